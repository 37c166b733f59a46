"""A drop falls through a lighter fluid onto a sharp wedge and splits in two.

Two immiscible fluids on the lattice (Cahn-Hilliard phase field): a water-like
drop (surface tension 0.072 N/m, a hundred times the light fluid's density by
default) released above a wedge in a closed box. Prints the number of drops
over time (connected regions where the drop's concentration exceeds ½), each
fluid's amount drift, throughput and wall time; writes PNG snapshots.

    python demos/drop_split.py                   # 2D, CPU, under two minutes
    python demos/drop_split.py --dim 3 --arch gpu
"""
import argparse
import time
from pathlib import Path

import numpy as np

import taichi_fluids as tf
from taichi_fluids.analysis import count_drops

WIDTH, HEIGHT = 0.016, 0.024          # m
RADIUS = 0.0025                      # m
NU = 1.0e-5                          # m²/s, both fluids (a syrupy drop keeps the lattice stable)


def scene(dim, ratio):
    drop = tf.Fluid("drop", density=1000.0, viscosity=NU)
    light = tf.Fluid("light", density=1000.0 / ratio, viscosity=NU)
    depth = (WIDTH / 2,) if dim == 3 else ()
    centre = (WIDTH / 2, HEIGHT - 1.6 * RADIUS) + ((WIDTH / 4,) if dim == 3 else ())
    boundary = {"z": "periodic"} if dim == 3 else {}
    return tf.Scene(size=(WIDTH, HEIGHT) + depth, fluids=[drop, light], fill="light",
                    pairs={("drop", "light"): tf.Immiscible(surface_tension=0.072)},
                    regions=[tf.Region("drop", tf.Sphere(centre, RADIUS))],
                    obstacles=[tf.Wedge(tip=(WIDTH / 2, 0.35 * HEIGHT), height=0.4 * HEIGHT,
                                        half_angle=15)],
                    boundary=boundary, gravity=(0.0, -9.81) + ((0.0,) if dim == 3 else ()))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2)
    ap.add_argument("--arch", default=None, help="cpu, gpu, cuda, vulkan, metal (default: cpu "
                    "or $TAICHI_FLUIDS_ARCH)")
    ap.add_argument("--resolution", type=int, default=None, help="cells along x (2D 128, 3D 96)")
    ap.add_argument("--steps", type=int, default=None, help="time steps (default: 0.09 s simulated)")
    ap.add_argument("--ratio", type=float, default=100.0, help="density ratio drop/light fluid")
    ap.add_argument("--snapshots", type=int, default=8)
    ap.add_argument("--out", default="out/drop_split")
    args = ap.parse_args(argv)

    arch = tf.init(args.arch)
    resolution = args.resolution or (128 if args.dim == 2 else 96)
    sim = tf.simulate(scene(args.dim, args.ratio), resolution=resolution)
    steps = args.steps if args.steps is not None else sim.units.steps(0.09)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = [f.name for f in sim.scene.fluids]
    start = sim.amounts()
    cells = int(np.prod(sim.shape))
    history, kernel_time = [], 0.0
    wall0 = time.perf_counter()
    print(f"density ratio {args.ratio:g}; {steps} steps of {sim.units.dt:.3g} s")
    for done, kernel_time in sim.chunks(steps, args.snapshots):
        f = sim.fields()
        c = f["concentration"]
        drops = count_drops(c["drop"], periodic=(2,) if args.dim == 3 else ())
        history.append((sim.time, drops))
        tf.render.fluids_snapshot([c[k] for k in reversed(names)], out / f"drop_{done:06d}.png",
                                  mask=f["solid"], colors=tf.render.FLUID_COLORS[:2])
        print(f"step {done:6d}  t = {sim.time * 1e3:6.1f} ms  drops {drops}")
    end = sim.amounts()
    drift = {k: abs(end[k] / start[k] - 1) for k in names}
    print("\nsummary")
    print(f"  drops over time: " + ", ".join(f"{t * 1e3:.0f} ms: {d}" for t, d in history))
    print(f"  amount drift: " + ", ".join(f"{k} {v:.1e}" for k, v in drift.items())
          + f" (integer totals {'equal' if end['integer_totals'] == start['integer_totals'] else 'differ'})")
    print(f"  {args.dim}D, density ratio {args.ratio:g}, {cells} cells, {steps} steps on {arch}: "
          f"{cells * steps / kernel_time / 1e6:.1f} MLUPS, wall time {time.perf_counter() - wall0:.1f} s")
    print(f"  snapshots in {out}/")
    return history, drift


if __name__ == "__main__":
    main()
