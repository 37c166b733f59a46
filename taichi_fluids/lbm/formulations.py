"""How the flow lattice of N fluids carries unequal densities: what its populations
sum to, the density its momentum uses, the pressure, and the terms each adds to
the force, the source and the equilibrium (docs/references.md §1).

``PressureFormulation`` (the default) holds density ratios to 1000: the
populations sum to p/c_s² (stored as h = f - w, Σh = p/c_s² - 1), and the density
of the mixture, ρ(c), enters only the momentum part of the equilibrium,
f_i^eq = w_i [p/c_s² + ρ(c)(e·u/c_s² + (e·u)²/(2c_s⁴) - u²/(2c_s²))], and
u = (Σ f e + F/2)/ρ(c) with Guo forcing. Where ρ(c) varies, the moments of f^eq
carry u·∇ρ terms the flow must not see: ∂_t(p/c_s²) gets -u·∇ρ from ∇·(ρu), and
the viscous stress ν[∇(ρu) + ∇(ρu)ᵀ] gets ν(u∇ρ + ∇ρu + u·∇ρ I). The even source
S_i = w_i (e_i·∇ρ)(e_i·u)/c_s² (``forcing.contrast_source``; the leading part of
Lee & Lin's (2005) (e_i - u)·∇ρ (Γ_i - w_i)) has exactly those moments, u·∇ρ and
c_s²(u∇ρ + ∇ρu + u·∇ρ I), and removes both; half of its zeroth moment enters the
equilibrium's p, as Guo's half force enters u. Without it a falling drop at
ratio 1000 builds a pressure dipole that grows with its speed (±0.1 lattice after
2000 steps; ±10⁻³ with it).

``VelocityFormulation`` carries the velocity itself (Fakhari, Mitchell, Leonardi &
Bolster 2017, PRE 96, 053301, eqs. 11-16): Σf = p/(ρ(c) c_s²) = p*, Σf e = u, the
equilibrium's momentum part at unit density, and the force (F - c_s² p* ∇ρ + F_μ)/ρ(c)
with the viscous part F_μ = ν(∇u + ∇uᵀ)·∇ρ read from the arriving populations'
non-equilibrium second moment, -(τ - ½)/τ Σ e e (f - f^eq)·∇ρ. What the phase
field's own fluxes (the Allen-Cahn sharpening, the Cahn-Hilliard diffusion) take
from ρ(c) in a cell then leaves its velocity alone, where the pressure formulation's
momentum ρu, divided by the new ρ(c), speeds up the light side: a drop's impact at
Re = 1000 and ratio 1000 ran away there within 200 steps (docs/validation.md,
"Drop splash on a thin film"). The Allen-Cahn phase field takes it by default.

``DensityFormulation`` is the simple one, kept as a measured baseline: the
populations carry the mixture's mass, Σf = ρ, with the textbook equilibrium and
u = (Σ f e + F/2)/ρ; the force c_s²∇ρ(c) takes the jump c_s²Δρ out of the lattice
pressure, p = c_s²(ρ - ρ(c)). ρ follows the flow and ρ(c) the concentration, and
what parts them (the Cahn-Hilliard flux moves c, not mass) is pressure: it needs
τ - ½ ≥ 0.1 with any contrast and blows up above ratio 100 (``units.RATIO_TAU``).

Each method takes δ = Σh (the arriving populations' sum), ρ(c), ∇ρ(c) (zero
without density contrast) and u, and is fused into the phase-field step; ``force``
also the arriving populations h, their momentum j and τ.
"""

from dataclasses import dataclass

import numpy as np
import taichi as ti

from .forcing import contrast_source
from .lattice import CS2


@ti.data_oriented
@dataclass(frozen=True)
class Formulation:
    """What the formulations share: the momentum at ρ(c), the force as it is, Σf^eq - 1 =
    δ and the source as it is; ``contrast``: the fluids' densities differ."""

    contrast: bool
    rest_density_in_populations = False  # the populations' rest state does not depend on ρ(c)

    def initial(self, delta, rho):
        """The populations' set-up for the hydrostatic δ and ρ(c) (arrays): their δ and
        the density of their momentum."""
        return delta, rho

    @ti.func
    def density(self, delta, rho_c):
        """The density of the mixture, ρ(c) (gravity's and the read-out's)."""
        return rho_c

    @ti.func
    def momentum_density(self, rho):
        """The density of the populations' momentum: ρ."""
        return rho

    @ti.func
    def force(self, lat: ti.template(), force, grad_rho, delta, rho, h, j, tau):
        return force

    @ti.func
    def zeroth(self, delta, p):
        """Σf^eq - 1 of the equilibrium: δ."""
        return delta

    @ti.func
    def source(self, lat: ti.template(), s_even, u, grad_rho):
        return s_even


@ti.data_oriented
@dataclass(frozen=True)
class PressureFormulation(Formulation):
    """Σf = p/c_s², the u·∇ρ source where the densities differ."""

    key = "pressure"

    @ti.func
    def pressure(self, delta, rho, rho_c, u, grad_rho):
        """c_s² δ, with half the source's zeroth moment c_s² u·∇ρ/2 where ρ(c) varies."""
        p = CS2 * delta
        if ti.static(self.contrast):
            p += CS2 * u.dot(grad_rho) / 2
        return p

    @ti.func
    def zeroth(self, delta, p):
        """Σf^eq - 1 of the equilibrium: p/c_s²."""
        return p / CS2

    @ti.func
    def source(self, lat: ti.template(), s_even, u, grad_rho):
        out = s_even
        if ti.static(self.contrast):
            out += contrast_source(lat, u, grad_rho)
        return out


@ti.data_oriented
@dataclass(frozen=True)
class DensityFormulation(Formulation):
    """Σf = ρ with the force c_s²∇ρ(c) (the simple baseline)."""

    key = "density"
    rest_density_in_populations = True  # the populations start at rest at ρ(c)

    def initial(self, delta, rho):
        return delta + rho - 1, rho

    @ti.func
    def density(self, delta, rho_c):
        """The density the momentum uses: the populations' own 1 + δ."""
        return 1 + delta

    @ti.func
    def force(self, lat: ti.template(), force, grad_rho, delta, rho, h, j, tau):
        return force + CS2 * grad_rho

    @ti.func
    def pressure(self, delta, rho, rho_c, u, grad_rho):
        return CS2 * (rho - rho_c)


@ti.data_oriented
@dataclass(frozen=True)
class VelocityFormulation(Formulation):
    """Σf = p/(ρ(c) c_s²), Σf e = u: the equilibrium and the collision see unit density."""

    key = "velocity"

    def initial(self, delta, rho):
        return delta / rho, np.ones_like(rho)

    @ti.func
    def momentum_density(self, rho):
        """The populations carry u: 1."""
        return 1.0

    @ti.func
    def force(self, lat: ti.template(), force, grad_rho, delta, rho, h, j, tau):
        """(F - c_s² p* ∇ρ + F_μ)/ρ, F_μ from the non-equilibrium second moment of h
        about the equilibrium at the velocity without it, Σ e e h - c_s² δ I - v vᵀ
        (Fakhari et al. 2017, eq. 16)."""
        f = force
        if ti.static(self.contrast):
            f -= CS2 * delta * grad_rho
            v = j + f / (2 * rho)
            pi = -CS2 * delta * ti.Matrix.identity(float, lat.dim) - v.outer_product(v)
            for i in ti.static(range(lat.q)):
                for a in ti.static(range(lat.dim)):
                    for b in ti.static(range(lat.dim)):
                        if ti.static(lat.c[i][a] * lat.c[i][b] != 0):
                            pi[a, b] += h[i] * lat.c[i][a] * lat.c[i][b]
            f -= (tau - 0.5) / tau * (pi @ grad_rho)
        return f / rho

    @ti.func
    def pressure(self, delta, rho, rho_c, u, grad_rho):
        """c_s² p* ρ(c)."""
        return CS2 * delta * rho_c


FORMULATIONS = {f.key: f for f in (PressureFormulation, DensityFormulation, VelocityFormulation)}
