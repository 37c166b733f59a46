"""Compile time of a 3D phase-field step: the seconds to the end of the first step
(uncached: the concentration, potential and fused step kernels are compiled) and of
the first read-out, for three fluids of which two mix in a periodic box
(``throughput.scene``), with Taichi's IR optimisations or without its advanced and
CFG passes (``--fewer-passes``: 3x faster to compile on the CPU, but it changed SPH
validation figures; docs/performance.md).

    python benchmarks/compile_time.py
    python benchmarks/compile_time.py --fewer-passes
"""

import argparse
import time

import taichi as ti
from throughput import scene

import taichi_fluids as tf


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", default=None)
    ap.add_argument("--resolution", type=int, default=32)
    ap.add_argument("--fewer-passes", action="store_true", help="Taichi's advanced and CFG optimisations off")
    args = ap.parse_args(argv)
    options = {"advanced_optimization": False, "cfg_optimization": False} if args.fewer_passes else {}
    arch = tf.init(args.arch, offline_cache=False, **options)
    sim = tf.simulate(scene(3, 3, mix=True), resolution=args.resolution, velocity=0.0, verbose=False)
    t0 = time.perf_counter()
    sim.step(1)
    ti.sync()
    t1 = time.perf_counter()
    sim.fields()
    t2 = time.perf_counter()
    sim.step(1)
    ti.sync()
    t3 = time.perf_counter()
    which = "without Taichi's advanced and CFG passes" if args.fewer_passes else "Taichi's defaults"
    print(
        f"{arch}, {which}: first step {t1 - t0:.1f} s, first read-out {t2 - t1:.1f} s, "
        f"next step {t3 - t2:.3f} s ({args.resolution}³, three fluids, two mixing)"
    )


if __name__ == "__main__":
    main()
