"""Diagnostics on numpy arrays: speeds, kinetic energy, mass."""
import numpy as np


def initial_speed(scene):
    """Largest initial speed of the scene in m/s (0 without an initial velocity)."""
    if scene.velocity is None:
        return 0.0
    u = np.asarray(scene.velocity(scene.sample_points()), dtype=float)
    if u.shape[-1] != scene.dim:
        raise ValueError(f"Scene.velocity returned {u.shape[-1]} components per point; "
                         f"the scene is {scene.dim}D")
    return float(np.sqrt((u ** 2).sum(-1)).max())


def kinetic_energy(rho, u, fluid=None):
    """½ Σ ρ|u|² over the cells (where ``fluid`` is true, when given), lattice units."""
    e = 0.5 * rho.astype(np.float64) * (u.astype(np.float64) ** 2).sum(-1)
    return float(e[fluid].sum() if fluid is not None else e.sum())
