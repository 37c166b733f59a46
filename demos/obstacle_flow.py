"""Flow past a cylinder in a channel: vortex shedding (Re = U D / ν, 120 in 2D).

The channel (scenes/obstacle_flow.toml) is periodic along x with free-slip side
walls; a body force keeps the stream near 1 cm/s against the cylinder's drag. The viscosity follows from
the Reynolds number (water at Re = 120). Writes speed and vorticity snapshots
to --out and prints throughput.

    python demos/obstacle_flow.py                 # 2D, CPU
    python demos/obstacle_flow.py --dim 3 --arch gpu
"""

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np

import taichi_fluids as tf

BASE, RUN = tf.scenefile.load("obstacle_flow")
U0 = float(BASE.velocity.velocity[0])  # m/s
D = 2 * BASE.obstacles[0].radius  # m


def scene(dim, reynolds=120.0):
    """The scene file's channel (its body force balances the drag ½ C_d ρ U² D per
    unit depth) with ν = U0 D / Re; in 3D half as deep as high, periodic along z."""
    water = dataclasses.replace(BASE.fluids[0], viscosity=U0 * D / reynolds)
    if dim == 2:
        return dataclasses.replace(BASE, fluids=[water])
    return dataclasses.replace(
        BASE,
        size=BASE.size + (BASE.size[1] / 2,),
        fluids=[water],
        boundary={"x": "periodic", "y": "free_slip", "z": "periodic"},
        gravity=BASE.gravity + (0.0,),
        velocity=tf.scenefile.Uniform([U0, 0.0, 0.0]),
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2)
    ap.add_argument(
        "--arch", default=None, help="cpu, gpu, cuda, vulkan, metal (default: cpu or $TAICHI_FLUIDS_ARCH)"
    )
    ap.add_argument("--resolution", type=int, default=None, help="cells along x (2D 480, 3D 192)")
    ap.add_argument("--steps", type=int, default=None, help="time steps (2D 24000, 3D 3000)")
    ap.add_argument("--re", type=float, default=None, help="Reynolds number (2D 120, 3D 60)")
    ap.add_argument("--snapshots", type=int, default=6, help="number of snapshot times")
    ap.add_argument("--collision", default="bgk", choices=("bgk", "trt"))
    ap.add_argument("--out", default="out/obstacle_flow")
    args = ap.parse_args(argv)

    arch = tf.init(args.arch)
    resolution = args.resolution or (480 if args.dim == 2 else 192)
    steps = args.steps if args.steps is not None else (24000 if args.dim == 2 else 3000)
    reynolds = args.re or (120.0 if args.dim == 2 else 60.0)
    sim = tf.simulate(scene(args.dim, reynolds), resolution=resolution, collision=args.collision)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    cells = sim.points
    kernel_time = 0.0
    for done, kernel_time in sim.chunks(math.inf, args.snapshots, max_steps=steps):  # noqa: B007 (read after)
        f = sim.fields()
        for q, cmap in (("speed", "viridis"), ("vorticity", "coolwarm")):
            w = tf.render.quantity(f, q)
            lim = np.percentile(np.abs(w[~f["solid"]]), 99) if q == "vorticity" else None
            tf.render.snapshot(
                w,
                out / f"{q}_{done:06d}.png",
                cmap=cmap,
                mask=f["solid"],
                vmin=-lim if lim else None,
                vmax=lim,
                scale=2,
            )
        d = sim.diagnostics()
        print(
            f"step {done:6d}  t = {sim.time:7.3f} s  max speed {d['max_speed'] * 100:.2f} cm/s"
            f"  Ma {d['max_mach']:.3f}"
        )
    mlups = cells * steps / kernel_time / 1e6 if kernel_time else 0.0
    print(
        f"{args.dim}D {sim.lattice.name} {args.collision.upper()} on {arch}: {steps} steps of "
        f"{cells} cells in {kernel_time:.2f} s (with snapshot checks): {mlups:.1f} MLUPS; "
        f"snapshots in {out}/"
    )


if __name__ == "__main__":
    main()
