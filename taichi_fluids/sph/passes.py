"""The neighbour sums of one SPH step, each a pair term over the particles within
the support of particle i (``NeighbourGrid.gather`` runs the one neighbour loop;
``solver`` holds the fields and finishes each sum). j < n_fluid are fluid
particles, the rest boundary particles; V_j is a fluid particle's volume (1/δ_j,
or m_j/ρ_j for the standard formulations).

- ``DensitySum``: the density variable, Σ_j w_fluid + Σ_b w_boundary (``formulations``).
- ``WallPressure``: for a boundary particle, Σ_f p_f W, Σ_f ρ_f g·x_bf W and Σ_f W
  (Adami, Hu & Adams 2012; the solver scales the gravity term and divides).
- ``Colour``: Σ_j V_j c^k_j W_ij per fluid k and Σ_j V_j W_ij (``tension``).
- ``Normal``: n^k_i = Σ_j V_j (⟨c^k⟩_j - ⟨c^k⟩_i) ∇W_ij.
- ``Curvature``: -Σ_j V_j (n̂^k_j - n̂^k_i)·∇W_ij and Σ_j V_j W_ij over the j whose n^k
  passes the threshold (Morris 2000).
- ``Force``: the pressure and viscous pair terms of the formulation, the wall terms
  and the contact repulsion from boundary particles.
"""
import taichi as ti

from .formulations import harmonic


@ti.data_oriented
class Terms:
    """A pair term of ``solver`` (``s``)."""

    def __init__(self, solver):
        self.s = solver


class DensitySum(Terms):
    @ti.func
    def pair(self, i, j, x, r, acc: ti.template()):
        if j < self.s.n_fluid:
            acc += self.s.formulation.w_fluid(self.s.per_fluid(self.s.mass, self.s.kind[j]), r)
        else:
            acc += self.s.formulation.w_boundary(self.s.per_fluid(self.s.rho0, self.s.kind[i]), r)


class WallPressure(Terms):
    @ti.func
    def pair(self, b, j, x, r, acc: ti.template()):
        if j < self.s.n_fluid:
            w = self.s.formulation.kernel.w(r)
            rho_j = self.s.formulation.density(self.s.per_fluid(self.s.mass, self.s.kind[j]),
                                               self.s.d[j])
            acc += ti.Vector([self.s.p[j], rho_j * ti.Vector(self.s.gravity).dot(x), 1.0]) * w


class Colour(Terms):
    @ti.func
    def pair(self, i, j, x, r, acc: ti.template()):
        if j < self.s.n_fluid:
            vw = self.s.fluid_volume(j) * self.s.tension_kernel.w(r)
            for k in ti.static(range(len(self.s.scene.fluids))):
                if self.s.kind[j] == k:
                    acc[k] += vw
            acc[ti.static(len(self.s.scene.fluids))] += vw


class Normal(Terms):
    @ti.func
    def pair(self, i, j, x, r, acc: ti.template()):
        if j < self.s.n_fluid and j != i:
            grad = self.s.tension_kernel.grad(x, r)
            acc += self.s.fluid_volume(j) * (self.s.colour[j] - self.s.colour[i]).outer_product(grad)


class Curvature(Terms):
    """acc rows: the curvature sum and the volume sum, per fluid."""
    @ti.func
    def pair(self, i, j, x, r, acc: ti.template()):
        if j < self.s.n_fluid:
            vj = self.s.fluid_volume(j)
            unit_i, unit_j = self.s.unit_normal[i], self.s.unit_normal[j]
            grad = self.s.tension_kernel.grad(x, r)
            for k in ti.static(range(len(self.s.scene.fluids))):
                row_j = ti.Vector([unit_j[k, d] for d in ti.static(range(self.s.dim))])
                row_i = ti.Vector([unit_i[k, d] for d in ti.static(range(self.s.dim))])
                if row_j.norm_sqr() > 0:
                    acc[0, k] -= vj * (row_j - row_i).dot(grad)
                    acc[1, k] += vj * self.s.tension_kernel.w(r)


class Force(Terms):
    @ti.func
    def pair(self, i, j, x, r, acc: ti.template()):
        if j != i:
            k_i = self.s.kind[i]
            m_i, rho0_i = self.s.per_fluid(self.s.mass, k_i), self.s.per_fluid(self.s.rho0, k_i)
            mu_i = self.s.per_fluid(self.s.mu, k_i)
            d_i, p_i, v_i = self.s.d[i], self.s.p[i], self.s.v[i]
            if j < self.s.n_fluid:
                k_j = self.s.kind[j]
                m_j, d_j = self.s.per_fluid(self.s.mass, k_j), self.s.d[j]
                rho_i, rho_j = self.s.formulation.density(m_i, d_i), self.s.formulation.density(m_j, d_j)
                mu = harmonic(mu_i, self.s.per_fluid(self.s.mu, k_j))
                acc += self.s.formulation.pressure_pair(x, r, m_i, d_i, p_i, m_j, d_j, self.s.p[j],
                                                        rho_i, rho_j)
                acc += self.s.formulation.viscous_pair(x, r, v_i - self.s.v[j], m_i, d_i, m_j, d_j, mu,
                                                       rho_i, rho_j)
            else:
                p_b = ti.max(0.5 * (p_i + self.s.p_wall[j - self.s.n_fluid]), 0.0)
                acc += self.s.formulation.pressure_wall(x, r, m_i, d_i, p_b, rho0_i)
                if ti.static(self.s.no_slip):
                    acc += self.s.formulation.viscous_wall(x, r, v_i, m_i, d_i, mu_i, rho0_i)
                if r < self.s.contact:
                    acc += self.s.contact_repulsion(rho0_i, r) / r * x


class Sums:
    """The pair terms of one solver, by the sum they build."""

    def __init__(self, solver):
        self.density, self.wall = DensitySum(solver), WallPressure(solver)
        self.colour, self.normal, self.curvature = Colour(solver), Normal(solver), Curvature(solver)
        self.force = Force(solver)
