"""What the mixing demos share: the solver for a method, the fluids' fields it
yields after each chunk of steps, snapshots and the summary line."""
import argparse
import time

import numpy as np

import taichi_fluids as tf
from taichi_fluids.analysis import particle_fractions


def arguments(doc, resolution, snapshots=8, out="out/demo"):
    """The demos' command line: --dim, --method, --arch, --resolution (defaults per
    (method, dim) in ``resolution``), --steps, --snapshots, --out."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2)
    ap.add_argument("--method", choices=tf.METHODS, default="lbm",
                    help="lbm: lattice phase field; sph: density-contrast particles")
    ap.add_argument("--arch", default=None, help="cpu, gpu, cuda, vulkan, metal (default: cpu "
                    "or $TAICHI_FLUIDS_ARCH)")
    ap.add_argument("--resolution", type=int, default=None,
                    help="cells (lbm) or particles (sph) along x; default "
                    + ", ".join(f"{m} {d}D {n}" for (m, d), n in resolution.items()))
    ap.add_argument("--steps", type=int, default=None, help="time steps (default: the scene's duration)")
    ap.add_argument("--snapshots", type=int, default=snapshots)
    ap.add_argument("--out", default=out)
    return ap


class Run:
    """A scene on the lattice or with particles, advanced in ``snapshots`` chunks
    of the duration (or of ``steps`` steps), with the solver options of the scene
    file's [run] table ``settings`` other than its resolution or spacing: iterate
    for (steps done, seconds stepping); ``fractions()`` gives each fluid's concentration (or share of the
    particles) per cell and the solid mask."""

    def __init__(self, scene, method, resolution, duration, snapshots, steps=None, settings=None):
        self.scene, self.method = scene, method
        options = {k: v for k, v in (settings or {}).get(method, {}).items()
                   if k not in ("resolution", "spacing")}
        if method == "lbm":
            self.sim = tf.simulate(scene, resolution=resolution, **options)
            total = steps if steps is not None else self.sim.units.steps(duration)
            print(f"{total} steps of {self.sim.units.dt:.3g} s")
            self._chunks = self.sim.chunks(total, snapshots)
            self.points, self.unit = int(np.prod(self.sim.shape)), "MLUPS"
        else:
            self.sim = tf.simulate(scene, method="sph", spacing=scene.size[0] / resolution, **options)
            print(f"{duration:g} s in adaptive steps" + (f" (at most {steps})" if steps is not None else ""))
            self._chunks = self.sim.chunks(duration, snapshots, max_steps=steps)
            self.points, self.unit = self.sim.n_fluid, "M particle-steps/s"
        self.start, self.wall = self.sim.amounts(), time.perf_counter()
        self.steps, self.seconds = 0, 0.0

    def __iter__(self):
        for self.steps, self.seconds in self._chunks:
            yield self.steps, self.seconds

    def fractions(self):
        if self.method == "lbm":
            f = self.sim.fields()
            return [f["concentration"][k.name] for k in self.scene.fluids], f["solid"]
        f = self.sim.fields()
        return particle_fractions(self.scene, f["position"], f["fluid"], self.sim.spacing)

    def progress(self):
        """The time-step part of a chunk's line (SPH: the step and its active limit)."""
        return f"  dt {self.sim.dt:.2e} s ({self.sim.limit} limit)" if self.method == "sph" else ""

    def summary(self, arch):
        """Each fluid's amount drift and whether it is exact, and the throughput line."""
        end = self.sim.amounts()
        names = [f.name for f in self.scene.fluids]
        if self.method == "lbm":
            drift = {k: abs(end[k] / self.start[k] - 1) for k in names}
            exact = f"integer totals {'equal' if end['integer_totals'] == self.start['integer_totals'] else 'differ'}"
        else:
            drift = {k: abs(end[k]["mass"] / self.start[k]["mass"] - 1) for k in names}
            exact = f"particle counts {'equal' if end == self.start else 'differ'}"
        unit = "cells" if self.method == "lbm" else "fluid particles"
        lines = [f"  amount drift: " + ", ".join(f"{k} {v:.1e}" for k, v in drift.items()) + f" ({exact})",
                 f"  {self.scene.dim}D {self.method}, {self.points} {unit}, {self.steps} steps on {arch}: "
                 f"{self.points * self.steps / self.seconds / 1e6:.1f} {self.unit}, "
                 f"wall time {time.perf_counter() - self.wall:.1f} s"]
        return drift, "\n".join(lines)
