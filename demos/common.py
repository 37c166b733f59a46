"""What the mixing demos share: their scene file and default resolutions, the 3D
version of a 2D scene, the command line, and the run itself (the solver for a
method, the fluids' fields after each chunk of steps, the summary)."""

import argparse
import dataclasses
import time
from pathlib import Path

import taichi_fluids as tf
from taichi_fluids.analysis import fluid_fractions


def scene_file(name, lbm_3d, sph_3d):
    """The package scene ``name`` (``scenefile.builtin``): its Scene, its [run] table, and the default resolution
    per (method, dim): 2D from the file's [run] table, 3D as given."""
    base, run = tf.scenefile.load(name)
    resolution = {
        ("lbm", 2): run["lbm"]["resolution"],
        ("lbm", 3): lbm_3d,
        ("sph", 2): round(base.size[0] / run["sph"]["spacing"]),
        ("sph", 3): sph_3d,
    }
    return base, run, resolution


def extrude(base, depth, periodic=False, **changes):
    """A 2D scene ``depth`` deep along z (periodic there, or walled): its circular
    regions become spheres at mid-depth, gravity gains a zero z component, and
    ``changes`` replace any other field."""
    regions = [
        tf.Region(r.fluid, tf.Sphere(r.shape.center + (depth / 2,), r.shape.radius)) for r in base.regions
    ]
    boundary = {**base.boundary, "z": "periodic"} if periodic else base.boundary
    return dataclasses.replace(
        base,
        **{
            "size": base.size + (depth,),
            "regions": regions,
            "boundary": boundary,
            "gravity": base.gravity + (0.0,),
            **changes,
        },
    )


def arguments(doc, resolution, snapshots=8, out="out/demo"):
    """The demos' command line: --dim, --method, --arch, --resolution (defaults per
    (method, dim) in ``resolution``), --steps, --snapshots, --out."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2)
    ap.add_argument(
        "--method",
        choices=tf.METHODS,
        default="lbm",
        help="lbm: lattice phase field; sph: density-contrast particles",
    )
    ap.add_argument(
        "--arch", default=None, help="cpu, gpu, cuda, vulkan, metal (default: cpu or $TAICHI_FLUIDS_ARCH)"
    )
    ap.add_argument(
        "--resolution",
        type=int,
        default=None,
        help="cells (lbm) or particles (sph) along x; default "
        + ", ".join(f"{m} {d}D {n}" for (m, d), n in resolution.items()),
    )
    ap.add_argument("--steps", type=int, default=None, help="time steps (default: the scene's duration)")
    ap.add_argument("--snapshots", type=int, default=snapshots)
    ap.add_argument("--out", default=out)
    return ap


class Run:
    """``scene`` with the method the command line ``args`` ask for (``resolution``: the
    defaults per (method, dim), cells or particles along x), advanced in
    ``args.snapshots`` chunks of ``settings['duration']`` (at most ``args.steps``
    steps), with the solver options of the scene file's [run] table ``settings``
    other than its resolution or spacing; snapshots go to ``out``. Iterate for (steps
    done, seconds stepping); ``snapshot(prefix)`` writes the pictures and gives each
    fluid's concentration (or share of the particles) per cell and the solid mask."""

    def __init__(self, scene, args, resolution, settings):
        self.scene, self.method = scene, args.method
        duration = settings["duration"]
        options = {
            k: v for k, v in settings.get(self.method, {}).items() if k not in ("resolution", "spacing")
        }
        self.sim = tf.simulate(
            scene,
            method=self.method,
            resolution=args.resolution or resolution[args.method, args.dim],
            **options,
        )
        fixed = self.sim.steps_in(duration)
        steps = fixed if args.steps is None else args.steps if fixed is None else min(fixed, args.steps)
        print(
            f"{duration:g} s in "
            + (
                f"{steps} steps of {self.sim.dt:.3g} s"
                if fixed is not None
                else "adaptive steps" + (f" (at most {steps})" if steps else "")
            )
        )
        self._chunks = self.sim.chunks(duration, args.snapshots, max_steps=args.steps)
        self.out = Path(args.out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.start, self.wall = self.sim.amounts(), time.perf_counter()
        self.steps, self.seconds = 0, 0.0

    def __iter__(self):
        for steps, seconds in self._chunks:
            self.steps, self.seconds = steps, seconds
            yield steps, seconds

    def snapshot(self, prefix):
        """``OUT/<prefix>_<steps>.png``, the fluids in their colours (in 3D the mid-plane
        z slice, and ``OUT/view_<steps>.png``, the 3D view); returns the fractions and
        the solid mask."""
        fields = self.sim.fields()
        c, solid = fluid_fractions(self.sim, fields)
        tf.render.fluids_snapshot(
            c,
            self.out / f"{prefix}_{self.steps:06d}.png",
            mask=solid,
            colors=tf.render.fluid_colors(self.scene),
        )
        if self.scene.dim == 3:
            tf.render3d.view(self.sim, self.out / f"view_{self.steps:06d}.png", fields)
        return c, solid

    def progress(self):
        """The time-step part of a chunk's line: an adaptive step and its active limit."""
        return f"  dt {self.sim.dt:.2e} s ({self.sim.limit} limit)" if self.sim.limit else ""

    def report(self, arch, *lines):
        """Print the summary: the demo's own ``lines``, each fluid's mass drift and
        whether its exact total held, the throughput, where the snapshots are; returns
        the drifts."""
        end = self.sim.amounts()
        drift = {k: abs(end[k].mass / a.mass - 1) for k, a in self.start.items()}
        held = all(end[k].exact == a.exact for k, a in self.start.items())
        print("\nsummary")
        for line in lines:
            print(f"  {line}")
        print(
            "  amount drift: "
            + ", ".join(f"{k} {v:.1e}" for k, v in drift.items())
            + f" (exact totals {'equal' if held else 'differ'})"
        )
        print(
            f"  {self.scene.dim}D {self.method}, {self.sim.points} {self.sim.POINTS}, {self.steps} steps "
            f"on {arch}: {self.sim.points * self.steps / self.seconds / 1e6:.3g} {self.sim.RATE_UNIT}, "
            f"wall time {time.perf_counter() - self.wall:.1f} s"
        )
        print(f"  snapshots in {self.out}/")
        return drift
