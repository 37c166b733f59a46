"""Equilibrium and collision operators on shifted populations h_i = f_i - w_i.

Storing the deviation from the rest weights keeps f32 round-off at the level of
the flow rather than of the weights (FluidX3D's DDF shifting; docs/references.md §1).

- ``equilibrium``: f_i^eq = w_i ρ [1 + e·u/c_s² + (e·u)²/(2c_s⁴) - u²/(2c_s²)],
  returned as the even (symmetric) and odd parts of f^eq - w.
- ``BGK`` (Bhatnagar, Gross, Krook 1954): f* = f - (f - f^eq)/τ + (1 - 1/(2τ)) S.
- ``TRT`` (Ginzburg 2008): even and odd parts relax with ω⁺ = 1/τ and ω⁻ set by
  the magic number Λ = (1/ω⁺ - ½)(1/ω⁻ - ½); Λ = 3/16 puts half-way bounce-back
  walls exactly mid-link in Poiseuille flow.

The source S = S⁺ + S⁻ (even and odd parts) comes from ``forcing``.
"""

from dataclasses import dataclass

import taichi as ti

from .lattice import CS2


@ti.func
def cdot(lat: ti.template(), i: ti.template(), v):
    """c_i · v, unrolled over the non-zero components of the lattice velocity."""
    s = v[0] * 0
    for d in ti.static(range(lat.dim)):
        if ti.static(lat.c[i][d] != 0):
            s += lat.c[i][d] * v[d]
    return s


@ti.func
def equilibrium(lat: ti.template(), drho, rho, u):
    """Even and odd parts of f^eq - w for density rho = 1 + drho and velocity u."""
    even = ti.Vector([drho * 0] * lat.q)
    odd = ti.Vector([drho * 0] * lat.q)
    uu = u.dot(u)
    for i in ti.static(range(lat.q)):
        eu = cdot(lat, i, u)
        even[i] = lat.w[i] * (drho + rho * (eu * eu / (2 * CS2 * CS2) - uu / (2 * CS2)))
        odd[i] = lat.w[i] * rho * eu / CS2
    return even, odd


@ti.data_oriented
@dataclass(frozen=True)
class BGK:
    """Single relaxation time: ω = 1/τ for every moment."""

    name = "BGK"

    @ti.func
    def collide(self, lat: ti.template(), h, eq_even, eq_odd, s_even, s_odd, tau):
        omega = 1.0 / tau
        return h - omega * (h - eq_even - eq_odd) + (1 - omega / 2) * (s_even + s_odd)


@ti.data_oriented
@dataclass(frozen=True)
class TRT:
    """Two relaxation times: τ⁺ = τ for the even part, τ⁻ = ½ + Λ/(τ - ½) for the odd."""

    magic: float = 3.0 / 16.0

    name = "TRT"

    @ti.func
    def collide(self, lat: ti.template(), h, eq_even, eq_odd, s_even, s_odd, tau):
        wp = 1.0 / tau
        wm = 1.0 / (0.5 + self.magic / (tau - 0.5))
        out = h
        for i in ti.static(range(lat.q)):
            o = ti.static(lat.opp[i])
            ne_even = (h[i] + h[o]) / 2 - eq_even[i]
            ne_odd = (h[i] - h[o]) / 2 - eq_odd[i]
            out[i] = h[i] - wp * ne_even - wm * ne_odd + (1 - wp / 2) * s_even[i] + (1 - wm / 2) * s_odd[i]
        return out


COLLISIONS = {"bgk": BGK, "trt": TRT}
