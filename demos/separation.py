"""Three immiscible fluids start as an emulsion and separate into layers.

Drops of oil (800 kg/m³) and of a heavy fluid (1250 kg/m³) scattered through
water (scenes/separation.toml) rise and sink under gravity, merge, and settle
as three layers: heavy at the bottom, water in the middle, oil on top. Prints
each fluid's mean height over time and, at the end, how much of each fluid lies
in its layer (the band of the box its volume would fill, in density order);
writes PNG snapshots.

    python demos/separation.py                   # 2D lattice, CPU
    python demos/separation.py --method sph      # particles
    python demos/separation.py --dim 3 --arch gpu
"""

import common
import numpy as np

import taichi_fluids as tf

BASE, RUN, RESOLUTION = common.scene_file("separation", lbm_3d=48, sph_3d=24)


def scene(dim):
    """The scene file's; in 3D a slab a quarter as deep (periodic along z) with the
    drops as spheres on its mid-plane."""
    return BASE if dim == 2 else common.extrude(BASE, BASE.size[0] / 4, periodic=True)


def heights(c, height):
    """Each fluid's mean height (m) from its concentration per cell."""
    y = (np.arange(c[0].shape[1]) + 0.5) * height / c[0].shape[1]
    shape = (1, -1) + (1,) * (c[0].ndim - 2)
    return [float((ci * y.reshape(shape)).sum() / ci.sum()) for ci in c]


def layered(c, densities):
    """The share of each fluid found in its layer: the fluids stacked by density,
    each in the band its amount fills."""
    amounts = np.array([ci.sum() for ci in c])
    order = np.argsort(densities)[::-1]  # densest at the bottom
    rows = [ci.sum(axis=tuple(d for d in range(ci.ndim) if d != 1)) for ci in c]
    n = len(rows[0])
    edges = np.concatenate([[0.0], np.cumsum(amounts[order]) / amounts.sum()]) * n
    share = {}
    for k, lo, hi in zip(order, edges[:-1], edges[1:]):
        y = np.arange(n) + 0.5
        share[int(k)] = float(rows[k][(y >= lo) & (y < hi)].sum() / amounts[k])
    return [share[k] for k in range(len(c))]


def main(argv=None):
    args = common.arguments(__doc__, RESOLUTION, snapshots=6, out="out/separation").parse_args(argv)
    arch = tf.init(args.arch)
    sc = scene(args.dim)
    names = [f.name for f in sc.fluids]
    run = common.Run(sc, args, RESOLUTION, RUN)
    for steps, _ in run:
        c, solid = run.snapshot("separation")
        h = heights(c, sc.size[1])
        print(
            f"step {steps:6d}  t = {run.sim.time:6.3f} s  mean height "
            + ", ".join(f"{n} {v * 1e3:.1f} mm" for n, v in zip(names, h))
            + run.progress()
        )
    share = layered(c, [f.density for f in sc.fluids])
    drift = run.report(arch, "in their layers: " + ", ".join(f"{n} {s:.0%}" for n, s in zip(names, share)))
    return share, drift


if __name__ == "__main__":
    main()
