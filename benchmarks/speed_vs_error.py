"""Speed against error for both methods: ``taichi_fluids.studies.speed_vs_error``
(see there), the same as ``taichi-fluids bench``, writing into benchmarks/results
unless ``--out`` says otherwise (``--quick``: out/bench-quick).

    python benchmarks/speed_vs_error.py [--quick] [--arch cuda] [--only laplace_lbm,tank_sph]
"""

import sys
from pathlib import Path

from taichi_fluids.studies.speed_vs_error import main

RESULTS = Path(__file__).resolve().parent / "results"

if __name__ == "__main__":
    argv = sys.argv[1:]
    chosen = "--quick" in argv or any(a == "--out" or a.startswith("--out=") for a in argv)
    sys.exit(main(argv if chosen else [*argv, "--out", str(RESULTS)]))
