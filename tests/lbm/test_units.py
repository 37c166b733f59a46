"""Physical-to-lattice units: the choice of Δt and the refusal of unstable requests."""

import math

import pytest
from helpers import WATER, channel

import taichi_fluids as tf
from taichi_fluids import physics
from taichi_fluids.lbm import units
from taichi_fluids.studies import stability, validation


def jet(speed=1.0, size=1e-2):
    """A fluid moving at ``speed`` m/s in a periodic box."""
    return tf.Scene(
        size=(size, size),
        fluids=[WATER],
        boundary={"x": "periodic", "y": "periodic"},
        velocity=lambda p: 0 * p + [speed, 0.0],
    )


def test_default_choice_is_tau_one_when_the_flow_is_slow():
    u = units.choose(channel(2, 32), 2)
    assert u.tau == pytest.approx(1.0)
    assert u.dx == pytest.approx(1e-3 / 32)
    assert u.dt == pytest.approx(u.dx**2 / (6 * WATER.viscosity))
    assert u.mach < units.MACH_TARGET


def test_fast_flow_takes_the_mach_limited_step():
    u = units.choose(jet(0.01), 400)
    assert u.mach == pytest.approx(units.MACH_TARGET)
    assert units.TAU_MIN["bgk"] <= u.tau < 1.0
    assert u.speed(0.01) == pytest.approx(units.MACH_TARGET * math.sqrt(1 / 3))


def test_refuses_mach_above_limit_with_the_resolution_that_works():
    with pytest.raises(tf.UnstableParameters) as e:
        units.choose(jet(1.0), 100)
    msg = str(e.value)
    assert "lattice Mach number 0.577 exceeds 0.1" in msg
    assert "raise the resolution" in msg and "about 578 cells along x" in msg
    ok = units.choose(jet(1.0), 578)  # the advice holds
    assert ok.mach <= units.MACH_MAX and ok.tau >= units.TAU_MIN["bgk"]


def test_refuses_tau_below_bound_and_names_the_fix():
    with pytest.raises(tf.UnstableParameters) as e:
        units.choose(channel(2, 32), 2, dt=1e-6)
    msg = str(e.value)
    assert "relaxation time τ = 0.5031 is below the safe bound 0.51 for BGK" in msg
    assert "use a time step of at least 3.26e-06 s" in msg and "collision='trt'" in msg
    assert units.choose(channel(2, 32), 2, collision="trt", dt=1e-5).tau > units.TAU_MIN["trt"]


def test_refuses_a_forced_step_that_is_too_fast():
    with pytest.raises(tf.UnstableParameters, match=r"Mach number .* use a smaller time step"):
        units.choose(jet(0.01), 400, dt=1e-3)


def test_refuses_strong_hydrostatic_compression():
    syrup = tf.Fluid("syrup", density=1400.0, viscosity=1e-2)
    scene = tf.Scene(size=(0.1, 0.1), fluids=[syrup], gravity=(0.0, -9.81))
    with pytest.raises(tf.UnstableParameters, match=r"gravity compresses the lattice fluid by 1\d\d\.\d %"):
        units.choose(scene, 32, dt=2e-3, velocity=0.0)
    assert units.choose(scene, 32, velocity=0.0).tau == pytest.approx(1.0)


def test_unbounded_periodic_forcing_needs_a_velocity():
    scene = tf.Scene(
        size=(1e-3, 1e-3), fluids=[WATER], gravity=(1.0, 0.0), boundary={"x": "periodic", "y": "periodic"}
    )
    with pytest.raises(tf.UnstableParameters, match="pass velocity="):
        units.choose(scene, 16)
    assert units.choose(scene, 16, velocity=1e-3).mach < 0.1


def test_solver_refuses_before_allocating():
    with pytest.raises(tf.UnstableParameters):
        tf.simulate(jet(1.0), resolution=100, verbose=False)


def test_a_step_past_the_mapped_capillary_coupling_is_chosen_within_half_of_it():
    """A capillary wave at 128 cells per wavelength (σ = 0.141 N/m, ν = 10⁻⁵ m²/s, the
    default mobility's growth g = 1): the capillary limit's step would put the coupling
    (σ/ρ̄)(σ/(ρ̄ν))/g² at 0.666 (lattice units; σ/ρ̄ = 0.159, σ/(ρ̄ν) = 4.19) past
    the 0.5 TRT holds, so the solver takes the step that keeps within half of it (K ∝
    Δt³); a forced step past the map is refused with the largest step that the map
    accepts, and that step is accepted."""
    scene = validation.capillary_wave_scene()
    p = tf.physics.plan(scene)
    dx = scene.size[0] / 128
    u = units.choose(scene, 128, "trt", formulation="pressure")
    assert units.coupling(p, 0, 1, u.dt, dx, 1.0)[0] == pytest.approx(units.CAPILLARY_TARGET * 0.5, rel=1e-6)
    assert u.dt == pytest.approx(units.coupling_step(p, "trt", dx, 1.0, units.CAPILLARY_TARGET))
    largest = units.coupling_step(p, "trt", dx, 1.0)
    with pytest.raises(tf.UnstableParameters) as e:
        units.choose(scene, 128, "trt", dt=units.capillary_step(p, dx), formulation="pressure")
    assert "capillary coupling (σ/ρ̄)(σ/(ρ̄ν))/g² of lower/upper is 0.666 " in str(e.value)
    assert f"use a time step of at most {largest:.3g} s" in str(e.value)
    assert "raise the mobility" not in str(e.value)  # g = 1 already
    ok = units.choose(scene, 128, "trt", dt=largest, formulation="pressure")
    assert units.coupling(p, 0, 1, ok.dt, dx, 1.0)[0] == pytest.approx(0.5)
    with pytest.raises(
        tf.UnstableParameters, match=r"is 2 in .*growth g = 0.5\), over the 0.5 .*to a growth g of 1;"
    ):
        units.choose(scene, 128, "trt", dt=largest, formulation="pressure", growth=0.5)


def test_a_mobility_below_the_default_is_put_to_the_coupling_bound():
    """The wave at 64 cells with a forced step (σ/ρ̄ = 0.044) runs at the default
    mobility (g = 1) and blew up at half of it (K = 0.548): that mobility is refused,
    naming the growth that would hold, and runs with ``refuse_unstable=False``, the refusal kept."""
    scene = validation.capillary_wave_scene()
    options = stability.wave_options(64, 0.044, 0.5, "trt")
    sim = tf.simulate(scene, resolution=64, dt=options["dt"], verbose=False)
    assert sim.energy.growth == pytest.approx(1.0)
    mobility = 0.5 * sim.energy.mobility
    with pytest.raises(
        tf.UnstableParameters, match=r"coupling .* is 0.548 .*growth g = 0.5\).*to a growth g of 0.523"
    ):
        tf.simulate(scene, resolution=64, dt=options["dt"], mobility=mobility, verbose=False)
    anyway = tf.simulate(
        scene, resolution=64, dt=options["dt"], mobility=mobility, verbose=False, refuse_unstable=False
    )
    assert anyway.energy.growth == pytest.approx(0.5) and "coupling" in anyway.units.overridden[0]


@pytest.mark.parametrize(
    "tau_excess, sigma, expected",
    [(0.1, 0.01, "trt"), (0.01, 0.1, "central"), (0.0005, 0.1, "trt")],
)
def test_several_fluids_take_the_central_moments_where_the_map_refuses_trt(tau_excess, sigma, expected):
    """With no collision named, TRT where the stability map accepts it; the central
    moments where it refuses TRT and accepts them (a drop in a shear flow at equal
    densities with σ = 0.1 lattice: TRT blew up below τ - ½ = 0.1, the central moments
    ran at 0.01 and 0.001); TRT, and its refusal, where both are refused (τ - ½ =
    0.0005, under the map's floor)."""
    scene, options, _ = stability.sheared_drop(tau_excess, 1.0, sigma, None)
    collision, why = units.default_collision(scene, options["resolution"], dt=options["dt"])
    assert collision == expected
    assert (why != "") == (expected == "central") and ("TRT" in why or not why)
    if expected == "trt" and tau_excess < 0.01:
        with pytest.raises(tf.UnstableParameters, match="TRT"):
            tf.simulate(scene, resolution=options["resolution"], dt=options["dt"], verbose=False)


def test_a_body_force_channel_is_bounded_by_its_no_slip_sides():
    """g along a periodic x: Poiseuille's g H²/(8ν) between no-slip walls H apart, four
    times it under a free-slip lid (the half of a channel 2H high), the free-slip
    height where only an obstacle holds the flow, unbounded where nothing does (the
    lattice then asks for velocity=), and 0 without such a force."""
    g, h, nu = 2.0, 0.01, 1e-4

    def scene(sides, **more):
        return tf.Scene(
            size=(0.02, h),
            fluids=[tf.Fluid("w", 1000.0, nu)],
            boundary={"x": "periodic", **sides},
            gravity=(g, 0.0),
            **more,
        )

    poiseuille = g * h**2 / (8 * nu)
    assert physics.channel_speed(scene({"y": "wall"})) == pytest.approx(poiseuille)
    assert physics.channel_speed(scene({"y-": "wall", "y+": "free_slip"})) == pytest.approx(4 * poiseuille)
    held = scene({"y": "free_slip"}, obstacles=[tf.Circle((0.01, 0.005), 0.002)])
    assert physics.channel_speed(held) == pytest.approx(poiseuille)
    assert physics.channel_speed(scene({"y": "free_slip"})) == math.inf
    with pytest.raises(tf.UnstableParameters, match="no no-slip wall .* pass velocity="):
        units.choose(scene({"y": "free_slip"}), 32)
    assert physics.channel_speed(tf.Scene(size=(0.02, h), fluids=[WATER], gravity=(0.0, -9.81))) == 0.0


def test_the_expected_speed_is_free_fall_through_the_height_along_gravity():
    """A column collapsing in a tank 8a long and 2.5a high falls 2.5a at most:
    √(2g·2.5a) = 1.67 m/s, not free fall along the tank's length (3.0 m/s); tilted
    gravity falls Σ|g_a|L_a. Two fluids take the map's floor τ = 0.501 where the
    Mach number needs it, or what the map needs at their density ratio (BGK: 0.51
    above ratio 1, 0.6 above 10; one fluid: the collision's, 0.505 for TRT)."""
    scene = validation.dam_break_scene(833.0, 2e-5)
    a = validation.COLUMN
    assert units.expected_speed(scene) == pytest.approx(math.sqrt(2 * 9.81 * 2.5 * a))
    tilted = tf.Scene(size=(0.3, 0.1), fluids=[WATER], gravity=(3.0, -4.0))
    assert units.expected_speed(tilted) == pytest.approx(math.sqrt(2 * (3.0 * 0.3 + 4.0 * 0.1)))
    u = units.choose(scene, 256, "central")
    assert u.tau == pytest.approx(0.5 + units.TAU_MAPPED) and u.mach < units.MACH_MAX
    assert u.dt == pytest.approx(units.TAU_MAPPED * units.CS2 * u.dx**2 / 2e-5)
    for ratio, bgk in ((5.0, 0.51), (50.0, 0.6)):  # BGK's own floor above ratio 1 and 10
        contrast = validation.dam_break_scene(ratio, 1e-4)
        assert units.choose(contrast, 128, "bgk", refuse=False).tau == pytest.approx(bgk)
    one = tf.Scene(size=scene.size, fluids=[tf.Fluid("water", 1000.0, 2e-5)], gravity=scene.gravity)
    assert units.choose(one, 256, "trt", refuse=False).tau == pytest.approx(units.TAU_MIN["trt"])


def test_a_scene_moved_by_capillarity_alone_says_its_capillary_mach_number():
    """No gravity and no initial speed: the step has no speed to plan for (Ma = 0),
    and the plan says what capillarity would reach, √(σ/ρ̄R) over the smallest
    region (R = 1 mm, σ = 0.01 N/m: 0.1 m/s), and its Mach number at that step."""
    a, b = tf.Fluid("a", 1000.0, 1e-6), tf.Fluid("b", 1000.0, 1e-6)
    scene = tf.Scene(
        size=(1e-2, 1e-2),
        fluids=[a, b],
        fill="b",
        pairs={("a", "b"): tf.Immiscible(0.01)},
        regions=[
            tf.Region("a", tf.Circle((5e-3, 5e-3), 1e-3)),
            tf.Region("a", tf.Circle((2e-3, 2e-3), 1.5e-3)),
        ],
    )
    u = units.choose(scene, 64, "trt")
    assert u.mach == 0 and u.capillary == pytest.approx(0.1)
    mach = 0.1 * u.dt / u.dx / math.sqrt(units.CS2)
    assert f"√(σ/ρ̄R) = 0.1 m/s over the smallest region would be Ma {mach:.3f}" in u.describe()
    moving = units.choose(jet(0.01), 400)
    assert moving.capillary == 0 and "capillarity" not in moving.describe()
