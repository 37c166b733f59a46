"""A drop falls through a lighter fluid onto a sharp wedge and splits in two.

Two immiscible fluids, a water-like drop (surface tension 0.072 N/m, a hundred
times the light fluid's density by default) released above a wedge in a closed
box (scenes/drop_split.toml), on the lattice (Cahn-Hilliard phase field, the
default) or with particles (density-contrast SPH). Prints the number of drops
over time (connected regions where the drop's concentration, or its share of
the particles, exceeds ½), each fluid's amount drift, throughput and wall time;
writes PNG snapshots.

    python demos/drop_split.py                   # 2D, CPU, under two minutes
    python demos/drop_split.py --dim 3 --arch gpu
    python demos/drop_split.py --method sph      # particles, 2D, CPU, about 4 minutes
"""
import dataclasses
from pathlib import Path

import common
import taichi_fluids as tf
from taichi_fluids.analysis import count_drops

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "drop_split.toml"
BASE, RUN = tf.scenefile.load(SCENE)
WIDTH = BASE.size[0]                                          # m
DURATION = RUN["duration"]                                    # s
RATIO = BASE.fluids[0].density / BASE.fluids[1].density      # drop / light fluid
RESOLUTION = {("lbm", 2): RUN["lbm"]["resolution"], ("lbm", 3): 96,
              ("sph", 2): round(WIDTH / RUN["sph"]["spacing"]), ("sph", 3): 32}


def scene(dim, ratio):
    """The scene file's, with the light fluid ``ratio`` times lighter than the drop;
    in 3D extruded by half its width along z (periodic), the drop in the middle."""
    drop, light = BASE.fluids
    fluids = [drop, dataclasses.replace(light, density=drop.density / ratio)]
    if dim == 2:
        return dataclasses.replace(BASE, fluids=fluids)
    depth, region = WIDTH / 2, BASE.regions[0]
    sphere = tf.Sphere(region.shape.center + (depth / 2,), region.shape.radius)
    return dataclasses.replace(BASE, size=BASE.size + (depth,), fluids=fluids,
                               regions=[tf.Region(region.fluid, sphere)], boundary={"z": "periodic"},
                               gravity=BASE.gravity + (0.0,))


def main(argv=None):
    ap = common.arguments(__doc__, RESOLUTION, out="out/drop_split")
    ap.add_argument("--ratio", type=float, default=RATIO,
                    help=f"density ratio drop/light fluid (default {RATIO:g})")
    args = ap.parse_args(argv)

    arch = tf.init(args.arch)
    sc = scene(args.dim, args.ratio)
    print(f"density ratio {args.ratio:g}")
    run = common.Run(sc, args.method, args.resolution or RESOLUTION[args.method, args.dim], DURATION,
                     args.snapshots, args.steps, RUN)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    history = []
    for steps, _ in run:
        c, solid = run.fractions()
        drops = count_drops(c[0], periodic=(2,) if args.dim == 3 else ())
        history.append((run.sim.time, drops))
        tf.render.fluids_snapshot(c[::-1], out / f"drop_{steps:06d}.png", mask=solid,
                                  colors=tf.render.FLUID_COLORS[:2])
        print(f"step {steps:6d}  t = {run.sim.time * 1e3:6.1f} ms  drops {drops}{run.progress()}")
    drift, lines = run.summary(arch)
    print("\nsummary")
    print(f"  drops over time: " + ", ".join(f"{t * 1e3:.0f} ms: {d}" for t, d in history))
    print(lines)
    print(f"  snapshots in {out}/")
    return history, drift


if __name__ == "__main__":
    main()
