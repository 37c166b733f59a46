"""Two-fluid scenes in SI units chosen so the lattice values are round:
Δx = 0.1 mm, ν = 10⁻⁶ m²/s, Δt = Δx²/(6ν) (τ = 1) and σ given in lattice units."""
import numpy as np

import taichi_fluids as tf

DX, NU, RHO = 1e-4, 1e-6, 1000.0
DT = DX * DX / (6 * NU)


def sigma_si(sigma_lu, rho_ref):
    """σ in N/m that is ``sigma_lu`` in lattice units with ``rho_ref`` as lattice density 1."""
    return sigma_lu * rho_ref * DX ** 3 / DT ** 2


def drop(n, radius, dim=2, ratio=1.0, sigma_lu=0.01, **scene):
    """A drop of ``radius`` cells at the centre of a periodic box of ``n`` cells,
    ``ratio`` times denser than its host (the host has lattice density 1)."""
    host = tf.Fluid("host", RHO / ratio, NU)
    size = (n * DX,) * dim
    return tf.Scene(size=size, fluids=[tf.Fluid("drop", RHO, NU), host], fill="host",
                    pairs={("drop", "host"): tf.Immiscible(sigma_si(sigma_lu, RHO / ratio))},
                    regions=[tf.Region("drop", tf.Sphere((n * DX / 2,) * dim, radius * DX))],
                    boundary={a: "periodic" for a in "xyz"[:dim]}, **scene)


def pressure_jump(sim):
    f = sim.lattice_fields()
    c = f["concentration"]["drop"]
    return f["p"][c > 0.99].mean() - f["p"][c < 0.01].mean()


def max_speed(sim):
    return float(np.sqrt((sim.lattice_fields()["u"] ** 2).sum(-1)).max())
