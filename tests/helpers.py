"""Scenes shared by the tests, in SI units (water-like fluid)."""

import contextlib
from collections import Counter
from unittest import mock

import numpy as np
import taichi as ti

import taichi_fluids as tf

WATER = tf.Fluid("water", density=1000.0, viscosity=1.0e-6)
HUNG = 1500  # s: a subprocess running this long has hung (a slow day's 3D compile alone takes minutes)


def channel(dim, cells, height=1e-3, g=1e-2, length_cells=2, obstacles=(), sides="wall"):
    """A channel periodic along x (and z), walls at y = 0 and y = height, driven by
    a body force ``g`` along x; ``cells`` across the channel."""
    dx = height / cells
    size = (length_cells * dx, height) + ((length_cells * dx,) if dim == 3 else ())
    boundary = {"x": "periodic", "y": sides}
    if dim == 3:
        boundary["z"] = "periodic"
    return tf.Scene(
        size=size, fluids=[WATER], boundary=boundary, gravity=(g,) + (0.0,) * (dim - 1), obstacles=obstacles
    )


def poiseuille(y, height, g, nu):
    return g / (2 * nu) * y * (height - y)


def rel_l2(a, b):
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


def demo_module(name):
    """The module of ``demos/<name>.py``, for tests that run a demo's scene."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "demos" / f"{name}.py"
    if str(path.parent) not in sys.path:
        sys.path.insert(0, str(path.parent))  # the demos' shared module, as when run
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_python(code, env=None, timeout=HUNG, cwd=None):
    """Run ``code`` in a fresh interpreter (its own Taichi backend), in ``cwd``; return
    the result."""
    import os
    import subprocess
    import sys

    full_env = dict(os.environ, **(env or {}))
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=full_env, timeout=timeout, cwd=cwd
    )


_vulkan = {}


def vulkan_available():
    """Whether Taichi's Vulkan backend starts on this machine (asked once, in a subprocess)."""
    if "ok" not in _vulkan:
        r = run_python("import taichi_fluids as tf; print(tf.init('vulkan'))")
        _vulkan["ok"] = r.returncode == 0 and r.stdout.strip().endswith("vulkan")
    return _vulkan["ok"]


def exact(amounts):
    """Each fluid's exactly conserved integer of ``sim.amounts()``."""
    return {k: a.exact for k, a in amounts.items()}


@contextlib.contextmanager
def declared_fields():
    """A counter of the Taichi fields declared while the block runs."""
    count = Counter()

    def counting(kind, original):
        def declare(*args, **kwargs):
            count[kind] += 1
            return original(*args, **kwargs)

        return declare

    with (
        mock.patch.object(ti, "field", counting("field", ti.field)),
        mock.patch.object(ti.Vector, "field", counting("vector", ti.Vector.field)),
        mock.patch.object(ti.Matrix, "field", counting("matrix", ti.Matrix.field)),
    ):
        yield count
