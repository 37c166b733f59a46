"""Uniform-grid neighbour search rebuilt each step by a counting sort, and a
neighbour list that the step's passes share.

Cells at least the support radius h wide, so a particle's neighbours lie in the
3^dim cells around its own. Each rebuild counts particles per cell (integer
atomics), turns the counts into cell starts with a blocked exclusive prefix sum
(portable: no backend scan primitive), scatters particle indices into cell order
and sorts each cell's few indices, so the order (and every sum over neighbours)
is the same from run to run. Then one scan of the 3^dim cells lists each
particle's neighbours within h, in that order, up to ``listed`` of them; every
pass of the step reads the list instead of scanning again (in 3D the cells hold
about nine candidates for each neighbour). A particle with more neighbours than
the list holds is scanned again in each pass, in the same order, so the sums do
not depend on the list's length. Periodic axes wrap cells and distances
(minimum image); they need at least three cells.
"""

import math

import taichi as ti

from .. import runtime

BLOCK = 256
LIGHT_S = 10e-9  # one core's time per particle or cell of a sort loop
PAIRS_S = {2: 0.3e-6, 3: 1e-6}  # and per particle of a neighbour pass, in 2D and 3D


@ti.data_oriented
class NeighbourGrid:
    """``lo``, ``hi``: the box the particles stay in; ``periodic``: per axis;
    ``capacity``: particles; ``listed``: neighbours listed per particle."""

    def __init__(self, lo, hi, h, periodic, capacity, listed):
        self.dim = len(lo)
        self.h = float(h)
        self.lo = tuple(float(a) for a in lo)
        self.span = tuple(float(b - a) for a, b in zip(lo, hi))
        self.periodic = tuple(bool(p) for p in periodic)
        shape = []
        for d in range(self.dim):
            n = max(1, int(math.floor(self.span[d] / self.h)))
            if self.periodic[d] and n < 3:
                raise ValueError(
                    f"a periodic axis {self.span[d]:.3g} m long holds fewer than three "
                    f"kernel supports ({self.h:.3g} m): enlarge it or use a finer spacing"
                )
            shape.append(n)
        self.shape = tuple(shape)
        self.cell_size = tuple(s / n for s, n in zip(self.span, self.shape))
        self.strides = tuple(int(math.prod(self.shape[d + 1 :])) for d in range(self.dim))
        self.n_cells = int(math.prod(self.shape))
        self.n_blocks = -(-self.n_cells // BLOCK)
        self.count = ti.field(ti.i32, self.n_cells)
        self.start = ti.field(ti.i32, self.n_cells)
        self.cursor = ti.field(ti.i32, self.n_cells)
        self.block_total = ti.field(ti.i32, self.n_blocks)
        self.cell = ti.field(ti.i32, capacity)
        self.order = ti.field(ti.i32, capacity)
        self.listed = int(listed)
        self.neighbours = ti.field(ti.i32, (capacity, self.listed))
        self.n_neighbours = ti.field(ti.i32, capacity)
        self.listing = Listing(self)
        # whether the light loops (sort, integration) and the neighbour passes of a
        # run this small are faster serial (``runtime.serial``)
        self.serial_light = runtime.serial(max(capacity, self.n_cells), LIGHT_S)
        self.serial_pairs = runtime.serial(capacity, PAIRS_S[self.dim])

    # ------------------------------------------------------------ rebuild
    def build(self, x, n):
        """Sort the first ``n`` positions of the vector field ``x`` into cells."""
        self._build_kernel(x, n)

    @ti.kernel
    def _build_kernel(self, x: ti.template(), n: ti.i32):
        self.rebuild(x, n)

    @ti.func
    def rebuild(self, x: ti.template(), n):
        """``build`` inside a caller's kernel: its loops run one after another; the
        neighbour list of the first ``n`` particles last."""
        ti.loop_config(serialize=self.serial_light)
        for c in range(self.n_cells):
            self.count[c] = 0
            self.cursor[c] = 0
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            c = self.flat(self.cell_index(x[i]))
            self.cell[i] = c
            ti.atomic_add(self.count[c], 1)
        ti.loop_config(serialize=self.serial_light)
        for b in range(self.n_blocks):
            s = 0
            for k in range(b * BLOCK, ti.min((b + 1) * BLOCK, self.n_cells)):
                self.start[k] = s
                s += self.count[k]
            self.block_total[b] = s
        ti.loop_config(serialize=True)
        for _ in range(1):
            s = 0
            for k in range(self.n_blocks):
                t = self.block_total[k]
                self.block_total[k] = s
                s += t
        ti.loop_config(serialize=self.serial_light)
        for k in range(self.n_cells):
            self.start[k] += self.block_total[k // BLOCK]
        ti.loop_config(serialize=self.serial_light)
        for i in range(n):
            c = self.cell[i]
            self.order[self.start[c] + ti.atomic_add(self.cursor[c], 1)] = i
        ti.loop_config(serialize=self.serial_light)
        for c in range(self.n_cells):
            a, b = self.start[c], self.start[c] + self.count[c]
            for k in range(a + 1, b):
                v = self.order[k]
                m = k - 1
                while m >= a and self.order[m] > v:
                    self.order[m + 1] = self.order[m]
                    m -= 1
                self.order[m + 1] = v
        ti.loop_config(serialize=self.serial_pairs)
        for i in range(n):
            self.n_neighbours[i] = self.listed + 1  # gather scans the cells ...
            m = 0
            self.gather(x, i, self.listing, m)  # ... and the listing term writes the list
            self.n_neighbours[i] = m

    @ti.func
    def cell_index(self, p):
        """The (clamped) cell coordinates of position p."""
        idx = ti.Vector([0] * self.dim)
        for d in ti.static(range(self.dim)):
            k = ti.cast(ti.floor((p[d] - self.lo[d]) / self.cell_size[d]), ti.i32)
            idx[d] = ti.min(ti.max(k, 0), self.shape[d] - 1)
        return idx

    @ti.func
    def flat(self, idx):
        c = 0
        for d in ti.static(range(self.dim)):
            c += idx[d] * self.strides[d]
        return c

    # ------------------------------------------------------------- queries
    @ti.func
    def neighbour_cell(self, base, offset):
        """Flat index of cell base + offset (wrapped on periodic axes), or -1 outside."""
        idx = base + offset
        inside = True
        for d in ti.static(range(self.dim)):
            if ti.static(self.periodic[d]):
                idx[d] = (idx[d] + self.shape[d]) % self.shape[d]
            elif idx[d] < 0 or idx[d] >= self.shape[d]:
                inside = False
        out = -1
        if inside:
            out = self.flat(idx)
        return out

    @ti.func
    def cell_range(self, base, k):
        """The slice [a, b) of ``order`` holding the k-th of the 3^dim cells around
        cell ``base`` (empty outside); k is a run-time index, so neighbour loops stay
        small when compiled."""
        offset = ti.Vector([0] * self.dim)
        rest = k
        for d in ti.static(range(self.dim)):
            offset[d] = rest % 3 - 1
            rest //= 3
        c = self.neighbour_cell(base, offset)
        a, b = 0, 0
        if c >= 0:
            a, b = self.start[c], self.start[c] + self.count[c]
        return a, b

    @ti.func
    def separation(self, a, b):
        """a - b, by the minimum image on periodic axes."""
        r = a - b
        for d in ti.static(range(self.dim)):
            if ti.static(self.periodic[d]):
                if r[d] > 0.5 * self.span[d]:
                    r[d] -= self.span[d]
                elif r[d] < -0.5 * self.span[d]:
                    r[d] += self.span[d]
        return r

    @ti.func
    def gather(self, x: ti.template(), i, terms: ti.template(), acc: ti.template()):
        """terms.pair(i, j, x_ij, r_ij, acc) for every particle j within h of particle i
        (i itself included), x_ij = x_i - x_j by the minimum image: the one neighbour
        loop, whose pair terms add into ``acc`` (a local, passed by reference). It
        reads i's neighbour list, or scans the cells again where the list is full."""
        h2 = self.h * self.h
        listed = self.n_neighbours[i] <= self.listed
        base = self.cell_index(x[i])
        for o in range(1 if listed else self.n_offsets):
            lo, hi = 0, self.n_neighbours[i]
            if not listed:
                lo, hi = self.cell_range(base, o)
            for n in range(lo, hi):
                j = 0
                if listed:
                    j = self.neighbours[i, n]
                else:
                    j = self.order[n]
                d = self.separation(x[i], x[j])
                if listed or d.norm_sqr() < h2:
                    terms.pair(i, j, d, d.norm(), acc)

    @property
    def n_offsets(self):
        """3^dim: the cells of a neighbourhood, for ``cell_range``."""
        return 3**self.dim


@ti.data_oriented
class Listing:
    """The pair term that writes a neighbour list: j into slot m of i's list while
    the list has room, and m counts every neighbour."""

    def __init__(self, grid):
        self.grid = grid

    @ti.func
    def pair(self, i, j, x, r, m: ti.template()):
        if m < self.grid.listed:
            self.grid.neighbours[i, m] = j
        m += 1
