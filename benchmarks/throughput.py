"""Lattice Boltzmann throughput (MLUPS) beside the memory-bandwidth roofline.

The roofline is measured in the same run: a Taichi copy kernel over a large f32
array gives the bandwidth B (bytes read + written per second), and a fused step
that moves b bytes per cell (2·Q·4 in f32: D2Q9 72 B, D3Q19 152 B) can reach at
most B / b cells per second. Medians over repeated timings.

    python benchmarks/throughput.py [--arch cuda] [--json results.json] [--quick]
"""
import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import taichi as ti

import taichi_fluids as tf
from taichi_fluids import runtime
from taichi_fluids.cli import taichi_version
from taichi_fluids.lbm.lattice import for_dim

CASES = [  # (dimension, cells per side, collision)
    (2, 512, "bgk"), (2, 1024, "bgk"), (3, 128, "bgk"), (2, 512, "trt"), (3, 128, "trt")]
QUICK = [(2, 64, "bgk"), (3, 16, "bgk")]


def timed(fn, reps):
    """Median wall time of ``fn`` over ``reps`` runs, synchronised with the device."""
    fn()
    ti.sync()
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ti.sync()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bandwidth(n_floats, reps):
    """Copy bandwidth in bytes/s (read + write) over ``n_floats`` f32 values."""
    src = ti.field(ti.f32, shape=n_floats)
    dst = ti.field(ti.f32, shape=n_floats)

    @ti.kernel
    def copy():
        for i in src:
            dst[i] = src[i]

    src.fill(1.0)
    return 2 * 4 * n_floats / timed(copy, reps)


def lbm_mlups(dim, n, collision, steps, reps):
    scene = tf.Scene(size=(1.0,) * dim, fluids=[tf.Fluid("water")],
                     boundary={a: "periodic" for a in "xyz"[:dim]})
    sim = tf.simulate(scene, resolution=n, collision=collision, velocity=0.0,
                      check_every=0, verbose=False)
    t = timed(lambda: sim.step(steps), reps)
    return n ** dim * steps / t / 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", default=None)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="tiny sizes: checks the harness only")
    ap.add_argument("--json", default=None, help="write the results here")
    args = ap.parse_args(argv)
    arch = tf.init(args.arch)
    cases = QUICK if args.quick else CASES
    bw = bandwidth(2 ** 20 if args.quick else 2 ** 26, args.reps)
    rows = []
    print(f"taichi_fluids {tf.__version__}, Taichi {taichi_version()}, arch {arch}, "
          f"{platform.machine()} {platform.processor() or ''}".rstrip())
    print(f"copy bandwidth {bw / 1e9:.1f} GB/s\n")
    print(f"{'lattice':8} {'cells':>10} {'coll':>4} {'MLUPS':>9} {'roofline':>9} {'% roof':>7}")
    for dim, n, collision in cases:
        lat = for_dim(dim)
        steps = max(2, int(2e7 // n ** dim)) if not args.quick else 5
        mlups = lbm_mlups(dim, n, collision, steps, args.reps)
        roof = bw / lat.bytes_per_cell / 1e6
        rows.append(dict(lattice=lat.name, cells=f"{n}^{dim}", collision=collision.upper(),
                         precision=runtime.precision(), mlups=mlups,
                         bytes_per_cell=lat.bytes_per_cell, roofline_mlups=roof,
                         percent_of_roofline=100 * mlups / roof))
        print(f"{lat.name:8} {f'{n}^{dim}':>10} {collision.upper():>4} {mlups:9.1f} {roof:9.1f} "
              f"{100 * mlups / roof:6.1f}%")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(dict(
            arch=arch, taichi=taichi_version(), version=tf.__version__, machine=platform.machine(),
            python=sys.version.split()[0], date=time.strftime("%Y-%m-%d"), reps=args.reps,
            bandwidth_gb_s=bw / 1e9, rows=rows), indent=2))
    return rows


if __name__ == "__main__":
    main()
