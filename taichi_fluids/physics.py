"""What a scene needs: the frozen plan that the solvers specialise on.

``plan(scene)`` lists the terms a scene asks for, so the solvers compile only
those (``ti.static`` branches) and allocate only the fields they use; the plan
prints itself as "modelling: ...; skipped: ...".
"""

import math
from dataclasses import dataclass

import numpy as np

from .errors import SceneError, UnstableParameters
from .scene import AXES, VACUUM, Immiscible, Miscible


def overridden(problems):
    """The lines ``describe()`` adds for refusals passed over (``refuse_unstable=False``)."""
    return "".join(f"\n  refusal overridden (refuse_unstable=False): {p.split(':')[0]}" for p in problems)


SIDE_KINDS = {"wall": "no-slip", "free_slip": "free-slip", "periodic": "periodic"}


@dataclass(frozen=True)
class Plan:
    """What a scene needs, as data: the fluids (names in the scene's order or with the
    lightest last, the fill's index (-1 for a free surface, ``scene.VACUUM``), densities, kinematic viscosities, contact
    angles), the pair matrices (σ of each immiscible pair, D of each miscible one,
    which pairs mix; 0 or False on the diagonal), the sides, and which terms are
    modelled (the booleans)."""

    dim: int
    n_fluids: int
    gravity: bool
    obstacles: bool
    initial_velocity: bool
    sides: tuple  # ((kind of x-, kind of x+), (y-, y+), ...)
    surface_tension: bool = False  # some pair is immiscible: double-well energy
    fickian: bool = False  # some miscible pair has D > 0
    density_contrast: bool = False
    viscosity_contrast: bool = False
    wetting: bool = False  # a contact angle other than 90 degrees
    names: tuple = ()  # the fluids, in the scene's order (or with the lightest last)
    fill: int = 0  # index of the fluid that fills the domain; -1: vacuum (a free surface)
    density: tuple = ()  # kg/m³ per fluid
    viscosity: tuple = ()  # m²/s per fluid (kinematic)
    contact_angle: tuple = ()  # degrees per fluid on the solids (Scene.contact_angle)
    sigma: tuple = ()  # N/m, σ[i][j] of each immiscible pair
    diffusivity: tuple = ()  # m²/s, D[i][j] of each miscible pair
    miscible: tuple = ()  # miscible[i][j]: the pair mixes
    vacuum_sigma: tuple = ()  # N/m per fluid, σ against the vacuum of a free surface

    @property
    def walls(self):
        return any(k != "periodic" for side in self.sides for k in side)

    @property
    def free_surface(self):
        """The fill is vacuum: the fluids meet empty space."""
        return self.fill < 0

    @property
    def density_ratio(self):
        """The densest fluid's density over the lightest's."""
        return max(self.density) / min(self.density)

    def index(self, name):
        return self.names.index(name)

    def pairs(self):
        """(i, j) of every pair of fluids, i < j."""
        return [(i, j) for i in range(self.n_fluids) for j in range(i + 1, self.n_fluids)]

    def terms(self):
        """Each term this kind of scene can have, and whether this scene needs it."""
        terms = {
            "single-phase flow" if self.n_fluids == 1 else f"{self.n_fluids} fluids": True,
            "gravity": self.gravity,
            "obstacles": self.obstacles,
            "walls": self.walls,
            "free surface": self.free_surface,
            "initial velocity": self.initial_velocity,
        }
        if self.free_surface:
            terms["free-surface tension"] = any(s > 0 for s in self.vacuum_sigma)
        if self.n_fluids == 1:
            terms["phase field"] = False
        else:
            terms.update(
                {
                    "surface tension": self.surface_tension,
                    "Fickian mixing": self.fickian,
                    "density contrast": self.density_contrast,
                    "viscosity contrast": self.viscosity_contrast,
                    "wetting": self.wetting,
                }
            )
        return terms

    def modelled(self, unsupported=()):
        """The terms the scene needs that a method with no model of ``unsupported`` models
        (walls with the kind of each side: ``side_kinds``)."""
        return tuple(
            f"walls ({self.side_kinds()})" if k == "walls" else k
            for k, v in self.terms().items()
            if v and k not in unsupported
        )

    def side_kinds(self):
        """Each kind of side and where: 'no-slip y x-, free-slip x+, periodic z' (an axis
        where both its sides are of that kind, else the side)."""
        kinds = []
        for kind, name in SIDE_KINDS.items():
            where = []
            for axis, (low, high) in zip(AXES, self.sides):
                if low == high == kind:
                    where.append(axis)
                else:
                    where += [axis + sign for sign, k in (("-", low), ("+", high)) if k == kind]
            if where:
                kinds.append(f"{name} {' '.join(where)}")
        return ", ".join(kinds)

    def skipped(self):
        """The terms the scene does not need (their code is not compiled)."""
        return tuple(k for k, v in self.terms().items() if not v)

    def __str__(self):
        return self.describe()

    def describe(self, method="", unsupported=()):
        """'modelling: ...; skipped: ...', and with a ``method`` the terms of
        ``unsupported`` that the scene asks for but it has no model of: 'not in <method>:
        ...' ('nothing' where it models them all)."""
        missing = [k for k, v in self.terms().items() if v and k in unsupported]
        head = f"{method} " if method else ""
        return (
            f"{head}modelling: {', '.join(self.modelled(unsupported))}; "
            f"skipped: {', '.join(self.skipped()) or 'nothing'}"
            + (f"; not in {method}: {', '.join(missing) or 'nothing'}" if method else "")
        )


def plan(scene, lightest_last=False):
    """The scene's ``Plan``; with ``lightest_last`` its lightest fluid moved to the end
    (the order as it is where the last is already one of the lightest)."""
    sides = tuple((scene.boundary[a + "-"], scene.boundary[a + "+"]) for a in AXES[: scene.dim])
    kinds = [kind for key, kind in scene.pairs.items() if VACUUM not in key]
    fluids = list(scene.fluids)
    light = min(fluids, key=lambda f: f.density)
    if lightest_last and fluids[-1].density != light.density:
        fluids.remove(light)
        fluids.append(light)
    names = tuple(f.name for f in fluids)
    dynamic = {f.density * f.viscosity for f in fluids}
    n = len(names)

    def matrix(value, diagonal=0.0):
        return tuple(
            tuple(diagonal if i == j else value(scene.pair(names[i], names[j])) for j in range(n))
            for i in range(n)
        )

    return Plan(
        dim=scene.dim,
        n_fluids=n,
        gravity=any(g != 0 for g in scene.gravity),
        obstacles=bool(scene.obstacles),
        initial_velocity=scene.velocity is not None,
        sides=sides,
        surface_tension=any(isinstance(k, Immiscible) for k in kinds),
        fickian=any(getattr(k, "diffusivity", 0) > 0 for k in kinds),
        density_contrast=len({f.density for f in scene.fluids}) > 1,
        viscosity_contrast=len(dynamic) > 1 or len({f.viscosity for f in scene.fluids}) > 1,
        wetting=any(t != 90.0 for t in scene.contact_angles.values()),
        names=names,
        fill=-1 if scene.fill == VACUUM else names.index(scene.fill),
        density=tuple(float(f.density) for f in fluids),
        viscosity=tuple(float(f.viscosity) for f in fluids),
        contact_angle=tuple(float(scene.contact_angle(k)) for k in names),
        sigma=matrix(lambda k: float(getattr(k, "surface_tension", 0.0))),
        diffusivity=matrix(lambda k: float(getattr(k, "diffusivity", 0.0))),
        miscible=matrix(lambda k: isinstance(k, Miscible), False),
        vacuum_sigma=tuple(scene.surface_tension(k) for k in names),
    )


def channel_speed(scene):
    """The top speed of a body force along the periodic axes driving the flow between
    walls, m/s: Poiseuille's |g| W²/(8ν) (ν the least viscous fluid's) over the
    narrowest channel the no-slip sides make, W the extent of an axis with both sides
    no-slip and twice it with one no-slip and one free-slip (the half of a channel
    twice as wide); without a no-slip side, where obstacles hold the flow, the
    narrowest extent between free-slip sides; infinite where nothing holds it (plug
    flow accelerates without bound), 0 without such a force."""
    g = math.sqrt(sum(g * g for a, g in enumerate(scene.gravity) if scene.periodic(a)))
    if g == 0:
        return 0.0
    widths, walled = [], []
    for a, axis in enumerate(AXES[: scene.dim]):
        held = [scene.boundary[axis + sign] == "wall" for sign in "-+"]
        if not scene.periodic(a):
            walled.append(scene.size[a])
            if any(held):
                widths.append(scene.size[a] * (1 if all(held) else 2))
    if not widths and scene.obstacles:
        widths = walled
    if not widths:
        return math.inf
    return g * min(widths) ** 2 / (8 * min(f.viscosity for f in scene.fluids))


def unbounded_channel(option, meaning=""):
    """The refusal of a scene whose ``channel_speed`` is infinite, asking for ``option``
    (the solver's expected speed, m/s, and what it sets: ``meaning``)."""
    return UnstableParameters(
        "gravity along a periodic axis with no no-slip wall accelerates the flow without bound; "
        f"pass {option}= (the top speed you expect, m/s{meaning}) or make a side a wall"
    )


def mixing_groups(plan):
    """The fluids joined by miscible pairs (connected components), as tuples of fluid
    indices in scene order, the last fluid's group last."""
    n = plan.n_fluids
    group = list(range(n))
    for a, b in plan.pairs():
        if plan.miscible[a][b]:
            old, new = group[b], group[a]
            group = [new if g == old else g for g in group]
    order = sorted(set(group), key=lambda g: (group[n - 1] == g, group.index(g)))
    return tuple(tuple(i for i in range(n) if group[i] == g) for g in order)


def wall_energies(plan, groups):
    """γ_A of each phase A (``groups``: the fluids of each) on the solids, N/m, up to a
    constant: the solid-fluid tensions that Young's law, σ_AB cos θ_AB = γ_B - γ_A (θ_AB
    measured in A against B), gives the scene's contact angles. Two fluids: (-σ cos θ_0, 0).
    Three or more: the angles are measured against the fill, γ_A = -σ_(A,fill) cos θ_A
    (γ_fill = 0); refused where mixing fluids have different angles, the fill has one,
    or a pair has no equilibrium angle (|cos θ_AB| > 1, ``wall_cosine``)."""
    names = plan.names
    if plan.n_fluids == 2:
        return (-plan.sigma[0][1] * math.cos(math.radians(plan.contact_angle[0])), 0.0)
    fill = next(a for a, g in enumerate(groups) if plan.fill in g)
    gamma = []
    for a, g in enumerate(groups):
        angles = {plan.contact_angle[k] for k in g}
        if len(angles) > 1:
            raise SceneError(
                f"the mixing fluids {[names[k] for k in g]} have different contact "
                "angles; give them one angle"
            )
        theta = angles.pop()
        if a == fill and theta != 90.0:
            raise SceneError(
                f"with three or more fluids the contact angles are measured "
                f"against the fill {names[plan.fill]!r}; leave out "
                f"{[names[k] for k in g]}"
            )
        gamma.append(0.0 if a == fill else -plan.sigma[g[0]][plan.fill] * math.cos(math.radians(theta)))
    for a in range(len(groups)):
        for b in range(len(groups)):
            if a != b:
                wall_cosine(plan, groups, gamma, a, b)
    return tuple(gamma)


def wall_cosine(plan, groups, gamma, a, b):
    """cos θ_AB = (γ_B - γ_A)/σ_AB of phases a and b (Young's law); refused where it has no angle."""
    ga, gb = groups[a], groups[b]
    cos = (gamma[b] - gamma[a]) / plan.sigma[ga[0]][gb[0]]
    if abs(cos) > 1:
        raise SceneError(
            f"the contact angles give {plan.names[ga[0]]!r} against {plan.names[gb[0]]!r} "
            f"cos θ = {cos:.3g} by Young's law: no equilibrium angle (one would "
            "spread over the wall); bring the angles closer to 90 degrees"
        )
    return float(cos)


def spreading_coefficients(sigma, allow_zero=False):
    """Σ_i with σ_ij = (Σ_i + Σ_j)/2 for the symmetric matrix ``sigma`` of pair
    tensions (least squares); refuses non-additive tensions (four or more fluids)
    and a fluid that spreads between two others (Σ_i ≤ 0; with ``allow_zero`` only
    Σ_i < 0: a colour-field tension takes Σ_i = 0, two fluids that mix and meet a
    third with one tension)."""
    n = len(sigma)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    a = np.zeros((len(pairs), n))
    for row, (i, j) in enumerate(pairs):
        a[row, [i, j]] = 0.5
    b = np.array([sigma[i][j] for i, j in pairs])
    spread = np.linalg.lstsq(a, b, rcond=None)[0]
    misfit = np.abs(a @ spread - b).max() / b.max()
    if misfit > 1e-3:
        raise SceneError(
            f"the pair surface tensions {b.tolist()} cannot be written as "
            f"σ_ij = (Σ_i + Σ_j)/2 (off by {misfit:.1%}); with four or more fluids "
            "this model needs such additive tensions"
        )
    floor = -1e-9 * b.max() if allow_zero else 0.0
    if spread.min() <= floor:
        raise SceneError(
            f"spreading coefficients {np.round(spread, 6).tolist()}: a fluid with "
            "σ_jk ≥ σ_ij + σ_ik would spread between the others, which this model "
            "does not handle; raise that fluid's tensions"
        )
    return tuple(max(float(x), 0.0) for x in spread)
