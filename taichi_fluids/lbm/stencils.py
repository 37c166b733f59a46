"""Isotropic finite-difference stencils on the flow lattice's neighbourhood
(docs/references.md §1): ∇φ ≈ (1/c_s²) Σ w_i e_i φ(x+e_i) and
∇²φ ≈ (2/c_s²) Σ w_i [φ(x+e_i) - φ(x)], and the largest eigenvalues of the
Laplacians the explicit Cahn-Hilliard step applies (its stability bound).

A stencil reads its neighbours through ``field.near(x, i, interior)``, so the
caller decides what lies beyond a wall or inside a solid (``boundary.Neighbours``,
or the wetting ghosts of ``phase_solver``); ``interior`` (compile time) says that
x is at least a cell away from every side.
"""

import taichi as ti

from .concentration import TAU_G


def checkerboard(lat, scale=1.0):
    """-scale Σ_i w_i [φ(x+e_i) - φ(x)] for φ = (-1)^(x+y+z): the largest eigenvalue of
    that Laplacian stencil."""
    return -sum(w * ((-1) ** sum(abs(v) for v in c) - 1) for w, c in zip(lat.w, lat.c)) * scale


def laplacian_eigenvalues(flow_lattice, scalar_lattice):
    """λ_g of the concentration lattice's diffusion (Γ = M/(c_s²(τ_g - ½))) and λ_μ of
    the chemical potential's isotropic Laplacian, at the checkerboard mode."""
    return (
        checkerboard(scalar_lattice, 1 / (scalar_lattice.cs2 * (TAU_G - 0.5))),
        checkerboard(flow_lattice, 2 / flow_lattice.cs2),
    )


@ti.func
def gradient(lat: ti.template(), field: ti.template(), x, interior: ti.template()):
    """(1/c_s²) Σ w_i e_i φ(x + e_i) for a vector φ (``field.near(x, i, interior)``
    gives φ(x + e_i)): the matrix whose row k is ∇φ_k."""
    grad, _ = gradients(lat, field, x, interior, None)
    return grad


@ti.func
def gradients(lat: ti.template(), field: ti.template(), x, interior: ti.template(), g: ti.template()):
    """``gradient`` of φ and, where ``g`` (a scalar function of φ) is given, the same
    stencil's ∇g(φ): one read of each neighbour serves both."""
    v0 = field.near(x, 0, interior)
    cols = [v0 * 0 for _ in ti.static(range(lat.dim))]
    grad_g = ti.Vector([v0[0] * 0] * lat.dim)
    for i in ti.static(range(1, lat.q)):
        v = field.near(x, i, interior)
        gi = v[0] * 0
        if ti.static(g):
            gi = g(v)
        for d in ti.static(range(lat.dim)):
            if ti.static(lat.c[i][d] != 0):
                cols[d] += lat.w[i] * lat.c[i][d] * v
                if ti.static(g):
                    grad_g[d] += lat.w[i] * lat.c[i][d] * gi
    return ti.Matrix.cols(cols) / lat.cs2, grad_g / lat.cs2


@ti.func
def laplacian(lat: ti.template(), field: ti.template(), x, centre, interior: ti.template()):
    """(2/c_s²) Σ w_i [φ(x + e_i) - φ(x)]."""
    s = centre * 0
    for i in ti.static(range(1, lat.q)):
        s += lat.w[i] * (field.near(x, i, interior) - centre)
    return 2 * s / lat.cs2
