"""Peers measured in the same run as ours, on the same machine, each printed as
a ratio to ours (``pip install -e ".[peers]"``; a peer that is not installed is
skipped with a note):

- lbmpy (pystencils' generated C, OpenMP on every core): D2Q9 and D3Q19 BGK in a
  periodic box, f32, MLUPS, against ``throughput.py``'s single-phase box;
- SPlisHSPlasH (pysplishsplash): its 3D dam break with WCSPH, fluid
  particle-steps per second, against our SP08 step in a 3D two-layer tank of
  about 10⁴ particles (``throughput.py``; neighbour counts alike).

    python benchmarks/peers/peers.py [--reps 3] [--json benchmarks/results/peers.json]
"""
import argparse
import importlib.util
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
import throughput  # noqa: E402  (benchmarks/throughput.py: our side)

import taichi_fluids as tf  # noqa: E402


def lbmpy_mlups(dim, n, steps, reps):
    """Median MLUPS of lbmpy's SRT (BGK) kernel, f32, periodic box of n^dim cells."""
    import pystencils as ps
    from lbmpy import LBMConfig, LBStencil, Method, Stencil
    from lbmpy.lbstep import LatticeBoltzmannStep
    stencil = Stencil.D2Q9 if dim == 2 else Stencil.D3Q19
    step = LatticeBoltzmannStep(domain_size=(n,) * dim, periodicity=True,
                                lbm_config=LBMConfig(stencil=LBStencil(stencil), method=Method.SRT,
                                                     relaxation_rate=1.8),
                                optimization={"target": ps.Target.CPU, "openmp": os.cpu_count(),
                                              "double_precision": False})
    step.run(10)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        step.run(steps)
        times.append(time.perf_counter() - t0)
    return n ** dim * steps / statistics.median(times) / 1e6


def splishsplash_rate(simulated, reps):
    """Median fluid particle-steps per second of SPlisHSPlasH's WCSPH dam break
    (in a subprocess; the wheel's GL libraries preloaded, see splishsplash_dambreak.py)."""
    libs = Path(importlib.util.find_spec("pysplishsplash").origin).parent / "pysplishsplash.libs"
    preload = ":".join(str(p) for p in sorted(libs.glob("libGL*.so*")) if "GLU" not in p.name)
    rates, particles = [], 0
    for _ in range(reps):
        r = subprocess.run([sys.executable, str(HERE / "splishsplash_dambreak.py"), str(simulated)],
                           capture_output=True, text=True, env=dict(os.environ, LD_PRELOAD=preload))
        line = next((l for l in r.stdout.splitlines() if l.startswith("{")), None)
        if line is None:
            raise RuntimeError(f"SPlisHSPlasH failed (exit {r.returncode}): {r.stderr[-300:]}")
        run = json.loads(line)
        particles = run["particles"]
        rates.append(run["particles"] * run["steps"] / run["seconds"])
    return particles, statistics.median(rates)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    arch = tf.init("cpu", quiet=True)
    results = {"machine": {"cores": os.cpu_count(), "backend": arch}, "pairs": []}

    def pair(name, peer, ours, unit):
        results["pairs"].append({"case": name, "peer": peer, "ours": ours, "unit": unit})
        print(f"{name:44} peer {peer:8.3g}  ours {ours:8.3g} {unit}   ours/peer {ours / peer:.2f}")

    if importlib.util.find_spec("lbmpy"):
        for dim, n, steps in ((2, 512, 200), (3, 128, 40)):
            ours = throughput.lbm_mlups(1, dim, n, "bgk", False, steps, args.reps)
            pair(f"lbmpy D{dim}Q{9 if dim == 2 else 19} BGK {n}^{dim} f32", lbmpy_mlups(dim, n, steps, args.reps),
                 ours, "MLUPS")
    else:
        print("lbmpy is not installed: skipped (pip install lbmpy)")
    if importlib.util.find_spec("pysplishsplash"):
        particles, peer = splishsplash_rate(0.25, args.reps)
        n, ours = throughput.sph_rate(3, 22, 200, args.reps)
        pair(f"SPlisHSPlasH WCSPH dam break ({particles} / our {n})", peer / 1e6, ours / 1e6,
             "M particle-steps/s")
    else:
        print("pysplishsplash is not installed: skipped (pip install pysplishsplash)")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
