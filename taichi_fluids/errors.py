"""The project's errors. ``SceneError``: input refused before any compute (a scene, a
scene file, a method's option, a call's argument), its message naming the field, the
value and a fix; ``UnstableParameters`` is the one for parameters that would blow up.
``RunError``: a run that failed while running, ``SimulationDiverged`` the one that
blew up (when and where, the last good state kept)."""

import math
import numbers


class SceneError(ValueError):
    """Input refused before any field is allocated: the field, the value and the fix."""


class UnstableParameters(SceneError):
    """The requested parameters would run into instability or large error; raised
    before any field is allocated, with the reason and the fix."""


class RunError(RuntimeError):
    """A run that failed while running: what happened, when and where, what to change."""


class SimulationDiverged(RunError):
    """The run became non-finite or too fast; the last good state was restored."""


def number(what, value, unit="", low=None, strict=True, example="", high=None):
    """``value`` as a float where it is a finite real number (not a string or a bool)
    above ``low`` (at least ``low`` where not ``strict``) and at most ``high`` in
    magnitude; else SceneError naming ``what``, the value, the unit and an
    ``example``."""
    hint = ", ".join(s for s in (unit, example and f"e.g. {example}") if s)
    hint = f" ({hint})" if hint else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SceneError(f"{what}={value!r} must be a number{hint}, not a {type(value).__name__}")
    v = float(value)
    if not math.isfinite(v):
        raise SceneError(f"{what}={value!r} must be a finite number{hint}")
    if low is not None and (v <= low if strict else v < low):
        bound = "positive" if low == 0 and strict else f"{'above' if strict else '≥'} {low:g}"
        raise SceneError(f"{what}={value!r} must be {bound}{hint}")
    if high is not None and abs(v) > high:
        raise SceneError(f"{what}={value!r} is past any physical value: at most {high:g} in magnitude{hint}")
    return v


def whole(what, value, low=0, unit=""):
    """``value`` as an int where it is a whole number (an int, or a float without a
    fraction) of at least ``low``; else SceneError naming ``what``, the value and the
    ``unit``."""
    integral = isinstance(value, numbers.Integral) or (
        isinstance(value, numbers.Real) and math.isfinite(value) and float(value).is_integer()
    )
    if isinstance(value, bool) or not integral or value < low:
        raise SceneError(f"{what}={value!r} must be a whole number{unit and ' of ' + unit} ≥ {low}")
    return int(value)
