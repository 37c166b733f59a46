"""Wetting walls and obstacles: the contact angle as a boundary condition on the
phase field's gradient (the ghost-node form n·∇c = -(4/W) cos θ c(1 - c),
docs/references.md §1), for two fluids and, through Young's law, for three or more.
"""

import numpy as np
import taichi as ti

from ..physics import wall_cosine, wall_energies


def wall_cosines(plan, groups):
    """cos θ_AB of every pair of phases on the solids (θ_AB measured in A against B).

    Two fluids: θ of the first fluid (``Scene.contact_angle``). Three or more: from
    the wall energies γ_A (``physics.wall_energies``: angles against the fill) by
    Young's law, cos θ_AB = (γ_B - γ_A)/σ_AB.
    """
    if plan.n_fluids == 2:
        c = np.cos(np.radians(plan.contact_angle[0]))
        return ((0.0, c), (-c, 0.0))
    gamma = wall_energies(plan, groups)
    return tuple(
        tuple(0.0 if a == b else wall_cosine(plan, groups, gamma, a, b) for b in range(len(groups)))
        for a in range(len(groups))
    )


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
