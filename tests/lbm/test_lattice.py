"""Lattice identities (docs/references.md §1) and the equilibrium's moments on the device."""

import numpy as np
import pytest
import taichi as ti

from taichi_fluids.lbm.collision import equilibrium
from taichi_fluids.lbm.lattice import CS2, D2Q5, D2Q9, D3Q7, D3Q19

LATTICES = [D2Q9, D3Q19]
SCALAR_LATTICES = [D2Q5, D3Q7]


@pytest.mark.portable
@pytest.mark.parametrize("lat", LATTICES, ids=lambda lat: lat.name)
def test_identities(lat):
    c = np.array(lat.c, float)
    w = np.array(lat.w)
    assert lat.q == {2: 9, 3: 19}[lat.dim] and lat.cs2 == pytest.approx(CS2, abs=1e-15)
    assert abs(w.sum() - 1.0) < 1e-15
    assert np.abs(w @ c).max() < 1e-15
    assert np.abs(np.einsum("i,ia,ib->ab", w, c, c) - CS2 * np.eye(lat.dim)).max() < 1e-15
    # fourth moment isotropy, needed for the viscous stress: Σ w c_a c_b c_c c_d = c_s⁴ (δδ + δδ + δδ)
    m4 = np.einsum("i,ia,ib,ic,id->abcd", w, c, c, c, c)
    d = np.eye(lat.dim)
    iso = CS2**2 * (
        np.einsum("ab,cd->abcd", d, d) + np.einsum("ac,bd->abcd", d, d) + np.einsum("ad,bc->abcd", d, d)
    )
    assert np.abs(m4 - iso).max() < 1e-15
    assert all(np.array_equal(c[lat.opp[i]], -c[i]) for i in range(lat.q))
    for axis in range(lat.dim):
        for i in range(lat.q):
            m = c[lat.mirror[axis][i]]
            assert m[axis] == -c[i][axis] and np.delete(m, axis).tolist() == np.delete(c[i], axis).tolist()


@pytest.mark.portable
@pytest.mark.parametrize("lat", SCALAR_LATTICES, ids=lambda lat: lat.name)
def test_scalar_lattice_identities(lat):
    """The concentration lattices need Σw = 1, Σ w c = 0 and Σ w c c = c_s² I."""
    c = np.array(lat.c, float)
    w = np.array(lat.w)
    assert (lat.q, lat.cs2) == {2: (5, 1 / 3), 3: (7, 1 / 4)}[lat.dim]
    assert abs(w.sum() - 1) < 1e-15 and np.abs(w @ c).max() < 1e-15
    assert np.abs(np.einsum("i,ia,ib->ab", w, c, c) - lat.cs2 * np.eye(lat.dim)).max() < 1e-15
    assert all(np.array_equal(c[lat.opp[i]], -c[i]) for i in range(lat.q))


@pytest.mark.portable
@pytest.mark.parametrize("lat", LATTICES, ids=lambda lat: lat.name)
def test_equilibrium_moments_on_device(lat):
    """Σ f^eq = ρ, Σ f^eq c = ρu, Σ f^eq cc = ρ(c_s² I + uu), computed by a kernel."""
    rho, u = 1.03, np.array([0.05, -0.03, 0.02][: lat.dim])
    out = ti.field(ti.f32, shape=lat.q)

    @ti.kernel
    def fill(drho: ti.f32, ux: ti.f32, uy: ti.f32, uz: ti.f32):
        v = ti.Vector([ux, uy, uz][: lat.dim])
        even, odd = equilibrium(lat, drho, 1 + drho, v)
        for i in ti.static(range(lat.q)):
            out[i] = even[i] + odd[i] + lat.w[i]

    fill(rho - 1, *np.pad(u, (0, 3 - lat.dim)))
    f = out.to_numpy().astype(np.float64)
    c = np.array(lat.c, float)
    assert abs(f.sum() - rho) < 1e-6
    assert np.abs(f @ c - rho * u).max() < 1e-6
    pi = np.einsum("i,ia,ib->ab", f, c, c)
    assert np.abs(pi - rho * (CS2 * np.eye(lat.dim) + np.outer(u, u))).max() < 1e-6
