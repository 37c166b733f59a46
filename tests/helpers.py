"""Scenes shared by the tests, in SI units (water-like fluid)."""
import numpy as np

import taichi_fluids as tf

WATER = tf.Fluid("water", density=1000.0, viscosity=1.0e-6)


def channel(dim, cells, height=1e-3, g=1e-2, length_cells=2, obstacles=(), sides="wall"):
    """A channel periodic along x (and z), walls at y = 0 and y = height, driven by
    a body force ``g`` along x; ``cells`` across the channel."""
    dx = height / cells
    size = (length_cells * dx, height) + ((length_cells * dx,) if dim == 3 else ())
    boundary = {"x": "periodic", "y": sides}
    if dim == 3:
        boundary["z"] = "periodic"
    return tf.Scene(size=size, fluids=[WATER], boundary=boundary,
                    gravity=(g,) + (0.0,) * (dim - 1), obstacles=obstacles)


def poiseuille(y, height, g, nu):
    return g / (2 * nu) * y * (height - y)


def rel_l2(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))
