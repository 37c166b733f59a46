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
import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

import taichi_fluids as tf
from taichi_fluids.analysis import count_drops, particle_fractions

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


def lattice_run(sc, args, resolution):
    """The phase-field solver, its chunks of steps, the fluids' concentrations and
    solid mask, and the cells it updates each step."""
    sim = tf.simulate(sc, resolution=resolution)
    steps = args.steps if args.steps is not None else sim.units.steps(DURATION)
    print(f"density ratio {args.ratio:g}; {steps} steps of {sim.units.dt:.3g} s")

    def concentrations():
        f = sim.fields()
        return [f["concentration"][k.name] for k in sc.fluids], f["solid"]
    return sim, sim.chunks(steps, args.snapshots), concentrations, int(np.prod(sim.shape)), "MLUPS"


def particle_run(sc, args, resolution):
    """The SPH solver, its chunks of time, each fluid's share of the particles per cell
    and the obstacle mask, and the fluid particles it moves each step."""
    sim = tf.simulate(sc, method="sph", spacing=WIDTH / resolution)
    print(f"density ratio {args.ratio:g}; {DURATION:g} s in adaptive steps"
          + (f" (at most {args.steps})" if args.steps is not None else ""))

    def concentrations():
        f = sim.fields()
        return particle_fractions(sc, f["position"], f["fluid"], sim.spacing)
    return (sim, sim.chunks(DURATION, args.snapshots, max_steps=args.steps), concentrations,
            sim.n_fluid, "M particle-steps/s")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2)
    ap.add_argument("--method", choices=tf.METHODS, default="lbm",
                    help="lbm: lattice phase field; sph: density-contrast particles")
    ap.add_argument("--arch", default=None, help="cpu, gpu, cuda, vulkan, metal (default: cpu "
                    "or $TAICHI_FLUIDS_ARCH)")
    ap.add_argument("--resolution", type=int, default=None,
                    help="cells (lbm) or particles (sph) along x; default "
                    + ", ".join(f"{m} {d}D {n}" for (m, d), n in RESOLUTION.items()))
    ap.add_argument("--steps", type=int, default=None,
                    help=f"time steps (default: {DURATION} s simulated)")
    ap.add_argument("--ratio", type=float, default=RATIO,
                    help=f"density ratio drop/light fluid (default {RATIO:g})")
    ap.add_argument("--snapshots", type=int, default=8)
    ap.add_argument("--out", default="out/drop_split")
    args = ap.parse_args(argv)

    arch = tf.init(args.arch)
    resolution = args.resolution or RESOLUTION[args.method, args.dim]
    sc = scene(args.dim, args.ratio)
    run = lattice_run if args.method == "lbm" else particle_run
    sim, chunks, concentrations, points, rate = run(sc, args, resolution)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = [f.name for f in sc.fluids]
    start = sim.amounts()
    history, kernel_time, steps = [], 0.0, 0
    wall0 = time.perf_counter()
    for steps, kernel_time in chunks:
        c, solid = concentrations()
        drops = count_drops(c[0], periodic=(2,) if args.dim == 3 else ())
        history.append((sim.time, drops))
        tf.render.fluids_snapshot(c[::-1], out / f"drop_{steps:06d}.png", mask=solid,
                                  colors=tf.render.FLUID_COLORS[:2])
        limit = f"  dt {sim.dt:.2e} s ({sim.limit} limit)" if args.method == "sph" else ""
        print(f"step {steps:6d}  t = {sim.time * 1e3:6.1f} ms  drops {drops}{limit}")
    end = sim.amounts()
    if args.method == "lbm":
        drift = {k: abs(end[k] / start[k] - 1) for k in names}
        exact = f"integer totals {'equal' if end['integer_totals'] == start['integer_totals'] else 'differ'}"
    else:
        drift = {k: abs(end[k]["mass"] / start[k]["mass"] - 1) for k in names}
        exact = f"particle counts {'equal' if end == start else 'differ'}"
    print("\nsummary")
    print(f"  drops over time: " + ", ".join(f"{t * 1e3:.0f} ms: {d}" for t, d in history))
    print(f"  amount drift: " + ", ".join(f"{k} {v:.1e}" for k, v in drift.items()) + f" ({exact})")
    unit = "cells" if args.method == "lbm" else "fluid particles"
    print(f"  {args.dim}D {args.method}, density ratio {args.ratio:g}, {points} {unit}, {steps} steps "
          f"on {arch}: {points * steps / kernel_time / 1e6:.1f} {rate}, "
          f"wall time {time.perf_counter() - wall0:.1f} s")
    print(f"  snapshots in {out}/")
    return history, drift


if __name__ == "__main__":
    main()
