"""Compile time of a 3D phase-field step: the seconds to the end of the first step
(uncached: the concentration, potential and fused step kernels are compiled) and of
the first read-out, for three fluids of which two mix in a periodic box
(``throughput.scene``), with the package's compile options (``runtime.COMPILE``) or
with Taichi's defaults.

    python benchmarks/compile_time.py                     # CPU, the package's options
    python benchmarks/compile_time.py --taichi-defaults   # Taichi's IR optimisations on
"""

import argparse
import time

import taichi as ti
from throughput import scene

import taichi_fluids as tf
from taichi_fluids import runtime


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", default=None)
    ap.add_argument("--resolution", type=int, default=32)
    ap.add_argument(
        "--taichi-defaults",
        action="store_true",
        help="Taichi's own IR optimisations on (runtime.COMPILE off)",
    )
    args = ap.parse_args(argv)
    options = {k: True for k in runtime.COMPILE} if args.taichi_defaults else {}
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
    which = "Taichi's defaults" if args.taichi_defaults else f"runtime.COMPILE {runtime.COMPILE}"
    print(
        f"{arch}, {which}: first step {t1 - t0:.1f} s, first read-out {t2 - t1:.1f} s, "
        f"next step {t3 - t2:.3f} s ({args.resolution}³, three fluids, two mixing)"
    )


if __name__ == "__main__":
    main()
