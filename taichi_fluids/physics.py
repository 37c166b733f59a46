"""What a scene needs: the frozen plan that the solvers specialise on.

``plan(scene)`` lists the terms a scene asks for, so the solvers compile only
those (``ti.static`` branches) and allocate only the fields they use; the plan
prints itself as "modelling: ...; skipped: ...".
"""
from dataclasses import dataclass

from .scene import Immiscible


@dataclass(frozen=True)
class Plan:
    dim: int
    n_fluids: int
    gravity: bool
    obstacles: bool
    initial_velocity: bool
    sides: tuple              # ((kind of x-, kind of x+), (y-, y+), ...)
    surface_tension: bool = False     # some pair is immiscible: double-well energy
    fickian: bool = False             # some miscible pair has D > 0
    density_contrast: bool = False
    viscosity_contrast: bool = False
    wetting: bool = False             # a contact angle other than 90 degrees

    @property
    def walls(self):
        return any(k != "periodic" for side in self.sides for k in side)

    def describe(self, method=""):
        terms = {
            "single-phase flow" if self.n_fluids == 1 else f"{self.n_fluids} fluids": True,
            "gravity": self.gravity,
            "obstacles": self.obstacles,
            "walls": self.walls,
            "initial velocity": self.initial_velocity,
        }
        if self.n_fluids == 1:
            terms["phase field"] = False
        else:
            terms.update({"surface tension": self.surface_tension,
                          "Fickian mixing": self.fickian,
                          "density contrast": self.density_contrast,
                          "viscosity contrast": self.viscosity_contrast,
                          "wetting": self.wetting})
        used = [k for k, v in terms.items() if v]
        skipped = [k for k, v in terms.items() if not v]
        head = f"{method} " if method else ""
        return f"{head}modelling: {', '.join(used)}; skipped: {', '.join(skipped) or 'nothing'}"


def plan(scene):
    sides = tuple((scene.boundary[a + "-"], scene.boundary[a + "+"]) for a in "xyz"[:scene.dim])
    kinds = scene.pairs.values()
    dynamic = {f.density * f.viscosity for f in scene.fluids}
    return Plan(dim=scene.dim, n_fluids=len(scene.fluids),
                gravity=any(g != 0 for g in scene.gravity),
                obstacles=bool(scene.obstacles),
                initial_velocity=scene.velocity is not None,
                sides=sides,
                surface_tension=any(isinstance(k, Immiscible) for k in kinds),
                fickian=any(getattr(k, "diffusivity", 0) > 0 for k in kinds),
                density_contrast=len({f.density for f in scene.fluids}) > 1,
                viscosity_contrast=len(dynamic) > 1 or len({f.viscosity for f in scene.fluids}) > 1,
                wetting=any(t != 90.0 for t in scene.contact_angles.values()))
