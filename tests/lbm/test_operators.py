"""Closed-form checks of the lattice Boltzmann operators (REFERENCES §1), each run by a
one-cell or tiny-grid kernel: the even/odd split of the equilibrium, BGK and TRT
relaxation, Guo's source, pull streaming at every side kind, and the isotropic stencils.

Populations are shifted, h = f - w. The default float is f32: moments of O(1) values
are compared to 1e-6 (a few ulp times Q ≤ 19 terms; the stencils, on φ up to ~20, to
4e-6); streaming moves integer labels, which f32 holds exactly.
"""

from functools import cache

import numpy as np
import pytest
import taichi as ti

from taichi_fluids import runtime
from taichi_fluids.lbm.boundary import Boundaries, Neighbours, cells_field, row_wise
from taichi_fluids.lbm.collision import BGK, TRT, CentralMoments, equilibrium, moment_basis
from taichi_fluids.lbm.forcing import contrast_source, guo_source
from taichi_fluids.lbm.lattice import CS2, D2Q9, D3Q19
from taichi_fluids.lbm.solver import populations_field
from taichi_fluids.lbm.stencils import gradient, laplacian

TOL = 1e-6
LATTICES = pytest.mark.parametrize("lat", [D2Q9, D3Q19], ids=lambda lat: lat.name)
COLLISIONS = pytest.mark.parametrize(
    "collision", [BGK(), TRT(), TRT(magic=0.25)], ids=["BGK", "TRT-3/16", "TRT-1/4"]
)
TAUS = (0.6, 1.0, 1.8)


def moments(lat, f):
    """Σ f, Σ f c and Σ f c c."""
    c = np.array(lat.c, float)
    f = np.asarray(f, float)
    return f.sum(), f @ c, np.einsum("i,ia,ib->ab", f, c, c)


def parts(lat, f):
    """Even and odd parts of f under c → -c."""
    f_opp = np.asarray(f)[list(lat.opp)]
    return (f + f_opp) / 2, (f - f_opp) / 2


def odd_rate(collision, tau):
    """ω⁻ as the code defines it: 1/τ for BGK, 1/(½ + Λ/(τ - ½)) for TRT, 1 for the
    central moments' momentum."""
    if isinstance(collision, CentralMoments):
        return 1.0
    return 1 / tau if isinstance(collision, BGK) else 1 / (0.5 + collision.magic / (tau - 0.5))


def random_cell(lat, seed):
    """An arbitrary non-equilibrium cell, near rest."""
    return 0.02 * np.random.default_rng(seed).standard_normal(lat.q)


@cache
def _one_cell(lat, collision=None):
    """A kernel on one cell: input h and vectors a, b; output f^eq - w and Guo's source
    (u = a, F = b), contrast_source (u = a, ∇ρ = b), and, with a collision, h* after it
    with u = (Σ h c + shift·F)/ρ. The momentum's ρ is 1 + Σh unless ``rho`` is given
    (the pressure formulation's f^eq, Σf^eq = 1 + Σh apart from ρ)."""
    q, dim = lat.q, lat.dim
    h_in, h_out, eq_even, eq_odd, s_even, s_odd, contrast = (ti.field(ti.f32, shape=q) for _ in range(7))
    a, b = (ti.Vector.field(dim, ti.f32, shape=()) for _ in range(2))
    collides = collision is not None

    @ti.kernel
    def run(delta: ti.f32, tau: ti.f32, shift: ti.f32, rho_given: ti.f32):
        drho, u, force = delta, a[None], b[None]
        rho = 1 + drho
        h = ti.Vector([0.0] * q)
        if ti.static(collides):
            for i in ti.static(range(q)):
                h[i] = h_in[i]
            drho = h.sum()
            rho = ti.select(rho_given > 0, rho_given, 1 + drho)
            m = force * 0
            for i in ti.static(range(q)):
                for d in ti.static(range(dim)):
                    m[d] += lat.c[i][d] * h[i]
            u = (m + shift * force) / rho
        ee, eo = equilibrium(lat, drho, rho, u)
        se, so = guo_source(lat, u, force)
        sc = contrast_source(lat, u, force)
        for i in ti.static(range(q)):
            eq_even[i], eq_odd[i], s_even[i], s_odd[i], contrast[i] = ee[i], eo[i], se[i], so[i], sc[i]
        if ti.static(collides):
            out = collision.collide(lat, h, ee, eo, se, so, tau, rho, u)
            for i in ti.static(range(q)):
                h_out[i] = out[i]

    def call(u=None, vec=None, drho=0.0, h=None, tau=1.0, shift=0.0, rho=0.0):
        a[None] = list(u if u is not None else [0.0] * dim)
        b[None] = list(vec if vec is not None else [0.0] * dim)
        if h is not None:
            h_in.from_numpy(np.asarray(h, np.float32))
        run(drho, tau, shift, rho)
        fields = dict(eq_even=eq_even, eq_odd=eq_odd, s_even=s_even, s_odd=s_odd, contrast=contrast, h=h_out)
        out = {name: field.to_numpy().astype(float) for name, field in fields.items()}
        out["eq"] = out["eq_even"] + out["eq_odd"]
        return out

    return call


@pytest.mark.portable
@LATTICES
@pytest.mark.parametrize(
    "rho, u", [(1.0, (0.0, 0.0, 0.0)), (0.97, (0.08, -0.05, 0.03)), (1.05, (-0.1, 0.02, -0.07))]
)
def test_equilibrium_even_odd_parts(lat, rho, u):
    """f^eq - w = E + O with E_opp(i) = E_i and O_opp(i) = -O_i, where the even part holds the even
    moments, Σ E = ρ - 1 and Σ E c c = (ρ - 1) c_s² I + ρ u u (as Σ w c c = c_s² I), and the odd
    part only the momentum, Σ O c = ρ u (test_lattice checks the sums at one state)."""
    u = np.array(u[: lat.dim])
    r = _one_cell(lat)(u=u, drho=rho - 1)
    for part in ("eq_even", "eq_odd"):
        sign = 1 if part == "eq_even" else -1
        assert np.abs(r[part][list(lat.opp)] - sign * r[part]).max() < TOL
    m0, m1, m2 = moments(lat, r["eq_even"])
    assert abs(m0 - (rho - 1)) < TOL and np.abs(m1).max() < TOL
    assert np.abs(m2 - (rho - 1) * CS2 * np.eye(lat.dim) - rho * np.outer(u, u)).max() < TOL
    m0, m1, m2 = moments(lat, r["eq_odd"])
    assert abs(m0) < TOL and np.abs(m1 - rho * u).max() < TOL and np.abs(m2).max() < TOL


@pytest.mark.portable
@LATTICES
@COLLISIONS
def test_collision_relaxation(lat, collision):
    """Without a source, with f^eq at the cell's own ρ = 1 + Σh and u = Σ h c/ρ: Σh and Σ h c are
    conserved, and h* - f^eq = (1 - ω⁺) N⁺ + (1 - ω⁻) N⁻ for the even and odd parts N± of
    N = h - f^eq, with ω⁺ = 1/τ and ω⁻ = 1/(½ + Λ/(τ - ½)) for TRT, ω⁻ = ω⁺ for BGK."""
    h = random_cell(lat, seed=1)
    for tau in TAUS:
        r = _one_cell(lat, collision)(h=h, tau=tau)
        (m0, m1, _), (n0, n1, _) = moments(lat, r["h"]), moments(lat, h)
        assert abs(m0 - n0) < TOL and np.abs(m1 - n1).max() < TOL
        n_even, n_odd = parts(lat, h - r["eq"])
        expected = (1 - 1 / tau) * n_even + (1 - odd_rate(collision, tau)) * n_odd
        assert np.abs(r["h"] - r["eq"] - expected).max() < TOL, tau


def central_moments(lat, f, u):
    """Σ f_i (c_i - u)^p over the central-moment basis."""
    c = np.array(lat.c, float) - u
    return np.array([f @ np.prod(c**p, axis=1) for p in moment_basis(lat)[0]])


@pytest.mark.portable
@LATTICES
@pytest.mark.parametrize("bulk", [1.0, 0.7])
@pytest.mark.parametrize("rho", [None, 3.0], ids=["sum", "pressure"])
def test_central_moments_relax_each_order(lat, bulk, rho):
    """About the cell's u, with k^eq_p = ρ G_p + (Σf^eq - ρ) Σ w (c - u)^p (G: the
    Gaussian's central moments, c_s² on the diagonal, c_s⁴ for xxyy, 0 at odd order):
    mass and momentum kept, the off-diagonal and deviatoric second moments' departure
    from k^eq scaled by 1 - 1/τ, their trace's by 1 - bulk, every higher one's by 0; with
    ρ = Σf (one fluid) and with ρ apart from Σf = 1 + Σh (the pressure formulation)."""
    basis = moment_basis(lat)[0]
    w, c = np.array(lat.w), np.array(lat.c, float)
    h = random_cell(lat, seed=4)
    momentum_density = 1 + h.sum() if rho is None else rho
    u = h @ c / momentum_density
    gauss = np.array([np.prod([0.0 if e % 2 else CS2 ** (e // 2) for e in p]) for p in basis])
    k_eq = momentum_density * gauss + (1 + h.sum() - momentum_density) * central_moments(lat, w, u)
    order = np.array([sum(p) for p in basis])
    diagonal = np.array([sum(p) == 2 and max(p) == 2 for p in basis])
    for tau in TAUS:
        out = _one_cell(lat, CentralMoments(bulk=bulk))(h=h, tau=tau, rho=rho or 0.0)["h"]
        before, after = (central_moments(lat, f + w, u) - k_eq for f in (h, out))
        assert np.abs(after[order <= 1] - before[order <= 1]).max() < TOL
        trace = before[diagonal].mean(), after[diagonal].mean()
        assert abs(trace[1] - (1 - bulk) * trace[0]) < TOL, tau
        deviator = before[diagonal] - trace[0], after[diagonal] - trace[1]
        assert np.abs(deviator[1] - (1 - 1 / tau) * deviator[0]).max() < TOL, tau
        shear = (order == 2) & ~diagonal
        assert np.abs(after[shear] - (1 - 1 / tau) * before[shear]).max() < TOL, tau
        assert np.abs(after[order > 2]).max() < TOL, tau
        assert np.abs(before[order > 2]).max() > 1e-3  # there was something to relax


@pytest.mark.portable
@LATTICES
def test_guo_source_moments(lat):
    """S_i = w_i [(e_i - u)/c_s² + (e_i·u) e_i/c_s⁴]·F: the even part S⁺ has Σ S⁺ = 0, Σ S⁺ c = 0,
    Σ S⁺ c c = u F + F u; the odd part S⁻ has Σ S⁻ = 0, Σ S⁻ c = F, Σ S⁻ c c = 0."""
    u, force = np.array([0.07, -0.04, 0.05][: lat.dim]), np.array([0.3, 0.5, -0.2][: lat.dim])
    r = _one_cell(lat)(u=u, vec=force)
    m0, m1, m2 = moments(lat, r["s_even"])
    assert abs(m0) < TOL and np.abs(m1).max() < TOL
    assert np.abs(m2 - np.outer(u, force) - np.outer(force, u)).max() < TOL
    m0, m1, m2 = moments(lat, r["s_odd"])
    assert abs(m0) < TOL and np.abs(m1 - force).max() < TOL and np.abs(m2).max() < TOL


@pytest.mark.portable
@LATTICES
def test_contrast_source_moments(lat):
    """s_i = w_i (e_i·∇ρ)(e_i·u)/c_s²: Σ s = u·∇ρ, Σ s c = 0, Σ s c c = c_s² (u ∇ρ + ∇ρ u + u·∇ρ I),
    from the fourth-moment isotropy Σ w c_a c_b c_c c_d = c_s⁴ (δδ + δδ + δδ)."""
    u, grad_rho = np.array([0.07, -0.04, 0.05][: lat.dim]), np.array([0.3, 0.5, -0.2][: lat.dim])
    m0, m1, m2 = moments(lat, _one_cell(lat)(u=u, vec=grad_rho)["contrast"])
    ug = u @ grad_rho
    assert abs(m0 - ug) < TOL and np.abs(m1).max() < TOL
    expected = CS2 * (np.outer(u, grad_rho) + np.outer(grad_rho, u) + ug * np.eye(lat.dim))
    assert np.abs(m2 - expected).max() < TOL


@pytest.mark.portable
@LATTICES
@pytest.mark.parametrize(
    "collision",
    [BGK(), TRT(), TRT(magic=0.25), CentralMoments()],
    ids=["BGK", "TRT-3/16", "TRT-1/4", "central"],
)
def test_forced_collision_momentum(lat, collision):
    """With Guo's source, an equilibrium cell h = f^eq(ρ, u) - w relaxed at that u gains momentum
    (1 - ω⁻/2) F, i.e. (1 - 1/(2τ)) F for BGK, and keeps Σh; with u = (Σ h c + F/2)/ρ, as the solvers
    form it, any cell gains exactly F."""
    force = np.array([2e-3, -1e-3, 1.5e-3][: lat.dim])
    cell = _one_cell(lat, collision)
    for tau in TAUS:
        h_eq = cell(h=random_cell(lat, seed=2))["eq"]
        _, p_eq, _ = moments(lat, h_eq)
        m0, m1, _ = moments(lat, cell(h=h_eq, vec=force, tau=tau)["h"])
        assert abs(m0 - h_eq.sum()) < TOL
        assert np.abs(m1 - p_eq - (1 - odd_rate(collision, tau) / 2) * force).max() < TOL, tau
        h = random_cell(lat, seed=3)
        _, m1, _ = moments(lat, cell(h=h, vec=force, tau=tau, shift=0.5)["h"])
        assert np.abs(m1 - moments(lat, h)[1] - force).max() < TOL, tau


def pulled_from(lat, shape, sides, solid, x, i):
    """(c_j, cell) of the post-collision population that f_i(x) takes, and the rule that says so."""
    c = np.array(lat.c[i])
    s, cj, rule = np.array(x) - c, c.copy(), "interior"
    for d in range(lat.dim):
        if 0 <= s[d] < shape[d]:
            continue
        kind = sides[d][0 if c[d] > 0 else 1]
        if kind == "wall":
            return tuple(-c), tuple(x), "wall"
        if kind == "periodic":
            s[d] %= shape[d]
        else:
            s[d], cj[d] = x[d], -c[d]
        rule = kind if rule == "interior" else rule
    if solid[tuple(s)]:
        return tuple(-c), tuple(x), "obstacle"
    return tuple(cj), tuple(s), rule


STREAMING = [
    (D2Q9, (4, 3), (("periodic", "periodic"), ("wall", "free_slip")), ()),
    (D2Q9, (5, 4), (("free_slip", "wall"), ("free_slip", "free_slip")), ((2, 1),)),
    (
        D3Q19,
        (3, 4, 3),
        (("wall", "free_slip"), ("periodic", "periodic"), ("free_slip", "free_slip")),
        ((1, 2, 1),),
    ),
]


@pytest.mark.portable
@pytest.mark.parametrize(
    "lat, shape, sides, obstacles", STREAMING, ids=["D2Q9", "D2Q9-obstacle", "D3Q19-obstacle"]
)
def test_pull_streaming(lat, shape, sides, obstacles):
    """f_i(x) ← f*_i(x - c_i), wrapped across periodic sides; across a wall, or from an obstacle
    cell, f*_opp(i)(x) (half-way bounce-back); across a free-slip side, f*_j(s) with s = x - c_i
    but s_d = x_d and c_j = c_i with component d negated (specular reflection)."""
    cells = int(np.prod(shape))
    mask = np.zeros(shape, np.uint8)
    for cell in obstacles:
        mask[cell] = 1
    rows = row_wise(lat.dim)  # the row sweep where the backend has it: its inner cells unchecked
    solid = None
    if obstacles:
        solid = cells_field(ti.u8, shape, rows=rows)
        solid.from_numpy(mask)
    f = populations_field(ti.f32, lat.q, shape, rows)  # buffer 1 labelled, streamed into 0
    label = np.arange(lat.q * cells, dtype=np.float32).reshape((lat.q,) + shape)
    f.from_numpy(np.stack([np.zeros_like(label), label, np.zeros_like(label)]))
    boundaries = Boundaries(lat, sides, shape, solid, rows)

    @ti.func
    def cell(b, x, interior: ti.template()):
        for i in ti.static(range(lat.q)):
            f[1 - b, i, x] = boundaries.pull(f, b, x, i, interior)

    @ti.kernel
    def stream(b: ti.i32):
        boundaries.cells(cell, b)

    stream(1)
    label = f.to_numpy()[0].astype(np.int64)
    rules = set()
    for x in zip(*np.nonzero(mask == 0)):
        for i in range(lat.q):
            j, s = divmod(int(label[(i,) + x]), cells)
            c, cell, rule = pulled_from(lat, shape, sides, mask, x, i)
            assert (lat.c[j], np.unravel_index(s, shape)) == (c, cell), (x, lat.c[i], rule)
            rules.add(rule)
    named = {kind for axis in sides for kind in axis} | ({"obstacle"} if obstacles else set())
    assert rules == {"interior"} | named  # each case exercises every side kind it names


@pytest.mark.portable
@pytest.mark.parametrize("rows", ["few", "slots - 1", "1.5 slots"])
def test_the_sweep_visits_every_cell_once(rows):
    """``Boundaries.cells`` calls its body once per cell, with ``interior`` exactly where no
    side is within a cell, whether the rows are fewer than the parallel slots
    (``runtime.cpu_slots``), one fewer, or more (two rows to some slots)."""
    slots = runtime.cpu_slots()
    shape = ({"few": 7, "slots - 1": slots - 1, "1.5 slots": slots * 3 // 2 + 1}[rows], 5)
    visits = cells_field(ti.i32, shape, rows=row_wise(2))
    inner = cells_field(ti.i32, shape, rows=row_wise(2))
    boundaries = Boundaries(D2Q9, (("periodic", "periodic"),) * 2, shape, rows=row_wise(2))

    @ti.func
    def cell(unused: ti.template(), x, interior: ti.template()):
        ti.atomic_add(visits[x], 1)
        inner[x] = 1 if ti.static(interior) else 0

    @ti.kernel
    def sweep():
        boundaries.cells(cell, ())

    sweep()
    assert (visits.to_numpy() == 1).all()
    if row_wise(2):  # the cell-major sweep checks every cell
        expected = np.zeros(shape, np.int32)
        expected[1:-1, 1:-1] = 1
        assert (inner.to_numpy() == expected).all()


@pytest.mark.portable
@LATTICES
def test_stencils_on_quadratics(lat):
    """Σ w e = 0, Σ w e e = c_s² I and the vanishing odd moments make (1/c_s²) Σ w e φ(x + e) = ∇φ and
    (2/c_s²) Σ w [φ(x + e) - φ(x)] = ∇²φ exact for φ = a + b·x + x·M x: ∇φ = b + 2 M x, ∇²φ = 2 tr M
    (0 for linear φ, 4 for x² + y², 6 for x² + y² + z²)."""
    dim, n = lat.dim, 5
    shape = (n,) * dim
    grad = ti.Matrix.field(1, dim, ti.f32, shape=shape)
    lap = ti.Vector.field(1, ti.f32, shape=shape)
    rows = row_wise(dim)
    phi = cells_field(ti.f32, shape, 1, rows)
    boundaries = Boundaries(lat, (("periodic", "periodic"),) * dim, shape, rows=rows)
    near = Neighbours(phi, boundaries)

    @ti.func
    def cell(unused: ti.template(), x, interior: ti.template()):
        grad[x] = gradient(lat, near, x, interior)
        lap[x] = laplacian(lat, near, x, phi[x], interior)

    @ti.kernel
    def apply():
        boundaries.cells(cell, ())

    x = np.stack(np.meshgrid(*[np.arange(n) - n // 2] * dim, indexing="ij"), axis=-1).astype(float)
    slope = np.array([0.5, -1.25, 0.75][:dim])
    cross = np.array([[0.5, 0.25, -0.5], [0.25, -1.0, 0.125], [-0.5, 0.125, 0.75]])[:dim, :dim]
    interior = (slice(1, -1),) * dim
    for a, b, m in [(2.0, slope, 0 * cross), (0.0, 0 * slope, np.eye(dim)), (1.5, slope, cross)]:
        phi.from_numpy((a + x @ b + np.einsum("...a,ab,...b->...", x, m, x))[..., None].astype(np.float32))
        apply()
        assert np.abs(grad.to_numpy()[..., 0, :][interior] - (b + 2 * x @ m)[interior]).max() < 4 * TOL
        assert np.abs(lap.to_numpy()[..., 0][interior] - 2 * np.trace(m)).max() < 4 * TOL
