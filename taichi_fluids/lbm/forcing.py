"""Guo forcing (Guo, Zheng, Shi 2002, Phys. Rev. E 65, 046308, eq. 20).

S_i = w_i [(e_i - u)/c_s² + (e_i·u) e_i/c_s⁴] · F with u = (Σ f_i e_i + F/2)/ρ.
Returned split into its even part w_i [(e·u)(e·F)/c_s⁴ - u·F/c_s²] and odd
part w_i (e·F)/c_s², which the collision scales by (1 - ω⁺/2) and (1 - ω⁻/2).
"""

import taichi as ti

from .collision import cdot
from .lattice import CS2


@ti.func
def guo_source(lat: ti.template(), u, force):
    even = ti.Vector([u[0] * 0] * lat.q)
    odd = ti.Vector([u[0] * 0] * lat.q)
    uf = u.dot(force)
    for i in ti.static(range(lat.q)):
        eu = cdot(lat, i, u)
        ef = cdot(lat, i, force)
        even[i] = lat.w[i] * (eu * ef / (CS2 * CS2) - uf / CS2)
        odd[i] = lat.w[i] * ef / CS2
    return even, odd


@ti.func
def contrast_source(lat: ti.template(), u, grad_rho):
    """Even source w_i (e·∇ρ)(e·u)/c_s² of the pressure-based flow lattice where ρ(c)
    varies: zeroth moment u·∇ρ, second moment c_s²(u∇ρ + ∇ρu + u·∇ρ I)."""
    s = ti.Vector([u[0] * 0] * lat.q)
    for i in ti.static(range(lat.q)):
        s[i] = lat.w[i] * cdot(lat, i, grad_rho) * cdot(lat, i, u) / CS2
    return s
