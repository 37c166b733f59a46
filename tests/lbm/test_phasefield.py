"""Two fluids on the lattice: the Cahn-Hilliard phase field against analytic
results (docs/references.md §1, LBM validation cases)."""

import dataclasses
import math

import numpy as np
import pytest
from helpers import exact

import taichi_fluids as tf
from taichi_fluids.analysis import count_drops
from taichi_fluids.studies.validation import (
    DT,
    DX,
    NU,
    RHO,
    capillary_wave,
    capillary_wave_amplitude,
    contact_angle,
    dam_break,
    dam_break_scene,
    damped_cosine,
    diffused_layer,
    drop,
    fickian_layer,
    laplace_lattice,
    layered_poiseuille,
    max_speed,
    pressure_jump,
    sigma_si,
)

CH = {"phase_equation": "cahn-hilliard"}  # above ratio 100 Allen-Cahn is the default


@pytest.mark.portable
@pytest.mark.parametrize(
    "radius, n, tolerance", [(10, 48, 0.10), (15, 60, 0.05), (20, 72, 0.05), (30, 96, 0.05)]
)
def test_laplace_law_2d(radius, n, tolerance):
    r = laplace_lattice(radius, n, steps=8000)
    assert r.sigma == pytest.approx(0.01)
    assert r.error < tolerance and r.spurious < 1e-4, (r.error, r.spurious)


@pytest.mark.parametrize("radius, n, tolerance", [(10, 32, 0.10), (15, 48, 0.05)])
def test_laplace_law_3d(radius, n, tolerance):
    """Δp = 2σ/R on D3Q19 with D3Q7 concentrations (larger radii: the benchmark report)."""
    r = laplace_lattice(radius, n, steps=2000, dim=3)
    assert r.error < tolerance and r.spurious < 1e-4, (r.error, r.spurious)


@pytest.mark.slow
@pytest.mark.parametrize("radius, n, steps", [(20, 64, 2000), (30, 96, 6000)])
def test_laplace_law_3d_large_radii(radius, n, steps, arch):
    """R = 20 and 30 in 3D relax slowly: R = 20 (64³, 2000 steps) runs everywhere;
    R = 30 (96³, 6000 steps, −0.7 %) takes five minutes on two CPU cores and runs on
    GPU backends."""
    if arch == "cpu" and radius == 30:
        pytest.skip(
            "a 3D drop of radius 30 takes five minutes on the CPU; run with --arch "
            "cuda (benchmarks/gpu_check.sh)"
        )
    r = laplace_lattice(radius, n, steps=steps, dim=3)
    assert r.error < 0.05 and r.spurious < 1e-4, (r.error, r.spurious)


@pytest.mark.portable
@pytest.mark.parametrize("ratio", [10.0, 1000.0])
def test_static_drop_at_density_ratio(ratio):
    """Heavy drop in a light host: finite, quiet and at the Laplace pressure."""
    sim = tf.simulate(drop(64, 16, ratio=ratio), resolution=64, velocity=0.0, verbose=False, **CH)
    sim.step(10_000)
    assert f"density ratio {ratio:g}" in sim.describe()
    assert max_speed(sim) < 1e-4
    assert abs(pressure_jump(sim) / (sim.energy.surface_tension() / 16) - 1) < 0.05


@pytest.mark.parametrize("formulation, ratio", [("pressure", 1000.0), ("density", 100.0)])
def test_a_dense_drop_starts_at_its_initial_velocity(formulation, ratio):
    """A drop 1000 (100) times denser than its host, everything moving at U: the flow
    reads U inside the drop, and the total momentum is U Σρ, from the start (the pressure formulation's
    populations once carried the host's momentum in the drop too: U/1000 there), and
    the drop travels U t."""
    u0 = 0.01 * DX / DT
    scene = drop(64, 16, ratio=ratio, velocity=lambda p: 0 * p + [u0, 0.0])
    sim = tf.simulate(scene, resolution=64, formulation=formulation, velocity=u0, verbose=False, **CH)
    f = sim.lattice_fields()
    c = f["concentration"]["drop"]
    inside = c > 0.999
    assert np.abs(f["u"][..., 0][inside] / sim.units.speed(u0) - 1).max() < 0.02
    momentum = (f["rho"] * f["u"][..., 0]).sum() / (f["rho"].sum() * sim.units.speed(u0))
    assert momentum == pytest.approx(1.0, abs=1e-4), momentum  # the half-forces sum to 0
    x = (np.arange(64) + 0.5)[:, None] * np.ones((1, 64))
    start = (c * x).sum() / c.sum()
    sim.step(400)
    c = sim.lattice_fields()["concentration"]["drop"]
    moved = ((c * x).sum() / c.sum() - start) * sim.units.dx
    assert moved == pytest.approx(u0 * sim.time, rel=0.02), (moved, u0 * sim.time)


def _box_drop(ratio, inner, first):
    """Water and air ``ratio`` times lighter (air's viscosity 15 times water's, σ =
    0.07 N/m) in a closed 1 cm box, a 3 × 2 mm box of ``inner`` in the other, ``first``
    listed first."""
    water, air = tf.Fluid("water", RHO, NU), tf.Fluid("air", RHO / ratio, 15 * NU)
    size = 0.01
    return tf.Scene(
        size=(size, size),
        fluids=[water, air] if first == "water" else [air, water],
        fill="air" if inner == "water" else "water",
        pairs={("air", "water"): tf.Immiscible(0.07)},
        regions=[tf.Region(inner, tf.Box((0.3 * size, 0.3 * size), (0.6 * size, 0.5 * size)))],
    )


def _aspect(c):
    """The second moments' ratio along x and y of the concentration ``c``."""
    x = np.arange(c.shape[0]) + 0.5
    y = np.arange(c.shape[1]) + 0.5
    m = c.sum()
    cx, cy = (c.sum(1) * x).sum() / m, (c.sum(0) * y).sum() / m
    return (c.sum(1) * (x - cx) ** 2).sum() / (c.sum(0) * (y - cy) ** 2).sum()


@pytest.mark.parametrize("ratio, inner", [(50.0, "water"), (1000.0, "water"), (50.0, "air")])
def test_a_box_drop_relaxes_whichever_fluid_is_listed_first(ratio, inner):
    """A box of water in air (or of air in water) relaxes towards a circle on 32²
    cells, its aspect 1.72 oscillating and decaying (over its last 500 of 2000 steps
    within 20 % of a circle's and half as far as over its first 500), its speeds below the capillary √(σ/ρ̄R) over the box, one drop, every amount
    exact; listed in either order, the fluids run bit for bit the same (the lightest is
    the one left over, 1 - c). With the water left over, the water drops blew up by step
    100 at ratios 20 to 1000, the bubble by step 400."""
    runs = {}
    for first in ("water", "air"):
        sim = tf.simulate(_box_drop(ratio, inner, first), resolution=32, verbose=False)
        assert sim.plan.names[-1] == "air"
        totals = exact(sim.amounts())
        aspects, fastest = [], 0.0
        for _ in range(20):
            sim.step(100)
            f = sim.fields()
            aspects.append(_aspect(f["concentration"][inner]))
            fastest = max(fastest, float(np.linalg.norm(f["velocity"], axis=-1).max()))
        assert exact(sim.amounts()) == totals
        runs[first] = sim.lattice_fields()
    assert np.array_equal(runs["water"]["u"], runs["air"]["u"])
    c = runs["air"]["concentration"][inner]
    assert count_drops(c) == 1
    early, late = (max(abs(a - 1) for a in part) for part in (aspects[:5], aspects[15:]))
    assert late < 0.2 and late < early / 2, aspects
    assert fastest < sim.units.capillary, (fastest, sim.units.capillary)


def test_simple_density_formulation_is_the_measured_baseline():
    """Σf = ρ with the c_s²∇ρ(c) force: the same Laplace pressure as the pressure
    formulation at ratio 1 (0.8 % at R = 16), off by several times σ/R at ratio 10
    (4.3: the Cahn-Hilliard flux moves c and not mass, and the difference is
    pressure), mass kept, and refused where it blows up."""
    ours = laplace_lattice(16, steps=8000)
    simple = laplace_lattice(16, steps=8000, formulation="density")
    assert simple.error == pytest.approx(ours.error, abs=1e-3) and ours.error < 0.02
    assert "density formulation" in simple.sim.describe()
    heavy = laplace_lattice(16, steps=2000, ratio=10.0, formulation="density")
    assert heavy.error > 1.0, heavy.error
    assert laplace_lattice(16, steps=2000, ratio=10.0).error < 0.05
    start = heavy.sim.mass()
    heavy.sim.step(200)
    assert heavy.sim.mass() == pytest.approx(start, rel=1e-5)
    with pytest.raises(
        tf.UnstableParameters,
        match=r"density formulation .* blows up above density "
        r"ratio 100 \(here 1000\): use formulation='pressure'",
    ):
        tf.simulate(
            drop(32, 8, ratio=1000.0), resolution=32, velocity=0.0, formulation="density", verbose=False
        )
    with pytest.raises(ValueError, match=r"formulation='mass' is unknown"):
        tf.simulate(drop(32, 8), resolution=32, formulation="mass", verbose=False)


def test_amount_of_each_fluid_is_exact_with_walls_and_obstacles():
    """The fixed-point populations make each fluid's amount an integer invariant."""
    n = 48
    scene = tf.Scene(
        size=(n * DX, n * DX),
        fluids=[tf.Fluid("oil", 800.0, 2 * NU), tf.Fluid("water", RHO, NU)],
        fill="water",
        pairs={("oil", "water"): tf.Immiscible(sigma_si(0.005, RHO))},
        regions=[tf.Region("oil", tf.Circle((24 * DX, 34 * DX), 8 * DX))],
        obstacles=[tf.Wedge(tip=(24 * DX, 20 * DX), height=10 * DX, half_angle=25)],
        boundary={"x": "periodic"},
        gravity=(0.0, -2.0),
    )
    sim = tf.simulate(scene, resolution=n, verbose=False)
    before = sim.amounts()
    sim.step(20_000)
    after = sim.amounts()
    assert exact(after) == exact(before)
    assert abs(after["oil"].mass / before["oil"].mass - 1) < 1e-8
    assert max_speed(sim) > 1e-4  # the oil really moved


def test_absent_fluid_stays_absent():
    n = 32
    scene = tf.Scene(
        size=(n * DX, n * DX),
        fluids=[tf.Fluid("ink", RHO, NU), tf.Fluid("water", RHO, NU)],
        fill="water",
        pairs={("ink", "water"): tf.Immiscible(sigma_si(0.01, RHO))},
        boundary={"x": "periodic"},
        gravity=(0.01, 0.0),
        obstacles=[tf.Circle((16 * DX, 16 * DX), 4 * DX)],
    )
    sim = tf.simulate(scene, resolution=n, verbose=False)
    sim.step(2000)
    assert np.abs(sim.lattice_fields()["concentration"]["ink"]).max() == 0.0
    assert max_speed(sim) > 1e-5


def _mode(n, amplitude=0.1, **pair):
    """c = ½ + A cos(kx) along a periodic strip of ``n`` cells."""
    k = 2 * math.pi / (n * DX)
    a, b = tf.Fluid("a", RHO, NU), tf.Fluid("b", RHO, NU)
    return tf.Scene(
        size=(n * DX, 2 * DX),
        fluids=[a, b],
        fill="b",
        pairs={("a", "b"): tf.Miscible(**pair)},
        boundary={"x": "periodic", "y": "periodic"},
    ), k


@pytest.mark.portable
def test_seed_model_mode_decays_at_m_kappa_k4():
    """β = 0, D = 0: ∂c/∂t = -Mκ∇⁴c, so a mode decays at Mκk⁴ (continuum) and at
    Mκ k_h⁴ with k_h² = 2 - 2 cos(kΔx) (the discrete stencils)."""
    n, mobility, kappa = 32, 0.02, 1.0
    scene, _ = _mode(n)
    sim = tf.simulate(scene, resolution=n, mobility=mobility, kappa=kappa, verbose=False)
    x = np.arange(n) + 0.5
    k = 2 * np.pi / n
    start = 0.5 + 0.1 * np.cos(k * x)[:, None] * np.ones((1, 2))
    sim.set_concentration(start)
    amplitude = []
    for _ in range(5):
        c = sim.lattice_fields()["concentration"]["a"][:, 0]
        amplitude.append(2 * np.abs(np.fft.rfft(c - c.mean())[1]) / n)
        sim.step(1000)
    rate = -np.polyfit(np.arange(5) * 1000, np.log(amplitude), 1)[0]
    kh2 = 2 - 2 * np.cos(k)
    discrete = -np.log(1 - mobility * kappa * kh2**2)
    assert abs(rate / (mobility * kappa * k**4) - 1) < 0.03
    assert abs(rate / discrete - 1) < 0.01


@pytest.mark.portable
def test_fickian_mixing_layer_follows_erf():
    """Miscible pair with D: a plane layer spreads as ½[erf((x-a)/2√(Dt)) - erf((x-b)/2√(Dt))]
    (summed over the periodic images; ``validation.fickian_layer``): within 0.02 of
    it everywhere after 4000 steps at 128 cells, the ink's total exact."""
    r = fickian_layer(128)
    assert "Fickian mixing" in r.sim.plan.describe().split(";")[0]
    assert r.error < 0.02 and abs(r.total_error) < 1e-6, (r.error, r.total_error)


def ink_water_oil(size, regions, diffusivity, oil_density=800.0, **scene):
    """Ink mixing with water (D), oil immiscible with both (σ = 0.01 lattice)."""
    s = sigma_si(0.01, RHO)
    return tf.Scene(
        size=size,
        fluids=[tf.Fluid("ink", RHO, NU), tf.Fluid("oil", oil_density, NU), tf.Fluid("water", RHO, NU)],
        fill="water",
        pairs={
            ("ink", "water"): tf.Miscible(diffusivity),
            ("ink", "oil"): tf.Immiscible(s),
            ("oil", "water"): tf.Immiscible(s),
        },
        regions=regions,
        **scene,
    )


@pytest.mark.portable
def test_ink_follows_erf_in_water_under_oil():
    """Three fluids, one pair miscible: an ink layer spreads through the water by
    Fick's law (the erf of the two-fluid test, within 2 %) under a layer of oil,
    which it does not enter (ink in the oil below 1 % of the layer's); every
    amount stays an exact integer invariant."""
    n, width = 128, 4.0
    diffusivity = 0.05 * DX * DX / DT
    a_, b_ = 32 * DX, 96 * DX
    scene = ink_water_oil(
        (n * DX, 48 * DX),
        [
            tf.Region("ink", tf.Box((a_, -1.0), (b_, 30 * DX))),
            tf.Region("oil", tf.Box((-1.0, 30 * DX), (1.0, 1.0))),
        ],
        diffusivity,
        boundary={"x": "periodic"},
    )
    sim = tf.simulate(scene, resolution=n, interface_width=width, velocity=0.0, verbose=False)
    assert "phases [ink + water | oil]" in sim.describe()  # the oil, lightest, is the one left over
    totals = exact(sim.amounts())
    sim.step(4000)
    x = (np.arange(n) + 0.5) * DX
    expected = diffused_layer(x, a_, b_, diffusivity, sim.time, n * DX, width * DX)
    c = sim.lattice_fields()["concentration"]
    assert np.abs(c["ink"][:, 12] - expected).max() < 0.02
    assert np.abs(c["ink"][c["oil"] > 0.99]).max() < 0.01
    assert exact(sim.amounts()) == totals


def test_ink_blob_in_walled_box_keeps_exact_amounts():
    """An ink blob spreading against the walls of a closed box beside an oil drop: each
    face's Fickian flux is one stored integer, so every amount stays an exact invariant
    (the float flux recomputed on either side of a face differs in its last bit under
    fast math, which moved ink and water by tens of units in ten steps)."""
    n = 48
    scene = ink_water_oil(
        (n * DX, n * DX),
        [
            tf.Region("ink", tf.Circle((10 * DX, 24 * DX), 8 * DX)),
            tf.Region("oil", tf.Circle((34 * DX, 24 * DX), 8 * DX)),
        ],
        0.05 * DX * DX / DT,
    )
    sim = tf.simulate(scene, resolution=n, velocity=0.0, verbose=False)
    totals = exact(sim.amounts())
    sim.step(200)
    assert exact(sim.amounts()) == totals
    ink = sim.lattice_fields()["concentration"]["ink"]
    assert ink[0, 24] > 0.05  # the ink reached the wall


def test_oil_drop_in_inky_water_keeps_laplace_and_composition():
    """An oil drop (R = 12) in water carrying ink at composition ½: the pressure jump
    stays within 5 % of σ/R, the ink's share of the water stays uniform (10⁻³), the
    ink stays out of the drop (below 1 % inside) and the amounts are exact."""
    n, radius = 64, 12
    scene = ink_water_oil(
        (n * DX, n * DX),
        [tf.Region("oil", tf.Circle((n * DX / 2,) * 2, radius * DX))],
        0.05 * DX * DX / DT,
        oil_density=RHO,
        boundary={"x": "periodic", "y": "periodic"},
    )
    sim = tf.simulate(scene, resolution=n, velocity=0.0, verbose=False)
    oil = sim.lattice_fields()["concentration"]["oil"]
    sim.set_concentration(np.stack([0.5 * (1 - oil), oil], -1))
    totals = exact(sim.amounts())
    sim.step(6000)
    f = sim.lattice_fields()
    c = f["concentration"]
    jump = f["p"][c["oil"] > 0.99].mean() - f["p"][c["oil"] < 0.01].mean()
    assert jump == pytest.approx(0.01 / radius, rel=0.05)
    water = c["oil"] < 0.5
    share = c["ink"][water] / (c["ink"][water] + c["water"][water])
    assert np.abs(share - 0.5).max() < 1e-3
    assert np.abs(c["ink"][c["oil"] > 0.99]).max() < 0.01
    assert exact(sim.amounts()) == totals


def test_three_miscible_fluids_mix_by_fick():
    """Every pair miscible: one phase, no surface tension, and a red layer spreads as
    the erf (within 2 %) while blue and water fill in; amounts exact."""
    n = 128
    diffusivity = 0.05 * DX * DX / DT
    fluids = [tf.Fluid(name, RHO, NU) for name in ("red", "blue", "water")]
    scene = tf.Scene(
        size=(n * DX, 2 * DX),
        fluids=fluids,
        fill="water",
        pairs={p: tf.Miscible(diffusivity) for p in [("red", "blue"), ("red", "water"), ("blue", "water")]},
        regions=[
            tf.Region("red", tf.Box((32 * DX, -1.0), (64 * DX, 1.0))),
            tf.Region("blue", tf.Box((64 * DX, -1.0), (96 * DX, 1.0))),
        ],
        boundary={"x": "periodic", "y": "periodic"},
    )
    sim = tf.simulate(scene, resolution=n, interface_width=4.0, velocity=0.0, verbose=False)
    assert "surface tension" in sim.plan.describe().split("skipped: ")[1]
    totals = exact(sim.amounts())
    sim.step(2000)
    x = (np.arange(n) + 0.5) * DX
    expected = {
        name: diffused_layer(x, a, b, diffusivity, sim.time, n * DX, 4 * DX)
        for name, a, b in (("red", 32 * DX, 64 * DX), ("blue", 64 * DX, 96 * DX))
    }
    c = sim.lattice_fields()["concentration"]
    for name, profile in expected.items():
        assert np.abs(c[name][:, 0] - profile).max() < 0.02, name
    assert exact(sim.amounts()) == totals


def test_two_layer_poiseuille_viscosity_ratio_10():
    """Layers of dynamic viscosity μ₁ and μ₂ = μ₁/10 between walls
    (``validation.layered_poiseuille``): the velocity within 3 % (L2) of the
    analytic piecewise parabola, 64 cells across."""
    r = layered_poiseuille(64)
    assert "viscosity contrast" in r.sim.plan.describe().split(";")[0]
    assert r.error < 0.03, r.error


def falling_drop(ratio, nu_light):
    """A water drop of radius 10 cells at 75 cells' height in a closed 48×96 box of a
    light host, gravity 0.01 m/s², and the height of its centre of mass (m)."""
    water, light = tf.Fluid("water", RHO, NU), tf.Fluid("light", RHO / ratio, nu_light)
    scene = tf.Scene(
        size=(48 * DX, 96 * DX),
        fluids=[water, light],
        fill="light",
        pairs={("water", "light"): tf.Immiscible(sigma_si(0.002, RHO / ratio))},
        regions=[tf.Region("water", tf.Circle((24 * DX, 75 * DX), 10 * DX))],
        gravity=(0.0, -0.01),
    )
    sim = tf.simulate(scene, resolution=48, collision="trt", verbose=False, **CH)
    y = (np.arange(96) + 0.5) * DX

    def centre():
        c = sim.lattice_fields()["concentration"]["water"]
        return (c * y).sum() / c.sum()

    return sim, centre


@pytest.mark.parametrize("ratio, nu_light", [(100.0, NU), (1000.0, 15 * NU)])
def test_heavy_drop_falls_at_the_buoyant_rate(ratio, nu_light):
    """Early on a heavy drop in a light host falls as (ρ_h - ρ_l)/(ρ_h + ρ_l) g t²/2
    (buoyancy and the added mass of a cylinder); the run stays finite and the drop
    whole. At ratio 1000 the host has air's viscosity, 15 times water's."""
    sim, centre = falling_drop(ratio, nu_light)
    start = centre()
    sim.step(2000)
    fallen = start - centre()
    expected = (ratio - 1) / (ratio + 1) * 0.01 * sim.time**2 / 2
    assert 0.85 < fallen / expected < 1.02, fallen / expected
    c = sim.lattice_fields()["concentration"]["water"]
    assert c.min() > -0.05 and c.max() < 1.05


def test_drop_at_ratio_1000_falls_to_the_floor_whole():
    """Water in air (ratio 1000, air's viscosity): the drop falls 64 cells, lands and
    settles on the floor in one piece. While it falls, the pressure varies by less
    than the hydrostatic head ρ_h g D it would have at rest (a missing u·∇ρ
    correction grows a pressure dipole with the fall speed: 7 times that head after
    2000 steps)."""
    sim, centre = falling_drop(1000.0, 15 * NU)
    totals = exact(sim.amounts())
    head = sim.rho_k[0] * abs(sim.gravity[1]) * 20
    for steps in (2000, 6000, 10000):
        sim.step(steps - sim.steps_done)
        p = sim.lattice_fields()["p"]
        assert p.max() - p.min() < head, (steps, p.max() - p.min(), head)
    sim.step(6000)
    f = sim.lattice_fields()
    c = f["concentration"]["water"]
    assert np.isfinite(f["p"]).all() and max_speed(sim) < 0.01
    assert count_drops(c) == 1
    assert np.argwhere(c > 0.5)[:, 1].min() <= 1  # resting on the floor
    assert exact(sim.amounts()) == totals


def test_prosperetti_amplitude_has_its_limits():
    """Prosperetti's initial-value solution: a(0) = a₀; with ν → 0 the inviscid
    cos ω₀t (within 10⁻³ over two periods); a free surface (upper density 0) decays
    late at Lamb's 2νk² less the boundary layer's share √(νk²/2ω₀) of it (within
    0.3 % at νk²/ω₀ = 0.002-0.01, its frequency within 0.2 % of ω₀)."""
    k, sigma = 2 * math.pi / 0.01, 0.141
    w0 = math.sqrt(sigma * k**3 / (2 * RHO))
    t = np.linspace(0, 4 * math.pi / w0, 400)
    assert capillary_wave_amplitude([0.0], k, 1e-5, sigma, RHO, RHO)[0] == pytest.approx(1.0, abs=1e-12)
    assert np.abs(capillary_wave_amplitude(t, k, 1e-12, sigma, RHO, RHO) - np.cos(w0 * t)).max() < 1e-3
    w0 = math.sqrt(sigma * k**3 / RHO)
    for eps in (0.002, 0.005, 0.01):
        nu, period = eps * w0 / k**2, 2 * math.pi / w0
        t = np.linspace(20 * period, 30 * period, 1000)
        a = capillary_wave_amplitude(t, k, nu, sigma, RHO, 0.0)
        omega, gamma = damped_cosine(t - t[0], a / a[0])
        assert abs(gamma / (2 * nu * k * k) - (1 - math.sqrt(eps / 2))) < 0.003, (eps, gamma)
        assert abs(omega / w0 - 1) < 0.002, (eps, omega)


def test_capillary_wave_follows_prosperetti_and_converges():
    """A capillary wave (λ = 10 mm, a₀ = 0.02 λ, equal densities and viscosities, the
    solver's own step and defaults) against Prosperetti's exact solution over two
    periods at 64, 96, 128 and 192 cells per wavelength: the interface widens as √N
    (4, 4.33, 5 and 6.12 cells), the mobility is the largest accepted (g = 1), the
    frequency error falls with N (-5.1, -2.8, -2.2, -1.5 %) and the damping's from 96
    cells (-9.4, +7.6, +3.6, +0.9 %). With W = 4 at every resolution and half the
    mobility the wave at 128 cells decayed twice as fast (+89 %), at 192 three times."""
    runs = [capillary_wave(n) for n in (64, 96, 128, 192)]
    widths = [r.sim.interface_width for r in runs]
    assert widths == pytest.approx([4.0, 4.330, 5.0, 6.124], abs=1e-3)
    assert [r.sim.energy.growth for r in runs] == pytest.approx([1.0] * 4)
    frequency = [r.frequency_error for r in runs]
    assert frequency == sorted(frequency, reverse=True) and frequency[2] < 0.03, frequency
    damping = [r.error for r in runs]
    assert damping[1] > damping[2] > damping[3] and max(damping) < 0.12 and damping[3] < 0.02, damping
    assert runs[3].rms < runs[2].rms < 0.1, [r.rms for r in runs]


def test_a_box_on_the_domain_sides_has_no_interface_there():
    """A column in the corner of a walled tank (its faces on the floor and the left
    wall) is water up to those walls, its top and side the ½(1 - tanh(2d/W)) profile; a
    layer spanning a periodic axis has no interface at the seam. (The faces on the
    sides used to start as interfaces: c = 0.62 in the cells along them.) A box up to
    a periodic seam has its interface there, through its periodic image."""
    sim = tf.simulate(dam_break_scene(100.0, 1e-4), resolution=64, verbose=False)
    c = sim.lattice_fields()["concentration"]["water"]
    a = sim.scene.size[0] / 8
    d = tf.Box((-1.0, -1.0), (a, 2 * a)).sdf(sim.cell_centres())  # the column's top and side
    # the read-out streams the populations once: one Cahn-Hilliard step off the profile
    assert np.abs(c - 0.5 * (1 - np.tanh(2 * d / (sim.interface_width * sim.units.dx)))).max() < 0.02
    assert c[0, :8].min() > 0.999  # along the wall, a W and more below the top (the old start: 0.62)
    layer = tf.Scene(
        size=(1e-3, 1e-3),
        fluids=[tf.Fluid("a"), tf.Fluid("b")],
        fill="b",
        regions=[tf.Region("a", tf.Box((0.0, 0.0), (1e-3, 4e-4)))],
        pairs={("a", "b"): tf.Immiscible(0.01)},
        boundary={"x": "periodic"},
    )
    c = tf.simulate(layer, resolution=32, verbose=False).lattice_fields()["concentration"]["a"]
    assert np.allclose(c, c[16][None, :], atol=1e-6)
    # a box up to the seam but not across the axis: its face there is an interface,
    # centred on the seam through the periodic image (0.62 and 0.38 either side)
    half = dataclasses.replace(layer, regions=[tf.Region("a", tf.Box((0.0, 0.0), (5e-4, 1e-3)))])
    c = tf.simulate(half, resolution=32, verbose=False).lattice_fields()["concentration"]["a"]
    side = 0.5 * (1 + math.tanh(1 / 4))
    assert np.abs(c[0] - side).max() < 0.01 and np.abs(c[-1] - (1 - side)).max() < 0.01


def test_dam_break_at_ratio_100_follows_martin_moyce():
    """A water column (a wide, 2a high, 24 cells per a) collapsing under a fluid 100
    times lighter, central moments, water's viscosity raised to 5.3·10⁻⁵ m²/s
    (Re = √(ga) a/ν = 800): the surge front within 10 % of Martin & Moyce (1952)
    from T = t√(2g/a) = 1.5 to 3.3 (4.8 % at 24 cells, 2.4 % at 32)."""
    r = dam_break(24, ratio=100.0, collision="central")
    assert r.error < 0.10, r.details
    assert r.T > 3.29 and r.front > 3.6, r.details  # it ran to T = 3.3 (front 3.88; Martin & Moyce 4.07)


@pytest.mark.parametrize(
    "theta, floor", [(60.0, "wall"), (90.0, "wall"), (120.0, "wall"), (60.0, "obstacle")]
)
def test_contact_angle_on_a_flat_floor(theta, floor):
    """A half-disc drop relaxes to a cap meeting the floor at θ (within 5°), on a
    wall of the domain and on a solid box standing in for it."""
    r = contact_angle(theta, 128, floor)
    assert ("wetting" in r.sim.plan.describe().split(";")[0]) == (theta != 90)
    assert r.error < 5, r.angle


@pytest.mark.parametrize("ink", [False, True])
def test_contact_angles_with_three_fluids(ink):
    """Three fluids on a floor, angles against the host: drop a at 60° and drop b at
    120° (within 5°); with b mixing into the host instead, a's 60° is unchanged."""
    from taichi_fluids.analysis import cap_contact_angle

    w, h, r = 160, 48, 16
    s = sigma_si(0.01, RHO)
    fluids = [tf.Fluid("a", RHO, NU), tf.Fluid("b", RHO, NU), tf.Fluid("host", RHO, NU)]
    pairs = {
        ("a", "b"): tf.Immiscible(s),
        ("a", "host"): tf.Immiscible(s),
        ("b", "host"): tf.Miscible(0.02 * DX * DX / DT) if ink else tf.Immiscible(s),
    }
    b = tf.Box((100 * DX, 30 * DX), (140 * DX, 44 * DX)) if ink else tf.Circle((120 * DX, 0.0), r * DX)
    scene = tf.Scene(
        size=(w * DX, h * DX),
        fluids=fluids,
        fill="host",
        pairs=pairs,
        regions=[tf.Region("a", tf.Circle((40 * DX, 0.0), r * DX)), tf.Region("b", b)],
        boundary={"x": "periodic"},
        contact_angles={"a": 60.0} if ink else {"a": 60.0, "b": 120.0},
    )
    sim = tf.simulate(scene, resolution=w, velocity=0.0, verbose=False)
    totals = exact(sim.amounts())
    sim.step(20_000)
    c = sim.lattice_fields()["concentration"]
    assert abs(cap_contact_angle(c["a"])[0] - 60) < 5
    if not ink:
        assert abs(cap_contact_angle(c["b"])[0] - 120) < 5
    assert exact(sim.amounts()) == totals


def _lens_scene(sigma_lens, width=128, height=64, radius=16, lens=True):
    """A lens of fluid 'lens' on the flat interface between 'bottom' and 'top'."""
    fluids = [tf.Fluid("lens", RHO, NU), tf.Fluid("bottom", RHO, NU), tf.Fluid("top", RHO, NU)]
    sigma = sigma_si(0.01, RHO)
    layer = tf.Box((-1.0, -1.0), (1.0, height / 2 * DX))
    disc = tf.Circle((width / 2 * DX, height / 2 * DX), radius * DX)
    regions = [tf.Region("bottom", layer)]
    if lens:
        regions = [
            tf.Region("bottom", tf.SDF(lambda p: np.maximum(layer.sdf(p), -disc.sdf(p)))),
            tf.Region("lens", disc),
        ]
    return tf.Scene(
        size=(width * DX, height * DX),
        fluids=fluids,
        fill="top",
        pairs={
            ("top", "bottom"): tf.Immiscible(sigma),
            ("top", "lens"): tf.Immiscible(sigma_lens * sigma),
            ("bottom", "lens"): tf.Immiscible(sigma_lens * sigma),
        },
        regions=regions,
        boundary={"x": "periodic"},
    )


@pytest.mark.parametrize("sigma_lens", [1.0, 0.7])
def test_three_fluid_lens_reaches_the_neumann_angles(sigma_lens):
    """σ_12² = σ_13² + σ_23² + 2σ_13σ_23 cos θ_3 and its two twins: 120° each for equal
    tensions; 88.8° in the lens and 135.6° either side at σ_lens = 0.7 σ."""
    from taichi_fluids.analysis import lens_angles

    sim = tf.simulate(_lens_scene(sigma_lens), resolution=128, velocity=0.0, verbose=False)
    start = sim.amounts()
    sim.step(20_000)
    measured = lens_angles(sim.lattice_fields()["concentration"]["lens"], level=32)
    s = sigma_lens
    lens_angle = math.degrees(math.acos((1 - 2 * s * s) / (2 * s * s)))
    side = (360 - lens_angle) / 2
    assert np.allclose(measured, (lens_angle, side, side), atol=5), measured
    assert exact(sim.amounts()) == exact(start)


def test_absent_third_fluid_stays_absent():
    sim = tf.simulate(_lens_scene(1.0, lens=False), resolution=128, verbose=False, velocity=0.0)
    sim.step(2000)
    c = sim.lattice_fields()["concentration"]
    assert np.abs(c["lens"]).max() < 1e-6
    assert 0.45 < c["bottom"].mean() < 0.55


def test_four_fluids_conserve_each_amount():
    """Four fluids with additive tensions σ_ij = (Σ_i + Σ_j)/2 in a sealed box with a
    wedge and gravity: every amount is an exact integer invariant, layers settle."""
    n = 48
    spread = {"oil": 0.006, "water": 0.01, "heavy": 0.008, "gas": 0.012}
    names = list(spread)
    fluids = [
        tf.Fluid("oil", 800.0, NU),
        tf.Fluid("water", RHO, NU),
        tf.Fluid("heavy", 1500.0, NU),
        tf.Fluid("gas", 200.0, NU),
    ]
    pairs = {
        (a, b): tf.Immiscible(sigma_si((spread[a] + spread[b]) / 2, 200.0))
        for i, a in enumerate(names)
        for b in names[i + 1 :]
    }
    scene = tf.Scene(
        size=(n * DX, n * DX),
        fluids=fluids,
        fill="gas",
        pairs=pairs,
        regions=[
            tf.Region("oil", tf.Circle((12 * DX, 30 * DX), 7 * DX)),
            tf.Region("water", tf.Circle((36 * DX, 30 * DX), 7 * DX)),
            tf.Region("heavy", tf.Box((0.0, 0.0), (n * DX, 8 * DX))),
        ],
        obstacles=[tf.Wedge(tip=(24 * DX, 20 * DX), height=8 * DX, half_angle=25)],
        gravity=(0.0, -0.5),
    )
    sim = tf.simulate(scene, resolution=n, verbose=False)
    assert "4 fluids" in sim.describe()
    start = sim.amounts()
    sim.step(3000)
    end = sim.amounts()
    assert exact(end) == exact(start)
    assert abs(end["gas"].mass / start["gas"].mass - 1) < 1e-6
    c = sim.lattice_fields()["concentration"]
    assert all(np.isfinite(v).all() and v.min() > -0.1 and v.max() < 1.1 for v in c.values())


def test_only_what_the_scene_needs_is_built():
    """One fluid runs the single-phase solver with no concentration fields; two fluids
    without gravity, walls or wetting skip those terms and say so."""
    from taichi_fluids.lbm.phase_solver import PhaseFieldSolver
    from taichi_fluids.lbm.solver import LBMSolver

    one = tf.simulate(
        tf.Scene(
            size=(16 * DX, 16 * DX),
            fluids=[tf.Fluid("water", RHO, NU)],
            boundary={"x": "periodic", "y": "periodic"},
        ),
        resolution=16,
        verbose=False,
    )
    assert type(one) is LBMSolver and not hasattr(one, "g") and not hasattr(one, "c")
    two = tf.simulate(drop(32, 8), resolution=32, velocity=0.0, verbose=False)
    assert type(two) is PhaseFieldSolver and not isinstance(two, LBMSolver) and len(two.g) == 1
    assert not hasattr(two, "wall_normal") and two.solid is None
    skipped = two.describe().split("skipped: ")[1].splitlines()[0]
    for term in ("gravity", "obstacles", "walls", "Fickian mixing", "density contrast", "wetting"):
        assert term in skipped


def test_refusals_name_the_limit():
    with pytest.raises(
        ValueError,
        match=r"mobility=1 makes the Cahn-Hilliard step unstable .* "
        r"use a mobility below 0\.\d+",
    ):
        tf.simulate(drop(32, 8), resolution=32, mobility=1.0, verbose=False)
    with pytest.raises(tf.SceneError, match=r"interface_width=1.0 must be ≥ 2 \(cells\)"):
        tf.simulate(drop(32, 8), resolution=32, interface_width=1.0, verbose=False)
    three = [tf.Fluid("a", RHO, NU), tf.Fluid("b", RHO, NU), tf.Fluid("c", RHO, NU)]
    box = dict(size=(32 * DX, 32 * DX), fluids=three, boundary={"x": "periodic", "y": "periodic"})
    s = sigma_si(0.01, RHO)
    refused = {
        r"'a' and 'c' are immiscible but both mix with \['b'\]": {
            ("a", "b"): tf.Miscible(1e-9),
            ("b", "c"): tf.Miscible(1e-9),
            ("a", "c"): tf.Immiscible(s),
        },
        r"\['b', 'c'\] mix, so they meet \['a'\] with one surface tension": {
            ("a", "b"): tf.Immiscible(s),
            ("a", "c"): tf.Immiscible(2 * s),
            ("b", "c"): tf.Miscible(0.0),
        },
        r"have different diffusivities": {
            ("a", "b"): tf.Miscible(1e-9),
            ("b", "c"): tf.Miscible(2e-9),
            ("a", "c"): tf.Miscible(1e-9),
        },
        r"beyond 0.125 \(half the explicit step's limit\): use a smaller time step": {
            ("a", "b"): tf.Immiscible(s),
            ("a", "c"): tf.Immiscible(s),
            ("b", "c"): tf.Miscible(0.2 * DX * DX / DT),
        },
    }
    for message, pairs in refused.items():
        with pytest.raises(ValueError, match=message):
            tf.simulate(tf.Scene(pairs=pairs, **box), resolution=32, velocity=0.0, verbose=False)
    walls = dict(box, boundary={"x": "periodic"})
    immiscible = {("a", "b"): tf.Immiscible(s), ("a", "c"): tf.Immiscible(s), ("b", "c"): tf.Immiscible(s)}
    for angles, message in (
        ({"a": 60.0}, "measured against the fill 'a'; leave out \\['a'\\]"),
        ({"b": 10.0, "c": 170.0}, "no equilibrium angle"),
    ):
        with pytest.raises(ValueError, match=message):
            tf.simulate(
                tf.Scene(pairs=immiscible, fill="a", contact_angles=angles, **walls),
                resolution=32,
                velocity=0.0,
                verbose=False,
            )
    spreading = tf.Scene(
        pairs={("a", "b"): tf.Immiscible(3 * s), ("a", "c"): tf.Immiscible(s), ("b", "c"): tf.Immiscible(s)},
        **box,
    )
    with pytest.raises(ValueError, match="would spread between the others"):
        tf.simulate(spreading, resolution=32, velocity=0.0, verbose=False)
    four = three + [tf.Fluid("d", RHO, NU)]
    uneven = {
        (x, y): tf.Immiscible(s * (2 if (x, y) == ("c", "d") else 1))
        for x, y in [("a", "b"), ("a", "c"), ("a", "d"), ("b", "c"), ("b", "d"), ("c", "d")]
    }
    with pytest.raises(ValueError, match=r"cannot be written as σ_ij = \(Σ_i \+ Σ_j\)/2"):
        tf.simulate(
            tf.Scene(pairs=uneven, **dict(box, fluids=four)), resolution=32, velocity=0.0, verbose=False
        )
