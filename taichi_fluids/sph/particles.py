"""The particles of an SPH run: positions, velocities, accelerations, the density
variable, pressures, fluid indices and lasting numbers (``number``: where a
particle was first stored, which ``fields()`` reports it by, however the grid
has moved it since), fluid particles first (``n_fluid``) and boundary particles
after them (a negative fluid index: ``boundary.NO_SLIP`` or ``FREE_SLIP``), with
the per-fluid constants of the run's ``parameters`` (mass, rest density, Tait
coefficient, viscosity, and each pair of fluids' mean viscosity μ̄), the
per-particle terms the force pairs read (the formulation's pressure term, 1/d)
and the read-outs the pair terms share (a particle's mass, volume and density)."""

import taichi as ti

from .grid import Reordering


@ti.func
def per_fluid(values: ti.template(), k):
    """values[k] for a fluid index k known only at run time."""
    out = values[0]
    for n in ti.static(range(1, len(values))):
        if k == n:
            out = values[n]
    return out


@ti.func
def per_pair(values: ti.template(), k_i, k_j):
    """values[k_i][k_j] for fluid indices known only at run time (``per_fluid`` of a row)."""
    out = per_fluid(values[0], k_j)
    for a in ti.static(range(1, len(values))):
        if k_i == a:
            out = per_fluid(values[a], k_j)
    return out


def harmonic_means(mu):
    """μ̄_kl = 2 μ_k μ_l/(μ_k + μ_l) of every pair of fluids (0 where both are inviscid)."""
    return tuple(tuple(2 * a * b / (a + b) if a + b > 0 else 0.0 for b in mu) for a in mu)


@ti.data_oriented
class Particles:
    def __init__(self, dim, n_fluid, n_boundary, params, real):
        self.dim, self.n_fluid, self.n = dim, n_fluid, n_fluid + n_boundary
        self.formulation = params.formulation
        self.mass, self.rho0, self.tait_b, self.mu = params.mass, params.rho0, params.tait_b, params.mu
        self.inv_mass = tuple(1 / m for m in params.mass)
        self.mu_pair = harmonic_means(params.mu)
        self.x = ti.Vector.field(dim, real, self.n)
        self.v = ti.Vector.field(dim, real, self.n)
        self.a = ti.Vector.field(dim, real, self.n)
        self.d = ti.field(real, self.n)  # density variable: δ (SP08) or ρ
        self.p = ti.field(real, self.n)
        self.pi = ti.field(real, self.n)  # the formulation's pressure term (p/δ² in SP08)
        self.inv_d = ti.field(real, self.n)  # 1/d
        self.kind = ti.field(ti.i32, self.n)  # fluid index; boundary: boundary.NO_SLIP, FREE_SLIP
        self.number = ti.field(ti.i32, self.n)  # where first stored (the grid's key)
        self.p_wall = ti.field(real, max(1, n_boundary))  # boundary particles' pressure

    def reordering(self):
        """The fluid particles' ``grid.Reordering``: they move with their position,
        velocity, fluid index and number (the rest is recomputed each step)."""
        spare_vector = ti.Vector.field(self.dim, self.x.dtype, self.n_fluid)
        spare_index = ti.field(ti.i32, self.n_fluid)
        moving = (
            (self.x, spare_vector),
            (self.v, spare_vector),
            (self.kind, spare_index),
            (self.number, spare_index),
        )
        return Reordering(self.n_fluid, self.number, moving)

    @ti.func
    def mass_of(self, j):
        return per_fluid(self.mass, self.kind[j])

    @ti.func
    def volume(self, j):
        """V_j of a fluid particle: 1/δ_j, or m_j/ρ_j for the standard formulations."""
        return self.formulation.volume(self.mass_of(j), self.d[j])

    @ti.func
    def density(self, j):
        return self.formulation.density(self.mass_of(j), self.d[j])
