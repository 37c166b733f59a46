"""The phase-field solver for N ≥ 2 fluids: per step, the concentrations from their
integer lattices, the chemical potentials, then one fused kernel for the flow
lattice (``formulations``) and every concentration lattice (``concentration``).
"""

import dataclasses
import itertools

import numpy as np
import taichi as ti

from .. import physics, runtime
from ..errors import SceneError, UnstableParameters, number, whole
from ..simulation import Amount
from . import units as lbm_units
from .boundary import Boundaries, Neighbours, cells_field
from .collision import equilibrium
from .concentration import FIXED_POINT, TAU_G, ch_equilibrium
from .energies import default_phase_equation, default_width, energy_for
from .forcing import guo_source
from .formulations import FORMULATIONS
from .lattice import CS2, scalar_for_dim
from .solver import BUFFERS, Buffer, LatticeSolver, populations_field
from .stencils import gradient, gradients, laplacian
from .wetting import wall_cosines, wetting_ghosts

C_BOUNDS = (-1.0, 2.0)  # c beyond these has diverged (c lies in [0, 1] up to overshoots of a few %)


@ti.data_oriented
class PhaseFieldSolver(LatticeSolver):
    """N ≥ 2 fluids: the Cahn-Hilliard phase field (``energies``, ``concentration``)
    coupled to a flow lattice that holds density ratios to 1000 (``formulations``).

    Density is linear in the concentrations and the kinematic viscosity their
    harmonic mean, τ = ν(c)/c_s² + ½ per cell: exact stress continuity in layered
    shear of equal densities, and never below the least viscous fluid's τ. (A
    harmonic dynamic viscosity over the linear ρ drives ν(c) on the light side of
    a water-air interface to a fraction of either fluid's: τ → ½ there.)

    The first N-1 fluids' concentrations are evolved (one fixed-point D2Q5/D3Q7
    lattice each), the last is 1 - Σc, and the plan lists the lightest fluid last
    (``LIGHTEST_LAST``): the weakly compressible lattice errs on each evolved c where
    that fluid is present (its advection ∇·(cu) with ∇·u ≠ 0), and the fluid left
    over takes minus their sum, which in the light fluid changes the density by the
    density ratio times as much. A box of water relaxing in air blew up within 200
    steps at density ratios from 20 to 1000 with the water left over, and ran with
    the air left over; so did a box of air in water (docs/stability.md). Two fluids
    use ``FreeEnergy`` (immiscible or miscible, wetting), three or more
    ``ConsistentEnergy`` (immiscible) or, where some of them mix, ``GroupedEnergy``
    (phases of mixing fluids).
    ``phase_equation`` 'allen-cahn' (two immiscible fluids, no wetting) evolves c by
    the conservative Allen-Cahn equation instead (``energies.AllenCahnEnergy``), the
    default for such a pair above a density ratio of 100 (``energies.default_phase_equation``).
    ``formulation`` is 'pressure' (the default with Cahn-Hilliard), 'velocity' (the
    default with Allen-Cahn) or 'density' (``formulations``).
    TRT is the default collision here (BGK lets the spurious currents of a static
    drop at density ratio 1000 grow), and the central moments where the stability
    map refuses TRT and accepts them (``units.default_collision``). Its kernels sweep cell by cell
    (``SWEEP_ROWS``): a row-wise sweep compiles the fused step once per kind of
    cell (rows at a side, the two peeled ends, the inner cells), which took minutes
    for each variant of a scene. ``interface_width`` W is in cells
    (default ``energies.default_width``: 4 up to 82 cells along x, growing as √N);
    ``mobility`` (default: a quarter of the explicit step's stability limit) and
    ``kappa`` (the gradient energy of a miscible pair) in lattice units.
    """

    SWEEP_ROWS = False
    CELL_S = 150e-9  # the fused step's loop, 2D
    LIGHTEST_LAST = True

    def __init__(
        self,
        scene,
        resolution,
        interface_width=None,
        mobility=None,
        kappa=None,
        phase_equation=None,
        formulation=None,
        verbose=True,
        **options,
    ):
        resolution = whole("resolution", resolution, 2, "cells along x")
        self.phase_because = ""
        if phase_equation is None:
            phase_equation, self.phase_because = default_phase_equation(physics.plan(scene))
        if formulation is None:
            formulation = "velocity" if phase_equation == "allen-cahn" else "pressure"
        if interface_width is None:
            interface_width = default_width(phase_equation, resolution)
        interface_width = number("interface_width", interface_width, "cells", 2, strict=False)
        longest = resolution * max(scene.size) / scene.size[0]
        if interface_width > longest / 2:
            raise SceneError(
                f"interface_width={interface_width:g} cells is wider than half the domain's "
                f"longest side ({longest:.3g} cells): use 4 to 6 cells (or leave it unset)"
            )
        if formulation not in FORMULATIONS:
            raise SceneError(f"formulation={formulation!r} is unknown; choose one of {tuple(FORMULATIONS)}")
        self.interface_width = float(interface_width)
        self.chosen_because = ""
        if "collision" not in options:
            options["collision"], self.chosen_because = lbm_units.default_collision(
                scene, resolution, options.get("velocity"), options.get("dt"), formulation
            )
        self._energy_options = (mobility, kappa, phase_equation, options["collision"])
        self._formulation = formulation
        super().__init__(scene, resolution, formulation=formulation, **options)
        scene, un, k = self.scene, self.units, self.n_evolved
        self.gamma = tuple(m / (self.scalar.cs2 * (TAU_G - 0.5)) for m in self.energy.mobilities)
        self.rho_k = tuple(rho / un.rho0 for rho in self.plan.density)
        self.nu_k = tuple(un.viscosity(nu) for nu in self.plan.viscosity)
        self.g = [populations_field(ti.i32, self.scalar.q, self.shape, self.rows) for _ in range(k)]
        self.c = cells_field(runtime.real(), self.shape, k, self.rows)
        self.moments = cells_field(runtime.real(), self.shape, 2 + scene.dim, self.rows)  # ρ, p, u
        self.moments.fill(ti.Vector([1.0] + [0.0] * (1 + scene.dim)))
        self.mu = cells_field(runtime.real(), self.shape, self.energy.n_potentials, self.rows)
        self.drifting = any(self.energy.drifts)
        if self.drifting:
            self.mu_near = Neighbours(self.mu, self.boundaries)
        self.face_fluxes = any(self.energy.fickian)
        if self.face_fluxes:
            self.y = cells_field(runtime.real(), self.shape, k, self.rows)
            self.share = cells_field(runtime.real(), self.shape, k, self.rows)
            self.fickian = tuple(j for j in range(k) if self.energy.fickian[j])
            self.flux = cells_field(ti.i32, self.shape, len(self.fickian) * scene.dim, self.rows)
        self.scalar_boundaries = Boundaries(
            self.scalar, self.plan.sides, self.shape, self.solid, self.rows, self.serial
        )
        if self.plan.wetting:
            self.wetted = len(self.energy.phase_groups) - 1  # evolved phase variables
            self.wall_normal = cells_field(runtime.real(), self.shape, scene.dim, self.rows)
            self.wall_normal.from_numpy(self._wall_normals().astype(self.dtype))
        self._build_kernels()
        self._load_concentration(self._initial_concentration(), self._initial_velocity(), flow=True)
        self._ready(verbose)

    def _before_fields(self):
        """The free energy, built and checked with its mobility, the phase equation's
        limits and the walls' contact angles before any field is declared."""
        mobility, kappa, phase_equation, collision = self._energy_options
        self.formulation = FORMULATIONS[self._formulation](contrast=self.plan.density_contrast)
        self.n_evolved = self.plan.n_fluids - 1
        self.scalar = scalar_for_dim(self.scene.dim)
        self.energy = energy_for(
            self.plan,
            self.units,
            self.interface_width,
            self.lattice,
            self.scalar,
            mobility,
            kappa,
            phase_equation,
        )
        self._check_mobility(mobility, collision, self.refuse_unstable)
        if self.energy.sharpens and self.plan.wetting:
            raise SceneError(
                "phase_equation='allen-cahn' has no wetting walls yet; scenes with contact angles "
                "need the default phase_equation='cahn-hilliard'"
            )
        if self.plan.wetting:
            self.cosines = wall_cosines(self.plan, self.energy.phase_groups)

    def field_bytes(self):
        """``LatticeSolver.field_bytes`` and, per cell, BUFFERS of each evolved
        variable's fixed-point populations, c, the moments, μ, the Fickian fluxes'
        y, share and face fluxes where a pair is miscible, and the wall normals
        where walls wet."""
        k, dim, real = self.n_evolved, self.scene.dim, self.dtype().itemsize
        cells = k * BUFFERS * self.scalar.q * 4 + real * (k + 2 + dim + self.energy.n_potentials)
        if any(self.energy.fickian):
            cells += 2 * k * real + 4 * k * dim
        if self.plan.wetting:
            cells += dim * real
        return super().field_bytes() + cells

    def _check_mobility(self, mobility, collision, refuse):
        """A Cahn-Hilliard mobility given below the default is put to the capillary
        coupling's bound at its own growth factor (``units.coupling_limits``), before
        any population is set."""
        growth = getattr(self.energy, "growth", None)
        if mobility is None or not growth or growth >= lbm_units.default_growth(self.plan):
            return
        problems = lbm_units.coupling_limits(self.plan, collision, self.units.dt, self.units.dx, growth)
        if problems and refuse:
            raise UnstableParameters(problems[0])
        self.units = dataclasses.replace(self.units, overridden=self.units.overridden + tuple(problems))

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
    def near(self, x, i: ti.template(), interior: ti.template()):
        """The evolved c at x + e_i for the stencils: across a solid, the wetting ghost."""
        v, inside = self.boundaries.neighbour(self.c, x, i, interior)
        if ti.static(self.plan.wetting):
            if not inside:
                e_dot_n = ti.Vector(self.lattice.c[i]).cast(self.c.dtype).dot(self.wall_normal[x])
                v = wetting_ghosts(
                    self.c[x],
                    self.energy.phases_of(self.c[x]),
                    self.wetted,
                    e_dot_n,
                    self.cosines,
                    self.interface_width,
                )
        return v

    def _load_concentration(self, c, u, flow):
        """The first N-1 fluids' c (cells × N-1; 0 in solids) as the evolved variables,
        μ, and g at equilibrium; with ``flow`` also f, at the fill's hydrostatic pressure
        (``_hydrostatic``; the density formulation: at its rest density ρ(c) besides) with
        the momentum ρ(c) u (the velocity formulation: u)."""
        c = self.energy.to_variables(c)
        c = np.where(self.solid_mask()[..., None], 0, c).astype(self.dtype)
        self.c.from_numpy(c)
        if flow:
            rho = np.ones(self.shape, self.dtype)
            self._density_kernel(rho)
            drho, m = self.formulation.initial(self._hydrostatic(self.rho_k[self.plan.fill]), rho)
            self._init_kernel(self.f, self.current, drho, m, np.asarray(u, self.dtype))
        self._potential_kernel()
        for k in range(self.n_evolved):
            self._ch_init_kernel(self.g[k], self.current, u, k)

    def _initial_concentration(self):
        """c of the first N-1 fluids from the regions: ½(1 - tanh(2d/W)) of the signed
        distance d to that fluid's regions and their images across periodic sides (a
        box's faces on walls, or spanning a periodic axis, are no interface: a column
        in a corner is water up to its walls); the fill takes the rest."""
        p = self.cell_centres()
        width = self.interface_width * self.units.dx
        names = self.plan.names
        scene = self.scene
        periodic = [scene.periodic(a) for a in range(scene.dim)]
        images = itertools.product(*[(0.0, -s, s) if w else (0.0,) for s, w in zip(scene.size, periodic)])
        shifts = [np.array(i) for i in images]
        distance = {}
        for r in scene.regions:
            shape = r.shape.meeting(scene.size, periodic)
            d = np.min([shape.sdf(p + shift) for shift in shifts], axis=0)
            distance[r.fluid] = np.minimum(distance.get(r.fluid, np.inf), d)
        share = np.zeros(self.shape + (len(names),))
        for name, d in distance.items():
            share[..., names.index(name)] = 0.5 * (1 - np.tanh(2 * d / width))
        fill = self.plan.fill
        others = share.sum(-1) - share[..., fill]
        share[..., fill] = np.clip(1 - others, 0, None)
        share /= share.sum(-1, keepdims=True)
        return share[..., :-1]

    def set_concentration(self, c):
        """Replace the first N-1 fluids' concentrations, in the order of ``plan.names``
        (array over the cells, with a last axis of N-1 entries; for two fluids the first
        fluid's c alone) and put the concentration populations at equilibrium with them
        and the current flow (with the density formulation, the flow's populations too,
        at the new ρ(c))."""
        c = np.asarray(c, dtype=self.dtype)
        if c.shape == self.shape and self.n_evolved == 1:
            c = c[..., None]
        if c.shape != self.shape + (self.n_evolved,):
            raise SceneError(
                f"concentration of shape {c.shape} given; expected {self.shape + (self.n_evolved,)}"
            )
        self._load_concentration(
            c, self.lattice_fields()["u"], flow=self.formulation.rest_density_in_populations
        )
        self._keep_good()

    def _advice(self):
        """Above a density ratio of 100 the velocity formulation and the Allen-Cahn phase
        field ran what blew up without them (docs/stability.md)."""
        if self.plan.density_ratio <= 100 or self.formulation.key == "velocity":
            return ""
        if self.energy.sharpens:
            return ", or use formulation='velocity'"
        return ", or use phase_equation='allen-cahn'"

    def describe(self):
        return (
            super().describe() + f"\n  phase field: W = {self.interface_width:g} cells, "
            f"{self.energy.describe(self.plan.names)} (lattice); "
            f"density ratio {max(self.rho_k) / min(self.rho_k):.4g}, {self.formulation.key} formulation"
            + (f"\n  Allen-Cahn chosen: {self.phase_because}" if self.phase_because else "")
            + (f"\n  central moments chosen: {self.chosen_because}" if self.chosen_because else "")
        )

    # ---------------------------------------------------------------- kernels
    @ti.kernel
    def _density_kernel(self, rho: ti.types.ndarray()):
        """ρ(c) of the loaded concentrations in the fluid cells (solids keep theirs)."""
        for x in ti.grouped(ti.ndrange(*self.shape)):
            if self._is_fluid(x):
                rho[x] = self._density(self.c[x])

    @ti.kernel
    def _ch_init_kernel(self, dst: ti.template(), b: ti.i32, u: ti.types.ndarray(), k: ti.template()):
        for x in ti.grouped(ti.ndrange(*self.shape)):
            if self._is_fluid(x):
                v = ti.Vector([u[x, d] for d in ti.static(range(self.lattice.dim))])
                total = ti.cast(ti.round(self.c[x][k] * FIXED_POINT), ti.i32)
                grad_c = gradient(self.lattice, self, x, False)
                self._ch_write(dst, b, x, total, k, self.c[x], self.mu[x], v, grad_c)

    @ti.func
    def _ch_write(self, dst: ti.template(), b, x, total, k: ti.template(), c, mu, u, grad_c):
        """Fixed-point g^eq of fluid k at x into buffer b (advected by u, with the
        energy's sharpening flux where it has one); the rest population keeps the
        integer total."""
        gm = self.gamma[k] * self.energy.potential(c, mu)[k]
        ck = total / FIXED_POINT
        j = ck * u
        if ti.static(self.energy.sharpens):
            j += ti.Vector(
                [self.energy.sharpening(c, grad_c)[k, d] for d in ti.static(range(self.lattice.dim))]
            )
        geq = ch_equilibrium(self.scalar, ck, gm, j)
        moving = 0
        for i in ti.static(range(1, self.scalar.q)):
            gi = ti.cast(ti.round(geq[i] * FIXED_POINT), ti.i32)
            dst[b, i, x] = gi
            moving += gi
        dst[b, 0, x] = total - moving

    def _axis(self, d, sign):
        """The scalar lattice's direction ±e_d."""
        return self.scalar.c.index(tuple(sign * int(a == d) for a in range(self.lattice.dim)))

    @ti.func
    def _face_fluxes(self, x, interior: ti.template()):
        """Per Fickian variable k and axis d, the integer amount that Fick's law brings
        into x from x + e_d in one step (``GroupedEnergy.face_flux``), stored once per
        face: x + e_d takes the same integer with the opposite sign, so the amounts
        stay exact integer invariants whatever the compiler does to the float flux."""
        for n, k in ti.static(enumerate(self.fickian)):
            for d in ti.static(range(self.lattice.dim)):
                i = ti.static(self._axis(d, 1))
                y, inside = self.scalar_boundaries.neighbour(self.y, x, i, interior)
                share, _ = self.scalar_boundaries.neighbour(self.share, x, i, interior)
                flux = self.energy.face_flux(self.y[x], self.share[x], y, share, k)
                self.flux[x][n * self.lattice.dim + d] = ti.select(
                    inside, ti.cast(flux * FIXED_POINT, ti.i32), 0
                )

    @ti.func
    def _fick(self, x, k: ti.template(), interior: ti.template()):
        """The integer amount of fluid k that Fick's law brings into x in one step: the
        stored fluxes of its own faces less those of its lower neighbours'."""
        inflow = 0
        for d in ti.static(range(self.lattice.dim)):
            j = ti.static(self.fickian.index(k) * self.lattice.dim + d)
            below, inside = self.scalar_boundaries.neighbour(
                self.flux, x, ti.static(self._axis(d, -1)), interior
            )
            inflow += self.flux[x][j] - ti.select(inside, below[j], 0)
        return inflow

    @ti.func
    def _ch_pull(self, k: ti.template(), b, x, interior: ti.template()):
        """The integer populations of fluid k's buffer b arriving at x."""
        return ti.Vector(
            [
                self.scalar_boundaries.pull(self.g[k], b, x, i, interior)
                for i in ti.static(range(self.scalar.q))
            ]
        )

    @ti.func
    def _concentration_cell(self, b, x, interior: ti.template()):
        if self._is_fluid(x):
            for k in ti.static(range(self.n_evolved)):
                self.c[x][k] = self._ch_pull(k, b, x, interior).sum() / FIXED_POINT
            if ti.static(self.face_fluxes):
                self.y[x], self.share[x] = self.energy.composition(self.c[x])

    @ti.func
    def _potential_cell(self, unused: ti.template(), x, interior: ti.template()):
        if self._is_fluid(x):
            self.mu[x] = self.energy.chemical(
                self.c[x], laplacian(self.lattice, self, x, self.c[x], interior)
            )
            if ti.static(self.face_fluxes):
                self._face_fluxes(x, interior)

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
    def _density(self, c):
        """ρ(c) of the evolved variables c."""
        rho, _ = self._mixture(self.energy.fluids(c))
        return rho

    @ti.func
    def _flow(self, b, x, interior: ti.template()):
        """Arriving h (from buffer b), their sum δ = Σh, the density ρ the momentum uses (the
        formulation's), u, force density F, τ, ∇ρ(c) and the lattice pressure p
        (relative to the rest state) at x."""
        h, delta, j = self._pull(b, x, interior)
        rho_c, nu = self._mixture(self.energy.fluids(self.c[x]))
        rho = self.formulation.density(delta, rho_c)
        tau = nu / CS2 + 0.5
        grad_c, grad_rho = gradients(
            self.lattice, self, x, interior, self._density if ti.static(self.plan.density_contrast) else None
        )
        force = self.energy.capillary(self.mu[x], grad_c)
        if ti.static(self.plan.gravity):
            force += rho * ti.Vector(self.gravity)
        force = self.formulation.force(self.lattice, force, grad_rho, delta, rho, h, j, tau)
        m = self.formulation.momentum_density(rho)
        u = (j + force / 2) / m
        p = self.formulation.pressure(delta, rho, rho_c, u, grad_rho)
        return h, delta, rho, m, u, force, tau, grad_rho, p, grad_c

    @ti.func
    def _phase_cell(self, step: ti.template(), x, interior: ti.template()):
        """One fluid cell's step from buffer b to d (``step`` = (b, d, out)); with ``out``,
        its ρ, p and u into ``moments`` too."""
        b, dst, out = step
        if self._is_fluid(x):
            h, delta, rho, m, u, force, tau, grad_rho, p, grad_c = self._flow(b, x, interior)
            if out:
                self.moments[x] = ti.Vector([rho, p] + [u[d] for d in ti.static(range(self.lattice.dim))])
            s_even, s_odd = guo_source(self.lattice, u, force)
            s_even = self.formulation.source(self.lattice, s_even, u, grad_rho)
            eq_even, eq_odd = equilibrium(self.lattice, self.formulation.zeroth(delta, p), m, u)
            h = self.collision.collide(self.lattice, h, eq_even, eq_odd, s_even, s_odd, tau, m, u)
            for i in ti.static(range(self.lattice.q)):
                self.f[dst, i, x] = h[i]
            grad_mu = ti.Matrix.zero(float, self.energy.n_potentials, self.lattice.dim)
            if ti.static(self.drifting):
                grad_mu = gradient(self.lattice, self.mu_near, x, interior)
            for k in ti.static(range(self.n_evolved)):
                total = self._ch_pull(k, b, x, interior).sum()
                if ti.static(self.energy.fickian[k]):
                    total += self._fick(x, k, interior)
                uk = u
                if ti.static(self.energy.drifts[k]):
                    uk += self.energy.drift(self.c[x], grad_mu, k)
                self._ch_write(self.g[k], dst, x, total, k, self.c[x], self.mu[x], uk, grad_c)

    def _build_kernels(self):
        """The step's three kernels, with no template argument (a graph runs them):
        the concentrations of buffer b, the potentials (and Fickian face fluxes), and
        the step from buffer b to d (with ``out``, the moments of buffer b too: a
        read-out steps into a spare buffer and keeps b, so one compiled step serves both)."""
        solver = self

        @ti.kernel
        def concentration(b: ti.i32):
            solver.boundaries.cells(solver._concentration_cell, b)

        @ti.kernel
        def potential():
            solver.boundaries.cells(solver._potential_cell, ())

        @ti.kernel
        def step(b: ti.i32, dst: ti.i32, out: ti.i32):
            solver.boundaries.cells(solver._phase_cell, (b, dst, out))

        self._concentration_kernel, self._potential_kernel, self._phase_step_kernel = (
            concentration,
            potential,
            step,
        )

    def _refresh(self):
        """c, μ and the Fickian face fluxes of the current state (read by the step and the
        read-outs)."""
        self._concentration_kernel(self.current)
        self._potential_kernel()

    def _step_calls(self, src, dst, off):
        return [
            (self._concentration_kernel, (src,)),
            (self._potential_kernel, ()),
            (self._phase_step_kernel, (src, dst, off)),
        ]

    def _read_out(self):
        """ρ, p and u of the current state into ``moments`` (a step into a spare buffer)."""
        self._refresh()
        self._phase_step_kernel(self.current, self._spare(), 1)

    @ti.func
    def _moments_at(self, b, x):
        m = self.moments[x]
        return m[0], ti.Vector([m[2 + d] for d in ti.static(range(self.lattice.dim))])

    def _first_bad(self):
        self._read_out()
        return self._first_bad_kernel(self.current)

    def _state_fields(self):
        return {
            "f": Buffer(self.f, self.current),
            **{f"g{k}": Buffer(g, self.current) for k, g in enumerate(self.g)},
        }

    # ---------------------------------------------------------------- read-out
    def lattice_fields(self):
        self._read_out()
        moments = self.moments.to_numpy()
        rho, p, u = (np.ascontiguousarray(m) for m in (moments[..., 0], moments[..., 1], moments[..., 2:]))
        rows, shift = self.energy.transform
        c = self.c.to_numpy() @ np.array(rows, self.dtype).T + np.array(shift, self.dtype)
        names = self.plan.names
        concentration = {name: c[..., k] for k, name in enumerate(names[:-1])}
        concentration[names[-1]] = 1 - c.sum(-1)
        return {
            "rho": rho,
            "u": u,
            "p": p,
            "solid": self.solid_mask(),
            "concentration": concentration,
            "mu": self.mu.to_numpy(),
        }

    def fields(self):
        """As ``LatticeSolver.fields``, plus ``concentration``: {fluid name: c} per fluid;
        a c outside C_BOUNDS (its fixed-point populations about to wrap) is a blow-up."""
        f = self.lattice_fields()
        return self._finite(
            {**self._si(f), "concentration": f["concentration"]},
            self._cell,
            within={"concentration": C_BOUNDS},
        )

    def amounts(self):
        """Each fluid's mass ρ_k Σ c Δx^d over the fluid cells, from the exact integer
        totals of the evolved variables (the last fluid's from the number of fluid cells
        less the others'), and that integer total (``exact``, FIXED_POINT per cell)."""
        fluid = ~self.solid_mask()
        totals = [int(Buffer(g, self.current).to_numpy().astype(np.int64)[:, fluid].sum()) for g in self.g]
        cells = int(fluid.sum()) * FIXED_POINT
        rows, shift = self.energy.transform
        exact = [
            sum(int(r) * t for r, t in zip(row, totals)) + int(t0) * cells for row, t0 in zip(rows, shift)
        ]
        exact.append(cells - sum(exact))
        volume = self.units.dx**self.scene.dim / FIXED_POINT
        return {
            name: Amount(rho * n * volume, n)
            for name, rho, n in zip(self.plan.names, self.plan.density, exact)
        }
