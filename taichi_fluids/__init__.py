"""taichi_fluids: mixing fluids on Taichi, lattice Boltzmann and SPH from one scene.

No Taichi state is created at import; call ``init`` (or let ``simulate`` do it).
"""

from . import export, render, render3d, scenefile
from .physics import SimulationDiverged, UnstableParameters
from .runtime import VERSION as __version__
from .runtime import init
from .scene import Fluid, Immiscible, Miscible, Region, Scene
from .shapes import SDF, Box, Circle, Sphere, Wedge
from .simulation import Amount, Simulation

METHODS = ("lbm", "sph")


def simulate(scene: Scene, method: str = "lbm", **options) -> Simulation:
    """Build the solver for ``scene``: ``method='lbm'`` with ``resolution=`` cells along x
    (the single-phase solver for one fluid, the phase field for several), or
    ``method='sph'`` with a particle ``spacing=`` in metres or ``resolution=`` particles
    along x. Both answer the calls of ``simulation.Simulation``."""
    if method == "lbm":
        from .lbm.phase_solver import PhaseFieldSolver
        from .lbm.solver import LBMSolver

        return (LBMSolver if len(scene.fluids) == 1 else PhaseFieldSolver)(scene, **options)
    if method == "sph":
        from .sph.solver import SPHSolver

        return SPHSolver(scene, **options)
    raise ValueError(f"method={method!r} is not available; choose one of {METHODS}")


__all__ = [
    "init",
    "simulate",
    "export",
    "render",
    "render3d",
    "scenefile",
    "Scene",
    "Fluid",
    "Immiscible",
    "Miscible",
    "Region",
    "Box",
    "Sphere",
    "Circle",
    "Wedge",
    "SDF",
    "UnstableParameters",
    "SimulationDiverged",
    "Simulation",
    "Amount",
    "__version__",
]
