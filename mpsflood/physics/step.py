"""One MPS time step as a recipe, in two or three dimensions (Koshizuka & Oka 1996; Gotoh, Sakai & Hayashi 2002,
"Procedure of computation"; mps_methods.md section 7).

explicit viscosity + gravity (+ the side walls' eddy viscosity, bed resistance) -> collision -> number density n*
and free surface -> pressure Poisson equation -> pressure gradient correction (+ dynamic stabilization) ->
particle shifting -> rigid timbers -> walls, inflow, outflow, drift supply.

One model for any dimension: the state's arrays are (N, d), every kernel and the neighbour search are written
once for any d (:mod:`mpsflood.kernels.mps`, :mod:`mpsflood.kernels.neighbours`), and the parts a scene has are
present or absent objects, so a scene pays only for what it has (bed resistance, timbers, inflow, outflow, walls,
viscosity, SPS turbulence, shifting, dynamic stabilization, the extrapolated surface pressure, a drift supply).
What differs with the dimension is in those objects: the rigid bodies (a 2-D body turns about z, a 3-D one
carries a quaternion: one :class:`.bodies.Timbers`) and the walls (2-D rectangles and polygons, 3-D boxes and
cylinders: :mod:`.boundaries`). Options not yet measured in 3-D are refused
by the config (:func:`mpsflood.scene.tank3d.check_3d`).
"""

from __future__ import annotations

import numpy as np

from .. import kinds as K
from ..kernels import mps as km
from ..kernels.neighbours import VerletList
from . import schemes
from .base import ModelBase, PhaseTimer
from .boundaries import BedResistance, BoxGuard, Inflow, Outflow, PolygonGuard, WallGuard
from .method import sound_speed, water_depth
from .pressure import PPEAssembler
from .shifting import DynamicStabilization, Shifting
from .surface import SurfacePressure
from .turbulence import Smagorinsky

__all__ = ["Model", "PhaseTimer", "sound_speed", "water_depth"]


class Model(ModelBase):
    """The particle state plus the method's constants (:class:`~mpsflood.physics.base.ModelBase`), in the scene's
    dimension (``scene.dimension``); ``step(dt)`` advances it."""

    def __init__(self, cfg, scene):
        dim = int(getattr(cfg.scene, "dimension", 2) or 2)
        super().__init__(cfg, scene, dim)
        st, me = self.state, self.method
        n = st.n
        pr = cfg.pressure
        info = scene.info
        self.count = np.zeros(n, np.int64)
        self.idx = np.full(n, -1, np.int64)
        self._vstar = st.vector()
        self._dv = st.vector()
        self._dx = st.vector()
        self._g = np.asarray(self.g, float)
        # the first guess of the most neighbours of a particle: 64 (2-D), 128 (3-D); the builds learn it
        self.nlist = VerletList(max(me.re_n, me.re_grad, me.re_lap), cfg.kernel.skin * me.l0, 64 * (dim - 1))
        # n* and the fixed numbering over every particle (2-D), or only over the fluid, the timbers and the walls
        # with fluid in their list (3-D, where the walls are most of the particles): ``_nd_rows``, ``_near``
        self._near_rows = dim == 3
        self._nd_rows = np.ones(n, np.bool_)
        self._near = np.zeros(n, np.bool_)
        # the scene's parts, present or absent; each receives the state (and the constants) it works on
        self.channel = scene.open_domain if dim == 2 else bool(info.get("channel3d", False))
        self.inflow = Inflow(scene.inflow, st) if scene.inflow else None
        self._inflow_margin = 1.0  # m: soluble-wall particles numbered ahead of their activation
        self._escaped = 0  # fluid removed after a splash out of the domain (escapes.action = 'remove')
        self.removed = 0  # 3-D open tank: fluid removed after leaving over the top of its walls
        if dim == 3:  # a channel without the tank: what falls past the weir below the bed leaves by the outflow
            self.outflow = (Outflow(scene.bounds, st, info.get("x_remove"), cfg.escapes.action == "remove",
                                    drop=info.get("drop")) if self.channel else None)
        else:
            self.outflow = (Outflow(scene.bounds, st, info.get("x_remove"), cfg.escapes.action == "remove")
                            if scene.open_domain else None)
        self.friction = BedResistance(scene.friction, st, me.g, me.l0) if scene.friction else None
        # with side walls (3-D): the eddy viscosity's Laplacian coefficient 2 d nu_t / (lambda n0) (0: none)
        nu_t = getattr(self.friction, "nu_t", 0.0) if self.friction is not None else 0.0
        self._eddy_coef = 2 * dim * nu_t / (me.lam * me.n0_lap) if nu_t > 0 else 0.0
        self.wallguard = WallGuard(scene.solids, st, me.l0) if dim == 2 and scene.solids else None
        self.polyguard = PolygonGuard(scene.polygons, st, me.l0) if dim == 2 and scene.polygons else None
        self.boxguard = BoxGuard(info, me.l0) if dim == 3 else None
        self.guard_corrections = 0
        self.shifting = Shifting(cfg.shifting, me, st) if cfg.shifting.scheme != "none" else None
        self.surface_p = SurfacePressure(cfg.free_surface, me, st) if cfg.free_surface.pressure != "zero" else None
        # particles whose corrected gradient takes (p_j - p_i) rather than (p_j - p^_i): the fluid surface
        # particles when their pressure is extrapolated (the state's surface flags, those of the step)
        own_ref = st.surface if self.surface_p is not None else np.zeros(n, np.bool_)
        self.ds = DynamicStabilization(cfg.stabilization, me, st) if cfg.stabilization.ds else None
        self.sps = Smagorinsky(cfg.turbulence, me, n) if cfg.turbulence.model == "smagorinsky" else None
        self._active = None
        self._fixed_rows = pr.amg_reuse > 1
        self.timbers = None
        if scene.bodies:  # rigid timbers: their density sigma in the correction and the collisions
            from .bodies import Timbers

            # 3-D: the rigid guards out of the walls' boxes and the round piers
            guard = (self.boxguard.faces(), self.boxguard.cylinders) if self.boxguard is not None else (None, None)
            self.timbers = Timbers(scene.bodies, st, me.rho, *guard)
        self._inv_rho = 1.0 / st.density
        # the scheme variants, chosen once by name (mpsflood.physics.schemes)
        self.source = schemes.source(me, st, pr)
        self.gradient = schemes.gradient(me, st, pr, self._inv_rho, own_ref)
        if pr.laplacian == "hl":  # pair coefficients (standard, HL) of km.ppe_rows
            self._fill_a = (0.0, 2.0 * dim / (km.hl_lattice_sum(cfg.kernel.re_lap, dim) * me.rho))
        else:
            self._fill_a = (me.lap_a, 0.0)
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

    def stable_dt(self) -> float:
        """The method's limits, and with the side walls' eddy viscosity its diffusion limit 0.2 l0^2 / nu_t (as the
        molecular viscosity's)."""
        dt = super().stable_dt()
        if self._eddy_coef:
            dt = min(dt, 0.2 * self.l0 ** 2 / self.friction.nu_t)
        return dt

    def _neighbours(self):
        """The neighbour list, valid at the current positions. Particles past the outflow are removed and the
        active set (the soluble wall's reach, removed particles) is refreshed at a rebuild only, so neither forces
        a rebuild of its own."""
        nl = self.nlist
        if not nl.valid(self.pos):
            if self.outflow is not None:
                self._escaped += self.outflow.remove(self._vstar)
            self._active = self.active()
            self.n_active = int(np.count_nonzero(self._active))  # particles in the kernels
            # dummies only ever appear as neighbours: no row of their own (their n* stays 0, unused)
            nl.build(self.pos, self._active, self._active & (self.kind != K.DUMMY))
            if self._near_rows:
                # the particles whose number density matters until the next build: the fluid, the timbers and
                # the walls with fluid in their list (radius plus skin), the only walls that can become unknowns
                km.near_fluid(self.kind, nl.start, nl.nbr, self._near)
                self._nd_rows = self._near | (self.kind == K.FLUID) | (self.kind == K.TIMBER)
        return nl.start, nl.nbr

    def _numbering(self):
        """Fixed row numbering over every particle that may enter the solve, so the AMG hierarchy can be reused.

        The numbering holds the fluid and timber particles, the walls (every wall, or with ``_near_rows`` those
        with fluid in their list at the last build) and the soluble wall's particles up to a margin beyond its
        active reach; a particle that leaves the solve (removed at the outflow, a surface particle) keeps an
        identity row. It is renumbered only when a particle outside it becomes eligible, or when the hierarchy is
        due for a rebuild anyway and rows have gone stale. The active set and the kinds change only at a
        neighbour-list rebuild, so between rebuilds the numbering is looked at only when the hierarchy is due (and,
        with ``_near_rows``, when an unknown has no row).
        """
        due = self.solver.due()
        if self._row is not None and not due and self._numbered_at == self.nlist.builds:
            if not self._near_rows or not np.any(self._unk & (self._row < 0)):
                return self._row, self._rows
        self._numbered_at = self.nlist.builds
        kind = self.kind
        inflow = self.inflow.active_mask(margin=self._inflow_margin) & (kind == K.INFLOW) if self.inflow else None
        if self._near_rows:  # the fluid, the timbers and the walls near fluid at the last build; the unknowns
            keep = (kind == K.FLUID) | (kind == K.TIMBER) | self._near
            if inflow is not None:
                keep |= inflow
            need = self._unk
            number = keep | need
        else:  # every fluid, timber and wall particle
            need = (kind == K.FLUID) | (kind == K.TIMBER) | (kind == K.WALL)
            keep = need
            if inflow is not None:
                keep = need | inflow
                need = need | (self._active & (kind == K.INFLOW))
            number = keep
        row = self._row
        if row is None or np.any(need & (row < 0)) or (due and np.any(~keep & (row >= 0))):
            row = np.empty(self.n, np.int64)
            km.number_rows(number, row)
            self._row, self._rows = row, np.flatnonzero(number)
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
        # the side walls' eddy viscosity among the water, bed resistance
        vstar = self._vstar
        if self.sps is None:
            km.viscosity_gravity(pos, vel, kind, start, nbr, self.re_lap, self.method.visc_coef, self._g, dt, vstar)
        else:  # plus the SPS eddy viscosity (turbulence.model = "smagorinsky")
            self.sps.explicit(pos, vel, kind, start, nbr, self.g, dt, vstar)
        if self._eddy_coef:  # scene.friction.side_walls
            km.eddy_viscosity_fluid(pos, vel, kind, start, nbr, self.re_lap, self._eddy_coef, dt, vstar)
        if self.friction is not None:
            self.friction.apply(vstar, dt)
        km.advance_mobile(pos, vstar, kind, dt)
        tm.lap("explicit")
        start, nbr = self._neighbours()  # the predictor moved the particles: still within the skin?
        tm.lap("neighbours")

        # 2. collision
        co = cfg.collision
        if co.enabled:
            km.collision(pos, vstar, kind, self.body, self.rho_i, start, nbr, co.distance * self.l0,
                         co.restitution, self._dv, self._dx)
            km.apply_collision(pos, vstar, self._dv, self._dx, dt, co.separate)
            if self.timbers is not None and self.dim == 3:  # their impulses on the bridge's parts (issue 38)
                self.timbers.collided(self.scene.info, co, self.l0, pos, vstar, self._dv, self._dx, start, nbr, dt)
            tm.lap("collision")

        # 3. number density n* and free surface (Gotoh et al. (2002) eqs. 7, 9)
        km.number_density(pos, start, nbr, self.re_n, self._nd_rows, self.n_star, self.count)
        fs = cfg.free_surface
        if self._fs_mode == 2:
            km.centroid_offset(pos, kind, start, nbr, self.re_n, self.centroid)
        km.surface_flags(kind, self.n_star, self.count, self.n0, fs.beta, self.count0, fs.count_ratio,
                         self._fs_mode, self.centroid, fs.centroid_offset * self.l0, self.surface)
        if self._contact is not None:  # near a solid-solid contact: free surface only if one-sided
            km.solid_contacts(pos, kind, self.body, self._timber_idx, start, nbr, co.contact_distance * self.l0,
                              self.re_n, self._seed, self._contact)
            km.contact_surface(pos, kind, self._contact, self.n_star, self.n0, fs.beta, start, nbr, self.re_n,
                               co.contact_offset * self.l0, self.surface)
        tm.lap("number_density")

        # 4. pressure Poisson equation (Gotoh et al. (2002) eq. 8)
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

        # 5. pressure gradient correction (Gotoh et al. (2002) eq. 3)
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

        # 7. boundaries: walls (fluid that tunnelled into a wall is put back; over the walls, removed), the
        # soluble wall, the outflow (at the neighbour-list rebuilds)
        if self.wallguard is not None:
            self.wallguard.apply()
        if self.polyguard is not None:
            self.polyguard.apply()
        if self.boxguard is not None:
            back, gone = self.boxguard.apply(pos, vel, kind)
            self.guard_corrections += back
            if gone.size:
                self._remove(gone)
                if self.channel:  # spray over a side wall's top, outside the channel
                    self._escaped += int(gone.size)
                else:
                    self.removed += int(gone.size)
        if self.inflow is not None:
            self.inflow.advance(dt)
        tm.lap("boundaries")
        self.t += dt
        self.steps += 1
        if self.supply is not None:
            self.supply.advance(self.t)

    def _remove(self, gone) -> None:
        self.kind[gone] = K.REMOVED
        self.vel[gone] = 0.0
        self.p[gone] = 0.0
        self.nlist.invalidate()
        self._row = None

    # --- counts --------------------------------------------------------------------------------------------
    @property
    def n_escaped(self) -> int:
        """Fluid particles removed after a splash out of the domain (a channel), or after leaving over the top of
        an open 3-D tank (written as ``n_removed`` in a 3-D file)."""
        return self.removed if self.boxguard is not None and not self.channel else self._escaped

    @n_escaped.setter
    def n_escaped(self, v: int) -> None:
        self._escaped = int(v)

    @property
    def n_removed(self) -> int:
        """Particles removed: at a channel's outflow, or over the walls of an open tank."""
        return self.outflow.removed if self.outflow is not None else self.removed

    def checkpoint_counts(self) -> tuple[int, int, int]:
        """(removed over the walls of an open tank, escaped from a channel, removed at the outflow): what a 3-D
        checkpoint keeps beside the particles (mpsflood.output.netcdf)."""
        return self.removed, self._escaped, self.outflow.removed if self.outflow is not None else 0

    # --- checkpoints ---------------------------------------------------------------------------------------
    def restore(self, ck: dict) -> None:
        """Set the state from a checkpoint (mpsflood.output.netcdf.read_checkpoint: the particles, ``state`` = (t,
        steps, converted, ...) and ``body``, one row per timber; a 3-D file's ``state`` also holds (record, removed,
        escaped, outflow removed, probe samples))."""
        self._restore_particles(ck)
        if self.timbers is not None:
            self.timbers.restore(ck["body"])
        if self.dim == 3:
            st = ck["state"]
            self.removed, self._escaped = int(st[4]), int(st[5])
            if self.outflow is not None:
                self.outflow.removed = int(st[6])
            if self.supply is not None:
                self.supply.restore(ck.get("supply", (0.0, 0.0)))
        else:
            displaced = 0
            if self.supply is not None:
                self.supply.restore(ck.get("supply", (0.0, 0.0)))
                displaced = self.supply.displaced
            self._escaped = int(ck.get("escaped", 0))
            if self.outflow is not None:  # removed through the outflow, not displaced by a timber or escaped
                self.outflow.removed = (int(np.count_nonzero(self.kind == K.REMOVED)) - displaced - self._escaped)
        self.reset_caches()
