"""What a scene needs: the frozen plan that the solvers specialise on.

``plan(scene)`` lists the terms a scene asks for, so the solvers compile only
those (``ti.static`` branches) and allocate only the fields they use; the plan
prints itself as "modelling: ...; skipped: ...".
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class Plan:
    dim: int
    n_fluids: int
    gravity: bool
    obstacles: bool
    initial_velocity: bool
    sides: tuple          # ((kind of x-, kind of x+), (y-, y+), ...)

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
        used = [k for k, v in terms.items() if v]
        skipped = [k for k, v in terms.items() if not v]
        head = f"{method} " if method else ""
        return f"{head}modelling: {', '.join(used)}; skipped: {', '.join(skipped) or 'nothing'}"


def plan(scene):
    sides = tuple((scene.boundary[a + "-"], scene.boundary[a + "+"]) for a in "xyz"[:scene.dim])
    return Plan(dim=scene.dim, n_fluids=len(scene.fluids),
                gravity=any(g != 0 for g in scene.gravity),
                obstacles=bool(scene.obstacles),
                initial_velocity=scene.velocity is not None,
                sides=sides)
