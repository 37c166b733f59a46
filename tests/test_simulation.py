"""The contract both solvers keep (``taichi_fluids.simulation``): the same calls, the
same shapes of answer, on the lattice and with particles."""

import math

import numpy as np
import pytest

import taichi_fluids as tf
from taichi_fluids.simulation import GRAPH_STEPS, Amount, Simulation

DROP = tf.Scene(
    size=(0.01, 0.01),
    fluids=[tf.Fluid("drop", 1000.0, 1e-5), tf.Fluid("host", 100.0, 1e-5)],
    fill="host",
    pairs={("drop", "host"): tf.Immiscible(0.01)},
    regions=[tf.Region("drop", tf.Circle((0.005, 0.004), 0.002))],
    gravity=(0.0, -1.0),
)
METHODS = {"lbm": {"resolution": 24}, "sph": {"resolution": 20}}


@pytest.fixture(scope="module", params=sorted(METHODS))
def sim(request):
    return tf.simulate(DROP, method=request.param, verbose=False, **METHODS[request.param])


def test_both_methods_answer_the_contract(sim):
    assert isinstance(sim, Simulation) and sim.plan.names == ("drop", "host")
    amounts = sim.amounts()
    assert list(amounts) == ["drop", "host"] and all(isinstance(a, Amount) for a in amounts.values())
    # the drop's mass per metre of depth. Lattice: ρ (π R² + π³W²/48), the tanh profile of
    # width W = 4 cells adding its second moment to the disc. Particles: the 52 lattice
    # points within R = 4 spacings of the drop's centre, each of mass ≈ ρ Δx²
    drop = amounts["drop"]
    if sim.POINTS == "cells":
        width = 4 * 0.01 / 24
        assert drop.mass == pytest.approx(1000 * (math.pi * 0.002**2 + math.pi**3 * width**2 / 48), rel=0.03)
    else:
        assert drop.exact == 52 and drop.mass == pytest.approx(52 * 1000 * 0.0005**2, rel=0.005)
    assert all(isinstance(a.exact, int) and a.exact > 0 for a in amounts.values())
    d = sim.diagnostics()
    assert {"step", "time", "amounts", "max_speed"} <= set(d) and d["amounts"] == amounts
    assert sim.RATE_UNIT and sim.POINTS and sim.points > 0


def test_chunks_cover_the_duration_and_keep_the_amounts(sim):
    start, first, t0 = sim.amounts(), sim.steps_done, sim.time
    done = [steps for steps, seconds in sim.chunks(2e-3, 4)]
    assert len(done) == 4 and done == sorted(done) and done[-1] == sim.steps_done - first
    assert sim.reached(t0 + 2e-3) and sim.time == pytest.approx(t0 + 2e-3, abs=sim.dt)
    assert {k: a.exact for k, a in sim.amounts().items()} == {k: a.exact for k, a in start.items()}


def test_advance_stops_at_max_steps_and_advance_to_at_the_time(sim):
    first = sim.steps_done
    sim.advance(1.0, max_steps=3)
    assert sim.steps_done == first + 3
    end = sim.time + 1e-4
    sim.advance_to(end)
    assert sim.reached(end) and abs(sim.time - end) <= sim.dt
    with pytest.raises(ValueError, match="needs max_steps"):
        next(sim.chunks(math.inf, 2))


def test_state_restores_bit_for_bit(sim):
    saved = sim.state()
    assert {"steps_done", "time"} < set(saved)
    sim.step(5)
    moved = sim.fields()["velocity"].copy()
    sim.restore(saved)
    assert sim.steps_done == saved["steps_done"] and sim.time == saved["time"]
    sim.step(5)
    assert np.array_equal(sim.fields()["velocity"], moved)
    with pytest.raises(ValueError, match="another scene, method or size"):
        sim.restore({**saved, "extra": np.zeros(3)})


def test_fixed_steps_split_evenly_and_adaptive_ones_by_time():
    lattice = tf.simulate(DROP, resolution=24, verbose=False)
    total = lattice.steps_in(1e-3)
    done = [steps for steps, _ in lattice.chunks(1e-3, 3)]
    assert done == [round(total * k / 3) for k in (1, 2, 3)]
    particles = tf.simulate(DROP, method="sph", resolution=20, verbose=False)
    assert particles.steps_in(1e-3) is None
    times = []
    for _ in particles.chunks(1e-3, 3):
        times.append(particles.time)
    assert all(t >= 1e-3 * k / 3 for k, t in zip((1, 2, 3), times))
    assert all(t - 1e-3 * k / 3 <= particles.dt for k, t in zip((1, 2, 3), times))


def test_steps_in_one_call_match_steps_one_by_one(sim):
    """However a run is split into calls (a graph of GRAPH_STEPS steps, checks between),
    the same steps give the same state and time bit for bit."""
    saved = sim.state()
    sim.step(2 * GRAPH_STEPS + 3)
    together = sim.state()
    sim.restore(saved)
    for _ in range(2 * GRAPH_STEPS + 3):
        sim.step(1)
    one_by_one = sim.state()
    assert together.keys() == one_by_one.keys()
    for key, value in together.items():
        assert np.array_equal(value, one_by_one[key]), key


def test_blow_up_found_on_the_device_keeps_the_last_good_state():
    """A lattice cell made non-finite between checks is caught at the next check (on the
    device), named, and the last good state comes back bit for bit and runs on."""
    sim = tf.simulate(DROP, resolution=24, check_every=20, verbose=False)
    sim.step(20)
    good = sim.state()
    sim.step(5)
    populations = sim.populations()
    populations[:, 5, 7] = np.nan
    sim._state_fields()["f"].from_numpy(populations)
    with pytest.raises(
        tf.SimulationDiverged, match=r"by step 40 .* non-finite at cell \(\d+, \d+\).* state of step 20"
    ):
        sim.step(100)
    restored = sim.state()
    assert all(np.array_equal(restored[k], v) for k, v in good.items())
    sim.step(20)
    assert sim.steps_done == 40 and np.isfinite(sim.lattice_fields()["rho"]).all()


@pytest.mark.parametrize("method", sorted(METHODS))
def test_a_state_that_is_not_finite_is_not_read_out(method):
    """A state made non-finite between checks is refused by ``fields()`` (which every
    output reads), with the step, the read-out and where; the last good state comes
    back bit for bit."""
    sim = tf.simulate(DROP, method=method, check_every=20, verbose=False, **METHODS[method])
    sim.step(20)
    good = sim.state()
    sim.step(5)
    if method == "lbm":
        populations = sim.populations()
        populations[:, 5, 7] = np.nan
        sim._state_fields()["f"].from_numpy(populations)
        where = r"velocity at cell \([456], [678]\), x = \(0.00\d+, 0.00\d+\) m"  # a cell that reads it
    else:
        x = sim.particles.x.to_numpy()
        x[5] = np.nan
        sim.particles.x.from_numpy(x)
        where = f"position at particle {sim.particles.number.to_numpy()[5]}"
    with pytest.raises(
        tf.SimulationDiverged, match=rf"state of step 25 .* is not finite: {where}; .* after step 20"
    ):
        sim.fields()
    assert sim.steps_done == 20
    restored = sim.state()
    assert all(np.array_equal(restored[k], v) for k, v in good.items())
    assert all(np.isfinite(a).all() for a in sim.fields().values() if isinstance(a, np.ndarray))


def test_a_concentration_past_its_bounds_is_a_blow_up():
    """A concentration far outside [0, 1] (its fixed-point populations about to wrap)
    is refused by ``fields()`` as a blow-up, with its value and cell."""
    sim = tf.simulate(DROP, check_every=20, verbose=False, **METHODS["lbm"])
    sim.step(20)
    c = sim.fields()["concentration"][DROP.fluids[0].name].copy()
    c[2:7, 3:8] = 3.0
    sim.set_concentration(c)
    with pytest.raises(
        tf.SimulationDiverged, match=r"is [\d.]+, outside \[-1, 2\]: .* at cell \([2-6], [3-7]\)"
    ):
        sim.fields()
