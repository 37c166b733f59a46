"""Lattice Boltzmann solver: one fused pull step (stream, moments, collide).

One kernel per step reads the Q populations arriving at each cell
(``boundary.Boundaries.pull``), forms ρ and u with Guo's half-force shift,
collides (``collision``) and writes the Q post-collision populations to the
other buffer: 2·Q·4 bytes per cell per step in f32, no atomics. Populations
are stored shifted, h_i = f_i - w_i (``collision``), in a memory
layout chosen per backend (``populations_field``).

Only what the plan needs is compiled: no gravity, no forcing term; no
obstacles, no solid mask; no free-slip side, no reflection code.
"""
import math
import time

import numpy as np
import taichi as ti

from .. import physics, render, runtime
from ..physics import SimulationDiverged
from ..analysis import kinetic_energy
from . import units as lbm_units
from .boundary import Boundaries, Neighbours
from .collision import COLLISIONS, equilibrium
from .forcing import contrast_source, guo_source
from .lattice import CS2, for_dim, scalar_for_dim
from .phasefield import (FIXED_POINT, TAU_G, ch_equilibrium, energy_for, gradient,
                         laplacian, wall_cosines, wetting_ghosts)

SPEED_LIMIT = 0.3   # lattice units: beyond this (Ma ≈ 0.5) a BGK run is about to fail


def populations_field(dtype, q, shape):
    """A field indexed [i, x, y(, z)]: cell-major on the CPU (the Q values of a cell
    share cache lines), direction-major on GPUs (neighbouring threads read
    neighbouring addresses)."""
    if runtime.arch() != "cpu":
        return ti.field(dtype, shape=(q,) + tuple(shape))
    f = ti.field(dtype)
    d = len(shape)
    ti.root.dense(ti.axes(*range(1, d + 1)), tuple(shape)).dense(ti.axes(0), q).place(f)
    return f


@ti.data_oriented
class LBMSolver:
    """Single-phase lattice Boltzmann for a ``Scene`` (D2Q9 in 2D, D3Q19 in 3D).

    ``resolution`` is the number of cells along x; ``collision`` is 'bgk' or
    'trt'; ``velocity`` (m/s) overrides the speed the time step is chosen for;
    ``dt`` (s) forces the time step; every ``check_every`` steps the state is
    checked for blow-up and kept as the last good state. Parameters that the
    unit checks refuse (``units.choose``) raise UnstableParameters before any
    field exists; ``refuse_unstable=False`` runs them anyway, for stability
    studies (``stability``), and ``describe()`` lists what was passed over.
    """

    RATE_UNIT = "MLUPS"          # of points (cells) × steps per second, in millions
    formulation = None           # the phase field's ("pressure" or "density")

    def __init__(self, scene, resolution, collision="bgk", velocity=None, dt=None,
                 check_every=200, verbose=True, refuse_unstable=True):
        self.scene = scene
        self.plan = physics.plan(scene)
        self.units = lbm_units.choose(scene, resolution, collision, velocity=velocity, dt=dt,
                                      refuse=refuse_unstable, formulation=self.formulation)
        self.lattice = lat = for_dim(scene.dim)
        self.shape = tuple(max(1, round(s / self.units.dx)) for s in scene.size)
        self.points = int(np.prod(self.shape))          # cells advanced per step
        self.collision = COLLISIONS[collision]()
        self.gravity = tuple(self.units.acceleration(g) for g in scene.gravity)
        self.check_every = int(check_every)
        runtime.require()
        real = runtime.real()
        self.dtype = np.float32 if real == ti.f32 else np.float64
        self.f = [populations_field(real, lat.q, self.shape) for _ in range(2)]
        self.solid = None
        if self.plan.obstacles:
            self.solid = ti.field(ti.u8, shape=self.shape)
            self.solid.from_numpy(self._obstacle_mask().astype(np.uint8))
        self.boundaries = Boundaries(lat, self.plan.sides, self.shape, self.solid)
        self.current = 0
        self.steps_done = 0
        self._good = None
        self._allocate()
        self._init_kernel(self.f[self.current], np.zeros(self.shape, self.dtype),
                          self._initial_velocity())
        self._initialise()
        self._keep_good()
        if verbose:
            print(f"taichi_fluids: {self.describe()}")

    # ----------------------------------------------------------------- set-up
    def _allocate(self):
        """Fields beyond the flow's populations (none for one fluid)."""

    def _initialise(self):
        """Initial state beyond the flow's populations (none for one fluid)."""

    def describe(self):
        cells = "×".join(map(str, self.shape))
        text = (f"{self.plan.describe('LBM')}\n  {self.lattice.name} {self.collision.name} on "
                f"{cells} cells ({runtime.arch()}, {runtime.precision()}); {self.units.describe()}")
        size = tuple(n * self.units.dx for n in self.shape)
        if any(abs(a - b) > 1e-6 * b for a, b in zip(size, self.scene.size)):
            text += f"\n  the lattice covers {tuple(round(s, 9) for s in size)} m (whole cells)"
        return text + physics.overridden(self.units.overridden)

    def cell_centres(self):
        axes = [(np.arange(n) + 0.5) * self.units.dx for n in self.shape]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)

    def _obstacle_mask(self):
        mask = self.scene.in_obstacle(self.cell_centres())
        if mask.all():
            raise ValueError("Scene.obstacles fill the whole domain; leave room for the fluid")
        return mask

    def _initial_velocity(self):
        u = np.zeros(self.shape + (self.scene.dim,), self.dtype)
        if self.scene.velocity is not None:
            u[:] = self.units.speed(np.asarray(self.scene.velocity(self.cell_centres())))
        if self.solid is not None:
            u[self.solid.to_numpy() != 0] = 0
        return u

    @ti.kernel
    def _init_kernel(self, dst: ti.template(), drho: ti.types.ndarray(),
                     u: ti.types.ndarray()):
        for x in ti.grouped(ti.ndrange(*self.shape)):
            v = ti.Vector([u[x, d] for d in ti.static(range(self.lattice.dim))])
            if ti.static(self.plan.gravity):
                v -= ti.Vector(self.gravity) / 2   # so that (Σ f c + F/2)/ρ = u at t = 0
            even, odd = equilibrium(self.lattice, drho[x], 1 + drho[x], v)
            for i in ti.static(range(self.lattice.q)):
                dst[i, x] = even[i] + odd[i]

    # ------------------------------------------------------------------ step
    @ti.func
    def _pull(self, src: ti.template(), x):
        """Populations arriving at cell x, their sum Σh and first moment Σ h c."""
        h = ti.Vector([self.boundaries.pull(src, x, i) for i in ti.static(range(self.lattice.q))])
        j = ti.Vector([0.0] * self.lattice.dim)
        for i in ti.static(range(self.lattice.q)):
            for d in ti.static(range(self.lattice.dim)):
                if ti.static(self.lattice.c[i][d] != 0):
                    j[d] += self.lattice.c[i][d] * h[i]
        return h, h.sum(), j

    @ti.func
    def _arrive(self, src: ti.template(), x):
        """Populations arriving at cell x, with ρ - 1, ρ, u (Guo: u = (Σ f c + F/2)/ρ)
        and the body force density F."""
        h, drho, j = self._pull(src, x)
        rho = 1 + drho
        force = ti.Vector([0.0] * self.lattice.dim)
        if ti.static(self.plan.gravity):
            force = rho * ti.Vector(self.gravity)
        return h, drho, rho, (j + force / 2) / rho, force

    @ti.func
    def _is_fluid(self, x):
        fluid = True
        if ti.static(self.plan.obstacles):
            fluid = self.solid[x] == 0
        return fluid

    @ti.kernel
    def _step_kernel(self, src: ti.template(), dst: ti.template()):
        for x in ti.grouped(ti.ndrange(*self.shape)):
            if self._is_fluid(x):
                h, drho, rho, u, force = self._arrive(src, x)
                s_even = ti.Vector([0.0] * self.lattice.q)
                s_odd = ti.Vector([0.0] * self.lattice.q)
                if ti.static(self.plan.gravity):
                    s_even, s_odd = guo_source(self.lattice, u, force)
                eq_even, eq_odd = equilibrium(self.lattice, drho, rho, u)
                h = self.collision.collide(self.lattice, h, eq_even, eq_odd, s_even, s_odd,
                                           ti.static(self.units.tau))
                for i in ti.static(range(self.lattice.q)):
                    dst[i, x] = h[i]

    def _step_once(self):
        self._step_kernel(self.f[self.current], self.f[1 - self.current])

    def step(self, n=1):
        """Advance ``n`` time steps, checking for blow-up every ``check_every`` steps."""
        for _ in range(int(n)):
            self._step_once()
            self.current = 1 - self.current
            self.steps_done += 1
            if self.check_every and self.steps_done % self.check_every == 0:
                self._check()
        return self

    def advance(self, t):
        """Advance ``t`` simulated seconds (rounded to whole steps)."""
        return self.step(self.units.steps(t))

    def chunks(self, steps, count):
        """Advance ``steps`` steps in ``count`` near-equal chunks, yielding after each the
        steps done so far and the seconds spent stepping (device synchronised)."""
        size = max(1, -(-int(steps) // max(1, int(count))))
        done, seconds = 0, 0.0
        while done < steps:
            n = min(size, steps - done)
            ti.sync()
            t0 = time.perf_counter()
            self.step(n)
            ti.sync()
            seconds += time.perf_counter() - t0
            done += n
            yield done, seconds

    @property
    def time(self):
        return self.steps_done * self.units.dt

    # ------------------------------------------------------------ read-out
    @ti.kernel
    def _moments_kernel(self, src: ti.template(), rho: ti.types.ndarray(),
                        u: ti.types.ndarray()):
        for x in ti.grouped(ti.ndrange(*self.shape)):
            r, v = 1.0, ti.Vector([0.0] * self.lattice.dim)
            if self._is_fluid(x):
                h, drho, r, v, force = self._arrive(src, x)
            rho[x] = r
            for d in ti.static(range(self.lattice.dim)):
                u[x, d] = v[d]

    def solid_mask(self):
        return (self.solid.to_numpy() != 0) if self.solid is not None else np.zeros(self.shape, bool)

    def lattice_fields(self):
        """ρ, u and p in lattice units at the current time (from the populations about
        to collide), and the solid mask, as numpy arrays; solid cells read ρ = 1, u = 0."""
        rho = np.zeros(self.shape, self.dtype)
        u = np.zeros(self.shape + (self.lattice.dim,), self.dtype)
        self._moments_kernel(self.f[self.current], rho, u)
        return {"rho": rho, "u": u, "p": CS2 * (rho - 1), "solid": self.solid_mask()}

    def fields(self):
        """Density (kg/m³), velocity (m/s), pressure (Pa, relative to the fill's rest
        state) and the solid mask, as numpy arrays indexed [x, y(, z)]."""
        return self._si(self.lattice_fields())

    def _si(self, f):
        un = self.units
        return {"density": f["rho"] * un.rho0,
                "velocity": f["u"] * un.dx / un.dt,
                "pressure": f["p"] * un.rho0 * (un.dx / un.dt) ** 2,
                "solid": f["solid"]}

    def snapshot(self, path, quantity="speed", cmap="viridis", backend="auto", **options):
        """PNG of a quantity ('speed', 'density', 'pressure', 'ux', ...) with obstacles in
        grey; the z mid-plane in 3D. Returns the writer used ('ggui' or 'builtin')."""
        f = self.fields()
        return render.snapshot(render.quantity(f, quantity), path, cmap=cmap, mask=f["solid"],
                               backend=backend, **options)

    def populations(self):
        """The stored shifted populations h = f - w, shape (Q, *cells)."""
        return self.f[self.current].to_numpy()

    def mass(self):
        """Total lattice mass Σ_fluid Σ_i f_i, summed in f64."""
        h = self.populations().astype(np.float64)
        fluid = np.ones(self.shape, bool) if self.solid is None else self.solid.to_numpy() == 0
        return float(fluid.sum() + h[:, fluid].sum())

    def diagnostics(self):
        f = self.lattice_fields()
        speed = np.sqrt((f["u"].astype(np.float64) ** 2).sum(-1))
        return {"step": self.steps_done, "time": self.time, "mass": self.mass(),
                "max_speed_lattice": float(speed.max()),
                "max_mach": float(speed.max() / math.sqrt(CS2)),
                "kinetic_energy": kinetic_energy(f["rho"], f["u"], ~f["solid"])}

    # ------------------------------------------------------- blow-up guard
    def _state_fields(self):
        """The fields that hold the state between steps, current buffer first."""
        return [self.f]

    def state(self):
        """What later steps read from earlier ones, as numpy arrays and numbers:
        ``restore`` sets it back (a checkpoint is this state, saved)."""
        return {"steps_done": self.steps_done, "current": self.current,
                **{f"field{k}": b[self.current].to_numpy() for k, b in enumerate(self._state_fields())}}

    def restore(self, state):
        """Set the solver to a ``state()``, taken from a solver of the same scene and lattice."""
        fields = self._state_fields()
        if len([k for k in state if k.startswith("field")]) != len(fields) or any(
                state[f"field{k}"].shape != b[0].shape for k, b in enumerate(fields)):
            raise ValueError("this state is of another scene or lattice: restore it into a solver "
                             "built with the same scene file and resolution")
        self.current, self.steps_done = int(state["current"]), int(state["steps_done"])
        for k, buffers in enumerate(fields):
            buffers[self.current].from_numpy(state[f"field{k}"])

    def _keep_good(self):
        self._good = self.state()

    def _check(self):
        f = self.lattice_fields()
        speed = np.sqrt((f["u"].astype(np.float64) ** 2).sum(-1))
        bad = ~np.isfinite(f["rho"]) | ~np.isfinite(speed) | (speed > SPEED_LIMIT)
        if not bad.any():
            self._keep_good()
            return
        cell = tuple(int(k) for k in np.argwhere(bad)[0])
        where = tuple(round((k + 0.5) * self.units.dx, 6) for k in cell)
        what = "non-finite" if not np.isfinite(speed[cell]) else f"speed {speed[cell]:.3f} (lattice)"
        step = self._good["steps_done"]
        self.restore(self._good)
        raise SimulationDiverged(
            f"the run diverged by step {step + self.check_every} (t = {(step + self.check_every) * self.units.dt:.4g} s): "
            f"{what} at cell {cell}, x = {where} m; state of step {step} restored. "
            f"τ = {self.units.tau:.4f}, Ma planned {self.units.mach:.3f}: the flow is faster than "
            "planned; pass a larger velocity= (smaller time step), raise the resolution, or use collision='trt'")


@ti.data_oriented
class PhaseFieldSolver(LBMSolver):
    """N ≥ 2 fluids: the Cahn-Hilliard phase field (``phasefield``) coupled to a
    pressure-based flow lattice that holds density ratios to 1000.

    The flow populations sum to p/c_s² (stored as h = f - w, Σh = p/c_s² - 1),
    and the density of the mixture, ρ(c), enters only the momentum part of the
    equilibrium, f_i^eq = w_i [p/c_s² + ρ(c)(e·u/c_s² + (e·u)²/(2c_s⁴) - u²/(2c_s²))],
    and u = (Σ f e + F/2)/ρ(c) with Guo forcing. F = F_s (capillary) + ρ(c)g.
    A total Σf = ρ (``formulation='density'``, below) needs τ - ½ ≥ 0.1 with any
    contrast and blows up above ratio 100 (``units.RATIO_TAU``).
    Where ρ(c) varies, the moments of f^eq carry u·∇ρ terms the flow must not
    see: ∂_t(p/c_s²) gets -u·∇ρ from ∇·(ρu), and the viscous stress
    ν[∇(ρu) + ∇(ρu)ᵀ] gets ν(u∇ρ + ∇ρu + u·∇ρ I). The even source
    S_i = w_i (e_i·∇ρ)(e_i·u)/c_s² (``forcing.contrast_source``; the leading part
    of Lee & Lin's (2005) (e_i - u)·∇ρ (Γ_i - w_i)) has exactly those moments,
    u·∇ρ and c_s²(u∇ρ + ∇ρu + u·∇ρ I), and removes both; half of its zeroth
    moment enters the equilibrium's p, as Guo's half force enters u. Without it
    a falling drop at ratio 1000 builds a pressure dipole that grows with its
    speed (±0.1 lattice after 2000 steps; ±10⁻³ with it).
    Density is linear in the concentrations and the kinematic viscosity their
    harmonic mean, τ = ν(c)/c_s² + ½ per cell: exact stress continuity in layered
    shear of equal densities, and never below the least viscous fluid's τ. (A
    harmonic dynamic viscosity over the linear ρ drives ν(c) on the light side of
    a water-air interface to a fraction of either fluid's: τ → ½ there.)

    The first N-1 fluids' concentrations are evolved (one fixed-point D2Q5/D3Q7
    lattice each), the last is 1 - Σc. Two fluids use ``FreeEnergy`` (immiscible
    or miscible, wetting), three or more ``ConsistentEnergy`` (immiscible).
    ``formulation='density'`` is the simple one, kept as a measured baseline:
    the populations carry the mixture's mass, Σf = ρ, with the textbook
    equilibrium and u = (Σ f e + F/2)/ρ; the force c_s²∇ρ(c) takes the jump
    c_s²Δρ out of the lattice pressure, p = c_s²(ρ - ρ(c)). ρ follows the flow
    and ρ(c) the concentration, and what parts them (the Cahn-Hilliard flux moves
    c, not mass) is pressure: it holds small ratios and blows up at large ones
    (``units.RATIO_TAU``).
    TRT is the default collision here: BGK lets the spurious currents of a static
    drop at density ratio 1000 grow. ``interface_width`` W is in cells;
    ``mobility`` (default: half the explicit step's stability limit) and
    ``kappa`` (the gradient energy of a miscible pair) in lattice units.
    """

    FORMULATIONS = ("pressure", "density")

    def __init__(self, scene, resolution, interface_width=4.0, mobility=None, kappa=None,
                 formulation="pressure", **options):
        if not interface_width >= 2:
            raise ValueError(f"interface_width={interface_width} cells is too thin to resolve; "
                             "use 3 to 5 cells")
        if formulation not in self.FORMULATIONS:
            raise ValueError(f"formulation={formulation!r} is unknown; choose one of {self.FORMULATIONS}")
        self.formulation = formulation
        self.density_based = formulation == "density"
        self.interface_width = float(interface_width)
        self._mobility = mobility
        self._kappa = kappa
        options.setdefault("collision", "trt")
        super().__init__(scene, resolution, **options)

    def _allocate(self):
        scene, un = self.scene, self.units
        names = [f.name for f in scene.fluids]
        self.n_evolved = k = len(names) - 1
        self.scalar = scalar_for_dim(scene.dim)
        self.energy = energy_for(scene, un, self.interface_width, self.lattice, self.scalar,
                                 self._mobility, self._kappa)
        self.gamma = tuple(m / (self.scalar.cs2 * (TAU_G - 0.5)) for m in self.energy.mobilities)
        self.rho_k = tuple(f.density / un.rho0 for f in scene.fluids)
        self.nu_k = tuple(un.viscosity(f.viscosity) for f in scene.fluids)
        self.g = [[populations_field(ti.i32, self.scalar.q, self.shape) for _ in range(2)]
                  for _ in range(k)]
        self.c = ti.Vector.field(k, runtime.real(), shape=self.shape)
        self.mu = ti.Vector.field(self.energy.n_potentials, runtime.real(), shape=self.shape)
        self.drifting = any(self.energy.drifts)
        if self.drifting:
            self.mu_near = Neighbours(self.mu, self.boundaries)
        self.face_fluxes = any(self.energy.fickian)
        if self.face_fluxes:
            self.y = ti.Vector.field(k, runtime.real(), shape=self.shape)
            self.share = ti.Vector.field(k, runtime.real(), shape=self.shape)
        self.scalar_boundaries = Boundaries(self.scalar, self.plan.sides, self.shape, self.solid)
        if self.plan.wetting:
            self.cosines = wall_cosines(scene, self.energy.phase_groups)
            self.wetted = len(self.energy.phase_groups) - 1     # evolved phase variables
            self.wall_normal = ti.Vector.field(scene.dim, runtime.real(), shape=self.shape)
            self.wall_normal.from_numpy(self._wall_normals().astype(self.dtype))

    def _wall_normals(self):
        """Unit normals pointing from the nearest solid (obstacle or wall) into the fluid,
        from the gradient of the distance to it."""
        p = self.cell_centres()
        distance = np.full(self.shape, np.inf)
        for o in self.scene.obstacles:
            distance = np.minimum(distance, o.sdf(p))
        for d in range(self.scene.dim):
            if not self.scene.periodic(d):
                distance = np.minimum(distance, np.minimum(p[..., d], self.scene.size[d] - p[..., d]))
        grad = np.stack(np.gradient(distance, self.units.dx), axis=-1)
        norm = np.linalg.norm(grad, axis=-1, keepdims=True)
        return np.where(norm > 0, grad / np.maximum(norm, 1e-30), 0.0)

    @ti.func
    def near(self, x, i: ti.template()):
        """The evolved c at x + e_i for the stencils: across a solid, the wetting ghost."""
        v, inside = self.boundaries.neighbour(self.c, x, i)
        if ti.static(self.plan.wetting):
            if not inside:
                e_dot_n = ti.Vector(self.lattice.c[i]).cast(self.c.dtype).dot(self.wall_normal[x])
                v = wetting_ghosts(self.c[x], self.energy.phases_of(self.c[x]),
                                   self.wetted, e_dot_n, self.cosines,
                                   self.interface_width)
        return v

    def _initialise(self):
        self._load_concentration(self._initial_concentration(), self._initial_velocity())

    def _load_concentration(self, c, u):
        """The first N-1 fluids' c (cells × N-1; 0 in solids) as the evolved variables,
        μ, and g at equilibrium; with the density formulation also f, at rest density ρ(c)."""
        c = self.energy.to_variables(c)
        c = np.where(self.solid_mask()[..., None], 0, c).astype(self.dtype)
        self.c.from_numpy(c)
        if self.density_based:
            drho = np.zeros(self.shape, self.dtype)
            self._rest_density_kernel(drho)
            self._init_kernel(self.f[self.current], drho, np.asarray(u, self.dtype))
        self._potential_kernel()
        for k in range(self.n_evolved):
            self._ch_init_kernel(self.g[k][self.current], u, k)

    def _initial_concentration(self):
        """c of the first N-1 fluids from the regions: ½(1 - tanh(2d/W)) of the signed
        distance d to that fluid's regions; the fill takes the rest."""
        p = self.cell_centres()
        width = self.interface_width * self.units.dx
        names = [f.name for f in self.scene.fluids]
        distance = {}
        for r in self.scene.regions:
            distance[r.fluid] = np.minimum(distance.get(r.fluid, np.inf), r.shape.sdf(p))
        share = np.zeros(self.shape + (len(names),))
        for name, d in distance.items():
            share[..., names.index(name)] = 0.5 * (1 - np.tanh(2 * d / width))
        fill = names.index(self.scene.fill)
        others = share.sum(-1) - share[..., fill]
        share[..., fill] = np.clip(1 - others, 0, None)
        share /= share.sum(-1, keepdims=True)
        return share[..., :-1]

    def set_concentration(self, c):
        """Replace the first N-1 fluids' concentrations (array over the cells, with a last
        axis of N-1 entries; for two fluids the first fluid's c alone) and put the
        concentration populations at equilibrium with them and the current flow (with the
        density formulation, the flow's populations too, at the new ρ(c))."""
        c = np.asarray(c, dtype=self.dtype)
        if c.shape == self.shape and self.n_evolved == 1:
            c = c[..., None]
        if c.shape != self.shape + (self.n_evolved,):
            raise ValueError(f"concentration of shape {c.shape} given; expected "
                             f"{self.shape + (self.n_evolved,)}")
        self._load_concentration(c, self.lattice_fields()["u"])
        self._keep_good()

    def describe(self):
        names = [f.name for f in self.scene.fluids]
        return (super().describe() + f"\n  phase field: W = {self.interface_width:g} cells, "
                f"{self.energy.describe(names)} (lattice); "
                f"density ratio {max(self.rho_k) / min(self.rho_k):.4g}, {self.formulation} formulation")

    # ---------------------------------------------------------------- kernels
    @ti.kernel
    def _rest_density_kernel(self, drho: ti.types.ndarray()):
        """ρ(c) - 1 of the loaded concentrations, 0 in solids (the density formulation's
        flow populations start at rest at it)."""
        for x in ti.grouped(ti.ndrange(*self.shape)):
            if self._is_fluid(x):
                rho, _ = self._mixture(self.energy.fluids(self.c[x]))
                drho[x] = rho - 1

    @ti.kernel
    def _ch_init_kernel(self, dst: ti.template(), u: ti.types.ndarray(), k: ti.template()):
        for x in ti.grouped(ti.ndrange(*self.shape)):
            if self._is_fluid(x):
                v = ti.Vector([u[x, d] for d in ti.static(range(self.lattice.dim))])
                total = ti.cast(ti.round(self.c[x][k] * FIXED_POINT), ti.i32)
                self._ch_write(dst, x, total, k, self.c[x], self.mu[x], v)

    @ti.func
    def _ch_write(self, dst: ti.template(), x, total, k: ti.template(), c, mu, u):
        """Fixed-point g^eq of fluid k at x; the rest population keeps the integer total."""
        gm = self.gamma[k] * self.energy.potential(c, mu)[k]
        geq = ch_equilibrium(self.scalar, total / FIXED_POINT, gm, u)
        moving = 0
        for i in ti.static(range(1, self.scalar.q)):
            gi = ti.cast(ti.round(geq[i] * FIXED_POINT), ti.i32)
            dst[i, x] = gi
            moving += gi
        dst[0, x] = total - moving

    @ti.func
    def _fick(self, x, k: ti.template()):
        """Integer amount of fluid k that Fick's law brings into x from its axis
        neighbours in one step (``GroupedEnergy.face_flux``); each face's flux is the
        exact negative of its neighbour's, so the amount stays an integer invariant."""
        inflow = 0
        for i in ti.static(range(1, self.scalar.q)):
            y, inside = self.scalar_boundaries.neighbour(self.y, x, i)
            share, _ = self.scalar_boundaries.neighbour(self.share, x, i)
            if inside:
                flux = self.energy.face_flux(self.y[x], self.share[x], y, share, k)
                inflow += ti.cast(flux * FIXED_POINT, ti.i32)
        return inflow

    @ti.func
    def _ch_pull(self, src: ti.template(), x):
        """The integer populations of a concentration lattice arriving at x."""
        return ti.Vector([self.scalar_boundaries.pull(src, x, i) for i in ti.static(range(self.scalar.q))])

    @ti.kernel
    def _concentration_kernel(self, cur: ti.template()):
        for x in ti.grouped(ti.ndrange(*self.shape)):
            if self._is_fluid(x):
                for k in ti.static(range(self.n_evolved)):
                    self.c[x][k] = self._ch_pull(self.g[k][cur], x).sum() / FIXED_POINT

    @ti.kernel
    def _potential_kernel(self):
        for x in ti.grouped(ti.ndrange(*self.shape)):
            if self._is_fluid(x):
                self.mu[x] = self.energy.chemical(self.c[x], laplacian(self.lattice, self, x, self.c[x]))
                if ti.static(self.face_fluxes):
                    self.y[x], self.share[x] = self.energy.composition(self.c[x])

    @ti.func
    def _mixture(self, c):
        """ρ and kinematic viscosity ν of the local mix of the first N-1 fluids' c."""
        n = ti.static(self.n_evolved)
        share = ti.min(ti.max(c, 0.0), 1.0)
        last = ti.max(1 - share.sum(), 0.0)
        norm = share.sum() + last
        rho = self.rho_k[n] * last
        fluidity = last / self.nu_k[n]
        for k in ti.static(range(n)):
            rho += self.rho_k[k] * share[k]
            fluidity += share[k] / self.nu_k[k]
        return rho / norm, norm / fluidity

    @ti.func
    def _flow(self, src: ti.template(), x):
        """Arriving h, their sum δ = Σh, the density ρ the momentum uses (ρ(c), or 1 + δ
        with the density formulation), u, force density F, τ, ∇ρ(c) and the lattice
        pressure p (relative to the rest state) at x."""
        h, delta, j = self._pull(src, x)
        rho_c, nu = self._mixture(self.energy.fluids(self.c[x]))
        rho = rho_c
        if ti.static(self.density_based):
            rho = 1 + delta
        tau = nu / CS2 + 0.5
        grad_c = gradient(self.lattice, self, x)
        force = self.energy.capillary(self.mu[x], grad_c)
        if ti.static(self.plan.gravity):
            force += rho * ti.Vector(self.gravity)
        grad_rho = ti.Vector([0.0] * self.lattice.dim)
        if ti.static(self.plan.density_contrast):
            for i in ti.static(range(1, self.lattice.q)):
                rho_i, _ = self._mixture(self.energy.fluids(self.near(x, i)))
                for d in ti.static(range(self.lattice.dim)):
                    if ti.static(self.lattice.c[i][d] != 0):
                        grad_rho[d] += self.lattice.w[i] * self.lattice.c[i][d] * rho_i
            grad_rho /= CS2
        if ti.static(self.density_based):
            force += CS2 * grad_rho
        u = (j + force / 2) / rho
        p = CS2 * delta
        if ti.static(self.density_based):
            p = CS2 * (rho - rho_c)
        elif ti.static(self.plan.density_contrast):
            p += CS2 * u.dot(grad_rho) / 2
        return h, delta, rho, u, force, tau, grad_rho, p

    @ti.kernel
    def _phase_step_kernel(self, cur: ti.template()):
        fsrc, fdst = ti.static(self.f[cur], self.f[1 - cur])
        for x in ti.grouped(ti.ndrange(*self.shape)):
            if self._is_fluid(x):
                h, delta, rho, u, force, tau, grad_rho, p = self._flow(fsrc, x)
                s_even, s_odd = guo_source(self.lattice, u, force)
                zeroth = delta                     # Σf^eq - 1: ρ - 1 ...
                if ti.static(not self.density_based):
                    zeroth = p / CS2               # ... or the lattice pressure over c_s²
                    if ti.static(self.plan.density_contrast):
                        s_even += contrast_source(self.lattice, u, grad_rho)
                eq_even, eq_odd = equilibrium(self.lattice, zeroth, rho, u)
                h = self.collision.collide(self.lattice, h, eq_even, eq_odd, s_even, s_odd, tau)
                for i in ti.static(range(self.lattice.q)):
                    fdst[i, x] = h[i]
                grad_mu = ti.Matrix.zero(float, self.energy.n_potentials, self.lattice.dim)
                if ti.static(self.drifting):
                    grad_mu = gradient(self.lattice, self.mu_near, x)
                for k in ti.static(range(self.n_evolved)):
                    total = self._ch_pull(self.g[k][cur], x).sum()
                    if ti.static(self.energy.fickian[k]):
                        total += self._fick(x, k)
                    uk = u
                    if ti.static(self.energy.drifts[k]):
                        uk += self.energy.drift(self.c[x], grad_mu, k)
                    self._ch_write(self.g[k][1 - cur], x, total, k, self.c[x], self.mu[x], uk)

    @ti.kernel
    def _phase_moments_kernel(self, src: ti.template(), rho: ti.types.ndarray(),
                              u: ti.types.ndarray(), p: ti.types.ndarray()):
        for x in ti.grouped(ti.ndrange(*self.shape)):
            r, v, pr = 1.0, ti.Vector([0.0] * self.lattice.dim), 0.0
            if self._is_fluid(x):
                h, delta, r, v, force, tau, grad_rho, pr = self._flow(src, x)
            rho[x] = r
            p[x] = pr
            for d in ti.static(range(self.lattice.dim)):
                u[x, d] = v[d]

    def _refresh(self):
        """c and μ of the current state (read by the step and the read-outs)."""
        self._concentration_kernel(self.current)
        self._potential_kernel()

    def _step_once(self):
        self._refresh()
        self._phase_step_kernel(self.current)

    def _state_fields(self):
        return [self.f] + self.g

    # ---------------------------------------------------------------- read-out
    def lattice_fields(self):
        self._refresh()
        rho = np.zeros(self.shape, self.dtype)
        u = np.zeros(self.shape + (self.lattice.dim,), self.dtype)
        p = np.zeros(self.shape, self.dtype)
        self._phase_moments_kernel(self.f[self.current], rho, u, p)
        rows, shift = self.energy.transform
        c = self.c.to_numpy() @ np.array(rows, self.dtype).T + np.array(shift, self.dtype)
        names = [f.name for f in self.scene.fluids]
        concentration = {name: c[..., k] for k, name in enumerate(names[:-1])}
        concentration[names[-1]] = 1 - c.sum(-1)
        return {"rho": rho, "u": u, "p": p, "solid": self.solid_mask(),
                "concentration": concentration, "mu": self.mu.to_numpy()}

    def fields(self):
        """As LBMSolver.fields, plus ``concentration``: {fluid name: c} per fluid."""
        f = self.lattice_fields()
        out = self._si(f)
        out["concentration"] = f["concentration"]
        return out

    def amounts(self):
        """Each fluid's amount Σ c over the fluid cells, from the exact integer totals
        of the evolved variables (the last fluid's as the number of fluid cells minus
        the others'), and those integer totals."""
        fluid = ~self.solid_mask()
        totals = [int(g[self.current].to_numpy().astype(np.int64)[:, fluid].sum()) for g in self.g]
        cells = int(fluid.sum()) * FIXED_POINT
        rows, shift = self.energy.transform
        amounts = [sum(int(r) * t for r, t in zip(row, totals)) + int(t0) * cells
                   for row, t0 in zip(rows, shift)]
        names = [f.name for f in self.scene.fluids]
        out = {name: a / FIXED_POINT for name, a in zip(names, amounts)}
        out[names[-1]] = (cells - sum(amounts)) / FIXED_POINT
        out["integer_totals"] = tuple(totals)
        return out

    def diagnostics(self):
        out = super().diagnostics()
        out["amounts"] = self.amounts()
        return out
