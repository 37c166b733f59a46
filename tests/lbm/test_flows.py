"""Analytic flows: Poiseuille (2D, 3D), Taylor-Green decay, conservation of mass
with walls and obstacles, free-slip walls (docs/references.md §1, LBM validation cases)."""

from pathlib import Path

import numpy as np
import pytest
from helpers import WATER, channel, poiseuille, rel_l2, run_python

import taichi_fluids as tf
from taichi_fluids.lbm.lattice import CS2
from taichi_fluids.studies import validation

H, G, NU = 1e-3, 1e-2, WATER.viscosity


def poiseuille_error(dim, cells, collision, diffusion_times=1.5):
    """Relative L2 error of the steady channel profile after ``diffusion_times`` H²/ν
    (the slowest mode decays by exp(-π² × that): 4e-7 at 1.5)."""
    sim = tf.simulate(channel(dim, cells, H, G), resolution=2, collision=collision, verbose=False)
    sim.advance(diffusion_times * H * H / NU)
    u = sim.fields()["velocity"]
    profile = u[0, :, 0, 0] if dim == 3 else u[0, :, 0]
    y = (np.arange(cells) + 0.5) * H / cells
    return rel_l2(profile, poiseuille(y, H, G, NU))


@pytest.mark.portable
@pytest.mark.parametrize("dim", [2, 3])
def test_poiseuille_bgk_second_order(dim):
    """BGK's wall slip is O(Δx²). Beyond 32 cells f32 round-off, amplified by the
    slow viscous relaxation (∝ 1/N² per step), hides the discretisation error."""
    errors = [poiseuille_error(dim, n, "bgk") for n in (8, 16, 32)]
    assert errors[2] < 0.01, errors
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2) < 0.25), (errors, orders)


@pytest.mark.portable
@pytest.mark.parametrize("dim", [2, 3])
def test_poiseuille_trt_exact_walls(dim):
    """TRT with Λ = 3/16 puts the bounce-back wall exactly mid-link: the parabola
    is reproduced to f32 round-off even on 16 cells."""
    assert poiseuille_error(dim, 16, "trt") < 2e-4


@pytest.mark.portable
def test_poiseuille_central_moments_second_order():
    """The central moments' wall slip, with every higher order at rate 1, is O(Δx²) as
    BGK's: 0.71 % on 8 cells, 0.18 % on 16, and D3Q19 as D2Q9 on 8 cells."""
    errors = [poiseuille_error(2, n, "central") for n in (8, 16)]
    assert errors[1] < 0.002, errors
    assert abs(np.log2(errors[0] / errors[1]) - 2) < 0.1, errors
    assert abs(poiseuille_error(3, 8, "central") / errors[0] - 1) < 0.02


@pytest.mark.portable
@pytest.mark.parametrize("collision", ["bgk", "central"])
def test_taylor_green_decay_rate(collision):
    L, U, n = 1e-3, 1e-3, 32
    k = 2 * np.pi / L

    def velocity(p):
        x, y = p[..., 0], p[..., 1]
        return np.stack([U * np.cos(k * x) * np.sin(k * y), -U * np.sin(k * x) * np.cos(k * y)], -1)

    scene = tf.Scene(
        size=(L, L), fluids=[WATER], boundary={"x": "periodic", "y": "periodic"}, velocity=velocity
    )
    sim = tf.simulate(scene, resolution=n, collision=collision, verbose=False)
    expected = 4 * NU * k * k  # kinetic energy ∝ exp(-4νk²t)
    times, energies = [], []
    for _ in range(8):
        sim.advance(0.25 / expected)
        times.append(sim.time)
        energies.append(sim.diagnostics()["kinetic_energy"])
    rate = -np.polyfit(times, np.log(energies), 1)[0]
    assert abs(rate / expected - 1) < 0.01, rate / expected - 1


@pytest.mark.parametrize("collision", ["trt", "central"])
def test_sound_decays_at_the_bulk_rate(collision):
    """A standing sound wave u_x = U sin(kx) (U = 10⁻³ lattice, 64 cells, τ = 0.55) decays at
    α = k²[(1 - 1/D)ν + ν_t/D] with ν_t = c_s²(1/ω_b - ½): ω_b = 1/τ for TRT (α = νk²), the
    central moments' trace rate 1 (5.5 times faster here): +0.2 % / -0.02 %; its frequency is
    c_s k within 0.03 %."""
    n, dx, tau = 64, 1e-5, 0.55
    dt = (tau - 0.5) * CS2 * dx**2 / NU
    k = 2 * np.pi / (n * dx)
    amplitude = 1e-3 * dx / dt

    def velocity(p):
        return np.stack([amplitude * np.sin(k * p[..., 0]), 0 * p[..., 1]], -1)

    scene = tf.Scene(
        size=(n * dx, 2 * dx),
        fluids=[WATER],
        boundary={"x": "periodic", "y": "periodic"},
        velocity=velocity,
    )
    sim = tf.simulate(scene, resolution=n, collision=collision, dt=dt, verbose=False)
    times, u = [], []
    for _ in range(60):
        sim.step(40)
        times.append(sim.time)
        u.append(sim.lattice_fields()["u"][n // 4, 0, 0])
    omega, alpha = validation.damped_cosine(times, np.array(u) / 1e-3)
    nu_lu = (tau - 0.5) * CS2
    nu_trace = nu_lu if collision == "trt" else CS2 / 2
    expected = (k * dx) ** 2 * ((1 - 1 / 2) * nu_lu + nu_trace / 2) / dt
    assert abs(alpha / expected - 1) < 0.01, (alpha, expected)
    assert abs(omega / (np.sqrt(CS2) * k * dx / dt) - 1) < 0.005, omega


def _obstacle_channel():
    cyl = tf.Sphere(center=(0.3e-3, 0.5e-3), radius=0.15e-3)
    wedge = tf.Wedge(tip=(0.8e-3, 0.35e-3), height=0.3e-3, half_angle=25)
    return channel(2, 32, H, 0.05, length_cells=40, obstacles=(cyl, wedge))


@pytest.mark.portable
def test_mass_conserved_with_walls_and_obstacles():
    sim = tf.simulate(_obstacle_channel(), resolution=40, verbose=False)
    m0 = sim.mass()
    sim.step(10_000)
    drift = abs(sim.mass() / m0 - 1)
    assert sim.diagnostics()["max_speed_lattice"] > 1e-3  # the flow really moved
    assert drift < 1e-7, drift  # f32 epsilon is 6e-8; shifted populations keep the sum exact


@pytest.mark.portable
def test_free_slip_walls_accelerate_freely():
    """Between free-slip walls a body force accelerates the fluid uniformly: u = g t."""
    scene = channel(2, 8, H, G, sides="free_slip")
    sim = tf.simulate(scene, resolution=2, velocity=0.01, verbose=False)
    sim.step(200)
    u = sim.fields()["velocity"][..., 0]
    assert np.abs(u / (G * sim.time) - 1).max() < 1e-4
    assert np.abs(sim.fields()["velocity"][..., 1]).max() < 1e-9


def test_still_fluid_under_gravity_starts_at_its_hydrostatic_pressure():
    """A closed box of water at rest under gravity starts at its hydrostatic pressure
    (``LatticeSolver._hydrostatic``): over 1000 steps its speeds stay below 0.003 m/s
    (0.00094); from a uniform pressure, gravity's onset launched a pressure wave that
    reached 0.017 m/s."""
    water = tf.Fluid("water", 1000.0, 1e-2)
    sim = tf.simulate(
        tf.Scene(size=(0.1, 0.2), fluids=[water], gravity=(0.0, -9.81)), resolution=16, verbose=False
    )
    p = sim.fields()["pressure"][0]  # (cells beside the walls read their bounced populations)
    assert np.allclose(np.diff(p)[1:-1], -1000.0 * 9.81 * sim.units.dx, rtol=0.01)
    peak = 0.0
    for _ in range(20):
        sim.step(50)
        peak = max(peak, float(np.abs(sim.fields()["velocity"]).max()))
    assert peak < 0.003, peak


def test_blow_up_is_reported_and_state_kept():
    """A flow far faster than the step was planned for is caught at the next check
    with the step and the place, and the last good state comes back, with the place
    where it is fastest (where a blow-up grows from)."""
    scene = channel(2, 16, H, 0.5)  # strong forcing; the step is planned for 1 mm/s
    sim = tf.simulate(scene, resolution=2, velocity=1e-3, check_every=50, verbose=False)
    with pytest.raises(
        tf.SimulationDiverged,
        match=r"diverged by step 150 .* at cell \(0, \d+\), x = .* state of step 100 restored, "
        r"fastest at cell \(\d, \d+\), x = .* m \(0\.\d+, lattice\)",
    ) as e:
        sim.step(10_000)
    assert sim.steps_done == 100
    f = sim.lattice_fields()
    speed = np.sqrt((f["u"] ** 2).sum(-1))
    assert np.isfinite(f["rho"]).all() and speed.max() < 0.3
    fastest = [
        tuple(int(k) for k in cell) for cell in np.argwhere(speed == speed.max())
    ]  # ties: the mid-channel pair
    assert any(f"fastest at cell {c}" in str(e.value) for c in fastest), (
        fastest
    )  # where the restored state is fastest
    sim.step(49)  # the restored state runs on


@pytest.mark.portable
def test_obstacle_walls_match_domain_walls():
    """A channel bounded by solid obstacle cells instead of domain walls: the same
    half-way bounce-back, so TRT reproduces the parabola exactly there too."""
    cells, pad = 16, 3
    dx = H / cells
    width = (cells + 2 * pad) * dx
    solid = [tf.Box((-1.0, -1.0), (1.0, pad * dx)), tf.Box((-1.0, width - pad * dx), (1.0, 1.0))]
    scene = tf.Scene(
        size=(2 * dx, width),
        fluids=[WATER],
        gravity=(G, 0.0),
        boundary={"x": "periodic", "y": "periodic"},
        obstacles=solid,
    )
    sim = tf.simulate(scene, resolution=2, collision="trt", velocity=G * H * H / (8 * NU), verbose=False)
    sim.advance(1.5 * H * H / NU)
    u = sim.fields()["velocity"][0, pad : pad + cells, 0]
    y = (np.arange(cells) + 0.5) * dx
    assert rel_l2(u, poiseuille(y, H, G, NU)) < 2e-4
    assert np.abs(sim.fields()["velocity"][0, :pad]).max() == 0.0  # solid cells read zero


def test_f64_is_exact_to_round_off():
    """In f64 the TRT channel matches the parabola to 10⁻¹⁰ (f32 gives 10⁻⁶)."""
    here = Path(__file__).resolve().parent  # this module, and the tests' helpers above it
    code = (
        f"import sys; sys.path[:0] = [{str(here)!r}, {str(here.parent)!r}]; import taichi_fluids as tf\n"
        "tf.init('cpu', 'f64')\n"
        "import test_flows\n"
        "print('ERR', test_flows.poiseuille_error(2, 16, 'trt', diffusion_times=3.5))\n"
    )
    r = run_python(code)
    assert r.returncode == 0, r.stderr[-2000:]
    err = float(r.stdout.split("ERR")[-1])
    assert err < 1e-10, err
