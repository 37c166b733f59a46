"""Pull-streaming with boundaries: which post-collision population arrives where.

f_i(x, t+1) = f*_i(x - c_i, t) inside the fluid, with at the domain sides
- periodic: the source wraps around;
- no-slip wall, and any solid obstacle cell: half-way bounce-back,
  f_i(x, t+1) = f*_opp(i)(x, t) (Ladd 1994; the wall sits half a cell out);
- free-slip wall: specular reflection, f_i(x, t+1) = f*_m(i)(x - c_i + c_i,d e_d, t)
  with m(i) the direction mirrored in the wall's axis d.
Everything about the sides is resolved at compile time (``ti.static``).
"""

from itertools import combinations

import taichi as ti

from ..scene import BOUNDARY_KINDS as KINDS

PERIODIC, WALL = KINDS.index("periodic"), KINDS.index("wall")


@ti.data_oriented
class Boundaries:
    def __init__(self, lat, sides, shape, solid=None):
        self.lat = lat
        self.sides = sides  # per axis: (kind at the low side, kind at the high side)
        self.shape = tuple(shape)
        self.solid = solid  # u8 field, 1 in obstacle cells; None without obstacles
        self.has_solid = solid is not None

    def _inflow_kind(self, i, d):
        """Kind of the side that direction i's source crosses on axis d."""
        c = self.lat.c[i][d]
        return self.sides[d][0] if c > 0 else self.sides[d][1]

    def _reflections(self, i):
        """(bit mask of reflected axes, mirrored direction) for every free-slip combination."""
        axes = [
            d for d in range(self.lat.dim) if self.lat.c[i][d] != 0 and self._inflow_kind(i, d) == "free_slip"
        ]
        out = []
        for k in range(1, len(axes) + 1):
            for subset in combinations(axes, k):
                j = i
                for d in subset:
                    j = self.lat.mirror[d][j]
                out.append((sum(1 << d for d in subset), j))
        return out

    @ti.func
    def pull(self, src: ti.template(), x, i: ti.template()):
        n = ti.static(self.shape)
        s = x - ti.Vector(self.lat.c[i])
        bounce = False
        flip = 0
        for d in ti.static(range(self.lat.dim)):
            if ti.static(self.lat.c[i][d] != 0):
                out = s[d] < 0 if ti.static(self.lat.c[i][d] > 0) else s[d] >= n[d]
                kind = ti.static(KINDS.index(self._inflow_kind(i, d)))
                if out:
                    if ti.static(kind == PERIODIC):
                        s[d] += n[d] if ti.static(self.lat.c[i][d] > 0) else -n[d]
                    elif ti.static(kind == WALL):
                        bounce = True
                    else:
                        s[d] = x[d]
                        flip |= 1 << d
        if ti.static(self.has_solid):
            if not bounce:
                bounce = self.solid[s] != 0
        value = ti.cast(0, src.dtype)
        if bounce:
            value = src[self.lat.opp[i], x]
        elif flip == 0:
            value = src[i, s]
        else:
            for mask, j in ti.static(self._reflections(i)):
                if flip == mask:
                    value = src[j, s]
        return value

    @ti.func
    def neighbour(self, phi: ti.template(), x, i: ti.template()):
        """φ at x + c_i wrapped across periodic sides, and whether that is a fluid
        cell; beyond a wall or in a solid, the cell's own value (zero normal gradient)."""
        n = ti.static(self.shape)
        s = x + ti.Vector(self.lat.c[i])
        inside = True
        for d in ti.static(range(self.lat.dim)):
            if ti.static(self.lat.c[i][d] != 0):
                out = s[d] >= n[d] if ti.static(self.lat.c[i][d] > 0) else s[d] < 0
                if out:
                    if ti.static(self.sides[d][1 if self.lat.c[i][d] > 0 else 0] == "periodic"):
                        s[d] -= n[d] if ti.static(self.lat.c[i][d] > 0) else -n[d]
                    else:
                        inside = False
        if ti.static(self.has_solid):
            if inside:
                inside = self.solid[s] == 0
        value = phi[x]
        if inside:
            value = phi[s]
        return value, inside


@ti.data_oriented
class Neighbours:
    """``field`` seen through ``boundaries.neighbour``: the ``near(x, i)`` the stencils
    of ``phasefield`` read."""

    def __init__(self, field, boundaries):
        self.field = field
        self.boundaries = boundaries

    @ti.func
    def near(self, x, i: ti.template()):
        value, inside = self.boundaries.neighbour(self.field, x, i)
        return value
