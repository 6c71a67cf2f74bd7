"""One MPS time step as a recipe (Koshizuka & Oka 1996; Gotoh, Sakai & Hayashi 2002, "Procedure of computation").

explicit viscosity + gravity (+ bed resistance) -> collision -> number density n* and free surface ->
pressure Poisson equation -> pressure gradient correction (+ dynamic stabilization) -> particle shifting ->
rigid timbers -> inflow / outflow / traps.

Optional parts (bed resistance, timbers, inflow, outflow, traps, viscosity, SPS turbulence, shifting, dynamic
stabilization) are present or absent objects, so a scene pays only for what it has.
"""

from __future__ import annotations

import math
import time
from collections import defaultdict

import numpy as np

from .. import kinds as K
from ..kernels import mps as km
from ..kernels import neighbours as kn
from ..kernels import stabilize as ks
from .bodies import Timbers
from .boundaries import BedResistance, Inflow, Outflow, PolygonGuard, WallGuard
from .pressure import PPEAssembler, PressureSolver
from .shifting import DynamicStabilization, Shifting
from .surface import SurfacePressure
from .turbulence import Smagorinsky


class PhaseTimer:
    def __init__(self):
        self.total = defaultdict(float)
        self._t = 0.0

    def start(self):
        self._t = time.perf_counter()

    def lap(self, name):
        t = time.perf_counter()
        self.total[name] += t - self._t
        self._t = t


def water_depth(info) -> float:
    """The scene's water depth H in m (``Scene.info``): a channel's depth, a tank's fluid height."""
    return info.get("depth", info.get("fluid_height"))


def sound_speed(cfg, info) -> float:
    """The weakly compressible PPE's sound speed in m/s: ``pressure.sound_speed``, else ``sound_speed_factor``
    times sqrt(2 g H) with H the scene's :func:`water_depth`; 0 for off."""
    pr = cfg.pressure
    if pr.sound_speed > 0 or pr.sound_speed_factor <= 0:
        return pr.sound_speed
    return pr.sound_speed_factor * math.sqrt(2.0 * cfg.physics.g * water_depth(info))


class Model:
    """Particle state plus the method's constants; ``step(dt)`` advances it."""

    def __init__(self, cfg, scene):
        self.cfg = cfg
        l0 = cfg.particles.l0
        self.l0 = l0
        self.dim = 2
        k = cfg.kernel
        self.re_n, self.re_grad, self.re_lap = k.re_n * l0, k.re_grad * l0, k.re_lap * l0
        n0n, n0l, lam, n0g, cnt = km.lattice_constants(k.re_n, k.re_lap, k.re_grad)
        self.n0 = n0n
        self.n0_lap = n0l
        self.lam = lam * l0 * l0
        self.n0_grad = n0g
        self.count0 = cnt
        ph = cfg.physics
        self.rho = ph.rho
        self.nu = ph.nu
        from ..scene import gravity_vector

        self.g = tuple(ph.gravity) if ph.gravity is not None else gravity_vector(ph.g, ph.slope)
        self.pos = scene.pos.astype(np.float64).copy()
        self.vel = scene.vel.astype(np.float64).copy()
        self.kind = scene.kind.astype(np.int8).copy()
        self.body = scene.body.astype(np.int32).copy()
        n = len(self.pos)
        self.n = n
        self.p = np.zeros(n)
        self.n_star = np.zeros(n)
        self.count = np.zeros(n, np.int64)
        self.surface = np.zeros(n, np.bool_)
        self.idx = np.full(n, -1, np.int64)
        self.rho_i = np.full(n, self.rho)
        self._vstar = np.zeros((n, 2))
        self.n_k = np.zeros(n)
        self.div = np.zeros(n)
        self._dv = np.zeros((n, 2))
        self._dx = np.zeros((n, 2))
        self.t = 0.0
        self.steps = 0
        self.timers = PhaseTimer()
        pr = cfg.pressure
        self.solver = PressureSolver(pr.solver, pr.tol, pr.maxiter, pr.amg_reuse, pr.amg_theta,
                                     pr.amg_interpolation, pr.amg_smoother, pr.amg_jacobi_omega)
        self.last_iters = 0
        self.last_residual = 0.0
        self.last_converged = True
        self.last_matrix = None
        self.scene = scene
        self.nlist = kn.VerletList(max(self.re_n, self.re_grad, self.re_lap), cfg.kernel.skin * l0)
        self.timbers = Timbers(scene.bodies, self) if scene.bodies else None
        self.inflow = Inflow(scene.inflow, self) if scene.inflow else None
        self.n_escaped = 0  # fluid particles removed after a splash out of the domain (escapes.action = 'remove')
        self.outflow = Outflow(scene.bounds, self, scene.info.get("x_remove"),
                               cfg.escapes.action == "remove") if scene.open_domain else None
        self.friction = BedResistance(scene.friction, self) if scene.friction else None
        self.wallguard = WallGuard(scene.solids, self) if scene.solids else None
        self.polyguard = PolygonGuard(scene.polygons, self) if scene.polygons else None
        self.shifting = Shifting(cfg.shifting, self) if cfg.shifting.scheme != "none" else None
        self.surface_p = SurfacePressure(cfg.free_surface, self) if cfg.free_surface.pressure != "zero" else None
        # particles whose corrected gradient takes (p_j - p_i) rather than (p_j - p^_i): the fluid surface
        # particles when their pressure is extrapolated (self.surface, whose flags are those of the step)
        self._own_ref = self.surface if self.surface_p is not None else np.zeros(n, np.bool_)
        self.ds = DynamicStabilization(cfg.stabilization, self) if cfg.stabilization.ds else None
        self.sps = Smagorinsky(cfg.turbulence, self) if cfg.turbulence.model == "smagorinsky" else None
        self._visc_coef = 2 * self.dim * self.nu / (self.lam * self.n0_lap)
        self._lap_a = 2 * self.dim / (self.lam * self.n0_lap * self.rho)
        self.ppe_unknowns = 0
        self.n_active = 0
        self._active = None
        self._inv_rho = 1.0 / self.rho_i
        self._fixed_rows = pr.amg_reuse > 1
        self.dndt = np.zeros(n)
        self.dndt_k = np.zeros(n)
        self._source = getattr(self, f"_source_{pr.source}")
        # PPE diagonal kappa / dt^2 (1/Pa): the quasi-compressibility, plus w / (rho c^2) for a sound speed c, w
        # the weight of the source's (n - n0) / n0 term, so that at rest (n - n0) / n0 = p / (rho c^2)
        self._kappa = pr.compressibility
        self.sound_speed = sound_speed(cfg, scene.info)
        if self.sound_speed > 0:
            w = pr.relaxation if pr.source == "standard" else pr.mixed_gamma
            self._kappa += w / (self.rho * self.sound_speed ** 2)
        # the source's shift w p_ref / (rho c^2) / dt^2: at rest (n - n0) / n0 = (p - p_ref) / (rho c^2), so that
        # with p_ref the mean hydrostatic pressure the water keeps its volume (its surface stays where it was put)
        self.p_ref = 0.0
        if self.sound_speed > 0 and pr.compression_reference == "mean":
            self.p_ref = 0.5 * self.rho * abs(self.g[1]) * water_depth(scene.info)
        self._src_shift = (self._kappa - pr.compressibility) * self.p_ref
        if pr.laplacian == "hl":  # pair coefficients (standard, HL) of km.ppe_rows
            self._fill_a = (0.0, 4.0 / (km.hl_lattice_sum(cfg.kernel.re_lap) * self.rho))
        else:
            self._fill_a = (self._lap_a, 0.0)
        self._row = None
        self._numbered_at = -1  # neighbour-list build at which the numbering was last examined
        self._inflow_margin = 1.0  # m: soluble-wall particles numbered ahead of their activation
        self._rows = None
        self._unk = np.zeros(n, np.bool_)
        self._ppe = PPEAssembler()
        self._grad = getattr(self, f"_grad_{pr.gradient}")
        self._re_min = pr.min_radius * l0 if pr.min_radius > 0 else self.re_grad  # p^ of the corrected gradient
        self.pmin = np.zeros(n)
        self._raw = np.zeros(n)  # the last two PPE solutions per particle (before the clamp) and the guess
        self._raw_prev = np.zeros(n)
        self._guess = np.zeros(n)
        self._history = 0
        self._dt_prev = 1.0
        self._fs_mode = {"number_density": 0, "neighbour_count": 1, "centroid": 2}[cfg.free_surface.criterion]
        self.centroid = np.zeros(n)
        # wetted solid-solid gaps: only when there are timbers to touch something
        self._timber_idx = np.flatnonzero((self.kind == K.TIMBER) | (self.kind == K.DORMANT))
        wet = cfg.collision.wetted_contacts and self._timber_idx.size > 0
        self._contact = np.zeros(n, np.bool_) if wet else None
        self._seed = np.zeros(n, np.bool_) if wet else None
        self.supply = None
        if scene.supply:  # a drift supply: its timbers due at t = 0 are released now
            from ..scene.supply import draws
            from .supply import Supply

            self.supply = Supply(scene.supply, self, draws(cfg))
            self.supply.advance(0.0)

    # --- helpers -------------------------------------------------------------------------------------------
    def active(self) -> np.ndarray:
        a = self.kind != K.REMOVED
        if self.inflow is not None:
            a &= self.inflow.active_mask()
        if self.supply is not None:
            a &= self.kind != K.DORMANT
        return a

    def max_speed(self) -> float:
        return float(km.max_speed(self.vel, self.kind))

    def stable_dt(self) -> float:
        """Largest dt allowed by Courant, gravity and viscous limits and the configured bounds."""
        t = self.cfg.time
        u = self.max_speed()
        dt = t.dt_max
        if u > 0:
            dt = min(dt, t.cfl * self.l0 / u)
        gmag = math.hypot(*self.g)
        if gmag > 0:
            dt = min(dt, t.gravity_number * math.sqrt(self.l0 / gmag))
        if self.nu > 0:
            dt = min(dt, 0.2 * self.l0 ** 2 / self.nu)
        return dt

    def _neighbours(self):
        """The neighbour list, valid at the current positions. Particles past the outflow are removed and the
        active set (the soluble wall's reach, removed particles) is refreshed at a rebuild only, so neither forces
        a rebuild of its own."""
        nl = self.nlist
        if not nl.valid(self.pos):
            if self.outflow is not None:
                self.outflow.remove(self._vstar)
            self._active = self.active()
            self.n_active = int(np.count_nonzero(self._active))  # particles in the kernels
            # dummies only ever appear as neighbours: no row of their own (their n* stays 0, unused)
            nl.build(self.pos, self._active, self._active & (self.kind != K.DUMMY))
        return nl.start, nl.nbr

    def _numbering(self):
        """Fixed row numbering over every particle that may enter the solve, so the AMG hierarchy can be reused.

        The numbering holds the fluid, timber and wall particles and the soluble wall's particles up to a
        margin beyond its active reach; a particle that leaves the solve (removed at the outflow, a surface
        particle) keeps an identity row. It is renumbered only when a particle outside it becomes eligible, or
        when the hierarchy is due for a rebuild anyway and rows have gone stale. The active set and the kinds
        change only at a neighbour-list rebuild (removals, the soluble wall's reach; a soluble-wall particle that
        turns fluid already has its row), so between rebuilds the numbering is looked at only when the hierarchy
        is due.
        """
        due = self.solver.due()
        if self._row is not None and not due and self._numbered_at == self.nlist.builds:
            return self._row, self._rows
        self._numbered_at = self.nlist.builds
        kind = self.kind
        need = (kind == K.FLUID) | (kind == K.TIMBER) | (kind == K.WALL)
        keep = need
        if self.inflow is not None:
            blk = kind == K.INFLOW
            keep = need | (self.inflow.active_mask(margin=self._inflow_margin) & blk)
            need = need | (self._active & blk)
        row = self._row
        if row is None or np.any(need & (row < 0)) or (due and np.any(~keep & (row >= 0))):
            row = np.empty(self.n, np.int64)
            km.number_rows(keep, row)
            self._row, self._rows = row, np.flatnonzero(keep)
        return self._row, self._rows

    # --- the step ------------------------------------------------------------------------------------------
    def step(self, dt: float) -> None:
        cfg = self.cfg
        tm = self.timers
        tm.start()
        pos, vel, kind = self.pos, self.vel, self.kind
        start, nbr = self._neighbours()
        tm.lap("neighbours")

        if cfg.pressure.source in ("mixed", "hs_ecs"):
            km.number_density(pos, start, nbr, self.re_n, self.n_k, self.count)
        if cfg.pressure.source == "hs_ecs":
            km.number_density_rate(pos, vel, kind, start, nbr, self.re_n, self.dndt_k)
        # 1. explicit: viscosity (+ SPS eddy viscosity) and gravity (Gotoh et al. (2002) eq. 2 without pressure),
        # bed resistance
        gx, gy = self.g
        if self.sps is None:
            km.viscosity_gravity(pos, vel, kind, start, nbr, self.re_lap, self._visc_coef, gx, gy, dt, self._vstar)
        else:  # plus the SPS eddy viscosity (turbulence.model = "smagorinsky")
            self.sps.explicit(pos, vel, kind, start, nbr, self.g, dt, self._vstar)
        vstar = self._vstar
        if self.friction is not None:
            self.friction.apply(vstar, dt)
        km.advance_mobile(pos, vstar, kind, dt)
        tm.lap("explicit")
        start, nbr = self._neighbours()  # the predictor moved the particles: still within the skin?
        tm.lap("neighbours")

        # 2. collision
        if cfg.collision.enabled:
            km.collision(pos, vstar, kind, self.body, self.rho_i, start, nbr, cfg.collision.distance * self.l0,
                         cfg.collision.restitution, self._dv, self._dx)
            km.apply_collision(pos, vstar, self._dv, self._dx, dt, cfg.collision.separate)
            tm.lap("collision")

        # 3. number density n* and free surface
        km.number_density(pos, start, nbr, self.re_n, self.n_star, self.count)
        fs = cfg.free_surface
        if self._fs_mode == 2:
            km.centroid_offset(pos, kind, start, nbr, self.re_n, self.centroid)
        km.surface_flags(kind, self.n_star, self.count, self.n0, fs.beta, self.count0, fs.count_ratio,
                         self._fs_mode, self.centroid, fs.centroid_offset * self.l0, self.surface)
        if self._contact is not None:
            km.solid_contacts(pos, kind, self.body, self._timber_idx, start, nbr,
                              cfg.collision.contact_distance * self.l0, self.re_n, self._seed, self._contact)
            km.contact_surface(pos, kind, self._contact, self.n_star, self.n0, fs.beta, start, nbr, self.re_n,
                               cfg.collision.contact_offset * self.l0, self.surface)
        tm.lap("number_density")

        # 4. pressure Poisson equation
        unk = self._unk
        m = km.ppe_unknown_flags(pos, kind, self.surface, start, nbr, self.re_lap, unk)
        if self._fixed_rows:
            row_of, rows = self._numbering()
        else:
            km.number_rows(unk, self.idx)
            row_of, rows = self.idx, np.flatnonzero(unk)
        pr = cfg.pressure
        diag_add = self._kappa / dt ** 2
        src = self._source(pos, vstar, kind, start, nbr, dt)
        if self._src_shift:
            src += self._src_shift / dt ** 2
        if self._contact is not None:  # a solid-solid gap pushes when it closes, never pulls
            np.maximum(src, 0.0, out=src, where=self._contact)
        if self.surface_p is not None:  # the surface particles' known pressures
            self.surface_p.values(start, nbr)
            self.surface_p.add_rhs(unk, start, nbr, *self._fill_a, src)
        A, b, x0 = self._ppe.assemble(pos, kind, row_of, rows, unk, start, nbr, self.re_lap, *self._fill_a,
                                      diag_add, self._lap_a * self.n0_lap + diag_add, src, self._warm_start(dt))
        tm.lap("assembly")
        s0, v0 = self.solver.setup_time, self.solver.solve_time
        x, its, res, ok = self.solver.solve(A, b, x0, self._ppe.diagonal)
        self.last_matrix = A
        self._raw, self._raw_prev = self._raw_prev, self._raw
        km.scatter_pressure(rows, unk, x, pr.clamp_negative, self.p, self._raw)
        if self.surface_p is not None:
            self.surface_p.impose()
        self._history = min(self._history + 1, 2)
        self._dt_prev = dt
        self.last_iters, self.last_residual, self.last_converged = its, res, ok
        self.ppe_unknowns = m
        tm.total["amg_setup"] += self.solver.setup_time - s0
        tm.total["solve"] += self.solver.solve_time - v0
        tm.start()

        # 5. pressure gradient correction
        self._grad(start, nbr, dt)
        if self.ds is not None:
            self.ds.apply(vstar, self._dv, start, nbr, dt)
        km.apply_correction(pos, vel, vstar, self._dv, dt)
        tm.lap("correction")
        if self.shifting is not None:
            self.shifting.apply(start, nbr, dt)
            tm.lap("shifting")

        # 6. rigid timbers (Gotoh et al. (2002) eqs. 10-14)
        if self.timbers is not None:
            self.timbers.update(dt)
            tm.lap("bodies")

        # 7. boundaries: walls, soluble wall, outflow
        if self.wallguard is not None:
            self.wallguard.apply()
        if self.polyguard is not None:
            self.polyguard.apply()
        if self.inflow is not None:
            self.inflow.advance(dt)
        if self.inflow is not None or self.outflow is not None:
            tm.lap("boundaries")
        self.t += dt
        self.steps += 1
        if self.supply is not None:
            self.supply.advance(self.t)

    def _warm_start(self, dt):
        """The CG's first guess: the pressure extrapolated linearly from the last two solutions (before the
        clamp), which saves about one iteration in seven; the last pressure when there is less history. The
        history starts again at every checkpoint (:meth:`reset_caches`), so a resumed run makes the same
        guesses."""
        if self._history < 2:
            return self.p
        km.extrapolate(self._raw, self._raw_prev, dt / self._dt_prev, self._guess)
        return self._guess

    # --- pressure source variants (chosen once; the hot loops carry no flags) --------------------------------
    # Each returns the source of every particle (the assembly takes the unknowns' rows).
    def _source_standard(self, pos, vstar, kind, start, nbr, dt):
        """Seed eq. 8 with relaxation: gamma / dt^2 (n* - n0) / n0 (Koshizuka & Oka 1996)."""
        return self.cfg.pressure.relaxation / dt ** 2 * (self.n_star - self.n0) / self.n0

    def _source_mixed(self, pos, vstar, kind, start, nbr, dt):
        """Tanaka & Masunaga (2010): -(div u*) / dt + gamma / dt^2 (n^k - n0) / n0."""
        km.divergence(pos, vstar, kind, start, nbr, self.re_n, self.dim / self.n0, self.div)
        g = self.cfg.pressure.mixed_gamma
        return -self.div / dt + g / dt ** 2 * (self.n_k - self.n0) / self.n0

    def _source_hs(self, pos, vstar, kind, start, nbr, dt):
        """Khayyer & Gotoh (2009): (Dn/Dt)* / (n0 dt), Dn/Dt from the exact derivative of the kernel."""
        km.number_density_rate(pos, vstar, kind, start, nbr, self.re_n, self.dndt)
        return self.dndt / (self.n0 * dt)

    def _source_hs_ecs(self, pos, vstar, kind, start, nbr, dt):
        """Khayyer & Gotoh (2011): HS plus the error-compensating terms
        alpha1 (Dn/Dt)^k / (n0 dt) + alpha2 (n^k - n0) / (n0 dt^2), alpha1 = |n^k - n0| / n0,
        alpha2 = |dt (Dn/Dt)^k / n0|."""
        hs = self._source_hs(pos, vstar, kind, start, nbr, dt)
        nk = self.n_k
        dk = self.dndt_k
        a1 = np.abs(nk - self.n0) / self.n0
        a2 = np.abs(dt * dk / self.n0)
        return hs + a1 * dk / (self.n0 * dt) + a2 * (nk - self.n0) / (self.n0 * dt ** 2)

    # --- pressure gradient variants: the velocity correction into self._dv ------------------------------------
    def _grad_standard(self, start, nbr, dt):
        """Seed eq. 3 (Koshizuka & Oka 1996): p_j - p^_i, the minimum and the sum in one pass."""
        km.pressure_gradient_standard(self.pos, self.kind, self.p, start, nbr, self.re_grad,
                                      self.dim / self.n0_grad, dt, self._inv_rho, self._dv)

    def _grad_cmps(self, start, nbr, dt):
        """Khayyer & Gotoh (2008): (p_i + p_j) - (p^_i + p^_j), the pair coefficient a_i + p_j - b_j of
        km.pressure_gradient."""
        km.neighbourhood_min(self.pos, self.kind, self.p, start, nbr, self.re_grad, True, self.pmin)
        km.pressure_gradient(self.pos, self.kind, self.p - self.pmin, self.p, self.pmin, start, nbr, self.re_grad,
                             self.dim / self.n0_grad, dt, self._inv_rho, self._dv)

    def _grad_corrected(self, start, nbr, dt):
        """Khayyer & Gotoh (2011): the gradient correction matrix C_i on Gotoh et al. (2002) eq. 3's (p_j - p^_i)
        (:func:`mpsflood.kernels.stabilize.pressure_gradient_corrected`)."""
        ks.pressure_gradient_corrected(self.pos, self.kind, self.p, start, nbr, self.re_grad, self.n0_grad,
                                       self.dim, dt, self._inv_rho, self.cfg.pressure.correction_det, True,
                                       self._own_ref, self._re_min, self._dv)

    # --- checkpoints ---------------------------------------------------------------------------------------
    def restore(self, ck: dict) -> None:
        """Set the state from a checkpoint (see mpsflood.output.netcdf.read_checkpoint)."""
        self.pos[:] = ck["pos"]
        self.vel[:] = ck["vel"]
        self.p[:] = ck["p"]
        self.kind[:] = ck["kind"]
        t, steps, conv, _ = ck["state"]
        self.t = float(t)
        self.steps = int(steps)
        if self.inflow is not None:
            self.inflow.block = np.flatnonzero(self.kind == K.INFLOW)
            self.inflow.converted = int(conv)
        if self.timbers is not None:
            for b, row in zip(self.timbers.bodies, ck["body"], strict=True):
                b.centre = row[:2].copy()
                b.angle = float(row[2])
                b.vel = row[3:5].copy()
                b.omega = float(row[5])
                b.trapped = bool(row[6])
        displaced = 0
        if self.supply is not None:
            self.supply.restore(ck.get("supply", (0.0, 0.0)))
            displaced = self.supply.displaced
        self.n_escaped = int(ck.get("escaped", 0))
        if self.outflow is not None:  # removed through the outflow, not displaced by a released timber or escaped
            self.outflow.removed = int(np.count_nonzero(self.kind == K.REMOVED)) - displaced - self.n_escaped
        self.reset_caches()

    def reset_caches(self) -> None:
        """Forget the neighbour list, the AMG hierarchy and the warm start's history. Done at every checkpoint
        (``output.checkpoint_every``), so a run resumed from one continues exactly as the uninterrupted run did."""
        self.nlist.invalidate()
        self.solver.reset()
        self._row = None
        self._history = 0
