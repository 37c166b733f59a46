"""Equilibrium and collision operators on shifted populations h_i = f_i - w_i.

Storing the deviation from the rest weights keeps f32 round-off at the level of
the flow rather than of the weights (FluidX3D's DDF shifting; docs/references.md §1).

- ``equilibrium``: f_i^eq = w_i ρ [1 + e·u/c_s² + (e·u)²/(2c_s⁴) - u²/(2c_s²)],
  returned as the even (symmetric) and odd parts of f^eq - w.
- ``BGK`` (Bhatnagar, Gross, Krook 1954): f* = f - (f - f^eq)/τ + (1 - 1/(2τ)) S.
- ``TRT`` (Ginzburg 2008): even and odd parts relax with ω⁺ = 1/τ and ω⁻ set by
  the magic number Λ = (1/ω⁺ - ½)(1/ω⁻ - ½); Λ = 3/16 puts half-way bounce-back
  walls exactly mid-link in Poiseuille flow.
- ``CentralMoments`` (Geier, Greiner, Korvink 2006; in the non-orthogonal basis of
  De Rosis 2017 and Fei, Luo, Li 2018): the moments about the cell's own u relax,
  the shear at 1/τ, the bulk, third and fourth orders at their own rates, towards
  the Maxwellian's central moments.

The source S = S⁺ + S⁻ (even and odd parts) comes from ``forcing``. Every
collision takes the cell's ρ (the density its momentum uses) and u; BGK and TRT
do not need them.
"""

from dataclasses import dataclass
from functools import cache
from itertools import product
from math import comb, prod

import numpy as np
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
    def collide(self, lat: ti.template(), h, eq_even, eq_odd, s_even, s_odd, tau, rho, u):
        omega = 1.0 / tau
        return h - omega * (h - eq_even - eq_odd) + (1 - omega / 2) * (s_even + s_odd)


@ti.data_oriented
@dataclass(frozen=True)
class TRT:
    """Two relaxation times: τ⁺ = τ for the even part, τ⁻ = ½ + Λ/(τ - ½) for the odd."""

    magic: float = 3.0 / 16.0

    name = "TRT"

    @ti.func
    def collide(self, lat: ti.template(), h, eq_even, eq_odd, s_even, s_odd, tau, rho, u):
        wp = 1.0 / tau
        wm = 1.0 / (0.5 + self.magic / (tau - 0.5))
        out = h
        for i in ti.static(range(lat.q)):
            o = ti.static(lat.opp[i])
            ne_even = (h[i] + h[o]) / 2 - eq_even[i]
            ne_odd = (h[i] - h[o]) / 2 - eq_odd[i]
            out[i] = h[i] - wp * ne_even - wm * ne_odd + (1 - wp / 2) * s_even[i] + (1 - wm / 2) * s_odd[i]
        return out


@cache
def moment_basis(lat):
    """The Q monomials c_x^a c_y^b (c_z^g) of the non-orthogonal central-moment basis:
    each exponent at most 2, at most two axes (D2Q9: 9, D3Q19: 19), ordered by
    degree; the raw-moment matrix M (Q x Q, entries 0 and ±1) and its inverse; and,
    per monomial p, the terms (r, p - r, Π binom(p, r)) of the binomial shift
    between raw and central moments, Σ_i v_i (c_i - u)^p = Σ_r binom (-u)^(p-r) Σ_i v_i c_i^r;
    and the unit Gaussian's central moments G_p (variance c_s² per axis), which the
    weights' raw moments Σ w c^p equal on the basis."""
    basis = [p for p in product(range(3), repeat=lat.dim) if sum(e > 0 for e in p) <= 2]
    basis.sort(key=lambda p: (sum(p), [-e for e in p]))
    raw = np.array([[prod(c[d] ** p[d] for d in range(lat.dim)) for c in lat.c] for p in basis])
    inverse = np.linalg.inv(raw)
    index = {p: a for a, p in enumerate(basis)}
    shift = tuple(
        tuple(
            (index[r], tuple(pd - rd for pd, rd in zip(p, r)), prod(comb(pd, rd) for pd, rd in zip(p, r)))
            for r in product(*(range(pd + 1) for pd in p))
        )
        for p in basis
    )
    matrix = tuple(tuple(int(x) for x in row) for row in raw)
    inv = tuple(tuple(float(round(x * 8) / 8) for x in row) for row in inverse)
    assert np.abs(np.array(inv) - inverse).max() < 1e-12  # entries are multiples of 1/8
    gauss = tuple(prod(0.0 if e % 2 else CS2 ** (e // 2) for e in p) for p in basis)
    assert np.abs(raw @ np.array(lat.w) - gauss).max() < 1e-12  # Σ w c^p: the Gaussian's
    return tuple(basis), matrix, inv, shift, gauss


def _diagonal(p):
    """The monomial is c_a² for one axis a."""
    return sorted(p) == [0] * (len(p) - 1) + [2]


@ti.func
def _times(lat: ti.template(), rows: ti.template(), v):
    """The constant Q x Q matrix ``rows`` times v, over its non-zero entries: the raw
    moments Σ_i v_i c_i^p (M) or the populations of raw moments (M⁻¹)."""
    out = ti.Vector([v[0] * 0] * lat.q)
    for a in ti.static(range(lat.q)):
        for i in ti.static(range(lat.q)):
            if ti.static(rows[a][i] != 0):
                out[a] += rows[a][i] * v[i]
    return out


@ti.func
def _shift(lat: ti.template(), m, v, identity: ti.template() = True):
    """Moments about -v from moments about 0: Σ_r binom(p, r) v^(p-r) m_r for each p
    (v = -u: raw to central about u; v = u: central to raw); without ``identity``,
    less m itself (the terms r = p), so that only the terms in v remain."""
    shift = ti.static(moment_basis(lat)[3])
    out = m * 0
    for a in ti.static(range(lat.q)):
        for r, e, binom in ti.static(shift[a]):
            if ti.static(identity or r != a):
                term = m[r] * binom
                for d in ti.static(range(lat.dim)):
                    for _ in ti.static(range(e[d])):
                        term *= v[d]
                out[a] += term
    return out


@ti.data_oriented
@dataclass(frozen=True)
class CentralMoments:
    """Central moments k_p = Σ f_i (c_i - u)^p relax as
    k* = k - ω_p (k - k^eq) + (1 - ω_p/2) k^S (Geier, Greiner, Korvink 2006; the
    source in Guo's MRT form, its central moments those of the S given). The
    deviatoric second moments relax at ω = 1/τ (ν = c_s²(τ - ½)), their trace at
    ``bulk`` (bulk viscosity (2/D) c_s²(1/ω_b - ½), sound damped at
    k²[(1 - 1/D)ν + c_s²(1/ω_b - ½)/D]), every higher order at 1; mass and momentum
    are conserved by construction.
    k^eq is the Maxwellian's, k_p = ρ G_p with G the Gaussian's central moments
    (c_s² on the diagonal, c_s⁴ for xxyy, 0 at odd order), plus, for populations
    that do not sum to ρ (the pressure formulation's Σf = 1 + p/c_s²), the
    difference at rest, (Σf^eq - ρ) Σ w_i (c_i - u)^p. Up to second order these are
    the discrete equilibrium's moments, above it the continuous ones (Fei, Luo,
    Li 2018, PRE 97, 053309, on why the discrete equilibrium's are inconsistent
    there)."""

    bulk: float = 1.0

    name = "central moments"

    @ti.func
    def collide(self, lat: ti.template(), h, eq_even, eq_odd, s_even, s_odd, tau, rho, u):
        basis, raw, inverse, _, g = ti.static(moment_basis(lat))
        k = _shift(lat, _times(lat, raw, h), -u)
        k_s = _shift(lat, _times(lat, raw, s_even + s_odd), -u)
        gauss = ti.Vector(g)  # = Σ w c^p
        drift = _shift(lat, gauss, -u, False)  # Σ w (c - u)^p - G: only terms in u
        delta_eq, excess = eq_even.sum(), eq_even.sum() - rho  # Σh^eq; Σf^eq - ρ less Σw = 1
        # k^eq of h = ρG + excess (G + drift) = Σh^eq G + excess drift: no O(1) terms cancel
        ne = k - delta_eq * gauss - excess * drift
        omega, bulk = 1.0 / tau, ti.static(self.bulk)
        trace_ne, trace_s = k[0] * 0, k[0] * 0
        for a in ti.static(range(lat.q)):
            if ti.static(_diagonal(basis[a])):
                trace_ne += ne[a] / lat.dim
                trace_s += k_s[a] / lat.dim
        dk = k * 0
        for a in ti.static(range(lat.q)):
            p = ti.static(basis[a])
            if ti.static(_diagonal(p)):  # diagonal: the deviator at ω, the trace at bulk
                dk[a] = (
                    -omega * (ne[a] - trace_ne)
                    - bulk * trace_ne
                    + (1 - omega / 2) * (k_s[a] - trace_s)
                    + (1 - bulk / 2) * trace_s
                )
            elif ti.static(sum(p) == 2):
                dk[a] = -omega * ne[a] + (1 - omega / 2) * k_s[a]
            else:  # mass and momentum (any one rate conserves them) and the higher orders
                dk[a] = -ne[a] + k_s[a] / 2
        return h + _times(lat, inverse, _shift(lat, dk, u))


COLLISIONS = {"bgk": BGK, "trt": TRT, "central": CentralMoments}
