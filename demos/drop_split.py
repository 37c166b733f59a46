"""A drop falls through a lighter fluid onto a sharp wedge and splits in two.

Two immiscible fluids, a water-like drop (surface tension 0.072 N/m, a hundred
times the light fluid's density by default) released above a wedge in a closed
box (scenes/drop_split.toml), on the lattice (Cahn-Hilliard phase field, the
default) or with particles (density-contrast SPH). Prints the number of drops
over time (connected regions where the drop's concentration, or its share of
the particles, exceeds ½), each fluid's amount drift, throughput and wall time;
writes PNG snapshots.

    python demos/drop_split.py                   # 2D, CPU, about 15 s on two cores
    python demos/drop_split.py --dim 3 --arch gpu
    python demos/drop_split.py --method sph      # particles, 2D, CPU, about 4 minutes
    python demos/drop_split.py --ratio 1000 --viscosity-ratio 15   # water in air

Above a density ratio of 100 the lattice's phase field follows the conservative
Allen-Cahn equation by default (``phase_equation``), which holds water in air where
the Cahn-Hilliard step blows up on landing (docs/stability.md).
"""

import dataclasses

import common

import taichi_fluids as tf
from taichi_fluids.analysis import count_drops

BASE, RUN, RESOLUTION = common.scene_file("drop_split", lbm_3d=96, sph_3d=32)
WIDTH = BASE.size[0]  # m
DURATION = RUN["duration"]  # s
RATIO = BASE.fluids[0].density / BASE.fluids[1].density  # drop / light fluid


def scene(dim, ratio, viscosity_ratio=1.0):
    """The scene file's, with the light fluid ``ratio`` times lighter than the drop and
    ``viscosity_ratio`` times its kinematic viscosity; in 3D extruded by half its width
    along z (periodic), the drop in the middle."""
    drop, light = BASE.fluids
    fluids = [
        drop,
        dataclasses.replace(light, density=drop.density / ratio, viscosity=drop.viscosity * viscosity_ratio),
    ]
    if dim == 2:
        return dataclasses.replace(BASE, fluids=fluids)
    return common.extrude(BASE, WIDTH / 2, periodic=True, fluids=fluids)


def main(argv=None):
    ap = common.arguments(__doc__, RESOLUTION, out="out/drop_split")
    ap.add_argument(
        "--ratio", type=float, default=RATIO, help=f"density ratio drop/light fluid (default {RATIO:g})"
    )
    ap.add_argument(
        "--viscosity-ratio",
        type=float,
        default=1.0,
        help="kinematic viscosity light/drop fluid (default 1; air over water: 15)",
    )
    args = ap.parse_args(argv)

    arch = tf.init(args.arch)
    sc = scene(args.dim, args.ratio, args.viscosity_ratio)
    print(f"density ratio {args.ratio:g}, viscosity ratio {args.viscosity_ratio:g}")
    run = common.Run(sc, args, RESOLUTION, RUN)
    history = []
    for steps, _ in run:
        c, solid = run.snapshot("drop")
        drops = count_drops(c[0], periodic=(2,) if args.dim == 3 else ())
        history.append((run.sim.time, drops))
        print(f"step {steps:6d}  t = {run.sim.time * 1e3:6.1f} ms  drops {drops}{run.progress()}")
    drift = run.report(arch, "drops over time: " + ", ".join(f"{t * 1e3:.0f} ms: {d}" for t, d in history))
    return history, drift


if __name__ == "__main__":
    main()
