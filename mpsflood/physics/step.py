"""One MPS time step as a recipe (Koshizuka & Oka 1996; Gotoh, Sakai & Hayashi 2002, "Procedure of computation").

explicit viscosity + gravity (+ bed resistance) -> collision -> number density n* and free surface ->
pressure Poisson equation -> pressure gradient correction (+ dynamic stabilization) -> particle shifting ->
rigid timbers -> inflow / outflow / traps.

Optional parts (bed resistance, timbers, inflow, outflow, traps, viscosity, SPS turbulence, shifting, dynamic
stabilization) are present or absent objects, so a scene pays only for what it has.
"""

from __future__ import annotations

import numpy as np

from .. import kinds as K
from ..kernels import mps as km
from ..kernels import neighbours as kn
from . import schemes
from .base import ModelBase, PhaseTimer
from .bodies import Timbers
from .boundaries import BedResistance, Inflow, Outflow, PolygonGuard, WallGuard
from .method import sound_speed, water_depth
from .pressure import PPEAssembler
from .shifting import DynamicStabilization, Shifting
from .surface import SurfacePressure
from .turbulence import Smagorinsky

__all__ = ["Model", "PhaseTimer", "sound_speed", "water_depth"]


class Model(ModelBase):
    """The 2-D particle state plus the method's constants (:class:`~mpsflood.physics.base.ModelBase`);
    ``step(dt)`` advances it."""

    def __init__(self, cfg, scene):
        super().__init__(cfg, scene, 2)
        st, me = self.state, self.method
        n = st.n
        pr = cfg.pressure
        self.count = np.zeros(n, np.int64)
        self.idx = np.full(n, -1, np.int64)
        self._nd_rows = np.ones(n, np.bool_)  # the number density of every particle
        self._g = np.asarray(self.g, float)
        self._vstar = st.vector()
        self._dv = st.vector()
        self._dx = st.vector()
        self.nlist = kn.VerletList(max(me.re_n, me.re_grad, me.re_lap), cfg.kernel.skin * me.l0)
        # the scene's parts, present or absent; each receives the state (and the constants) it works on
        self.timbers = Timbers(scene.bodies, st, me.rho) if scene.bodies else None
        self.inflow = Inflow(scene.inflow, st) if scene.inflow else None
        self.n_escaped = 0  # fluid particles removed after a splash out of the domain (escapes.action = 'remove')
        self.outflow = Outflow(scene.bounds, st, scene.info.get("x_remove"),
                               cfg.escapes.action == "remove") if scene.open_domain else None
        self.friction = BedResistance(scene.friction, st, me.g, me.l0) if scene.friction else None
        self.wallguard = WallGuard(scene.solids, st, me.l0) if scene.solids else None
        self.polyguard = PolygonGuard(scene.polygons, st, me.l0) if scene.polygons else None
        self.shifting = Shifting(cfg.shifting, me, st) if cfg.shifting.scheme != "none" else None
        self.surface_p = SurfacePressure(cfg.free_surface, me, st) if cfg.free_surface.pressure != "zero" else None
        # particles whose corrected gradient takes (p_j - p_i) rather than (p_j - p^_i): the fluid surface
        # particles when their pressure is extrapolated (the state's surface flags, those of the step)
        own_ref = st.surface if self.surface_p is not None else np.zeros(n, np.bool_)
        self.ds = DynamicStabilization(cfg.stabilization, me, st) if cfg.stabilization.ds else None
        self.sps = Smagorinsky(cfg.turbulence, me, n) if cfg.turbulence.model == "smagorinsky" else None
        self._active = None
        self._inv_rho = 1.0 / st.density
        self._fixed_rows = pr.amg_reuse > 1
        # the scheme variants, chosen once by name (mpsflood.physics.schemes)
        self.source = schemes.source(me, st, pr)
        self.gradient = schemes.gradient(me, st, pr, self._inv_rho, own_ref)
        if pr.laplacian == "hl":  # pair coefficients (standard, HL) of km.ppe_rows
            self._fill_a = (0.0, 4.0 / (km.hl_lattice_sum(cfg.kernel.re_lap, 2) * me.rho))
        else:
            self._fill_a = (me.lap_a, 0.0)
        self._inflow_margin = 1.0  # m: soluble-wall particles numbered ahead of their activation
        self._unk = np.zeros(n, np.bool_)
        self._ppe = PPEAssembler()
        self._fs_mode = {"number_density": 0, "neighbour_count": 1, "centroid": 2}[cfg.free_surface.criterion]
        self.centroid = np.zeros(n)
        # wetted solid-solid gaps: only when there are timbers to touch something
        self._timber_idx = np.flatnonzero((st.kind == K.TIMBER) | (st.kind == K.DORMANT))
        wet = cfg.collision.wetted_contacts and self._timber_idx.size > 0
        self._contact = np.zeros(n, np.bool_) if wet else None
        self._seed = np.zeros(n, np.bool_) if wet else None
        self.supply = None
        if scene.supply:  # a drift supply: its timbers due at t = 0 are released now
            from ..scene.supply import draws
            from .supply import Supply

            self.supply = Supply(scene.supply, st, me.l0, draws(cfg), on_release=self.nlist.invalidate)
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

    def _neighbours(self):
        """The neighbour list, valid at the current positions. Particles past the outflow are removed and the
        active set (the soluble wall's reach, removed particles) is refreshed at a rebuild only, so neither forces
        a rebuild of its own."""
        nl = self.nlist
        if not nl.valid(self.pos):
            if self.outflow is not None:
                self.n_escaped += self.outflow.remove(self._vstar)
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

        source = self.source
        if source.needs_nk:
            km.number_density(pos, start, nbr, self.re_n, self._nd_rows, source.n_k, self.count)
        if source.needs_rate_k:
            km.number_density_rate(pos, vel, kind, start, nbr, self.re_n, source.dndt_k)
        # 1. explicit: viscosity (+ SPS eddy viscosity) and gravity (Gotoh et al. (2002) eq. 2 without pressure),
        # bed resistance
        if self.sps is None:
            km.viscosity_gravity(pos, vel, kind, start, nbr, self.re_lap, self.method.visc_coef, self._g, dt,
                                 self._vstar)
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
        km.number_density(pos, start, nbr, self.re_n, self._nd_rows, self.n_star, self.count)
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
        src, diag_add = self._ppe_source(pos, vstar, kind, start, nbr, dt)
        if self.surface_p is not None:  # the surface particles' known pressures
            self.surface_p.values(start, nbr)
            self.surface_p.add_rhs(unk, start, nbr, *self._fill_a, src)
        A, b, x0 = self._ppe.assemble(pos, kind, row_of, rows, unk, start, nbr, self.re_lap, *self._fill_a,
                                      diag_add, self.method.lap_a * self.n0_lap + diag_add, src,
                                      self._warm_start(dt))
        tm.lap("assembly")
        self._solve(A, b, x0, rows, unk, m, dt)
        if self.surface_p is not None:
            self.surface_p.impose()
        tm.start()

        # 5. pressure gradient correction
        self.gradient(start, nbr, dt, self._dv)
        if self.ds is not None:
            self.ds.apply(vstar, self._dv, start, nbr, dt)
        km.apply_correction(pos, vel, vstar, self._dv, dt)
        tm.lap("correction")
        if self.shifting is not None:
            self.shifting.apply(start, nbr, dt)
            tm.lap("shifting")

        # 6. rigid timbers (Gotoh et al. (2002) eqs. 10-14)
        if self.timbers is not None:
            self.timbers.update(dt, self.t)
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

    # --- checkpoints ---------------------------------------------------------------------------------------
    def restore(self, ck: dict) -> None:
        """Set the state from a checkpoint (see mpsflood.output.netcdf.read_checkpoint)."""
        self._restore_particles(ck)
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
