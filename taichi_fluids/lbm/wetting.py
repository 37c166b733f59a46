"""Wetting walls and obstacles: the contact angle as a boundary condition on the
phase field's gradient (the ghost-node form n·∇c = -(4/W) cos θ c(1 - c),
docs/references.md §1), for two fluids and, through Young's law, for three or more.
"""

import numpy as np
import taichi as ti

from ..errors import SceneError


def wall_cosines(plan, groups):
    """cos θ_AB of every pair of phases on the solids (θ_AB measured in A against B).

    Two fluids: θ of the first fluid (``Scene.contact_angle``). Three or more: the
    angles are measured against the fill, so each phase A has the wall energy
    γ_A = -σ_(A,fill) cos θ_A (γ_fill = 0) and Young's law gives every other pair,
    cos θ_AB = (γ_B - γ_A)/σ_AB; refused where that has no angle (|cos| > 1).
    """
    names = plan.names
    if plan.n_fluids == 2:
        c = np.cos(np.radians(plan.contact_angle[0]))
        return ((0.0, c), (-c, 0.0))
    fill = next(a for a, g in enumerate(groups) if plan.fill in g)
    gamma = []
    for a, g in enumerate(groups):
        angles = {plan.contact_angle[k] for k in g}
        if len(angles) > 1:
            raise SceneError(
                f"the mixing fluids {[names[k] for k in g]} have different contact "
                "angles; give them one angle"
            )
        theta = angles.pop()
        if a == fill:
            if theta != 90.0:
                raise SceneError(
                    f"with three or more fluids the contact angles are measured "
                    f"against the fill {names[plan.fill]!r}; leave out "
                    f"{[names[k] for k in g]}"
                )
            gamma.append(0.0)
        else:
            gamma.append(-plan.sigma[g[0]][plan.fill] * np.cos(np.radians(theta)))
    out = [[0.0] * len(groups) for _ in groups]
    for a, ga in enumerate(groups):
        for b, gb in enumerate(groups):
            if a != b:
                cos = (gamma[b] - gamma[a]) / plan.sigma[ga[0]][gb[0]]
                if abs(cos) > 1:
                    raise SceneError(
                        f"the contact angles give {names[ga[0]]!r} against {names[gb[0]]!r} "
                        f"cos θ = {cos:.3g} by Young's law: no equilibrium angle (one would "
                        "spread over the wall); bring the angles closer to 90 degrees"
                    )
                out[a][b] = float(cos)
    return tuple(tuple(row) for row in out)


@ti.func
def wetting_ghosts(v, phases, n: ti.template(), e_dot_n, cosines: ti.template(), width):
    """The first ``n`` variables (the evolved phases, of fractions ``phases``) beyond a
    wall from n·∇c_A = -(4/W) Σ_B cos θ_AB c_A c_B (n into the fluid), which is the
    two-fluid -(4/W) cos θ c(1-c) at each pair's interface: c_A(x + e) ≈ c_A + (e·n)(n·∇c_A)."""
    out = v
    for a in ti.static(range(n)):
        s = v[a] * 0
        for b in ti.static(range(len(cosines))):
            if ti.static(cosines[a][b] != 0):
                s += cosines[a][b] * phases[b]
        out[a] = v[a] - e_dot_n * (4 / width) * v[a] * s
    return out
