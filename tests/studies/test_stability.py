"""The stability maps (``taichi_fluids.studies.stability``, ``benchmarks/stability.py``)
and the up-front refusals: an input is refused exactly where its run blows up.
The committed maps are checked whole; a sample of inputs on both sides of each
boundary is run again here."""

import json
from pathlib import Path

import pytest

from taichi_fluids.studies import stability

MAPS = Path(__file__).resolve().parents[2] / "benchmarks" / "results" / "stability.json"
# particle inputs that blow up although nothing in them predicts it: Mon92 at ratio
# 10 (runs at 20 and 30 across, blows up at the map's 10) and MCG03 at ratio 1 (its
# tank leaks through the floor 0.4-0.75 s in; its square drop runs)
UNPREDICTED = {("mon92", 10.0), ("mcg03", 1.0)}
# the demo's falling drop with the Cahn-Hilliard phase field blows up where it lands at
# ratio 100 on 32 cells (it lands on 40, and on 32 with three times the viscosity) and
# at ratio 1000 at every resolution, time step (σ/ρ_light 0.05-0.5 in lattice units,
# Ma 0.016-0.1) and viscosity tried (τ - ½ up to 0.15); nothing in the inputs tells
# these apart from runs that land whole (the tests' water drop in air at ratio 1000)
UNPREDICTED_FALLS = {
    ("cahn-hilliard", 1.0, 100.0, 32),
    ("cahn-hilliard", 1.0, 1000.0, 32),
    ("cahn-hilliard", 1.0, 1000.0, 48),
    ("cahn-hilliard", 1.0, 1000.0, 64),
    ("cahn-hilliard", 1.0, 1000.0, 128),
}
# the splash with the pressure formulation runs away on the light side of the interface
# within 200 steps from Re = 1000 (τ - ½ = 0.003 in the liquid at 32 cells per
# diameter) and runs at 300 (0.009); the velocity formulation runs every point
UNPREDICTED_SPLASHES = {("pressure", 1000.0), ("pressure", 3000.0)}
# the sheared drop, started with the shear in the heavy drop too, blows up with the
# pressure formulation at ratio 100 below τ - ½ = 0.01 (TRT; the central moments pass
# 5U there) and at ratio 1000 at every τ up to 0.1 (BGK, TRT and central moments);
# the falling drop, the dam break and the demo run at those ratios and τ (with the
# Allen-Cahn phase field the sheared drop at 1000 runs from τ - ½ = 0.1)
UNPREDICTED_SHEAR = {("pressure", 100.0), ("pressure", 1000.0)}
# refused although it ran: the capillary wave with BGK below a mobility growth g of ½ is
# held to TRT's coupling bound (it ran K = 0.664 at g = ¼ and blew up at 0.672 at g = ⅛)
OVER_REFUSED = {(128, 0.025, 0.25, "bgk")}


def wave_key(inputs):
    return tuple(inputs[k] for k in ("resolution", "sigma", "growth", "collision"))


def fall_key(inputs):
    return tuple(inputs[k] for k in ("ratio", "resolution", "phase_equation", "viscosity_ratio"))


def splash_key(inputs):
    return tuple(inputs[k] for k in ("re", "we", "resolution", "collision", "formulation"))


def test_committed_maps_refuse_exactly_what_blows_up():
    """Each point of the committed maps put to the current code's refusals (no run:
    the up-front checks alone): every refused input blew up when run anyway, and every
    accepted one ran, but for the named holes. Loosening or tightening a refusal past
    a mapped point fails here."""
    maps = json.loads(MAPS.read_text())
    assert len(maps["lbm"]) == len(stability.TAU_EXCESS) * len(stability.RATIOS) * len(
        stability.SIGMAS
    ) * len(stability.COLLISIONS) * len(stability.LATTICE_FORMULATIONS)
    assert [fall_key(p["inputs"]) for p in maps["fall"]] == stability.falling_inputs()
    assert [splash_key(p["inputs"]) for p in maps["splash"]] == stability.splash_inputs()
    assert [wave_key(p["inputs"]) for p in maps["wave"]] == stability.wave_inputs()
    assert len(maps["sph"]) == len(stability.RATIOS) * len(stability.DT_FACTORS) * len(stability.FORMULATIONS)
    refused = {}
    for name, points in maps.items():
        refused[name] = [stability.refusal(name, p["inputs"]) is not None for p in points]
        refused_stable = [p["inputs"] for p, r in zip(points, refused[name]) if r and p["stable"]]
        if name == "wave":
            assert {wave_key(i) for i in refused_stable} == OVER_REFUSED
            assert all(r or p["stable"] for p, r in zip(points, refused[name])), "an accepted wave blew up"
            continue
        assert not refused_stable, (name, refused_stable)
        hole = {
            "lbm": lambda i: (i["formulation"], i["ratio"]),
            "fall": lambda i: (i["phase_equation"], i["viscosity_ratio"], i["ratio"], i["resolution"]),
            "splash": lambda i: (i["formulation"], i["re"]),
            "sph": lambda i: (i["formulation"], i["ratio"]),
        }[name]
        holes = {hole(p["inputs"]) for p, r in zip(points, refused[name]) if not r and not p["stable"]}
        named = {
            "lbm": UNPREDICTED_SHEAR,
            "fall": UNPREDICTED_FALLS,
            "splash": UNPREDICTED_SPLASHES,
            "sph": UNPREDICTED,
        }[name]
        assert holes <= named, (name, holes)
    assert sum(refused["lbm"]) >= 40  # the map reaches past the bounds
    assert sum(refused["sph"]) >= 20
    assert sum(refused["wave"]) >= 60 and sum(not r for r in refused["wave"]) >= 50
    landed = {fall_key(p["inputs"]) for p in maps["fall"] if p["stable"]}
    assert landed >= {(10.0, 32, "cahn-hilliard", 1.0), (100.0, 48, "cahn-hilliard", 1.0)}
    assert landed >= set(i for i in stability.falling_inputs() if i[2] == "allen-cahn")  # water in air
    assert all(p["stable"] for p in maps["splash"] if p["inputs"]["formulation"] == "velocity")


def test_the_recomputed_refusals_are_the_recorded_ones():
    """The refusals recorded when the maps ran are the current code's: a changed
    refusal means the maps are run again (benchmarks/stability.py)."""
    maps = json.loads(MAPS.read_text())
    changed = [
        (name, p["inputs"])
        for name, points in maps.items()
        for p in points
        if (stability.refusal(name, p["inputs"]) is not None) != (p["refused"] is not None)
    ]
    assert not changed, changed


@pytest.mark.parametrize(
    "tau_excess, ratio, sigma, collision, formulation, refused",
    [
        (0.003, 10.0, 0.01, "bgk", "pressure", True),
        (0.01, 10.0, 0.01, "bgk", "pressure", False),
        (0.03, 100.0, 0.01, "bgk", "pressure", True),
        (0.1, 100.0, 0.01, "bgk", "pressure", False),
        (0.01, 1.0, 0.1, "bgk", "pressure", True),
        (0.03, 1.0, 0.1, "bgk", "pressure", False),  # coupling K 3 / 1 (g = 1)
        (0.03, 1.0, 0.1, "trt", "pressure", True),
        (0.1, 1.0, 0.1, "trt", "pressure", False),  # K 1 / 0.3
        (0.01, 100.0, 0.01, "trt", "pressure", False),  # TRT at ratio 100, τ - ½ = 0.01
        (0.03, 10.0, 0.01, "trt", "density", True),
        (0.1, 10.0, 0.01, "trt", "density", False),
        (0.1, 100.0, 0.01, "trt", "density", True),
        (0.3, 100.0, 0.01, "trt", "density", False),
        (0.3, 1000.0, 0.01, "trt", "density", True),  # the density formulation's limits
        (0.001, 1.0, 0.1, "central", "pressure", False),  # K 30 (120 blew up at g = ½)
        (0.001, 100.0, 0.1, "central", "density", False),  # the density formulation at any τ
    ],
)
def test_lattice_refusals_match_the_runs(tau_excess, ratio, sigma, collision, formulation, refused):
    p = stability.lattice_point(tau_excess, ratio, sigma, collision, formulation)
    assert (p.refused is not None) == refused, p.refused
    assert p.stable != refused, p.reason


@pytest.mark.parametrize(
    "resolution, sigma, growth, collision, refused",
    [
        (64, 0.044, 0.5, "trt", True),  # K 0.548
        (64, 0.1, 1.0, "trt", False),  # K 0.469
        (64, 0.1, 0.5, "bgk", True),  # K 1.88
        (64, 0.07, 0.5, "bgk", False),  # K 1.1
        (64, 0.1, 0.25, "central", True),  # K 7.5
        (64, 0.07, 0.25, "central", False),  # K 4.4
    ],
)
def test_wave_refusals_match_the_runs(resolution, sigma, growth, collision, refused):
    """The capillary wave with a forced step and mobility on both sides of the
    coupling bound, per collision."""
    p = stability.wave_point(resolution, sigma, growth, collision)
    assert (p.refused is not None) == refused, p.refused
    assert p.stable != refused, p.reason


@pytest.mark.parametrize(
    "ratio, dt_factor, formulation, refused",
    [
        (10.0, 1.0, "mcg03", True),
        (100.0, 1.0, "mon92", True),
        (10.0, 1.0, "sp08", False),
        (1.0, 4.0, "sp08", False),
    ],
)
def test_particle_refusals_match_the_runs(ratio, dt_factor, formulation, refused):
    p = stability.particle_point(ratio, dt_factor, formulation)
    assert (p.refused is not None) == refused, p.refused
    assert p.stable != refused, p.reason


@pytest.mark.parametrize(
    "re, formulation, stable",
    [
        (3000.0, "velocity", True),  # the velocity formulation's hardest point
        (300.0, "pressure", True),
        (1000.0, "pressure", False),  # named: the pressure formulation's runaway
    ],
)
def test_splashes_at_ratio_1000_run_as_mapped(re, formulation, stable):
    """The drop splashing on a film at ratio 1000, We = 8000, 32 cells per diameter:
    accepted, and it runs (or blows up) as the map recorded."""
    p = stability.splash_point(re, 8000.0, 32, "central", formulation)
    assert p.refused is None and p.stable == stable, p.reason


@pytest.mark.slow
@pytest.mark.parametrize("ratio, resolution", [(10.0, 32), (100.0, 48)])
def test_the_demo_drop_lands_where_accepted(ratio, resolution):
    p = stability.falling_point(ratio, resolution)
    assert p.refused is None and p.stable, p.reason
