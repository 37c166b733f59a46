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

from .. import runtime
from ..scene import BOUNDARY_KINDS as KINDS

PERIODIC, WALL = KINDS.index("periodic"), KINDS.index("wall")


def row_wise(dim):
    """Whether a lattice of ``dim`` dimensions can be stored and swept row by row to
    advantage: 2D on the CPU, where that vectorises (D2Q9 BGK 512², f32: 1.9x the
    cell-major sweep on one thread). 3D on the CPU stays cell-major (LLVM does not
    vectorise the D3Q19 row: too many run-time checks of its 38 row pointers; the
    scalar row sweep ran at 0.4-0.6x); GPUs read direction-major fields one cell per
    thread."""
    return runtime.arch() == "cpu" and dim == 2


def cells_field(dtype, shape, n=None, rows=False):
    """A field over the cells (a vector of ``n`` per cell, or a scalar); with ``rows``
    each row along the last axis is a block of its own (``Boundaries.cells``)."""
    f = ti.field(dtype) if n is None else ti.Vector.field(n, dtype)
    if rows:
        d = len(shape)
        ti.root.dense(ti.axes(*range(d - 1)), tuple(shape[:-1])).dense(ti.axes(d - 1), shape[-1]).place(f)
    else:
        ti.root.dense(ti.axes(*range(len(shape))), tuple(shape)).place(f)
    return f


@ti.data_oriented
class Boundaries:
    def __init__(self, lat, sides, shape, solid=None, rows=False, serial=False):
        self.lat = lat
        self.sides = sides  # per axis: (kind at the low side, kind at the high side)
        self.shape = tuple(shape)
        self.solid = solid  # u8 field, 1 in obstacle cells; None without obstacles
        self.has_solid = solid is not None
        self.rows = rows  # fields stored and swept row by row (``cells``)
        self.serial = serial  # ``cells`` sweeps serially (a small grid: ``runtime.serial``)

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
    def cells(self, body: ti.template(), args: ti.template()):
        """Call ``body(args, x, interior)`` once for every cell x, ``interior`` True
        where no side is within one cell (no side checks needed). Where the fields
        are stored row-wise (``rows``): the rows along the last axis are spread over
        ``runtime.cpu_slots()`` parallel iterations (so that every thread gets rows), and
        a row's inner cells run as a serial loop that LLVM vectorises (their addresses
        are affine in the loop index; the row's first and last cells, peeled off, go
        through the checked path). Elsewhere: one iteration per cell."""
        n = ti.static(self.shape)
        if ti.static(not self.rows):
            ti.loop_config(serialize=self.serial)
            for x in ti.grouped(ti.ndrange(*n)):
                body(args, x, False)
        else:
            ti.static_assert(len(n) == 2, "the row sweep is 2D (row_wise)")
            ti.loop_config(serialize=self.serial)
            for s in range(ti.static(runtime.cpu_slots())):
                first, end = runtime.slot_rows(s, n[0])
                for x in range(first, end):
                    if x == 0 or x == n[0] - 1 or ti.static(n[1] < 3):
                        for y in range(n[1]):
                            body(args, ti.Vector([x, y]), False)
                    else:
                        body(args, ti.Vector([x, 0]), False)
                        for y in range(1, n[1] - 1):
                            body(args, ti.Vector([x, y]), True)
                        body(args, ti.Vector([x, n[1] - 1]), False)

    @ti.func
    def pull(self, src: ti.template(), b, x, i: ti.template(), interior: ti.template()):
        """f*_i of buffer b of ``src`` (``populations_field``) arriving at x;
        ``interior``: x is at least a cell away from every side."""
        n = ti.static(self.shape)
        s = x - ti.Vector(self.lat.c[i])
        value = ti.cast(0, src.dtype)
        if ti.static(interior):
            value = src[b, i, s]
            if ti.static(self.has_solid):
                value = ti.select(self.solid[s] != 0, src[b, self.lat.opp[i], x], value)
        else:
            # branch-free: each side test selects an index or a flag, so the step's
            # control flow stays one block per cell (Taichi's compile passes grow
            # with the blocks times the stores)
            bounce = 0
            flip = 0
            for d in ti.static(range(self.lat.dim)):
                if ti.static(self.lat.c[i][d] != 0):
                    out = s[d] < 0 if ti.static(self.lat.c[i][d] > 0) else s[d] >= n[d]
                    kind = ti.static(KINDS.index(self._inflow_kind(i, d)))
                    if ti.static(kind == PERIODIC):
                        s[d] = ti.select(
                            out, s[d] + (n[d] if ti.static(self.lat.c[i][d] > 0) else -n[d]), s[d]
                        )
                    else:
                        s[d] = ti.select(out, x[d], s[d])  # a wall's bounce reads x: any cell inside
                        if ti.static(kind == WALL):
                            bounce |= ti.select(out, 1, 0)
                        else:
                            flip |= ti.select(out, 1 << d, 0)
            if ti.static(self.has_solid):
                bounce |= ti.select(self.solid[s] != 0, 1, 0)
            value = src[b, i, s]
            for mask, j in ti.static(self._reflections(i)):
                value = ti.select(flip == mask, src[b, j, s], value)
            value = ti.select(bounce != 0, src[b, self.lat.opp[i], x], value)
        return value

    @ti.func
    def neighbour(self, phi: ti.template(), x, i: ti.template(), interior: ti.template()):
        """φ at x + c_i wrapped across periodic sides, and whether that is a fluid
        cell; beyond a wall or in a solid, the cell's own value (zero normal gradient).
        ``interior``: x is at least a cell away from every side."""
        n = ti.static(self.shape)
        s = x + ti.Vector(self.lat.c[i])
        inside = 1
        if ti.static(not interior):
            for d in ti.static(range(self.lat.dim)):
                if ti.static(self.lat.c[i][d] != 0):
                    out = s[d] >= n[d] if ti.static(self.lat.c[i][d] > 0) else s[d] < 0
                    if ti.static(self.sides[d][1 if self.lat.c[i][d] > 0 else 0] == "periodic"):
                        s[d] = ti.select(
                            out, s[d] - (n[d] if ti.static(self.lat.c[i][d] > 0) else -n[d]), s[d]
                        )
                    else:
                        inside = ti.select(out, 0, inside)
                        s[d] = ti.select(out, x[d], s[d])
        if ti.static(self.has_solid):
            inside = ti.select(self.solid[s] != 0, 0, inside)
        return ti.select(inside != 0, phi[s], phi[x]), inside != 0


@ti.data_oriented
class Neighbours:
    """``field`` seen through ``boundary.neighbour``: the ``near(x, i, interior)`` the
    stencils of ``phasefield`` read."""

    def __init__(self, field, boundaries):
        self.field = field
        self.boundaries = boundaries

    @ti.func
    def near(self, x, i: ti.template(), interior: ti.template()):
        value, inside = self.boundaries.neighbour(self.field, x, i, interior)
        return value
