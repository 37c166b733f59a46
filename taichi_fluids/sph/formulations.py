"""The three SPH formulations, compared on the same scenes (docs/references.md §2).

Particle i has mass m_i, rest density ρ0_i and Tait coefficient B_i; j runs over
fluid neighbours, b over boundary particles (Akinci et al. 2012) of the rest
volume V_0 (``boundary``), which take the phase of the fluid particle they meet
(ρ0_i, density mirrored from i). A wall term is a pair term with p_j = p_i
replaced by the pair's wall pressure, passed in as ``p_i`` (the solver's
(p_i + p_b)/2, p_b from the fluid around the boundary particle).
x_ij = x_i - x_j, v_ij = v_i - v_j.

- ``MCG03`` (Müller, Charypar, Gross 2003): ρ_i = Σ_j m_j W_ij + Σ_b ρ0_i V_0 W_ib
  with the poly6 kernel, f_p = -Σ_j m_j (p_i + p_j)/(2ρ_j) ∇W_ij (spiky gradient),
  viscosity f_v = μ Σ_j m_j v_ji/ρ_j ∇²W_ij (viscosity kernel), a = f/ρ_i.
- ``MON92`` (Monaghan 1992): the same density sum with the cubic spline (or
  Wendland C2, as SP08: the solver's ``kernel``),
  a_p = -Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij, and Morris's (1997) laminar
  viscosity a_v = Σ_j m_j 2μ̄_ij/(ρ_iρ_j) (x_ij·∇W_ij)/(r² + 0.01h²) v_ij.
- ``SP08`` (Solenthaler & Pajarola 2008): number density δ_i = Σ_j W_ij +
  Σ_b W_ib, ρ_i = m_i δ_i,
  a_p = -(1/m_i) Σ_j (p_i/δ_i² + p_j/δ_j²) ∇W_ij and
  a_v = (1/m_i) Σ_j 2μ̄_ij/(δ_iδ_j) (x_ij·∇W_ij)/(r² + 0.01h²) v_ij:
  the density of a particle no longer smears across an interface of unequal masses.

μ̄_ij is the harmonic mean of the two dynamic viscosities
(``particles.harmonic_means``). The pair terms read what each particle
brings, computed once per step: the formulation's ``pressure_term`` (p/δ², p/ρ²
or p: ``Particles.pi``), 1/d (``Particles.inv_d``) and 1/m_i, so that a pair
divides only by r and r² + 0.01h². Pressure from the
Tait equation p = B((ρ/ρ0)^7 - 1), B = ρ0 c²/7 (Becker & Teschner 2007).
"""

from dataclasses import dataclass

import taichi as ti

from .kernels import CubicSpline, Poly6, Spiky, Viscosity

GAMMA = 7


@ti.func
def tait(rho, rho0, b):
    return b * ((rho / rho0) ** GAMMA - 1)


@dataclass(frozen=True)
class SP08:
    dim: int
    h: float
    v0: float  # rest volume of a particle, 1/δ0
    smoothing: type = CubicSpline  # or kernels.WendlandC2
    name = "SP08 density contrast"
    key = "sp08"

    @property
    def kernel(self):
        return self.smoothing(self.dim, self.h)

    @ti.func
    def w_fluid(self, m_j, r):
        """A fluid neighbour's share of the density variable (δ here)."""
        return self.kernel.w(r)

    @ti.func
    def w_boundary(self, rho0_i, r):
        return self.kernel.w(r)

    @ti.func
    def density(self, m_i, d):
        return m_i * d

    def densities(self, m, d):
        """``density`` of numpy arrays (read-outs)."""
        return m * d

    @ti.func
    def volume(self, m_i, d):
        return 1 / d

    @ti.func
    def pressure_term(self, d, p):
        return p / (d * d)

    @ti.func
    def pressure_pair(self, x, r, inv_m_i, inv_i, pi_i, m_j, inv_j, pi_j):
        return -(pi_i + pi_j) * inv_m_i * self.kernel.grad(x, r)

    @ti.func
    def pressure_wall(self, x, r, inv_m_i, inv_i, p_i, rho0_i):
        return -2 * p_i * inv_i * inv_i * inv_m_i * self.kernel.grad(x, r)

    @ti.func
    def viscous_pair(self, x, r, v, inv_m_i, inv_i, m_j, inv_j, mu):
        scale = 2 * mu * inv_i * inv_j * inv_m_i
        return (scale * x.dot(self.kernel.grad(x, r)) / (r * r + 0.01 * self.h * self.h)) * v

    @ti.func
    def viscous_wall(self, x, r, v, inv_m_i, inv_i, m_i, mu, rho0_i):
        return self.viscous_pair(x, r, v, inv_m_i, inv_i, m_i, inv_i, mu)


@dataclass(frozen=True)
class StandardSummation:
    """What MON92 and MCG03 share: ρ_i = Σ_j m_j W_ij + Σ_b ρ0_i V_0 W_ib, V = m/ρ."""

    dim: int
    h: float
    v0: float

    @ti.func
    def w_fluid(self, m_j, r):
        return m_j * self.kernel.w(r)

    @ti.func
    def w_boundary(self, rho0_i, r):
        return rho0_i * self.v0 * self.kernel.w(r)

    @ti.func
    def density(self, m_i, d):
        return d

    def densities(self, m, d):
        return d

    @ti.func
    def volume(self, m_i, d):
        return m_i / d

    @ti.func
    def viscous_wall(self, x, r, v, inv_m_i, inv_i, m_i, mu, rho0_i):
        return self.viscous_pair(x, r, v, inv_m_i, inv_i, rho0_i * self.v0, inv_i, mu)


@dataclass(frozen=True)
class MON92(StandardSummation):
    smoothing: type = CubicSpline  # or kernels.WendlandC2
    name = "standard, Mon92 forces"
    key = "mon92"

    @property
    def kernel(self):
        return self.smoothing(self.dim, self.h)

    @ti.func
    def pressure_term(self, d, p):
        return p / (d * d)

    @ti.func
    def pressure_pair(self, x, r, inv_m_i, inv_i, pi_i, m_j, inv_j, pi_j):
        return -m_j * (pi_i + pi_j) * self.kernel.grad(x, r)

    @ti.func
    def pressure_wall(self, x, r, inv_m_i, inv_i, p_i, rho0_i):
        return -rho0_i * self.v0 * 2 * p_i * inv_i * inv_i * self.kernel.grad(x, r)

    @ti.func
    def viscous_pair(self, x, r, v, inv_m_i, inv_i, m_j, inv_j, mu):
        return (
            2 * m_j * mu * inv_i * inv_j * x.dot(self.kernel.grad(x, r)) / (r * r + 0.01 * self.h * self.h)
        ) * v


@dataclass(frozen=True)
class MCG03(StandardSummation):
    name = "standard, MCG03 forces"
    key = "mcg03"

    @property
    def kernel(self):
        return Poly6(self.dim, self.h)

    @property
    def spiky(self):
        return Spiky(self.dim, self.h)

    @property
    def viscosity(self):
        return Viscosity(self.dim, self.h)

    @ti.func
    def pressure_term(self, d, p):
        return p

    @ti.func
    def pressure_pair(self, x, r, inv_m_i, inv_i, pi_i, m_j, inv_j, pi_j):
        return -m_j * (pi_i + pi_j) * 0.5 * inv_j * inv_i * self.spiky.grad(x, r)

    @ti.func
    def pressure_wall(self, x, r, inv_m_i, inv_i, p_i, rho0_i):
        return -rho0_i * self.v0 * p_i * inv_i * inv_i * self.spiky.grad(x, r)

    @ti.func
    def viscous_pair(self, x, r, v, inv_m_i, inv_i, m_j, inv_j, mu):
        return -mu * m_j * inv_j * inv_i * self.viscosity.laplacian(r) * v


FORMULATIONS = {f.key: f for f in (SP08, MON92, MCG03)}
