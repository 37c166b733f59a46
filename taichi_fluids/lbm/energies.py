"""Free energies of the Cahn-Hilliard phase field for N fluids (Park et al. 2008;
docs/references.md §1), each behind one interface (``Energy``).

Two fluids (``FreeEnergy``): F = ∫ β c²(1-c)² + (κ/2)|∇c|² dx for an immiscible
pair, with interface width W = √(8κ/β) and surface tension σ = √(2κβ)/6, so
β = 12σ/W and κ = 3σW/2 (c ∈ [0, 1], profile ½[1 + tanh(2x/W)]). A miscible pair
has β = 0; its Fickian diffusivity D enters as B_mix = -(D/2M) c(1-c), whose
potential -(D/2M)(1 - 2c) gives M∇²μ_mix = D∇²c. That term acts in the
concentration equation only, never in the capillary force μ∇c. Chemical
potential μ = 2βc(1-c)(1-2c) - κ∇²c (``stencils``).

Three or more immiscible fluids (``ConsistentEnergy``, Boyer & Lapuerta, M2AN
40, 2006): F = (12/W) Σ_i (Σ_i/2) f(c_i) + (3W/8) Σ_i Σ_i |∇c_i|², f = c²(1-c)²,
with spreading coefficients Σ_i fitted to σ_ij = (Σ_i + Σ_j)/2 (exact for three
fluids: Σ_1 = σ_12 + σ_13 - σ_23). Then
μ_i = (6/W)[Σ_i f'(c_i) - (1/S) Σ_j f'(c_j)] - (3W/4) Σ_i ∇²c_i, S = Σ_j 1/Σ_j,
∂_t c_i + ∇·(c_i u) = ∇·(M_0/Σ_i ∇μ_i) and F_s = Σ_i μ_i ∇c_i. Σ_i μ_i/Σ_i = 0, so
the amounts add up, and a fluid absent at the start has no flux: the model
reduces to the two-fluid one wherever a fluid is missing. Each fluid pair then
has exactly the two-fluid σ_ij, W and the effective mobility M_0/(2σ_ij).

Two immiscible fluids may instead follow the conservative Allen-Cahn equation
(``AllenCahnEnergy``; Chiu & Lin, J. Comput. Phys. 230, 2011; its lattice form
Geier, Fakhari & Lee, Phys. Rev. E 91, 2015):
∂_t c + ∇·(cu) = ∇·M[∇c - (4/W) c(1-c) n], n = ∇c/|∇c|, whose flux vanishes on
the equilibrium profile, so the interface keeps its width at any mobility while
the capillary force is the same μ∇c. Its mobility is a diffusivity, free of β:
where σ is large in lattice units the Cahn-Hilliard step's stability bound
(M ∝ 1/β) leaves the interface too slow to follow the flow.

Three or more fluids of which some mix: ``GroupedEnergy``.
"""

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import taichi as ti

from ..errors import SceneError
from ..physics import mixing_groups, spreading_coefficients
from .concentration import TAU_G
from .stencils import laplacian_eigenvalues

MISCIBLE_MOBILITY = 0.05  # default M without gradient energy


def default_growth(plan):
    """The default Cahn-Hilliard mobility as its growth factor g = M λ_g (2β + κλ_μ) on
    the grid-scale mode (1 the largest accepted, 2 the explicit step's stability limit),
    (1 + ρ_min/ρ_max)/2: 1 at equal densities, falling to ½ at a large density contrast.
    The explicit step leaves 1 - g of a checkerboard of c each step; along a flat
    interface the capillary force feeds that mode back, and a small capillary wave
    blew up at g = ½ once σ/ρ̄ passed 0.04-0.07 in lattice units and ran to 0.1 at
    g = 1, where the damping rate was also nearer the exact one; the stability maps at
    density ratios of 100 and more were measured at ½ (docs/stability.md)."""
    return (1 + 1 / plan.density_ratio) / 2


class Energy(Protocol):
    """What ``phase_solver.PhaseFieldSolver`` asks of a free energy. The evolved
    variables v (one fixed-point lattice each) are the first N-1 fluids'
    concentrations, or (``GroupedEnergy``) phase fractions and members."""

    n_potentials: int  # chemical potentials μ per cell
    transform: tuple  # (T, t): the first N-1 fluids' c = T v + t
    mobilities: tuple  # M of each evolved variable's lattice (lattice units)
    fickian: tuple  # per variable: mixes by explicit Fickian face fluxes
    drifts: tuple  # per variable: moves with its phase's Cahn-Hilliard velocity
    phase_groups: tuple  # the fluids of each immiscible phase

    def to_variables(self, c):
        """Evolved variables from the first N-1 fluids' c (numpy)."""

    def fluids(self, v):
        """ti.func: the first N-1 fluids' c from the variables."""

    def phases_of(self, v):
        """ti.func: every phase's fraction."""

    def chemical(self, v, lap):
        """ti.func: μ from the variables and their Laplacians."""

    def capillary(self, mu, grad):
        """ti.func: the capillary force Σ μ_i ∇c_i."""

    def potential(self, v, mu):
        """ti.func: per variable, the potential its lattice diffuses down."""

    def drift(self, v, grad_mu, j):
        """ti.func: variable j's drift velocity (where ``drifts``)."""

    def composition(self, v):
        """ti.func: per variable, y and its phase's share (where ``fickian``)."""

    def face_flux(self, y, share, y_near, share_near, j):
        """ti.func: variable j's Fickian face flux."""

    def describe(self, names):
        """One line of the lattice-unit coefficients."""


class FluidVariables:
    """Energies whose evolved variables are the first N-1 fluids' concentrations."""

    @property
    def transform(self):
        n = self.n_potentials
        return tuple(tuple(float(i == j) for j in range(n)) for i in range(n)), (0.0,) * n

    def to_variables(self, c):
        return c

    @ti.func
    def fluids(self, v):
        return v

    @property
    def fickian(self):
        return (False,) * self.n_potentials

    drifts = fickian
    sharpens = False  # the lattices carry no sharpening flux (``AllenCahnEnergy``)

    @property
    def phase_groups(self):
        """The fluids of each phase: here every fluid is its own phase."""
        return tuple((k,) for k in range(self.n_potentials + 1))

    @ti.func
    def phases_of(self, v):
        """Every phase's fraction; the evolved variables are the first N-1 of them."""
        return ti.Vector([v[k] for k in ti.static(range(self.n_potentials))] + [1 - v.sum()])


@dataclass(frozen=True)
class FreeEnergy(FluidVariables):
    """Lattice-unit coefficients of one fluid pair's free energy and its mobility."""

    beta: float
    kappa: float
    diffusivity: float  # Fickian D of a miscible pair
    mobility: float
    growth: float = 0.0  # M λ_g (2β + κλ_μ), the explicit step's factor on the grid-scale mode

    @classmethod
    def for_pair(cls, plan, units, width, flow_lattice, scalar_lattice, mobility=None, kappa=None):
        """From the relation of the plan's two fluids: ``width`` W in cells; ``mobility`` M and
        ``kappa`` (miscible pairs only; default 0) in lattice units. The explicit
        step damps the checkerboard mode only while M λ_g (2β + κ λ_μ) < 2, with
        λ_g, λ_μ the largest eigenvalues of the concentration lattice's and the
        chemical potential's Laplacians; an M past 1 (half the limit) is refused.
        The default M puts it at ``default_growth``, M ∝ 1/β, so the interface keeps
        its profile against advection whatever σ is in lattice units."""
        if not plan.miscible[0][1]:
            sigma = units.surface_tension(plan.sigma[0][1])
            beta, kappa, diffusivity = 12 * sigma / width, 1.5 * sigma * width, 0.0
        else:
            beta, kappa = 0.0, kappa or 0.0
            diffusivity = plan.diffusivity[0][1] * units.dt / units.dx**2
        lam_g, lam_mu = laplacian_eigenvalues(flow_lattice, scalar_lattice)
        stiffness = lam_g * (2 * beta + kappa * lam_mu)
        if mobility is None:
            mobility = default_growth(plan) / stiffness if stiffness > 0 else MISCIBLE_MOBILITY
        if not mobility > 0:
            raise SceneError(f"mobility={mobility} must be positive (lattice units)")
        growth = mobility * stiffness
        if growth > 1 + 1e-9:  # 1 within round-off
            raise SceneError(
                f"mobility={mobility:.3g} makes the Cahn-Hilliard step unstable "
                f"(M λ_g (2β + κ λ_μ) = {growth:.3g} > 1): use a mobility below "
                f"{mobility / growth:.3g}"
            )
        if growth + diffusivity * lam_g > 1 + 1e-9:  # B_mix adds D λ_g to the factor
            largest = (1 - growth) / lam_g * units.dx**2 / units.dt
            raise SceneError(
                f"Miscible.diffusivity={plan.diffusivity[0][1]:.3g} m²/s is past half the explicit "
                f"step's limit (M λ_g (2β + κ λ_μ) + D λ_g = {growth + diffusivity * lam_g:.3g} > 1, "
                f"D = {diffusivity:.3g} in lattice units): use at most {largest:.3g} m²/s, or a time "
                f"step of at most {units.dt * (1 - growth) / (diffusivity * lam_g):.3g} s (dt=)"
            )
        return cls(beta=beta, kappa=kappa, diffusivity=diffusivity, mobility=float(mobility), growth=growth)

    @property
    def mixing(self):
        """D/(2M), the coefficient of B_mix = -(D/2M) c(1-c)."""
        return self.diffusivity / (2 * self.mobility)

    def surface_tension(self):
        return (2 * self.kappa * self.beta) ** 0.5 / 6

    @property
    def mobilities(self):
        return (self.mobility,)

    @ti.func
    def chemical(self, c, lap):
        """μ = ∂B/∂c - κ∇²c (the capillary part) of the evolved fluid, as a 1-vector."""
        return ti.Vector([2 * self.beta * c[0] * (1 - c[0]) * (1 - 2 * c[0]) - self.kappa * lap[0]])

    @ti.func
    def capillary(self, mu, grad):
        """F_s = μ∇c; ``grad`` holds ∇c as a 1×dim matrix."""
        return grad.transpose() @ mu

    n_potentials = 1

    def describe(self, names):
        return (
            f"M = {self.mobility:.3g}, σ = {self.surface_tension():.3g}, β = {self.beta:.3g}, "
            f"κ = {self.kappa:.3g}"
        )

    @ti.func
    def potential(self, c, mu):
        """The potential each concentration lattice diffuses down (M∇² of it): μ plus the
        Fickian part -(D/2M)(1 - 2c)."""
        return mu - self.mixing * (1 - 2 * c[0])


@dataclass(frozen=True)
class AllenCahnEnergy(FreeEnergy):
    """An immiscible pair's free energy (its μ drives the capillary force) with the
    conservative Allen-Cahn equation for c: the lattice diffuses c itself at the
    mobility M (a diffusivity, lattice units) against the sharpening flux
    B = M (4/W) c(1-c) n up the gradient of c. Its step is stable for M below ``MOBILITY_LIMIT`` of
    the rest population (g_0^eq ≥ 0); the default M = ``MOBILITY`` puts the
    interface's own speed M/W above the flows a lattice at Ma ≤ 0.1 carries
    (Péclet number U W/M ≤ 1 at U = 0.05 and W = 4: Fakhari et al., Phys. Rev. E 96,
    2017, use M = 0.02 to 0.1)."""

    width: float = 4.0
    MOBILITY = 0.1

    @classmethod
    def for_pair(cls, plan, units, width, flow_lattice, scalar_lattice, mobility=None, kappa=None):
        if plan.miscible[0][1]:
            raise SceneError(
                "phase_equation='allen-cahn' holds an immiscible pair only; a miscible pair "
                "needs the default phase_equation='cahn-hilliard'"
            )
        sigma = units.surface_tension(plan.sigma[0][1])
        mobility = cls.MOBILITY if mobility is None else float(mobility)
        limit = cls.mobility_limit(scalar_lattice)
        if not 0 < mobility <= limit:
            raise SceneError(
                f"mobility={mobility:.3g} makes the Allen-Cahn step unstable: use a positive "
                f"mobility up to {limit:.3g} (lattice units)"
            )
        return cls(12 * sigma / width, 1.5 * sigma * width, 0.0, mobility, float(width))

    @staticmethod
    def mobility_limit(scalar_lattice):
        """The largest M that keeps the rest population's equilibrium c(1 - (1 - w_0)Γ)
        non-negative, Γ = M/(c_s²(τ_g - ½))."""
        return scalar_lattice.cs2 * (TAU_G - 0.5) / (1 - scalar_lattice.w[0])

    sharpens = True

    @ti.func
    def potential(self, c, mu):
        """The lattice diffuses c itself."""
        return c

    @ti.func
    def sharpening(self, c, grad):
        """B = M (4/W) c(1-c) ∇c/|∇c| of the evolved fluid (``grad``: ∇c, 1×dim), as rows."""
        g = ti.Vector([grad[0, d] for d in ti.static(range(grad.m))])
        norm = ti.sqrt(g.dot(g))
        n = g / ti.max(norm, 1e-12)
        x = ti.min(ti.max(c[0], 0.0), 1.0)
        return ti.Matrix.rows([self.mobility * (4 / self.width) * x * (1 - x) * n])

    def describe(self, names):
        return "Allen-Cahn, " + super().describe(names)


@dataclass(frozen=True)
class ConsistentEnergy(FluidVariables):
    """Boyer-Lapuerta free energy of N ≥ 3 immiscible fluids (see the module text).
    The first N-1 fluids are evolved; the last is 1 - Σ c."""

    spread: tuple  # Σ_i, lattice units, all N fluids
    width: float
    m0: float
    growth: float  # as ``FreeEnergy.growth``, of every fluid

    @classmethod
    def for_tensions(cls, sigma, width, flow_lattice, scalar_lattice, growth, mobility=None):
        """From the symmetric matrix ``sigma`` of pair tensions (lattice units); ``growth``
        the default mobility's (``default_growth``)."""
        lam_g, lam_mu = laplacian_eigenvalues(flow_lattice, scalar_lattice)
        stiffness = lam_g * (24 / width + 1.5 * width * lam_mu) / 2
        m0 = growth / stiffness if mobility is None else float(mobility)
        if not 0 < m0 * stiffness <= 1 + 1e-9:
            raise SceneError(
                f"mobility={m0:.3g} makes the Cahn-Hilliard step unstable: use a "
                f"positive mobility below {1 / stiffness:.3g}"
            )
        return cls(spreading_coefficients(sigma), float(width), m0, m0 * stiffness)

    @property
    def mobilities(self):
        return tuple(self.m0 / s for s in self.spread[:-1])

    def surface_tension(self, i, j):
        return (self.spread[i] + self.spread[j]) / 2

    @property
    def inverse_sum(self):
        """S = Σ_j 1/Σ_j."""
        return sum(1 / s for s in self.spread)

    @ti.func
    def chemical(self, c, lap):
        """μ_k of the N-1 evolved fluids from their c and Laplacians."""
        spread = ti.Vector(self.spread[:-1])
        cn = 1 - c.sum()
        df = 2 * c * (1 - c) * (1 - 2 * c)
        mean = (df.sum() + 2 * cn * (1 - cn) * (1 - 2 * cn)) / self.inverse_sum
        return (6 / self.width) * (spread * df - mean) - 0.75 * self.width * spread * lap

    @ti.func
    def capillary(self, mu, grad):
        """Σ_i μ_i ∇c_i over all N fluids = Σ_k (μ_k - μ_N) ∇c_k, with μ_N from
        Σ_i μ_i/Σ_i = 0."""
        return grad.transpose() @ (mu - self.last_potential(mu))

    @ti.func
    def last_potential(self, mu):
        """μ_N from Σ_i μ_i/Σ_i = 0, for μ (or ∇μ: a list of rows) of the first N-1."""
        n = ti.static(len(self.spread))
        mu_n = mu[0] * 0
        for k in ti.static(range(n - 1)):
            mu_n -= self.spread[n - 1] * mu[k] / self.spread[k]
        return mu_n

    @property
    def n_potentials(self):
        return len(self.spread) - 1

    def describe(self, names):
        return f"M₀ = {self.m0:.3g}, spreading Σ = " + ", ".join(f"{x:.3g}" for x in self.spread)

    @ti.func
    def potential(self, c, mu):
        return mu


def miscible_groups(plan):
    """The fluids joined by miscible pairs (``physics.mixing_groups``). Refuses a group
    whose members are not all miscible with each other, members that meet an outside
    fluid with different tensions, and different diffusivities inside a group."""
    names = plan.names
    groups = mixing_groups(plan)
    for members in groups:
        inside = [plan.diffusivity[i][j] for i in members for j in members if i < j]
        for i in members:
            for j in members:
                if i < j and not plan.miscible[i][j]:
                    raise SceneError(
                        f"{names[i]!r} and {names[j]!r} are immiscible but both mix with "
                        f"{[names[k] for k in members if k not in (i, j)]}: fluids that mix "
                        "with a common fluid must mix with each other; make the pair Miscible"
                    )
        if len(set(inside)) > 1:
            raise SceneError(
                f"the miscible fluids {[names[i] for i in members]} have different "
                "diffusivities; one D per group of mixing fluids is modelled"
            )
    for a, ga in enumerate(groups):
        for gb in groups[a + 1 :]:
            tensions = {plan.sigma[i][j] for i in ga for j in gb}
            if max(tensions) > min(tensions) * (1 + 1e-9):
                mixing, other = (ga, gb) if len(ga) > 1 else (gb, ga)
                raise SceneError(
                    f"{[names[i] for i in mixing]} mix, so they meet {[names[j] for j in other]} "
                    f"with one surface tension; the pairs give {sorted(tensions)} N/m: make "
                    "them equal"
                )
    return tuple(groups)


@dataclass(frozen=True)
class GroupedEnergy:
    """Three or more fluids of which some mix: the fluids joined by miscible pairs form
    one phase, the phases are immiscible (``ConsistentEnergy`` over the phase
    fractions φ_A), and inside a phase the fluids mix by Fick's law.

    The evolved variables are the fractions φ_A of every phase but the last (exact
    Cahn-Hilliard lattices, potential μ_A) and the fractions c_k of every member of a
    phase but its last-listed one, the carrier, which is φ_A - Σ_(others) c_k. A
    member moves with the flow and with its phase's Cahn-Hilliard velocity
    v_A = -M_A∇μ_A/φ_A (φ_A ≥ FLOOR), so the members share the phase's flux by
    composition, and mixes by Fick's law in composition y_k = c_k/φ_A,
    J_k = -D_A φ_A ∇y_k, as explicit face fluxes between axis neighbours with the
    weight min(φ_A, φ_A'): ink at uniform y in water next to oil has no flux into
    the oil, and none crosses where φ_A vanishes. The face fluxes are antisymmetric
    integers and every variable's lattice is integer, so each fluid's amount stays
    exact. Without members this is ``ConsistentEnergy`` over the phases; with every
    pair miscible there is one phase and Fickian mixing only.
    """

    phases: object  # ConsistentEnergy over the phases, or None for one phase
    groups: tuple  # fluid indices per phase, the carrier last; the last fluid's last
    members: tuple  # (fluid, phase) of each evolved member, after the G-1 phases
    diffusivity: tuple  # D_A per phase (lattice units)
    mobility: tuple  # M_A per phase
    sharpens = False
    FLOOR = 1e-6  # φ below which y is taken over FLOOR
    DRIFT_FLOOR = 0.05  # φ below which v_A is taken over DRIFT_FLOOR

    @classmethod
    def for_plan(cls, plan, units, width, flow_lattice, scalar_lattice, mobility=None):
        """Refuses a D past half the explicit face-flux step's limit 1/(2·dim)."""
        groups = miscible_groups(plan)
        names = plan.names
        phases, mobilities = None, (0.0,)
        if len(groups) > 1:
            sigma = [
                [
                    0.0 if a == b else units.surface_tension(plan.sigma[ga[0]][gb[0]])
                    for b, gb in enumerate(groups)
                ]
                for a, ga in enumerate(groups)
            ]
            phases = ConsistentEnergy.for_tensions(
                sigma, width, flow_lattice, scalar_lattice, default_growth(plan), mobility
            )
            mobilities = tuple(phases.m0 / s for s in phases.spread)
        limit = 1 / (4 * plan.dim)
        diffusivity = []
        for members in groups:
            d = 0.0
            if len(members) > 1:
                d = plan.diffusivity[members[0]][members[1]] * units.dt / units.dx**2
            if d > limit:
                raise SceneError(
                    f"the diffusivity of {[names[i] for i in members]} is "
                    f"{d:.3g} Δx²/Δt, beyond {limit:.3g} (half the explicit "
                    "step's limit): use a smaller time step (a larger velocity=) "
                    "or coarser cells"
                )
            diffusivity.append(d)
        members = tuple((k, a) for a, g in enumerate(groups) for k in g[:-1])
        return cls(phases, groups, members, tuple(diffusivity), tuple(mobilities))

    # ------------------------------------------------ variables and fluids
    @property
    def growth(self):
        """The phases' mobility growth factor (``FreeEnergy.growth``); 0 for one phase."""
        return self.phases.growth if self.phases is not None else 0.0

    @property
    def n_phases(self):
        return len(self.groups)

    @property
    def immiscible(self):
        """Two or more phases."""
        return self.n_phases > 1

    @property
    def n_potentials(self):
        return max(1, self.n_phases - 1)

    @property
    def transform(self):
        """(T, t): the first N-1 fluids' c = T v + t from the evolved variables v."""
        g, n = self.n_phases, sum(len(m) for m in self.groups)
        column = {k: g - 1 + j for j, (k, a) in enumerate(self.members)}
        rows, shift = [], []
        for fluid in range(n - 1):
            row, t = [0.0] * (n - 1), 0.0
            if fluid in column:
                row[column[fluid]] = 1.0
            else:
                a = next(a for a, m in enumerate(self.groups) if m[-1] == fluid)
                if a < g - 1:
                    row[a] = 1.0
                else:
                    t = 1.0
                    for b in range(g - 1):
                        row[b] = -1.0
                for k in self.groups[a][:-1]:
                    row[column[k]] = -1.0
            rows.append(tuple(row))
            shift.append(t)
        return tuple(rows), tuple(shift)

    def to_variables(self, c):
        """Evolved variables from the first N-1 fluids' c (numpy, last axis)."""
        full = np.concatenate([c, 1 - c.sum(-1, keepdims=True)], axis=-1)
        phases = [full[..., list(m)].sum(-1) for m in self.groups[:-1]]
        return np.stack(phases + [full[..., k] for k, a in self.members], axis=-1)

    @ti.func
    def fluids(self, v):
        rows, shift = ti.static(self.transform)
        return ti.Matrix(rows) @ v + ti.Vector(shift)

    @property
    def mobilities(self):
        return self.mobility[: self.n_phases - 1] + (0.0,) * len(self.members)

    @property
    def fickian(self):
        """Per evolved variable: a member that mixes by Fick's law."""
        return (False,) * (self.n_phases - 1) + tuple(self.diffusivity[a] > 0 for k, a in self.members)

    @property
    def drifts(self):
        """Per evolved variable: a member that drifts with its phase's v_A."""
        return (False,) * (self.n_phases - 1) + (self.immiscible,) * len(self.members)

    def describe(self, names):
        members = [" + ".join(names[k] for k in m) for m in self.groups]
        d = ", ".join(f"{m}: D = {x:.3g}" for m, x in zip(members, self.diffusivity) if "+" in m)
        text = f"phases [{' | '.join(members)}], mixing inside ({d})"
        if self.immiscible:
            text += "; between them " + self.phases.describe(members)
        return text

    # ------------------------------------------------------------ kernels
    @ti.func
    def _head(self, v):
        """The phase variables φ_0 .. φ_(G-2) of v."""
        return ti.Vector([v[a] for a in ti.static(range(self.n_potentials))])

    @property
    def phase_groups(self):
        return self.groups

    @ti.func
    def phases_of(self, v):
        """Every phase's fraction; the evolved variables start with the first G-1."""
        g = ti.static(self.n_phases)
        phi = ti.Vector([1.0] * g)
        if ti.static(self.immiscible):
            for a in ti.static(range(g - 1)):
                phi[a] = v[a]
            phi[g - 1] = 1 - self._head(v).sum()
        return phi

    @ti.func
    def _phase_all(self, v):
        """φ of every phase, in [0, 1]."""
        return ti.min(ti.max(self.phases_of(v), 0.0), 1.0)

    @ti.func
    def _phase_rows(self, m):
        """The rows of the evolved phases (the first G-1) of a matrix over the variables."""
        return [
            ti.Vector([m[a, d] for d in ti.static(range(m.m))]) for a in ti.static(range(self.n_potentials))
        ]

    @ti.func
    def _mu_all(self, mu):
        """μ (or ∇μ) of every phase, the last from Σ_A μ_A/Σ_A = 0."""
        return [mu[a] for a in ti.static(range(self.n_phases - 1))] + [self.phases.last_potential(mu)]

    @ti.func
    def chemical(self, v, lap):
        mu = ti.Vector([0.0] * self.n_potentials)
        if ti.static(self.immiscible):
            mu = self.phases.chemical(self._head(v), self._head(lap))
        return mu

    @ti.func
    def capillary(self, mu, grad):
        force = ti.Vector([0.0] * grad.m)
        if ti.static(self.immiscible):
            force = self.phases.capillary(mu, ti.Matrix.rows(self._phase_rows(grad)))
        return force

    @ti.func
    def potential(self, v, mu):
        x = v * 0
        for a in ti.static(range(self.n_phases - 1)):
            x[a] = mu[a]
        return x

    @ti.func
    def drift(self, v, grad_mu, j: ti.template()):
        """v_A = -M_A ∇μ_A / max(φ_A, DRIFT_FLOOR) of variable j's phase (``grad_mu``: the rows
        ∇μ_A of the evolved phases)."""
        k, a = ti.static(self.members[j - self.n_phases + 1])
        return (-self.mobility[a] / ti.max(self._phase_all(v)[a], self.DRIFT_FLOOR)) * self._mu_all(
            self._phase_rows(grad_mu)
        )[a]

    @ti.func
    def composition(self, v):
        """Per evolved variable: y = c/max(φ_A, FLOOR) and φ_A of a member (0 for the
        phases), stored per cell so both sides of a face read the same bits."""
        phi = self._phase_all(v)
        y, share = v * 0, v * 0
        for j in ti.static(range(self.n_phases - 1, len(v))):
            a = ti.static(self.members[j - self.n_phases + 1][1])
            share[j] = phi[a]
            y[j] = v[j] / ti.max(phi[a], self.FLOOR)
        return y, share

    @ti.func
    def face_flux(self, y, share, y_near, share_near, j: ti.template()):
        """D_A min(φ_A, φ_A') (y_j' - y_j): member j's Fickian flux into a cell from its
        neighbour, exactly antisymmetric in the two cells' stored values."""
        a = ti.static(self.members[j - self.n_phases + 1][1])
        return self.diffusivity[a] * ti.min(share[j], share_near[j]) * (y_near[j] - y[j])


PHASE_EQUATIONS = ("cahn-hilliard", "allen-cahn")
ALLEN_CAHN_ABOVE = 100.0  # density ratio


def default_phase_equation(plan):
    """The phase equation when none is named, and why: the conservative Allen-Cahn one
    for two immiscible fluids without wetting walls above a density ratio of
    ``ALLEN_CAHN_ABOVE``, where drops falling onto the demo's wedge blew up with
    Cahn-Hilliard at every resolution of the stability map and landed with Allen-Cahn
    (docs/stability.md); Cahn-Hilliard elsewhere."""
    ratio = plan.density_ratio
    if plan.n_fluids == 2 and not plan.miscible[0][1] and not plan.wetting and ratio > ALLEN_CAHN_ABOVE:
        return "allen-cahn", (
            f"density ratio {ratio:.4g} > {ALLEN_CAHN_ABOVE:g} (impacts blew up with Cahn-Hilliard); "
            "phase_equation='cahn-hilliard' keeps it"
        )
    return "cahn-hilliard", ""


def default_width(equation, resolution):
    """The interface width W (cells) at ``resolution`` N cells along x. Cahn-Hilliard's
    grows as √N from 4 cells (N ≤ 82; 5 at 128): the sharp-interface limit needs the
    interface to narrow against the flow (the Cahn number W/N → 0, here as N^(-1/2))
    and to widen in cells, for the lattice holds a thin moving profile (Jacqmin 1999,
    JCP 155; the capillary wave's measurements in docs/validation.md). Allen-Cahn
    keeps 4 cells (its sharpening holds the profile)."""
    if equation == "allen-cahn":
        return 4.0
    return max(4.0, 5.0 * math.sqrt(resolution / 128))


def energy_for(
    plan, units, width, flow_lattice, scalar_lattice, mobility=None, kappa=None, equation="cahn-hilliard"
):
    """The free energy the plan's fluids need: ``FreeEnergy`` for two, ``ConsistentEnergy``
    for three or more immiscible ones, ``GroupedEnergy`` when some of three or more mix;
    with ``equation='allen-cahn'`` (two immiscible fluids) ``AllenCahnEnergy``."""
    if equation not in PHASE_EQUATIONS:
        raise SceneError(f"phase_equation={equation!r} is unknown; choose one of {PHASE_EQUATIONS}")
    if equation == "allen-cahn":
        if plan.n_fluids != 2:
            raise SceneError(
                f"phase_equation='allen-cahn' holds two fluids; {plan.n_fluids} need the default "
                "phase_equation='cahn-hilliard'"
            )
        return AllenCahnEnergy.for_pair(plan, units, width, flow_lattice, scalar_lattice, mobility)
    if plan.n_fluids == 2:
        return FreeEnergy.for_pair(plan, units, width, flow_lattice, scalar_lattice, mobility, kappa)
    if any(plan.miscible[i][j] for i, j in plan.pairs()):
        return GroupedEnergy.for_plan(plan, units, width, flow_lattice, scalar_lattice, mobility)
    sigma = [[units.surface_tension(s) for s in row] for row in plan.sigma]
    return ConsistentEnergy.for_tensions(
        sigma, width, flow_lattice, scalar_lattice, default_growth(plan), mobility
    )
