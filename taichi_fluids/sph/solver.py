"""Weakly compressible SPH for a ``Scene``: N fluids sharing one particle spacing.

Every step: sort the particles into the neighbour grid (``grid``), gather each
fluid particle's density variable and Tait pressure, gather its pressure,
viscous and body forces (``formulations``: SP08 density contrast, or the
standard MCG03 / Mon92 baselines), choose the time step and integrate
(symplectic Euler). All sums are gathers over neighbours (``NeighbourGrid.gather``
with the pair terms of ``passes``): no float atomics.
A boundary particle's pressure p_b is extrapolated from the fluid around it
with the hydrostatic term (Adami, Hu & Adams 2012; ``_wall_pressures``) and a
fluid particle meets it with (p_i + p_b)/2, never below 0 (a wall pushes and
never pulls: a tension beside a wall would draw particles into it). Mirroring
p_i alone left a 3D tank in motion near its floor (33 % pressure error at ratio
10) and cost 2D tanks a percent. A fluid particle nearer to a boundary particle
than ¾ spacing also meets a contact repulsion (``contact_repulsion``). With
interface tension every pressure carries a background p_b
(``_background_pressure``; Hu & Adams 2006), so the negative pressures beside a
curved interface do not clump and tear the particles there (tensile
instability); read-outs subtract it. It cancels in the continuum.

Time step: the smallest of the acoustic 0.4 Δx/(c_eff + |v|max), force
0.25 √(Δx/|a|max), viscous 0.125 Δx²/ν and capillary 0.25 √(ρΔx³/(2πσ)) limits
(REFERENCES §2), chosen on the device each step; the active one is reported.
The sound speed c is ten times the expected speed (free fall across the walled
height, the capillary speed, or ``speed=``), for
density errors near 1 %. With unequal rest densities a light particle beside
heavy ones feels the heavy fluid's stiffness, c√(ρmax/ρmin); c_eff is twice that
(once that kept a ratio-100 tank at rest on 20 particles across but not on 16).
"""
import math
import time

import numpy as np
import taichi as ti

from .. import physics, runtime
from .boundary import lattice
from ..physics import SimulationDiverged, UnstableParameters, spreading_coefficients
from ..scene import Immiscible
from .formulations import FORMULATIONS, tait
from .grid import NeighbourGrid
from .kernels import SMOOTHING, Poly6
from .passes import Sums
from .tension import THRESHOLD

LIMITS = ("acoustic", "force", "viscous", "capillary")
ACOUSTIC = 0.4                  # the acoustic limit's Courant number, Δt = 0.4 Δx / (c_eff + |v|max)
WENDLAND_SUPPORT_MIN = 2.5      # spacings: over 2 the oscillating drop did not oscillate
MON92_RATIO_MAX = 10.0          # the stability map's boundaries (``refusals``)
COURANT_MAX = 2.0
UNSUPPORTED = ("wetting", "Fickian mixing")      # scene terms this solver has no model of


def refusals(formulation, contrast, dt_factor):
    """Why these inputs would blow up (the stability map's measured boundaries,
    ``stability``: the two-layer tank), each with the fix; empty when they run.
    MCG03's forces blow the tank up at every density ratio from 2 on and at every
    resolution tried (10, 20, 30 across); Mon92's from ratio 100 on within 200
    steps. (Mon92 at ratio 10 blows up at 10 across and runs at 20 and 30 with a
    gap of 61 %: not refused.) A time-step factor f puts the acoustic step at a
    Courant number 0.4 f / s with the densest fluid's sound speed, s = 2√ratio the
    stiffening (1 without contrast): 1.6 ran and 3.2 blew up (f = 4 and 8 at ratio
    1), ratio 10 ran at f = 16 (1.0); above COURANT_MAX it is refused."""
    problems = []
    if formulation == "mcg03" and contrast > 1 + 1e-9:
        problems.append(f"formulation 'mcg03' blows up at density ratio {contrast:.3g} (it does from "
                        "ratio 2 on): use 'sp08' (density contrast), or refuse_unstable=False to "
                        "measure the baseline")
    if formulation == "mon92" and contrast > MON92_RATIO_MAX:
        problems.append(f"formulation 'mon92' blows up at density ratio {contrast:.3g} (above "
                        f"{MON92_RATIO_MAX:g}): use 'sp08' (density contrast), or refuse_unstable=False "
                        "to measure the baseline")
    courant = ACOUSTIC * dt_factor / stiffening(contrast)
    if courant > COURANT_MAX:
        problems.append(f"dt_factor={dt_factor:g} puts the acoustic step at a Courant number of "
                        f"{courant:.3g} with the densest fluid's sound speed, over {COURANT_MAX:g}: use "
                        f"at most {dt_factor * COURANT_MAX / courant:.3g} (1: the stated limits)")
    return problems


def stiffening(contrast):
    """c_eff / c at density ratio ``contrast``: 2√ratio, 1 without contrast (module docstring)."""
    return 2 * math.sqrt(contrast) if contrast > 1 else 1.0


@ti.data_oriented
class SPHSolver:
    """``spacing``: particle spacing in metres; ``formulation``: 'sp08' (default),
    'mon92' or 'mcg03'; ``kernel``: 'cubic' (default) or 'wendland' (C2) for SP08
    and Mon92 (MCG03 has its own three); ``support``: kernel support in spacings; ``speed``: the
    flow speed (m/s) the sound speed is set from; ``dt_factor``: a factor on every
    time-step limit; ``damping`` (1/s): a drag
    -damping·v for settling. ``damping`` and ``gravity_scale`` (a factor on
    gravity, to ramp it up while a layered scene settles) may change between steps.
    Every ``check_every`` steps the state is checked for blow-up (a non-finite value,
    a speed past the signal speed c_eff of the acoustic limit, a fluid particle
    through a wall or into an obstacle: ``leaked``) and kept as the last good state.
    Inputs that the stability map shows blowing up (``refusals``) raise
    UnstableParameters before any field exists; ``refuse_unstable=False`` runs
    them anyway (to measure a baseline). Wendland C2 over fewer than 2.5 spacings is
    refused as too narrow (ValueError)."""

    RATE_UNIT = "M particle-steps/s"     # of points (fluid particles) × steps per second

    def __init__(self, scene, spacing, formulation="sp08", support=2.0, speed=None, damping=0.0,
                 dt_factor=1.0, check_every=200, verbose=True, refuse_unstable=True, kernel=None):
        if formulation not in FORMULATIONS:
            raise ValueError(f"formulation={formulation!r} is unknown; choose one of "
                             f"{sorted(FORMULATIONS)}")
        if kernel not in (None, *SMOOTHING) or (formulation == "mcg03" and kernel is not None):
            raise ValueError(f"kernel={kernel!r} is not available for {formulation!r}: 'sp08' and 'mon92' "
                             f"take one of {sorted(SMOOTHING)}, 'mcg03' has its own (poly6, spiky, viscosity)")
        smoothing = SMOOTHING[kernel or "cubic"]
        if kernel == "wendland" and support < WENDLAND_SUPPORT_MIN:
            raise ValueError(f"kernel='wendland' over support={support:g} spacings is too narrow (over 2 "
                             "the oscillating drop does not oscillate and the square drop misses σ/R by "
                             f"12 %): pass support={WENDLAND_SUPPORT_MIN:g} or more")
        if not spacing > 0:
            raise ValueError(f"spacing={spacing} must be a positive length in metres")
        if not dt_factor > 0:
            raise ValueError(f"dt_factor={dt_factor} must be positive (1: the stated limits)")
        rho0 = np.array([f.density for f in scene.fluids])
        contrast = float(rho0.max() / rho0.min())
        self.overridden = refusals(formulation, contrast, dt_factor)
        if self.overridden and refuse_unstable:
            raise UnstableParameters(self.overridden[0])
        self.dt_factor = float(dt_factor)
        runtime.require()
        self.scene = scene
        self.plan = physics.plan(scene)
        self.dim = dim = scene.dim
        layers = int(math.ceil(support))
        xf, fluid, xb, dx = lattice(scene, spacing, layers)
        if len(xf) == 0:
            raise ValueError("no fluid particle fits in the domain: use a finer spacing")
        self.spacing = float(dx.max())
        self.h = support * float(dx.min())
        probe = self._lattice_sum(dx, support, smoothing)
        options = {} if formulation == "mcg03" else {"smoothing": smoothing}
        self.formulation = FORMULATIONS[formulation](dim, self.h, 1.0 / probe["smoothing"], **options)
        self.rest_sum = probe["poly6"] if formulation == "mcg03" else probe["smoothing"]
        self.n_fluid, self.n = len(xf), len(xf) + len(xb)
        self.points = self.n_fluid                      # particles advanced per step
        self.speed = float(speed) if speed is not None else self._expected_speed()
        self.sound = 10 * max(self.speed, 1e-12)
        self.damping = float(damping)
        self.gravity_scale = 1.0
        nu = np.array([f.viscosity for f in scene.fluids])
        self.signal = self.sound * stiffening(contrast)      # c_eff
        self.nu_max = float(nu.max())
        real = runtime.real()
        self.dtype = np.float32 if real == ti.f32 else np.float64
        self.x = ti.Vector.field(dim, real, self.n)
        self.v = ti.Vector.field(dim, real, self.n)
        self.a = ti.Vector.field(dim, real, self.n)
        self.d = ti.field(real, self.n)          # density variable: δ (SP08) or ρ
        self.p = ti.field(real, self.n)
        self.kind = ti.field(ti.i32, self.n)     # fluid index, -1 for boundary
        self.extremes = ti.Vector.field(2, real, shape=())
        self.dt_field = ti.field(real, shape=())
        self.p_wall = ti.field(real, max(1, len(xb)))   # boundary particles' pressure
        self.spread = self._spreading()
        self.tension = any(x > 0 for x in self.spread)
        self.capillary_dt = (0.25 * math.sqrt(rho0.min() * self.spacing ** 3 / (2 * math.pi * max(self.spread)))
                             if self.tension else 1e30)
        if self.tension:
            nf = len(scene.fluids)
            self.colour = ti.Vector.field(nf, real, self.n_fluid)
            self.shepard = ti.field(real, self.n_fluid)
            self.normal = ti.Matrix.field(nf, dim, real, self.n_fluid)
            self.unit_normal = ti.Matrix.field(nf, dim, real, self.n_fluid)
            self.curvature = ti.Vector.field(nf, real, self.n_fluid)
            self.tension_kernel = smoothing(dim, self.h)
        self.sums = Sums(self)
        self.limit_index = ti.field(ti.i32, shape=())
        self.rho0 = tuple(float(r) for r in rho0)
        self.rho0_max = float(rho0.max())
        self.contact = 0.75 * self.spacing
        self.mass = tuple(float(r * (1.0 / self.rest_sum)) for r in rho0)
        self.tait_b = tuple(float(r * self.sound ** 2 / 7) for r in rho0)
        self.background = self._background_pressure()
        self.mu = tuple(float(r * n) for r, n in zip(rho0, nu))
        self.gravity = tuple(float(g) for g in scene.gravity)
        self.x.from_numpy(np.concatenate([xf, xb]).astype(self.dtype))
        self.kind.from_numpy(np.concatenate([fluid, np.full(len(xb), -1, np.int32)]))
        self.v.fill(0)
        lo = [0.0 if scene.periodic(d) else -layers * dx[d] for d in range(dim)]
        hi = [s if scene.periodic(d) else s + layers * dx[d] for d, s in enumerate(scene.size)]
        self.grid = NeighbourGrid(lo, hi, self.h, [scene.periodic(d) for d in range(dim)], self.n)
        self.steps_done, self.time, self.dt = 0, 0.0, 0.0
        self.check_every = int(check_every)
        self._keep_good()
        if verbose:
            print(f"taichi_fluids: {self.describe()}")

    # ----------------------------------------------------------------- set-up
    def _lattice_sum(self, dx, support, smoothing):
        """Kernel sums over a full lattice neighbourhood: 1/V_0 for the smoothing
        kernel, the poly6 sum for MCG03 (each formulation's mass is ρ0 over its sum)."""
        h = support * dx.min()
        k = int(math.ceil(support)) + 1
        offsets = np.stack(np.meshgrid(*[np.arange(-k, k + 1) * dx[d] for d in range(self.dim)],
                                       indexing="ij"), -1).reshape(-1, self.dim)
        r = np.linalg.norm(offsets, axis=1)
        return {"smoothing": float(smoothing(self.dim, h).values(r).sum()),
                "poly6": float(Poly6(self.dim, h).values(r).sum())}

    def _fall_height(self):
        """The walled extent along gravity (0 without gravity)."""
        g = np.array(self.scene.gravity)
        if not np.any(g):
            return 0.0
        return max((s for d, s in enumerate(self.scene.size)
                    if g[d] != 0 and not self.scene.periodic(d)), default=max(self.scene.size))

    def _surface_tension(self):
        return max([k.surface_tension for k in self.scene.pairs.values() if isinstance(k, Immiscible)],
                   default=0.0)

    def _expected_speed(self):
        """Free fall across the walled extent along gravity, √(2|g|L), or the capillary
        speed √(σ/(ρ L)) of each immiscible pair over a tenth of the domain, ρ the
        denser fluid's (the light fluid of a drop moves with the dense one), whichever
        is larger."""
        fall = math.sqrt(2 * np.linalg.norm(self.scene.gravity) * self._fall_height())
        fluids = {f.name: f.density for f in self.scene.fluids}
        capillary = max([math.sqrt(k.surface_tension / (max(fluids[a], fluids[b]) * min(self.scene.size) / 10))
                         for (a, b), k in self.scene.pairs.items() if isinstance(k, Immiscible)],
                        default=0.0)
        return max(fall, capillary)

    def _background_pressure(self):
        """p_b with interface tension: twice the capillary pressure σ/(L/10) of a drop of
        radius a tenth of the smallest side, capped at 0.15 B of the lightest fluid
        (0.3 B stops a drop's oscillation); 0 without tension, where two-layer tanks
        at rest came out better or worse by chance with p_b from 0.1 to 1 ρgH."""
        if not self.tension:
            return 0.0
        return float(min(20 * self._surface_tension() / min(self.scene.size), 0.15 * min(self.tait_b)))

    def _spreading(self):
        """Σ_k of each fluid, σ_ij = (Σ_i + Σ_j)/2 (two fluids: Σ = σ; miscible pairs 0)."""
        names = [f.name for f in self.scene.fluids]
        sigma = [[0.0] * len(names) for _ in names]
        for (a, b), kind in self.scene.pairs.items():
            if isinstance(kind, Immiscible):
                i, j = names.index(a), names.index(b)
                sigma[i][j] = sigma[j][i] = kind.surface_tension
        if len(names) == 2:
            return (sigma[0][1],) * 2
        if len(names) == 1 or not any(map(any, sigma)):
            return (0.0,) * len(names)
        return spreading_coefficients(sigma, allow_zero=True)

    def describe(self):
        names = [f.name for f in self.scene.fluids]
        fluid = self.kind.to_numpy()[:self.n_fluid]
        counts = ", ".join(f"{n} {int((fluid == k).sum())}" for k, n in enumerate(names))
        return (f"{self.plan.describe('SPH', unsupported=UNSUPPORTED)}\n"
                f"  {self.formulation.name}, {self.formulation.kernel.__class__.__name__} kernel, {self.dim}D, "
                f"{self.n_fluid} fluid particles ({counts}) and {self.n - self.n_fluid} boundary "
                f"particles, spacing {self.spacing:.3g} m, support {self.h:.3g} m "
                f"({runtime.arch()}, {runtime.precision()}); sound speed {self.sound:.3g} m/s"
                + physics.overridden(self.overridden))

    # ---------------------------------------------------------------- kernels
    @ti.func
    def _densities(self):
        """The density variable (δ or ρ) and the Tait pressure of every fluid particle."""
        for i in range(self.n_fluid):
            k_i = self.kind[i]
            s = 0.0
            self.grid.gather(self.x, i, self.sums.density, s)
            self.d[i] = s
            rho = self.formulation.density(self.per_fluid(self.mass, k_i), s)
            self.p[i] = (tait(rho, self.per_fluid(self.rho0, k_i), self.per_fluid(self.tait_b, k_i))
                         + self.background)

    @ti.func
    def _wall_pressures(self, gravity):
        """Each boundary particle's pressure from its fluid neighbours (Adami, Hu &
        Adams 2012), p_b = Σ_f (p_f + ρ_f g·(x_b - x_f)) W_bf / Σ_f W_bf."""
        for b in range(self.n_fluid, self.n):
            sums = ti.Vector([0.0, 0.0, 0.0])
            self.grid.gather(self.x, b, self.sums.wall, sums)
            self.p_wall[b - self.n_fluid] = (sums[0] + gravity * sums[1]) / sums[2] if sums[2] > 0 else 0.0

    @ti.func
    def fluid_volume(self, j):
        return self.formulation.volume(self.per_fluid(self.mass, self.kind[j]), self.d[j])

    @ti.func
    def _colours(self):
        """⟨c^k⟩ of every fluid k at each fluid particle, and Σ_j V_j W_ij (``tension``)."""
        nf = ti.static(len(self.scene.fluids))
        for i in range(self.n_fluid):
            sums = ti.Vector([0.0] * (nf + 1))
            self.grid.gather(self.x, i, self.sums.colour, sums)
            self.colour[i] = ti.Vector([sums[k] for k in ti.static(range(nf))]) / sums[nf]
            self.shepard[i] = sums[nf]

    @ti.func
    def _normals(self):
        """n^k_i, and n̂^k_i where |n^k_i| passes THRESHOLD/h (zero rows elsewhere)."""
        for i in range(self.n_fluid):
            normal = self.normal[i] * 0
            self.grid.gather(self.x, i, self.sums.normal, normal)
            self.normal[i] = normal
            unit = normal * 0
            for k in ti.static(range(len(self.scene.fluids))):
                row = ti.Vector([normal[k, d] for d in ti.static(range(self.dim))])
                norm = row.norm()
                if norm > THRESHOLD / self.h:
                    for d in ti.static(range(self.dim)):
                        unit[k, d] = row[d] / norm
            self.unit_normal[i] = unit

    @ti.func
    def _curvatures(self):
        """κ^k_i = -Σ_j V_j (n̂^k_j - n̂^k_i)·∇W_ij / Σ_j V_j W_ij (``Curvature``)."""
        nf = ti.static(len(self.scene.fluids))
        for i in range(self.n_fluid):
            sums = ti.Matrix([[0.0] * nf, [0.0] * nf])
            self.grid.gather(self.x, i, self.sums.curvature, sums)
            kappa = self.curvature[i] * 0
            for k in ti.static(range(nf)):
                if sums[1, k] > 0:
                    kappa[k] = sums[0, k] / sums[1, k]
            self.curvature[i] = kappa

    @ti.func
    def _tension_force(self, i, m_i, d_i):
        """V_i/m_i Σ_k (Σ_k/2) κ^k n^k over the fluids whose |n^k| passes THRESHOLD/h."""
        acc = ti.Vector([0.0] * self.dim)
        for k in ti.static(range(len(self.scene.fluids))):
            if ti.static(self.spread[k] > 0):
                row = ti.Vector([self.normal[i][k, d] for d in ti.static(range(self.dim))])
                if row.norm() > THRESHOLD / self.h:
                    acc += (self.spread[k] / 2 * self.curvature[i][k]) * row
        return self.formulation.volume(m_i, d_i) / m_i * acc

    @ti.func
    def _forces(self, damping, gravity):
        """Accelerations of the fluid particles, and the largest |a| and |v| (one
        reduction each, for the time step)."""
        self.extremes[None] = ti.Vector([0.0, 0.0])
        for i in range(self.n_fluid):
            acc = gravity * ti.Vector(self.gravity) - damping * self.v[i]
            if ti.static(self.tension):
                acc += self._tension_force(i, self.per_fluid(self.mass, self.kind[i]), self.d[i])
            self.grid.gather(self.x, i, self.sums.force, acc)
            self.a[i] = acc
            ti.atomic_max(self.extremes[None][0], acc.norm())
            ti.atomic_max(self.extremes[None][1], self.v[i].norm())

    @ti.func
    def contact_repulsion(self, rho0_i, r):
        """Contact repulsion from a boundary particle nearer than ``contact``
        (Monaghan 1994's boundary force): (ρ_max/ρ0_i) c²/Δx (1 - r/r_c)², the push of
        the densest fluid's stiffness, which a light particle caught between a heavy
        fluid and a wall lacks; zero at rest, where no particle comes that near."""
        q = 1 - r / self.contact
        return self.rho0_max / rho0_i * self.sound ** 2 / self.spacing * q * q

    @ti.func
    def _time_step(self):
        """dt from the limits, and which one is active (an index into LIMITS)."""
        for _ in range(1):
            a_max, v_max = self.extremes[None][0], self.extremes[None][1]
            limits = ti.Vector([ACOUSTIC * self.spacing / (self.signal + v_max),
                                0.25 * ti.sqrt(self.spacing / ti.max(a_max, 1e-30)),
                                0.125 * self.spacing ** 2 / self.nu_max, self.capillary_dt])
            k = 0
            for j in ti.static(range(1, 4)):
                if limits[j] < limits[k]:
                    k = j
            self.dt_field[None] = self.dt_factor * limits[k]
            self.limit_index[None] = k

    @ti.kernel
    def _step_kernel(self, damping: float, gravity: float) -> float:
        """One time step: sort, densities, forces, time step, symplectic Euler."""
        self.grid.rebuild(self.x, self.n)
        self._densities()
        self._wall_pressures(gravity)
        if ti.static(self.tension):
            self._colours()
            self._normals()
            self._curvatures()
        self._forces(damping, gravity)
        self._time_step()
        for i in range(self.n_fluid):
            dt = self.dt_field[None]
            self.v[i] += dt * self.a[i]
            x = self.x[i] + dt * self.v[i]
            for d in ti.static(range(self.dim)):
                if ti.static(self.grid.periodic[d]):
                    x[d] -= ti.floor(x[d] / self.grid.span[d]) * self.grid.span[d]
            self.x[i] = x
        return self.dt_field[None]

    @ti.func
    def per_fluid(self, values: ti.template(), k):
        """values[k] for a fluid index k known only at run time."""
        out = values[0]
        for n in ti.static(range(1, len(values))):
            if k == n:
                out = values[n]
        return out

    # ------------------------------------------------------------------ step
    @property
    def no_slip(self):
        return any(k == "wall" for side in self.plan.sides for k in side) or bool(self.scene.obstacles)

    def step(self, n=1):
        """Advance ``n`` adaptive time steps, checking for blow-up every ``check_every``."""
        for _ in range(int(n)):
            self.dt = self._step_kernel(self.damping, self.gravity_scale)
            self.time += self.dt
            self.steps_done += 1
            if self.check_every and self.steps_done % self.check_every == 0:
                self._check()
        return self

    @property
    def limit(self):
        """The time-step limit active in the last step: one of LIMITS."""
        return LIMITS[self.limit_index[None]] if self.steps_done else None

    def advance(self, t):
        """Advance ``t`` simulated seconds (the last step ends at or past it)."""
        end = self.time + t
        while self.time < end:
            self.step()
        return self

    def chunks(self, duration, count, max_steps=None):
        """Advance ``duration`` simulated seconds in ``count`` equal spans of time (or of
        ``max_steps`` steps, where those run out first), yielding after each the steps
        done so far and the seconds spent stepping (device synchronised)."""
        start, first, seconds = self.time, self.steps_done, 0.0
        for k in range(1, int(count) + 1):
            end = start + duration * k / count
            last = first + -(-max_steps * k // count) if max_steps is not None else None
            ti.sync()
            t0 = time.perf_counter()
            while self.time < end and (last is None or self.steps_done < last):
                self.step()
            ti.sync()
            seconds += time.perf_counter() - t0
            yield self.steps_done - first, seconds

    # ------------------------------------------------------- blow-up guard
    def leaked(self, x):
        """Which positions have reached the first layer of boundary particles: half a
        spacing behind a wall, a spacing inside an obstacle (whose lattice-sampled
        first layer lies anywhere from 0 to a spacing below its surface, so that a
        centre resting on a slanted face or in a corner may sit that deep)."""
        out = np.zeros(len(x), bool)
        for d, s in enumerate(self.scene.size):
            if not self.scene.periodic(d):
                out |= (x[:, d] < -self.spacing / 2) | (x[:, d] > s + self.spacing / 2)
        for o in self.scene.obstacles:
            out |= o.sdf(x) < -self.spacing
        return out

    def state(self):
        """What later steps read from earlier ones (positions, velocities, time, step
        count): ``restore`` sets it back (a checkpoint is this state, saved)."""
        return {"steps_done": self.steps_done, "time": self.time, "x": self.x.to_numpy(),
                "v": self.v.to_numpy()}

    def restore(self, state):
        """Set the solver to a ``state()``, taken from a solver of the same scene and spacing."""
        if state["x"].shape != (self.n, self.dim):
            raise ValueError(f"this state holds {state['x'].shape[0]} particles, this solver {self.n}: "
                             "restore it into a solver built with the same scene file and spacing")
        self.x.from_numpy(state["x"])
        self.v.from_numpy(state["v"])
        self.steps_done, self.time = int(state["steps_done"]), float(state["time"])

    def _keep_good(self):
        self._good = self.state()

    def _check(self):
        f = self.fields()
        x, speed = f["position"].astype(np.float64), np.linalg.norm(f["velocity"], axis=1)
        bad = ~np.isfinite(x).all(1) | ~np.isfinite(speed) | (speed > self.signal) | self.leaked(x)
        if not bad.any():
            self._keep_good()
            return
        i = int(np.argmax(bad))
        what = ("non-finite" if not np.isfinite(speed[i]) else
                f"speed {speed[i]:.3g} m/s (signal speed {self.signal:.3g} m/s)" if speed[i] > self.signal
                else "through a wall or into an obstacle")
        step, t = self._good["steps_done"], self._good["time"]
        self.restore(self._good)
        raise SimulationDiverged(
            f"the run diverged by step {step + self.check_every} (t > {t:.4g} s): particle {i} "
            f"({self.scene.fluids[f['fluid'][i]].name}) {what} at x = {tuple(round(float(c), 6) for c in x[i])} m; "
            f"state of step {step} restored. Pass a larger speed= (stiffer fluids, a smaller time "
            f"step), a finer spacing, or damping= while the scene settles")

    # ------------------------------------------------------------- read-out
    def fields(self):
        """Fluid particles as numpy arrays: position (m), velocity (m/s), density
        (kg/m³), pressure (Pa), fluid index."""
        n = self.n_fluid
        kind = self.kind.to_numpy()[:n]
        d = self.d.to_numpy()[:n].astype(np.float64)
        mass = np.array(self.mass)[kind]
        density = mass * d if self.formulation.key == "sp08" else d
        return {"position": self.x.to_numpy()[:n], "velocity": self.v.to_numpy()[:n],
                "density": density, "pressure": self.p.to_numpy()[:n] - self.background, "fluid": kind}

    def amounts(self):
        """Particle count and mass of each fluid."""
        kind = self.kind.to_numpy()[:self.n_fluid]
        return {f.name: {"particles": int((kind == k).sum()),
                         "mass": float((kind == k).sum() * self.mass[k])}
                for k, f in enumerate(self.scene.fluids)}

    def diagnostics(self):
        f = self.fields()
        speed = np.linalg.norm(f["velocity"], axis=1)
        return {"step": self.steps_done, "time": self.time, "dt": self.dt, "limit": self.limit,
                "max_speed": float(speed.max()), "amounts": self.amounts()}
