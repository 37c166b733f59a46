"""The concentration lattice Boltzmann of the phase field (D2Q5/D3Q7, τ_g = 1;
docs/references.md §1):
g_0^eq = c - (1 - w_0) Γμ, g_i^eq = w_i Γμ + w_i (e_i·j)/c_s² (i ≠ 0), j = cu + B,
so that ∂_t c + ∇·(cu + B) = M∇²μ with M = Γ c_s² (τ_g - ½) (B: the conservative
Allen-Cahn equation's sharpening flux, ``energies.AllenCahnEnergy``; zero otherwise). Populations are stored
as fixed-point integers (FIXED_POINT units per unit concentration) and the rest
population takes the remainder of each cell's integer total, so every fluid's
amount is an exact integer invariant of collision and streaming.
"""

import taichi as ti

FIXED_POINT = 2**28  # i32 populations: |g| < 8, resolution 3.7e-9
TAU_G = 1.0


@ti.func
def ch_equilibrium(lat: ti.template(), c, gamma_mu, j):
    """g^eq for concentration c, Γμ and flux j (cu + B)."""
    g = ti.Vector([c * 0] * lat.q)
    for i in ti.static(range(1, lat.q)):
        ej = j[0] * 0
        for d in ti.static(range(lat.dim)):
            if ti.static(lat.c[i][d] != 0):
                ej += lat.c[i][d] * j[d]
        g[i] = lat.w[i] * (gamma_mu + ej / lat.cs2)
    g[0] = c - (1 - lat.w[0]) * gamma_mu
    return g
