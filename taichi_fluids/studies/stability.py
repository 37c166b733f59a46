"""Stability maps on the hard cases: which inputs run and which blow up, and
whether the up-front refusals agree.

Lattice: a drop in a sheared periodic box (R = 8 cells in 32², u_x = U sin(2πy/L)
with U = 0.02 lattice, Ma = 0.035, for the time the fastest layer needs to
cross the box: 1600 steps) over the relaxation time (τ - ½ from 10⁻³ to 0.3,
both fluids), the density ratio (1 to 1000) and the surface tension (lattice
units), for BGK, TRT and central moments, with the pressure formulation and the simple density
one (``PhaseFieldSolver``). Particles: the
two-layer tank (``validation.tank``, 10 particles across, 1 s) over the density
ratio (1 to 1000) and a factor on the time step, for the three formulations.

A run is stable when it reaches its end with finite fields and every velocity
below a stated bound: on the lattice |u| < 5U = 0.1 (lattice units, Ma 0.17:
a run that blows up passes it within a few steps), for the tank the free-fall
speed √(2gH) = 1.4 m/s (a tank at rest whose fluid moves as fast as it would
falling the whole height is broken; settled tanks stay below 0.2 m/s).
The demo's drop falling onto its wedge (``falling_point``) adds what a shear
flow does not have, an impact, over the density ratio and the resolution (the
Mach number and σ in lattice units follow from it).
Each point is also put to the solver's own checks: ``refused`` holds the
message of an up-front refusal, and the run then goes ahead with
``refuse_unstable=False`` to see whether the refusal was right.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

import taichi_fluids as tf

from .. import physics
from ..errors import UnstableParameters
from ..lbm import units
from ..sph import parameters
from . import validation

TAU_EXCESS = (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3)
RATIOS = (1.0, 10.0, 100.0, 1000.0)
SIGMAS = (1e-3, 1e-2, 1e-1)
COLLISIONS = ("bgk", "trt", "central")
LATTICE_FORMULATIONS = ("pressure", "density")
FALL_RATIOS = (10.0, 100.0, 1000.0)
FALL_RESOLUTIONS = (32, 48, 64, 128)
FALL_PHASES = ("cahn-hilliard", "allen-cahn")
FALL_VISCOSITY_RATIOS = (1.0, 15.0)  # ν_light/ν_drop of the Allen-Cahn falls at ratio 1000
SPLASH_REYNOLDS = (100.0, 300.0, 1000.0, 3000.0)
SPLASH_WEBERS = (1000.0, 3000.0, 8000.0)
SPLASH_RUNS = (  # (cells per diameter, collision, formulation)
    (32, "central", "velocity"),
    (32, "central", "pressure"),
    (32, "trt", "velocity"),
    (64, "central", "velocity"),
)
SPLASH_SPEED_BOUND = 5.0  # U, the impact speed
WAVE_RESOLUTIONS = (64, 128)
WAVE_SIGMAS = (0.01, 0.025, 0.044, 0.07, 0.1)  # σ/ρ̄ in lattice units, from a forced step
WAVE_GROWTHS = (0.05, 0.125, 0.25, 0.5, 1.0)  # M λ_g (2β + κλ_μ): the mobility's share of its limit
WAVE_COLLISIONS = ("bgk", "trt", "central")
DT_FACTORS = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
FORMULATIONS = ("sp08", "mon92", "mcg03")
ADVECTION = 0.02  # lattice units
TANK_SPEED_BOUND = math.sqrt(2 * 9.81 * validation.TANK_HEIGHT)
TANK_ACROSS = 10  # particles across the particle map's tank


@dataclass
class Point:
    """One run of a map: its inputs, the refusal (None if accepted), and whether it ran
    stably (with the reason when not)."""

    inputs: dict
    refused: str = None
    stable: bool = False
    reason: str = ""

    @property
    def agrees(self):
        """A refusal of an unstable run, or an accepted run that was stable."""
        return (self.refused is not None) != self.stable


def sheared_drop(tau_excess, ratio, sigma_lu, collision, n=32, radius=8, passes=1.0, **options):
    """The lattice map's scene and solver options: ν from τ - ½ at Δt = DT."""
    nu = tau_excess / 3 * validation.DX**2 / validation.DT
    u = ADVECTION * validation.DX / validation.DT
    host = tf.Fluid("host", validation.RHO / ratio, nu)
    size = (n * validation.DX,) * 2
    scene = tf.Scene(
        size=size,
        fluids=[tf.Fluid("drop", validation.RHO, nu), host],
        fill="host",
        pairs={("drop", "host"): tf.Immiscible(validation.sigma_si(sigma_lu, validation.RHO / ratio))},
        regions=[tf.Region("drop", tf.Circle((size[0] / 2, size[1] / 2), radius * validation.DX))],
        boundary={"x": "periodic", "y": "periodic"},
        velocity=lambda p: np.stack([u * np.sin(2 * np.pi * p[..., 1] / size[1]), 0 * p[..., 1]], -1),
    )
    steps = round(passes * n / ADVECTION)
    options = dict(
        resolution=n, collision=collision, dt=validation.DT, phase_equation="cahn-hilliard", **options
    )
    return scene, options, steps


def _simulate(point, scene, **options):
    """The solver, built even where refused (the refusal noted in ``point``)."""
    try:
        return tf.simulate(scene, verbose=False, **options)
    except UnstableParameters as e:
        point.refused = str(e).split(":")[0]
        return tf.simulate(scene, verbose=False, refuse_unstable=False, **options)


def lattice_point(tau_excess, ratio, sigma_lu, collision, formulation="pressure", **kw):
    scene, options, steps = sheared_drop(
        tau_excess, ratio, sigma_lu, collision, formulation=formulation, **kw
    )
    point = Point(
        {
            "tau_excess": tau_excess,
            "ratio": ratio,
            "sigma": sigma_lu,
            "collision": collision,
            "formulation": formulation,
        }
    )
    sim = _simulate(point, scene, **options)
    try:
        sim.step(steps)
    except tf.SimulationDiverged as e:
        point.reason = str(e).split(";")[0]
        return point
    u = sim.lattice_fields()["u"]
    fastest = float(np.sqrt((u**2).sum(-1)).max())
    point.stable = bool(np.isfinite(u).all()) and fastest < 5 * ADVECTION
    point.reason = f"|u| ≤ {fastest / ADVECTION:.2g} U"
    return point


def falling_scene(ratio, viscosity_ratio=1.0):
    """The demo's scene with the light fluid ``ratio`` times lighter than the drop and
    ``viscosity_ratio`` times its kinematic viscosity, and its duration."""
    scene, run = tf.scenefile.load("drop_split")
    drop, light = scene.fluids
    light = dataclasses.replace(
        light, density=drop.density / ratio, viscosity=drop.viscosity * viscosity_ratio
    )
    return dataclasses.replace(scene, fluids=[drop, light]), run["duration"]


def falling_point(ratio, resolution, phase_equation="cahn-hilliard", viscosity_ratio=1.0):
    """The demo's drop (``scenes/drop_split.toml``) at density ``ratio`` to the fill
    (``viscosity_ratio`` times the drop's kinematic viscosity) falling onto the wedge
    for its 90 ms at ``resolution`` cells across with ``phase_equation`` and its
    default formulation, with the time step the solver picks (Ma = 0.05 at each
    resolution, τ - ½ from 0.0025 at 32 cells to 0.01 at 128); stable when every
    |u| stays below twice the free-fall speed √(2gH) the step was chosen for."""
    scene, duration = falling_scene(ratio, viscosity_ratio)
    point = Point(
        {
            "ratio": ratio,
            "resolution": resolution,
            "phase_equation": phase_equation,
            "viscosity_ratio": viscosity_ratio,
        }
    )
    sim = _simulate(point, scene, resolution=resolution, phase_equation=phase_equation)
    point.inputs.update(
        mach=sim.units.mach,
        tau_excess=sim.units.tau - 0.5,
        sigma=sim.units.surface_tension(scene.pairs[("drop", "light")].surface_tension),
    )
    try:
        sim.advance(duration)
    except tf.SimulationDiverged as e:
        point.reason = str(e).split(";")[0]
        return point
    u = sim.lattice_fields()["u"]
    fastest = float(np.sqrt((u**2).sum(-1)).max()) / sim.units.speed(sim.units.velocity)
    point.stable = bool(np.isfinite(u).all()) and fastest < 2
    point.reason = f"|u| ≤ {fastest:.2g} √(2gH)"
    return point


def splash_point(re, we, resolution, collision="central", formulation="velocity"):
    """The drop splashing on a film at density ratio 1000 (``validation.splash_run``,
    the Allen-Cahn phase field, Ut/D to 1 after the touch) at Reynolds ``re`` and Weber
    ``we``, ``resolution`` cells per diameter; stable when it runs its time with every
    |u| below ``SPLASH_SPEED_BOUND`` times the impact speed U, the fitted C and
    exponent noted."""
    point = Point(
        {"re": re, "we": we, "resolution": resolution, "collision": collision, "formulation": formulation}
    )
    point.refused = refusal("splash", point.inputs)
    if point.refused is not None:
        point.refused = point.refused.split(":")[0]
    try:
        sim, t, r, _, _ = validation.splash_run(
            resolution, re, we, collision=collision, formulation=formulation, refuse_unstable=False
        )
    except tf.SimulationDiverged as e:
        point.reason = str(e).split(";")[0]
        return point
    u = sim.lattice_fields()["u"]
    fastest = float(np.sqrt((u**2).sum(-1)).max()) / sim.units.speed(validation.SPLASH_U)
    point.stable = bool(np.isfinite(u).all()) and fastest < SPLASH_SPEED_BOUND
    try:
        c, b, c_half, _, _ = validation.splash_fit(t, r)
        fit = f"C {c:.2f}, exponent {b:.2f}, C at ½ {c_half:.2f}"
    except RuntimeError as e:
        fit = str(e)
    point.reason = f"|u| ≤ {fastest:.2g} U, {fit}"
    return point


def wave_options(resolution, sigma_lu, growth, collision):
    """The wave map's ``validation.capillary_wave`` options: the step that puts σ/ρ̄
    (lattice units) at ``sigma_lu`` at ``resolution`` cells per wavelength, and the
    mobility's growth factor ``growth`` (1 the largest accepted)."""
    dx = validation.WAVE_LENGTH / resolution
    dt = math.sqrt(sigma_lu * validation.RHO * dx**3 / validation.WAVE_SIGMA)
    return dict(n=resolution, dt=dt, growth=growth, collision=collision)


def wave_point(resolution, sigma_lu, growth, collision="trt"):
    """The capillary wave (``validation.capillary_wave``, two inviscid periods) with a
    forced step and mobility (``wave_options``); stable when it runs its time with every
    |u| below ten times the inviscid wave's crest speed a₀ω₀, the frequency and
    damping errors noted."""
    point = Point({"resolution": resolution, "sigma": sigma_lu, "growth": growth, "collision": collision})
    point.refused = refusal("wave", point.inputs)
    if point.refused is not None:
        point.refused = point.refused.split(":")[0]
    try:
        r = validation.capillary_wave(
            **wave_options(resolution, sigma_lu, growth, collision), refuse_unstable=False
        )
    except tf.SimulationDiverged as e:
        point.reason = str(e).split(";")[0]
        return point
    sim = r.sim
    u = sim.lattice_fields()["u"]
    k = 2 * math.pi / validation.WAVE_LENGTH
    crest = validation.WAVE_AMPLITUDE * math.sqrt(validation.WAVE_SIGMA * k**3 / (2 * validation.RHO))
    fastest = float(np.sqrt((u**2).sum(-1)).max()) / sim.units.speed(crest)
    point.stable = bool(np.isfinite(u).all()) and fastest < 10
    point.reason = (
        f"|u| ≤ {fastest:.2g} a₀ω₀, frequency {r.details['omega'] / r.details['exact_omega'] - 1:+.1%}, "
        f"damping {r.details['gamma'] / r.details['exact_gamma'] - 1:+.1%}"
    )
    return point


def particle_point(ratio, dt_factor, formulation, n=TANK_ACROSS):
    point = Point({"ratio": ratio, "dt_factor": dt_factor, "formulation": formulation})
    try:
        t = validation.tank(ratio, formulation, n=n, dt_factor=dt_factor)
    except UnstableParameters as e:
        point.refused = str(e).split(":")[0]
        t = validation.tank(ratio, formulation, n=n, dt_factor=dt_factor, refuse_unstable=False)
    if t.error is None:
        point.reason = t.failure.split(";")[0]
        return point
    point.stable = t.inside and t.fastest < TANK_SPEED_BOUND
    point.reason = f"fastest {t.fastest:.2g} m/s" + ("" if t.inside else ", left the box")
    return point


def lattice_inputs(collisions=COLLISIONS, formulations=LATTICE_FORMULATIONS, ratios=RATIOS):
    """The lattice map's points in its order, as (τ - ½, ratio, σ, collision, formulation)."""
    return [
        (t, r, s, c, f)
        for f in formulations
        for c in collisions
        for s in SIGMAS
        for r in ratios
        for t in TAU_EXCESS
    ]


def lattice_map(collisions=COLLISIONS, formulations=LATTICE_FORMULATIONS, ratios=RATIOS, **kw):
    return [lattice_point(*inputs, **kw) for inputs in lattice_inputs(collisions, formulations, ratios)]


def falling_inputs():
    """The falling map's points in its order, as (ratio, resolution, phase equation,
    viscosity ratio): the Cahn-Hilliard phase field at every ratio with equal
    viscosities, the Allen-Cahn one at the largest ratio with each viscosity ratio."""
    return [(r, n, FALL_PHASES[0], 1.0) for r in FALL_RATIOS for n in FALL_RESOLUTIONS] + [
        (FALL_RATIOS[-1], n, FALL_PHASES[1], v) for v in FALL_VISCOSITY_RATIOS for n in FALL_RESOLUTIONS
    ]


def falling_map(phases=FALL_PHASES):
    return [falling_point(*inputs) for inputs in falling_inputs() if inputs[2] in phases]


def splash_inputs():
    """The splash map's points in its order, as (Re, We, resolution, collision, formulation)."""
    return [(re, we, *run) for run in SPLASH_RUNS for we in SPLASH_WEBERS for re in SPLASH_REYNOLDS]


def splash_map():
    return [splash_point(*inputs) for inputs in splash_inputs()]


def wave_inputs():
    """The wave map's points in its order, as (resolution, σ/ρ̄, growth, collision)."""
    return [
        (n, s, g, c)
        for c in WAVE_COLLISIONS
        for n in WAVE_RESOLUTIONS
        for g in WAVE_GROWTHS
        for s in WAVE_SIGMAS
    ]


def wave_map(collisions=WAVE_COLLISIONS):
    return [wave_point(*inputs) for inputs in wave_inputs() if inputs[3] in collisions]


def particle_map(**kw):
    return [particle_point(r, f, m, **kw) for m in FORMULATIONS for r in RATIOS for f in DT_FACTORS]


def refusal(name, inputs):
    """The refusal the current code gives the point of ``inputs`` of the map ``name``
    ('lbm', 'fall', 'splash', 'wave' or 'sph'), as its message, or None: the solvers' own up-front checks
    (``lbm.units.choose``, ``sph.parameters.choose``), without a field or a step."""
    try:
        if name == "lbm":
            scene, options, _ = sheared_drop(
                inputs["tau_excess"],
                inputs["ratio"],
                inputs["sigma"],
                inputs["collision"],
                formulation=inputs["formulation"],
            )
            units.choose(
                scene,
                options["resolution"],
                options["collision"],
                dt=options["dt"],
                formulation=options["formulation"],
            )
        elif name == "wave":
            options = wave_options(
                inputs["resolution"], inputs["sigma"], inputs["growth"], inputs["collision"]
            )
            units.choose(
                validation.capillary_wave_scene(),
                inputs["resolution"],
                inputs["collision"],
                dt=options["dt"],
                formulation="pressure",
                growth=inputs["growth"],
            )
        elif name == "fall":
            scene = falling_scene(inputs["ratio"], inputs["viscosity_ratio"])[0]
            formulation = "velocity" if inputs["phase_equation"] == "allen-cahn" else "pressure"
            collision, _ = units.default_collision(scene, inputs["resolution"], formulation=formulation)
            units.choose(scene, inputs["resolution"], collision, formulation=formulation)
        elif name == "splash":
            units.choose(
                validation.film_splash_scene(inputs["re"], inputs["we"]),
                3 * inputs["resolution"],
                inputs["collision"],
                formulation=inputs["formulation"],
            )
        else:
            scene = validation.tank_scene(inputs["ratio"])
            parameters.choose(
                scene,
                physics.plan(scene),
                spacing=validation.TANK_HEIGHT / TANK_ACROSS,
                formulation=inputs["formulation"],
                dt_factor=inputs["dt_factor"],
            )
    except UnstableParameters as e:
        return str(e)
    return None
