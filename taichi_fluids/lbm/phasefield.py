"""Cahn-Hilliard phase field for two fluids (Park et al. 2008; REFERENCES §1).

Free energy F = ∫ β c²(1-c)² + (κ/2)|∇c|² dx for an immiscible pair, with
interface width W = √(8κ/β) and surface tension σ = √(2κβ)/6, so β = 12σ/W and
κ = 3σW/2 (c ∈ [0, 1], profile ½[1 + tanh(2x/W)]). A miscible pair has β = 0;
its Fickian diffusivity D enters as B_mix = -(D/2M) c(1-c), whose potential
-(D/2M)(1 - 2c) gives M∇²μ_mix = D∇²c. That term acts in the concentration
equation only, never in the capillary force μ∇c.

Chemical potential μ = 2βc(1-c)(1-2c) - κ∇²c with the isotropic stencils
∇φ ≈ (1/c_s²) Σ w_i e_i φ(x+e_i), ∇²φ ≈ (2/c_s²) Σ w_i [φ(x+e_i) - φ(x)].

Concentration lattice Boltzmann (D2Q5/D3Q7, τ_g = 1):
g_0^eq = c - (1 - w_0) Γμ, g_i^eq = w_i Γμ + w_i c (e_i·u)/c_s² (i ≠ 0),
so that ∂_t c + ∇·(cu) = M∇²μ with M = Γ c_s² (τ_g - ½). Populations are stored
as fixed-point integers (FIXED_POINT units per unit concentration) and the
rest population takes the remainder of each cell's integer total, so every
fluid's amount is an exact integer invariant of collision and streaming.
"""
from dataclasses import dataclass

import taichi as ti

from ..scene import Immiscible

FIXED_POINT = 2 ** 28          # i32 populations: |g| < 8, resolution 3.7e-9
TAU_G = 1.0


DEFAULT_GROWTH = 0.5            # default M: half the explicit step's stability limit
MISCIBLE_MOBILITY = 0.05        # default M without gradient energy


def checkerboard(lat, weights_times=1.0):
    """-(Σ_i w_i [φ(x+e_i) - φ(x)]) for φ = (-1)^(x+y+z), the stencil's largest eigenvalue."""
    return -sum(w * ((-1) ** sum(abs(v) for v in c) - 1) for w, c in zip(lat.w, lat.c)) * weights_times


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
        lam_g = checkerboard(scalar_lattice, 1 / (scalar_lattice.cs2 * (TAU_G - 0.5)))
        lam_mu = checkerboard(flow_lattice, 2 / flow_lattice.cs2)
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

    @ti.func
    def potential(self, c, lap_c):
        """μ = ∂B/∂c - κ∇²c (the capillary part)."""
        return 2 * self.beta * c * (1 - c) * (1 - 2 * c) - self.kappa * lap_c

    @ti.func
    def mixing_potential(self, c):
        return -self.mixing * (1 - 2 * c)


@ti.func
def gradient(lat: ti.template(), field: ti.template(), x):
    """(1/c_s²) Σ w_i e_i φ(x + e_i); ``field.near(x, i)`` gives φ(x + e_i)."""
    grad = ti.Vector([0.0] * lat.dim)
    for i in ti.static(range(1, lat.q)):
        v = field.near(x, i)
        for d in ti.static(range(lat.dim)):
            if ti.static(lat.c[i][d] != 0):
                grad[d] += lat.w[i] * lat.c[i][d] * v
    return grad / lat.cs2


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
