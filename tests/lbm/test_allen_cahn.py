"""The conservative Allen-Cahn phase field (``phase_equation='allen-cahn'``): its
interface profile, Laplace's law, exact amounts, water in air, and its refusals."""

import numpy as np
import pytest
from helpers import exact
from scipy.optimize import curve_fit

import taichi_fluids as tf
from taichi_fluids.lbm.energies import default_phase_equation
from taichi_fluids.physics import plan
from taichi_fluids.studies.validation import (
    NU,
    RHO,
    dam_break,
    drop,
    film_splash,
    film_splash_scene,
    laplace_lattice,
    max_speed,
    pressure_jump,
    rising_bubble,
    sigma_si,
)

AC = {"phase_equation": "allen-cahn"}
CH = {"phase_equation": "cahn-hilliard"}


def layer(n=80):
    """A flat interface across a periodic column 16 cells wide, n cells high."""
    dx = 1e-4
    return tf.Scene(
        size=(16 * dx, n * dx),
        fluids=[tf.Fluid("lower", RHO, NU), tf.Fluid("upper", RHO, NU)],
        pairs={("lower", "upper"): tf.Immiscible(0.01)},
        fill="upper",
        regions=[tf.Region("lower", tf.SDF(lambda p: p[..., 1] - (n / 2 + 0.3) * dx))],
        boundary={"x": "periodic"},
    )


def test_a_flat_interface_keeps_its_width_and_bounds():
    """Against the sharpening flux a flat interface relaxes to the tanh profile of the
    width asked for (4.055 cells for W = 4 after 4000 steps; the Cahn-Hilliard step's
    own minimiser is 3.90), c stays in [0, 1] to 5·10⁻⁴ (1 + 1.1·10⁻⁴ at the wall) and the
    amounts are exact."""
    sim = tf.simulate(layer(), resolution=16, velocity=0.05, verbose=False, **AC)
    totals = exact(sim.amounts())
    sim.step(4000)
    c = sim.lattice_fields()["concentration"]["lower"]
    y = np.arange(80) + 0.5
    (_, width), _ = curve_fit(lambda y, y0, w: 0.5 * (1 - np.tanh(2 * (y - y0) / w)), y, c[8], p0=(40, 4))
    assert width == pytest.approx(4.0, rel=0.02), width
    assert c.min() > -5e-4 and c.max() < 1 + 5e-4, (c.min(), c.max())
    assert np.abs(c - c[:1]).max() < 1e-6  # still flat
    assert exact(sim.amounts()) == totals
    assert "Allen-Cahn, M = 0.1" in sim.describe()


@pytest.mark.portable
@pytest.mark.parametrize("ratio", [1.0, 1000.0])
def test_laplace_law_and_a_quiet_drop(ratio):
    """A drop of radius 16 at rest: Δp is 6.4 % below σ/R at ratio 1 (the Cahn-Hilliard
    step: 0.8 %; the sharpened profile is not the free energy's minimiser) and 2.2 %
    at ratio 1000 with the velocity formulation (the pressure formulation: 6.4 %),
    spurious speeds below 10⁻⁴ (lattice)."""
    if ratio == 1.0:
        r = laplace_lattice(16, **AC)
        error, spurious = r.error, r.spurious
    else:
        sim = tf.simulate(drop(64, 16, ratio=ratio), resolution=64, velocity=0.0, verbose=False, **AC)
        sim.step(10_000)
        error = abs(pressure_jump(sim) / (sim.energy.surface_tension() / 16) - 1)
        spurious = max_speed(sim)
    low, high = (0.03, 0.08) if ratio == 1.0 else (0.0, 0.04)
    assert low < error < high and spurious < 1e-4, (error, spurious)


def test_water_column_collapses_in_air_like_martin_and_moyce():
    """The dam break at density ratio 833 (air's kinematic viscosity 15 times water's,
    water's raised to 5.3·10⁻⁵ m²/s at 24 cells per column width) with the central
    moments runs to T = 3.3, its surge front within 10 % of Martin & Moyce from T = 1.5
    (3.8 %; the pressure formulation: 5.8 %); with Cahn-Hilliard it blew up by T = 0.6
    in every setting."""
    r = dam_break(24, 833.0, collision="central", **AC)
    assert r.details["T"] > 3.29 and r.error < 0.10, (r.details, r.error)


def test_a_drop_splashing_on_a_film_spreads_like_josserand_and_zaleski():
    """A drop (64 cells across) hitting a film 0.2 D deep of its own liquid in air
    (ratio 1000, air's viscosity 15 times the liquid's), Re = 300, We = 1000, the
    central moments and the velocity formulation: after contact (delayed to Ut/D =
    0.13 by the gas cushion) the neck spreads as r/D = C √(Ut/D) with C = 1.15
    against Josserand & Zaleski's 1.1 until the ejecta sheet lands on the film
    (Ut/D = 0.43); the free fit's exponent is 0.30. Amounts exact, the run finite
    to Ut/D = 1."""
    r = film_splash(64, re=300.0, we=1000.0)
    assert r.error < 0.10, r.details["C_half"]
    assert 0.4 < r.details["until"] and 0.25 < r.details["exponent"] < 0.6, r.details
    assert r.details["t"][-1] > 0.99 and r.details["speed"] < 0.2
    start = tf.simulate(
        film_splash_scene(300.0, 1000.0), resolution=192, verbose=False, collision="central", **AC
    )
    assert exact(r.sim.amounts()) == exact(start.amounts())


def test_a_splash_at_reynolds_1000_runs_on_the_velocity_formulation():
    """The same splash at Re = 1000 on 32 cells across: the velocity formulation runs
    it to Ut/D = 1 (largest speed 0.038, lattice) and the neck spreads with C = 1.08
    (exponent 0.26); the pressure formulation ran away on the light side of the
    interface within 200 steps, and its message names the velocity formulation."""
    r = film_splash(32, re=1000.0, we=1000.0)
    assert r.error < 0.10 and 0.15 < r.details["exponent"] < 0.6, r.details
    assert r.details["t"][-1] > 0.99 and r.details["speed"] < 0.1, r.details
    start = tf.simulate(
        film_splash_scene(1000.0, 1000.0), resolution=96, verbose=False, collision="central", **AC
    )
    assert exact(r.sim.amounts()) == exact(start.amounts())
    with pytest.raises(tf.SimulationDiverged, match="formulation='velocity'"):
        film_splash(32, re=1000.0, we=1000.0, until=0.3, formulation="pressure")


def test_a_splash_in_3d_spreads_like_josserand_and_zaleski():
    """The splash in 3D (a quarter of the space, free-slip at x = 0 and z = 0), Re =
    300, We = 1000, 16 cells per diameter: the neck, measured along x at the z = 0
    side, spreads as r/D = 0.95 (Ut/D)^0.59 to Ut/D = 1 (C at ½ 0.89 against 1.1;
    1.05 at 24 cells, 1.14 at 32); amounts exact, the run finite."""
    r = film_splash(16, re=300.0, we=1000.0, dim=3)
    assert r.error < 0.25 and 0.4 < r.details["exponent"] < 0.8, r.details
    assert r.details["t"][-1] > 0.99 and r.details["speed"] < 0.1, r.details
    start = tf.simulate(
        film_splash_scene(300.0, 1000.0, dim=3), resolution=48, verbose=False, collision="central", **AC
    )
    assert exact(r.sim.amounts()) == exact(start.amounts())


def test_rising_bubble_follows_hysing_and_rises_smoothly():
    """Hysing et al.'s (2009) rising bubble, case 1 (density ratio 10), at 32 and 64
    cells across: the largest rise velocity 10.2 % / 2.0 % under their 0.2417 m/s,
    the centroid at t = 3 s 1.7 % / 0.9 % under their 1.0813 m; the rise velocity's
    wobble about a smooth curve (pressure waves between the lid and the floor)
    0.0021 / 0.0030 m/s, where a start at uniform pressure gave 0.013 m/s (5.7 % of
    the rise). The pressure formulation at 64 cells: 8.0 % and 1.2 % under."""
    coarse, fine = rising_bubble(32), rising_bubble(64)
    assert fine.error < 0.05 and coarse.error < 0.13, (coarse.error, fine.error)
    for r in (coarse, fine):
        assert abs(r.details["centroid"] / 1.0813 - 1) < 0.03, r.details["centroid"]
        assert r.details["wobble"] < 0.005, r.details["wobble"]


def test_allen_cahn_is_the_default_for_a_pair_above_ratio_100():
    """Two immiscible fluids without wetting walls above a density ratio of 100 take the
    Allen-Cahn phase field (Cahn-Hilliard blew up on impact there) and its velocity
    formulation, and say so; at 100, with wetting, mixing or a third fluid Cahn-Hilliard
    stays."""
    sim = tf.simulate(drop(32, 8, ratio=1000.0), resolution=32, velocity=0.0, verbose=False)
    assert sim.energy.sharpens and sim.formulation.key == "velocity"
    assert "Allen-Cahn chosen: density ratio 1000 > 100" in sim.describe()
    kept = tf.simulate(drop(32, 8, ratio=1000.0), resolution=32, velocity=0.0, verbose=False, **CH)
    assert not kept.energy.sharpens and "Allen-Cahn chosen" not in kept.describe()
    heavy = tf.Fluid("a", RHO, NU)
    light = tf.Fluid("b", RHO / 1000, NU)
    s = sigma_si(0.01, RHO)
    for scene in (
        drop(32, 8, ratio=100.0),
        tf.Scene(
            size=(1e-3, 1e-3),
            fluids=[heavy, light],
            pairs={("a", "b"): tf.Immiscible(s)},
            contact_angles={"a": 60.0},
        ),
        tf.Scene(size=(1e-3, 1e-3), fluids=[heavy, light], pairs={("a", "b"): tf.Miscible(1e-9)}),
        tf.Scene(
            size=(1e-3, 1e-3),
            fluids=[heavy, light, tf.Fluid("c", RHO, NU)],
            pairs={p: tf.Immiscible(s) for p in (("a", "b"), ("a", "c"), ("b", "c"))},
        ),
    ):
        assert default_phase_equation(plan(scene)) == ("cahn-hilliard", "")


def test_allen_cahn_refuses_what_it_does_not_hold():
    """Two immiscible fluids only, no wetting walls, a mobility within the rest
    population's bound."""
    s = sigma_si(0.01, RHO)
    three = tf.Scene(
        size=(32e-4, 32e-4),
        fluids=[tf.Fluid("a", RHO, NU), tf.Fluid("b", RHO, NU), tf.Fluid("c", RHO, NU)],
        pairs={p: tf.Immiscible(s) for p in (("a", "b"), ("a", "c"), ("b", "c"))},
        boundary={"x": "periodic", "y": "periodic"},
    )
    mixing = tf.Scene(
        size=(32e-4, 32e-4),
        fluids=[tf.Fluid("a", RHO, NU), tf.Fluid("b", RHO, NU)],
        pairs={("a", "b"): tf.Miscible(1e-9)},
    )
    wetting = tf.Scene(
        size=(32e-4, 32e-4),
        fluids=[tf.Fluid("a", RHO, NU), tf.Fluid("b", RHO, NU)],
        pairs={("a", "b"): tf.Immiscible(s)},
        contact_angles={"a": 60.0},
    )
    for scene, message in (
        (three, "holds two fluids; 3 need the default phase_equation='cahn-hilliard'"),
        (mixing, "holds an immiscible pair only"),
        (wetting, "has no wetting walls yet"),
    ):
        with pytest.raises(ValueError, match=message):
            tf.simulate(scene, resolution=32, velocity=0.0, verbose=False, **AC)
    with pytest.raises(ValueError, match=r"mobility=0.3 makes the Allen-Cahn step unstable: .* up to 0.25"):
        tf.simulate(drop(32, 8), resolution=32, velocity=0.0, verbose=False, mobility=0.3, **AC)
    with pytest.raises(ValueError, match="phase_equation='cahn' is unknown"):
        tf.simulate(drop(32, 8), resolution=32, velocity=0.0, verbose=False, phase_equation="cahn")
