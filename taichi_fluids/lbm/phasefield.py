"""Cahn-Hilliard phase field for N fluids (Park et al. 2008; REFERENCES §1).

Two fluids (``FreeEnergy``):

Free energy F = ∫ β c²(1-c)² + (κ/2)|∇c|² dx for an immiscible pair, with
interface width W = √(8κ/β) and surface tension σ = √(2κβ)/6, so β = 12σ/W and
κ = 3σW/2 (c ∈ [0, 1], profile ½[1 + tanh(2x/W)]). A miscible pair has β = 0;
its Fickian diffusivity D enters as B_mix = -(D/2M) c(1-c), whose potential
-(D/2M)(1 - 2c) gives M∇²μ_mix = D∇²c. That term acts in the concentration
equation only, never in the capillary force μ∇c.

Chemical potential μ = 2βc(1-c)(1-2c) - κ∇²c with the isotropic stencils
∇φ ≈ (1/c_s²) Σ w_i e_i φ(x+e_i), ∇²φ ≈ (2/c_s²) Σ w_i [φ(x+e_i) - φ(x)].

Three or more immiscible fluids (``ConsistentEnergy``, Boyer & Lapuerta, M2AN
40, 2006): F = (12/W) Σ_i (Σ_i/2) f(c_i) + (3W/8) Σ_i Σ_i |∇c_i|², f = c²(1-c)²,
with spreading coefficients Σ_i fitted to σ_ij = (Σ_i + Σ_j)/2 (exact for three
fluids: Σ_1 = σ_12 + σ_13 - σ_23). Then
μ_i = (6/W)[Σ_i f'(c_i) - (1/S) Σ_j f'(c_j)] - (3W/4) Σ_i ∇²c_i, S = Σ_j 1/Σ_j,
∂_t c_i + ∇·(c_i u) = ∇·(M_0/Σ_i ∇μ_i) and F_s = Σ_i μ_i ∇c_i. Σ_i μ_i/Σ_i = 0, so
the amounts add up, and a fluid absent at the start has no flux: the model
reduces to the two-fluid one wherever a fluid is missing. Each fluid pair then
has exactly the two-fluid σ_ij, W and the effective mobility M_0/(2σ_ij).

Concentration lattice Boltzmann (D2Q5/D3Q7, τ_g = 1):
g_0^eq = c - (1 - w_0) Γμ, g_i^eq = w_i Γμ + w_i c (e_i·u)/c_s² (i ≠ 0),
so that ∂_t c + ∇·(cu) = M∇²μ with M = Γ c_s² (τ_g - ½). Populations are stored
as fixed-point integers (FIXED_POINT units per unit concentration) and the
rest population takes the remainder of each cell's integer total, so every
fluid's amount is an exact integer invariant of collision and streaming.
"""
from dataclasses import dataclass

import numpy as np
import taichi as ti

from ..scene import Immiscible, Miscible

FIXED_POINT = 2 ** 28          # i32 populations: |g| < 8, resolution 3.7e-9
TAU_G = 1.0


DEFAULT_GROWTH = 0.5            # default M: half the explicit step's stability limit
MISCIBLE_MOBILITY = 0.05        # default M without gradient energy


def checkerboard(lat, scale=1.0):
    """-scale Σ_i w_i [φ(x+e_i) - φ(x)] for φ = (-1)^(x+y+z): the largest eigenvalue of
    that Laplacian stencil."""
    return -sum(w * ((-1) ** sum(abs(v) for v in c) - 1) for w, c in zip(lat.w, lat.c)) * scale


def laplacian_eigenvalues(flow_lattice, scalar_lattice):
    """λ_g of the concentration lattice's diffusion (Γ = M/(c_s²(τ_g - ½))) and λ_μ of
    the chemical potential's isotropic Laplacian, at the checkerboard mode."""
    return (checkerboard(scalar_lattice, 1 / (scalar_lattice.cs2 * (TAU_G - 0.5))),
            checkerboard(flow_lattice, 2 / flow_lattice.cs2))


@dataclass(frozen=True)
class FreeEnergy:
    """Lattice-unit coefficients of one fluid pair's free energy and its mobility."""
    beta: float
    kappa: float
    diffusivity: float   # Fickian D of a miscible pair
    mobility: float

    @classmethod
    def for_pair(cls, kind, units, width, flow_lattice, scalar_lattice, mobility=None, kappa=None):
        """From the scene's pair relation: ``width`` W in cells; ``mobility`` M and
        ``kappa`` (miscible pairs only; default 0) in lattice units. The explicit
        step damps the checkerboard mode only while M λ_g (2β + κ λ_μ) < 2, with
        λ_g, λ_μ the largest eigenvalues of the concentration lattice's and the
        chemical potential's Laplacians; an M past 1 (half the limit) is refused.
        The default M puts it at DEFAULT_GROWTH, M ∝ 1/β, so the interface keeps
        its profile against advection whatever σ is in lattice units."""
        if isinstance(kind, Immiscible):
            sigma = units.surface_tension(kind.surface_tension)
            beta, kappa, diffusivity = 12 * sigma / width, 1.5 * sigma * width, 0.0
        else:
            beta, kappa = 0.0, kappa or 0.0
            diffusivity = kind.diffusivity * units.dt / units.dx ** 2
        lam_g, lam_mu = laplacian_eigenvalues(flow_lattice, scalar_lattice)
        stiffness = lam_g * (2 * beta + kappa * lam_mu)
        if mobility is None:
            mobility = DEFAULT_GROWTH / stiffness if stiffness > 0 else MISCIBLE_MOBILITY
        if not mobility > 0:
            raise ValueError(f"mobility={mobility} must be positive (lattice units)")
        growth = mobility * stiffness
        if growth > 1.0:
            raise ValueError(f"mobility={mobility:.3g} makes the Cahn-Hilliard step unstable "
                             f"(M λ_g (2β + κ λ_μ) = {growth:.3g} > 1): use a mobility below "
                             f"{mobility / growth:.3g}")
        return cls(beta=beta, kappa=kappa, diffusivity=diffusivity, mobility=float(mobility))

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

    @ti.func
    def mixing_potential(self, c):
        return ti.Vector([-self.mixing * (1 - 2 * c[0])])


def spreading_coefficients(sigma):
    """Σ_i with σ_ij = (Σ_i + Σ_j)/2 for the symmetric matrix ``sigma`` of pair
    tensions (least squares); refuses non-additive tensions (four or more fluids)
    and a fluid that spreads between two others (Σ_i ≤ 0)."""
    n = len(sigma)
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    a = np.zeros((len(pairs), n))
    for row, (i, j) in enumerate(pairs):
        a[row, [i, j]] = 0.5
    b = np.array([sigma[i][j] for i, j in pairs])
    spread = np.linalg.lstsq(a, b, rcond=None)[0]
    misfit = np.abs(a @ spread - b).max() / b.max()
    if misfit > 1e-3:
        raise ValueError(f"the pair surface tensions {b.tolist()} cannot be written as "
                         f"σ_ij = (Σ_i + Σ_j)/2 (off by {misfit:.1%}); with four or more fluids "
                         "this model needs such additive tensions")
    if spread.min() <= 0:
        raise ValueError(f"spreading coefficients {np.round(spread, 6).tolist()}: a fluid with "
                         "σ_jk ≥ σ_ij + σ_ik would spread between the others, which this model "
                         "does not handle; raise that fluid's tensions")
    return tuple(float(x) for x in spread)


@dataclass(frozen=True)
class ConsistentEnergy:
    """Boyer-Lapuerta free energy of N ≥ 3 immiscible fluids (see the module text).
    The first N-1 fluids are evolved; the last is 1 - Σ c."""
    spread: tuple        # Σ_i, lattice units, all N fluids
    width: float
    m0: float

    @classmethod
    def for_scene(cls, scene, units, width, flow_lattice, scalar_lattice, mobility=None):
        names = [f.name for f in scene.fluids]
        sigma = [[0.0] * len(names) for _ in names]
        for (a, b), kind in scene.pairs.items():
            if isinstance(kind, Miscible):
                raise NotImplementedError(
                    f"miscible pairs ({a!r}, {b!r}) among three or more fluids are not modelled "
                    "yet; make every pair Immiscible or use two fluids")
            i, j = names.index(a), names.index(b)
            sigma[i][j] = sigma[j][i] = units.surface_tension(kind.surface_tension)
        lam_g, lam_mu = laplacian_eigenvalues(flow_lattice, scalar_lattice)
        stiffness = lam_g * (24 / width + 1.5 * width * lam_mu) / 2
        m0 = DEFAULT_GROWTH / stiffness if mobility is None else float(mobility)
        if not 0 < m0 * stiffness <= 1.0:
            raise ValueError(f"mobility={m0:.3g} makes the Cahn-Hilliard step unstable: use a "
                             f"positive mobility below {1 / stiffness:.3g}")
        return cls(spreading_coefficients(sigma), float(width), m0)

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
        n = ti.static(len(self.spread))
        mu_n = 0.0
        for k in ti.static(range(n - 1)):
            mu_n -= self.spread[n - 1] * mu[k] / self.spread[k]
        return grad.transpose() @ (mu - mu_n)

    @ti.func
    def mixing_potential(self, c):
        return c * 0


@ti.func
def gradient(lat: ti.template(), field: ti.template(), x):
    """(1/c_s²) Σ w_i e_i φ(x + e_i) for a vector φ (``field.near(x, i)`` gives
    φ(x + e_i)): the matrix whose row k is ∇φ_k."""
    v0 = field.near(x, 0)
    cols = [v0 * 0 for _ in ti.static(range(lat.dim))]
    for i in ti.static(range(1, lat.q)):
        v = field.near(x, i)
        for d in ti.static(range(lat.dim)):
            if ti.static(lat.c[i][d] != 0):
                cols[d] += lat.w[i] * lat.c[i][d] * v
    return ti.Matrix.cols(cols) / lat.cs2


@ti.func
def laplacian(lat: ti.template(), field: ti.template(), x, centre):
    """(2/c_s²) Σ w_i [φ(x + e_i) - φ(x)]."""
    s = centre * 0
    for i in ti.static(range(1, lat.q)):
        s += lat.w[i] * (field.near(x, i) - centre)
    return 2 * s / lat.cs2


@ti.func
def wetting_ghost(c, e_dot_n, cos_theta, width):
    """c beyond a wall from n·∇c = -(4/W) cos θ c(1-c) (n into the fluid, θ measured
    in the fluid of concentration c): c(x + e) ≈ c(x) + (e·n)(n·∇c)."""
    return c - e_dot_n * cos_theta * (4 / width) * c * (1 - c)


@ti.func
def ch_equilibrium(lat: ti.template(), c, gamma_mu, u):
    """g^eq for concentration c, Γμ and velocity u."""
    g = ti.Vector([c * 0] * lat.q)
    for i in ti.static(range(1, lat.q)):
        eu = u[0] * 0
        for d in ti.static(range(lat.dim)):
            if ti.static(lat.c[i][d] != 0):
                eu += lat.c[i][d] * u[d]
        g[i] = lat.w[i] * (gamma_mu + c * eu / lat.cs2)
    g[0] = c - (1 - lat.w[0]) * gamma_mu
    return g
