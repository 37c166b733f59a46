"""The stability maps (``taichi_fluids.stability``, ``benchmarks/stability.py``)
and the up-front refusals: an input is refused exactly where its run blows up.
The committed maps are checked whole; a sample of inputs on both sides of each
boundary is run again here."""
import json
from pathlib import Path

import pytest

from taichi_fluids import stability

MAPS = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "stability.json"
# particle inputs that blow up although nothing in them predicts it: Mon92 at ratio
# 10 (runs at 20 and 30 across, blows up at the map's 10) and MCG03 at ratio 1 (its
# tank leaks through the floor 0.4-0.75 s in; its square drop runs)
UNPREDICTED = {("mon92", 10.0), ("mcg03", 1.0)}


def test_committed_maps_refuse_exactly_what_blows_up():
    maps = json.loads(MAPS.read_text())
    assert len(maps["lbm"]) == len(stability.TAU_EXCESS) * len(stability.RATIOS) * len(
        stability.SIGMAS) * len(stability.COLLISIONS)
    assert len(maps["sph"]) == len(stability.RATIOS) * len(stability.DT_FACTORS) * len(stability.FORMULATIONS)
    for name, points in maps.items():
        refused_stable = [p["inputs"] for p in points if p["refused"] and p["stable"]]
        assert not refused_stable, (name, refused_stable)
        holes = {(p["inputs"].get("formulation"), p["inputs"]["ratio"]) for p in points
                 if not p["refused"] and not p["stable"]}
        assert holes <= (UNPREDICTED if name == "sph" else set()), (name, holes)
    assert sum(p["refused"] is not None for p in maps["lbm"]) >= 40   # the map reaches past the bounds


@pytest.mark.parametrize("tau_excess, ratio, sigma, collision, refused", [
    (0.003, 10.0, 0.01, "bgk", True), (0.01, 10.0, 0.01, "bgk", False),       # BGK, unequal densities
    (0.03, 100.0, 0.01, "bgk", True), (0.1, 100.0, 0.01, "bgk", False),       # BGK above ratio 10
    (0.001, 1.0, 0.01, "trt", True), (0.003, 1.0, 0.01, "trt", False),       # capillary speed 30 / 10
    (0.1, 1.0, 0.1, "trt", True), (0.3, 1.0, 0.1, "trt", False),             # σ/ρ̄ = 0.1
    (0.001, 1000.0, 0.01, "trt", False),                                     # TRT at ratio 1000, τ - ½ = 10⁻³
])
def test_lattice_refusals_match_the_runs(tau_excess, ratio, sigma, collision, refused):
    p = stability.lattice_point(tau_excess, ratio, sigma, collision)
    assert (p.refused is not None) == refused, p.refused
    assert p.stable != refused, p.reason


@pytest.mark.parametrize("ratio, dt_factor, formulation, refused", [
    (10.0, 1.0, "mcg03", True), (100.0, 1.0, "mon92", True), (10.0, 1.0, "sp08", False),
    (1.0, 4.0, "sp08", False),
])
def test_particle_refusals_match_the_runs(ratio, dt_factor, formulation, refused):
    p = stability.particle_point(ratio, dt_factor, formulation)
    assert (p.refused is not None) == refused, p.refused
    assert p.stable != refused, p.reason
