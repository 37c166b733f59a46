"""The contract both solvers keep: stepping in chunks, the blow-up guard, the state,
each fluid's amount and the diagnostics, so that demos, the command line and the
studies call the lattice and the particles alike.

A solver provides ``_step_once()`` (one step; returns its time step in seconds),
``_state_fields()`` (the Taichi fields that carry the state from step to step),
``_blowup()`` (what went wrong, or None), ``steps_in(duration)`` (the steps a
fixed time step takes for ``duration``, None for an adaptive one), ``amounts()``,
``fields()`` and ``describe()``; everything else lives here. A solver may also run
several steps per call (``_steps``) and keep the last good state on the device
(``_keep_state``, ``_restore_state``).
"""

import math
import time
from dataclasses import dataclass
from typing import Dict, Iterator, Optional, Tuple

import numpy as np
import taichi as ti

from .errors import SceneError, SimulationDiverged, number, whole

GRAPH_STEPS = 16  # steps a solver may run per call from Python (a compute graph; even)


@dataclass(frozen=True)
class Amount:
    """One fluid's amount: its ``mass`` (kg; per metre of depth in 2D) and ``exact``,
    the integer the method conserves exactly for it (particles, or the fluid's total
    concentration in fixed-point units on the lattice), or None where the amount is
    conserved to round-off only (a single fluid on the lattice)."""

    mass: float
    exact: Optional[int] = None


def _array_shape(field):
    """The shape of ``field.to_numpy()``: the field's, then a vector's or matrix's entries."""
    entries = {1: (getattr(field, "n", 0),), 2: (getattr(field, "n", 0), getattr(field, "m", 0))}
    return tuple(field.shape) + entries.get(getattr(field, "ndim", 0), ())


class Simulation:
    """What every solver answers. ``RATE_UNIT`` names the throughput of ``points``
    (cells or fluid particles) advanced per step; every ``check_every`` steps the
    state is checked for blow-up and kept as the last good state."""

    RATE_UNIT = ""
    POINTS = ""  # what ``points`` counts
    limit = None  # the time-step limit active in the last step, where adaptive
    scene = None
    plan = None
    points = 0
    check_every = 0
    steps_done = 0
    _time = 0.0

    # ------------------------------------------------------- what solvers provide
    def _step_once(self) -> float:
        raise NotImplementedError

    def _state_fields(self) -> Dict[str, object]:
        raise NotImplementedError

    def _blowup(self) -> Optional[Tuple[str, str]]:
        """(what went wrong and where, what to change), or None for a healthy state."""
        raise NotImplementedError

    def _hot_spot(self) -> str:
        """Where the present (restored) state is fastest, as a clause for the divergence
        messages ("" where a solver does not say, or nothing moves): often where a
        blow-up grows from."""
        return ""

    def steps_in(self, duration: float) -> Optional[int]:
        """Steps covering ``duration`` seconds with a fixed time step; None when adaptive."""
        return None

    def amounts(self) -> Dict[str, Amount]:
        raise NotImplementedError

    def fields(self) -> dict:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError

    def _diagnostics(self) -> dict:
        """The solver's own entries of ``diagnostics()``."""
        return {}

    # ------------------------------------------------------------------ stepping
    @property
    def time(self) -> float:
        """Simulated seconds."""
        return self._time

    def _steps(self, n: int) -> None:
        """``n`` steps with no check between them (a solver may run them in fewer calls)."""
        for _ in range(n):
            self._time += self._step_once()

    def step(self, n: int = 1) -> "Simulation":
        """Advance ``n`` time steps (a whole number ≥ 0), checking for blow-up every
        ``check_every`` steps."""
        n = whole("step: n", n)
        while n > 0:
            k = n if not self.check_every else min(n, self.check_every - self.steps_done % self.check_every)
            self._steps(k)
            self.steps_done += k
            n -= k
            if self.check_every and self.steps_done % self.check_every == 0:
                self._check()
        return self

    def advance(self, t: float, max_steps: Optional[int] = None) -> "Simulation":
        """Advance ``t`` simulated seconds (finite, ≥ 0; a fixed step: rounded to whole
        steps, at least one for t > 0; an adaptive one: the last step ends at or past
        it), at most ``max_steps`` steps."""
        t = number("advance: t", t, "s", 0, strict=False)
        return self._advance_to(self.time + t, max_steps, at_least=1 if t > 0 else 0)

    def advance_to(self, end: float, max_steps: Optional[int] = None) -> "Simulation":
        """Advance to simulated time ``end`` (finite; a fixed step: to the nearest step;
        an adaptive one: the last step ends at or past it), at most ``max_steps`` steps."""
        return self._advance_to(number("advance_to: end", end, "s"), max_steps)

    def _advance_to(self, end, max_steps, at_least=0):
        max_steps = None if max_steps is None else whole("max_steps", max_steps)
        fixed = self.steps_in(end - self.time)
        if fixed is not None:
            fixed = max(fixed, at_least)
            self.step(fixed if max_steps is None else min(fixed, max_steps))
        else:
            self._run((end, None if max_steps is None else self.steps_done + max_steps))
        return self

    def reached(self, end: float) -> bool:
        """Whether the run has reached simulated time ``end`` (a fixed step: to the
        nearest step)."""
        fixed = self.steps_in(end - self.time)
        return self.time >= end if fixed is None else fixed == 0

    def chunks(
        self, duration: float, count: int, max_steps: Optional[int] = None
    ) -> Iterator[Tuple[int, float]]:
        """Advance ``duration`` simulated seconds (at most ``max_steps`` steps) in
        ``count`` near-equal chunks, yielding after each the steps done so far and the
        seconds spent stepping (device synchronised); ``duration`` may be ``math.inf``
        with ``max_steps`` set."""
        first, seconds = self.steps_done, 0.0
        for target in self._targets(duration, count, max_steps):
            ti.sync()
            t0 = time.perf_counter()
            self._run(target)
            ti.sync()
            seconds += time.perf_counter() - t0
            yield self.steps_done - first, seconds

    def _targets(self, duration, count, max_steps):
        """Per chunk, the (end time, last step) to step to: a fixed step splits its
        steps evenly (to the nearest step), an adaptive one the time."""
        count = whole("chunks: count", count, 1)
        if duration != math.inf:
            duration = number("chunks: duration", duration, "s", 0, strict=False)
        max_steps = None if max_steps is None else whole("max_steps", max_steps)
        first, start = self.steps_done, self.time
        if not math.isfinite(duration) and max_steps is None:
            raise SceneError("an unbounded duration needs max_steps")
        fixed = self.steps_in(duration) if math.isfinite(duration) else None
        total = fixed if max_steps is None else max_steps if fixed is None else min(fixed, max_steps)
        return [
            (
                math.inf if fixed is not None else start + duration * k / count,
                None if total is None else first + round(total * k / count),
            )
            for k in range(1, count + 1)
        ]

    def _steps_short_of(self, end: float) -> int:
        """Steps that may be taken at once towards ``end``: all but the last of them
        surely end before it (an adaptive step: from the largest step it can take)."""
        return 1

    def _run(self, target):
        end, last = target
        if end == math.inf:
            self.step(last - self.steps_done)
            return
        while self.time < end and (last is None or self.steps_done < last):
            n = max(1, self._steps_short_of(end))
            self.step(n if last is None else min(n, last - self.steps_done))

    # ------------------------------------------------------- state and blow-ups
    def state(self) -> dict:
        """What later steps read from earlier ones, as numpy arrays and numbers:
        ``restore`` sets it back (a checkpoint is this state, saved)."""
        return {
            "steps_done": self.steps_done,
            "time": self.time,
            **{k: f.to_numpy() for k, f in self._state_fields().items()},
        }

    def restore(self, state: dict) -> None:
        """Set the solver to a ``state()`` taken from a solver of the same scene and options."""
        fields = self._state_fields()
        if set(state) - {"steps_done", "time"} != set(fields) or any(
            np.shape(state[k]) != _array_shape(f) for k, f in fields.items()
        ):
            raise SceneError(
                "this state is of another scene, method or size: restore it into a "
                "solver built with the same scene file and options"
            )
        for k, f in fields.items():
            f.from_numpy(state[k])
        self.steps_done, self._time = int(state["steps_done"]), float(state["time"])
        self._keep_good()

    def _keep_state(self):
        """Keep the present state as the last good one (a solver may keep it on the device)."""
        self._good = {k: f.to_numpy() for k, f in self._state_fields().items()}

    def _restore_state(self):
        """Set the state kept by ``_keep_state`` back."""
        for k, f in self._state_fields().items():
            f.from_numpy(self._good[k])

    def _keep_good(self):
        self._good_at = (self.steps_done, self._time)
        self._keep_state()

    def _back_to_good(self):
        """The last good state, step count and time back."""
        self._restore_state()
        self.steps_done, self._time = self._good_at

    def _check(self):
        problem = self._blowup()
        if problem is None:
            self._keep_good()
            return
        what, fix = problem
        self._back_to_good()
        step, t = self.steps_done, self.time
        raise SimulationDiverged(
            f"the run diverged by step {step + self.check_every} (t > {t:.4g} s): {what}; "
            f"state of step {step} restored{self._hot_spot()}. {fix}"
        )

    def _finite(self, fields: dict, place, within=None) -> dict:
        """``fields`` (a solver's read-out), if each of its float arrays is finite (and
        within ``within[key]`` = (lo, hi) for the read-outs it names); otherwise the
        last good state is restored and SimulationDiverged says which read-out is
        not, at which step and where (``place(index)`` of the array's first bad
        entry), so that no output takes it silently."""
        arrays = [
            (top, k, a)
            for top, v in fields.items()
            for k, a in (v.items() if isinstance(v, dict) else [(top, v)])
        ]
        for top, name, a in arrays:
            if not np.issubdtype(a.dtype, np.floating):
                continue
            bad = ~np.isfinite(a)
            lo, hi = (within or {}).get(top, (-np.inf, np.inf))
            with np.errstate(invalid="ignore"):
                bad |= (a < lo) | (a > hi)
            if bad.any():
                index = tuple(int(i) for i in np.argwhere(bad)[0])
                value = a[index]
                what = "not finite" if not np.isfinite(value) else f"{value:.3g}, outside [{lo:g}, {hi:g}]"
                step, t = self.steps_done, self.time
                self._back_to_good()
                raise SimulationDiverged(
                    f"the state of step {step} (t = {t:.4g} s) is {what}: {name} at "
                    f"{place(index)}; the run diverged after step {self.steps_done}, the last "
                    f"check (every {self.check_every} steps), whose state is restored{self._hot_spot()}"
                )
        return fields

    # ---------------------------------------------------------------- read-outs
    def diagnostics(self) -> dict:
        """Step, time, each fluid's amount, and the solver's own figures."""
        return {"step": self.steps_done, "time": self.time, "amounts": self.amounts(), **self._diagnostics()}
