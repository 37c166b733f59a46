"""Speed against error for both methods: ``taichi_fluids.benchmark`` (see there),
the same as ``taichi-fluids bench``.

    python benchmarks/speed_vs_error.py [--quick] [--arch cuda] [--only laplace_lbm,tank_sph]
"""
import sys

from taichi_fluids.benchmark import main

if __name__ == "__main__":
    sys.exit(main())
