"""One MPS time step in three dimensions, as a recipe (Koshizuka & Oka 1996; mps_methods.md section 7).

explicit viscosity + gravity -> collision -> number density n* and free surface -> pressure Poisson equation
(PyAMG hierarchy, compiled CG: :class:`~mpsflood.physics.pressure.PressureSolver`) -> pressure gradient correction
-> particles over the top of an open tank removed.

It shares :class:`~mpsflood.physics.base.ModelBase` with the 2-D :class:`~mpsflood.physics.step.Model` (the
state, the constants, the solver's bookkeeping) and the kernels of :mod:`mpsflood.kernels.mps` (each written once
for any dimension), and has its own recipe: it runs on a :class:`~mpsflood.state.ParticleState` of (N, 3) arrays
with :mod:`mpsflood.kernels.neighbours3d` and the 3-D wall guards of :mod:`mpsflood.kernels.guards`. The options
3-D does not support are refused by the config (:func:`mpsflood.scene.tank3d.check_3d`).
"""

from __future__ import annotations

import math

import numpy as np

from .. import kinds as K
from ..kernels import guards as kg
from ..kernels import mps as km
from ..kernels.neighbours3d import VerletList3D, grown
from . import schemes
from .amg import csr_unsorted
from .base import ModelBase
from .boundaries import BedResistance, Inflow, Outflow
from .pressure import PPEAssembler
from .turbulence import Smagorinsky


class PPEAssembler3D(PPEAssembler):
    """:class:`~mpsflood.physics.pressure.PPEAssembler` (the rows of :func:`~mpsflood.kernels.mps.ppe_rows`
    with the standard Laplacian, and their compaction) into storage kept between steps as the padded buffers are
    (a 3-D matrix is a hundred megabytes and more: faulting in a fresh one each step costs more than its
    compaction)."""

    def __init__(self):
        super().__init__()
        self._work = {}

    def assemble(self, pos, kind, row_of, rows, unk, start, nbr, re_lap, a, diag_add, diag_ident, src, p):
        need = nbr.shape[0] + pos.shape[0]
        if self._idx.shape[0] < need:
            self._idx = np.empty(int(need * 1.25) + 16, np.int32)
            self._dat = np.empty(self._idx.shape[0])
        nrow = rows.shape[0]
        counts = np.empty(nrow, np.int32)
        km.ppe_rows(pos, kind, row_of, unk, start, nbr, re_lap, a, 0.0, diag_add, diag_ident, self._idx, self._dat,
                    counts)
        indptr = np.zeros(nrow + 1, np.int32)
        np.cumsum(counts, out=indptr[1:])
        nnz = int(indptr[-1])
        # the compacted matrix's storage is kept too: by the next assembly the solver has done with the last
        # matrix (a reused AMG hierarchy takes the new one as its finest level before it solves)
        indices = grown(self._work, "indices", nnz, np.int32)
        data = grown(self._work, "data", nnz, np.float64)
        b = np.empty(nrow)
        x0 = np.empty(nrow)
        self.diagonal = np.empty(nrow)
        km.ppe_compact(rows, start, self._idx, self._dat, indptr, indices, data, unk, src, p, b, x0, self.diagonal)
        return csr_unsorted(data, indices, indptr, (nrow, nrow)), b, x0


class Model3D(ModelBase):
    """The 3-D particle state plus the method's constants (:class:`~mpsflood.physics.base.ModelBase`);
    ``step(dt)`` advances it. The interface the run loop uses is the 2-D Model's."""

    def __init__(self, cfg, scene):
        super().__init__(cfg, scene, 3)
        st, me = self.state, self.method
        n = st.n
        l0 = me.l0
        info = scene.info
        pr = cfg.pressure
        self.count = np.zeros(n, np.int64)
        self.idx = np.full(n, -1, np.int64)
        self._vstar = st.vector()
        self._dv = st.vector()
        self._dx = st.vector()
        self.nlist = VerletList3D(max(me.re_n, me.re_grad, me.re_lap), cfg.kernel.skin * l0)
        # the open channel's parts (scene.type = "channel": mpsflood.scene.channel3d), the 2-D model's own classes
        self.channel = bool(info.get("channel3d", False))
        self.supply = None
        self._escaped = 0  # channel: fluid removed after a splash out of the domain (escapes.action = 'remove')
        self.inflow = Inflow(scene.inflow, st) if scene.inflow else None
        self._inflow_margin = 1.0  # m: soluble-wall particles numbered ahead of their activation (as 2-D)
        # a channel without the tank: what falls past the weir below the bed's underside leaves through the outflow
        self.outflow = (Outflow(scene.bounds, st, info.get("x_remove"), cfg.escapes.action == "remove",
                                drop=info.get("drop")) if self.channel else None)
        self.friction = BedResistance(scene.friction, st, me.g, l0) if scene.friction else None
        # with side walls: the eddy viscosity's Laplacian coefficient 2 d nu_t / (lambda n0) (0: none)
        nu_t = self.friction.nu_t if self.friction is not None else 0.0
        self._eddy_coef = 2 * 3 * nu_t / (me.lam * me.n0_lap) if nu_t > 0 else 0.0
        self.sps = Smagorinsky(cfg.turbulence, me, n) if cfg.turbulence.model == "smagorinsky" else None
        self._fs_mode = {"number_density": 0, "neighbour_count": 1}[cfg.free_surface.criterion]
        self._centroid = np.zeros(n)  # unused by modes 0 and 1 (km.surface_flags' argument)
        self.source = schemes.sources_3d(me, st, pr)
        self._fixed_rows = pr.amg_reuse > 1
        self._unk = np.zeros(n, np.bool_)
        self._near = np.zeros(n, np.bool_)
        self._nd_rows = np.ones(n, np.bool_)
        self._g = np.asarray(self.g, float)
        self._ppe = PPEAssembler3D()
        self._active = None
        self._open_top = bool(info.get("open_top", False))
        self._side_top = info.get("side_top", math.inf)  # a channel: its side walls' top and width
        self._width = info.get("width", 0.0)
        self._box = None if self.channel else (0.0, info["tank_width"], info["tank_height"], 0.0, info["tank_span"])
        self.removed = 0
        # a particle more than a quarter spacing past a face is put back (as the 2-D WallGuard)
        self._guard_depth = 0.25 * l0
        self._boxes = np.array([[*b[0], *b[1], *b[2]] for b in info.get("boxes", [])], float).reshape(-1, 6)
        # a channel's round piers: vertical cylinders (x_c, z_c, r, y0, y1)
        self._cyls = np.array(info.get("cylinders", []), float).reshape(-1, 5)
        self.guard_corrections = 0
        # what the timbers' rigid guard needs (x1, top, z1, lid, depth, boxes; a channel: boxes only):
        # mpsflood.physics.bodies3d
        if self.channel:
            self.tank_faces = (None, None, None, False, self._guard_depth, self._boxes)
        else:
            self.tank_faces = (self._box[1], self._box[2], self._box[4], not self._open_top, self._guard_depth,
                               self._boxes)
        self.timbers = None
        if scene.bodies:  # rigid timbers: their density sigma in the correction and the collisions
            from .bodies3d import Timbers3D

            self.timbers = Timbers3D(scene.bodies, st, me.rho, self.tank_faces, self._cyls)
        self._inv_rho = 1.0 / st.density
        self.gradient = schemes.StandardGradient(me, st, pr, self._inv_rho, km.pressure_gradient_standard)
        # wetted solid-solid gaps (collision.wetted_contacts, as 2-D): only when there are timbers
        self._timber_idx = np.flatnonzero(st.kind == K.TIMBER)
        wet = cfg.collision.wetted_contacts and self._timber_idx.size > 0
        self._contact = np.zeros(n, np.bool_) if wet else None
        self._seed = np.zeros(n, np.bool_) if wet else None

    # --- helpers -------------------------------------------------------------------------------------------
    def active(self) -> np.ndarray:
        a = self.kind != K.REMOVED
        if self.inflow is not None:
            a &= self.inflow.active_mask()
        return a

    def max_speed(self) -> float:
        return float(km.max_speed(self.vel, self.kind))

    def stable_dt(self) -> float:
        """The base limits, and with the side walls' eddy viscosity its diffusion limit 0.2 l0^2 / nu_t (as the
        molecular viscosity's)."""
        dt = super().stable_dt()
        if self._eddy_coef:
            dt = min(dt, 0.2 * self.l0 ** 2 / self.friction.nu_t)
        return dt

    def _neighbours(self):
        nl = self.nlist
        if not nl.valid(self.pos):
            if self.outflow is not None:
                self._escaped += self.outflow.remove(self._vstar)
            self._active = self.active()
            self.n_active = int(np.count_nonzero(self._active))
            nl.build(self.pos, self._active, self._active & (self.kind != K.DUMMY))
            # the particles whose number density matters until the next build: the fluid, and the walls with
            # fluid in their list (radius plus skin), the only walls that can become unknowns before then
            km.near_fluid(self.kind, nl.start, nl.nbr, self._near)
            self._nd_rows = self._near | (self.kind == K.FLUID)
            if self.timbers is not None:
                self._nd_rows |= self.kind == K.TIMBER
        return nl.start, nl.nbr

    def _numbering(self, start, nbr):
        """Fixed row numbering so that the AMG hierarchy can be reused (as the 2-D model's): the fluid particles
        and the wall particles with a fluid particle in their neighbour list (radius plus skin); renumbered when
        a particle outside it becomes an unknown, or when the hierarchy is due and rows have gone stale."""
        due = self.solver.due()
        if self._row is not None and not due and self._numbered_at == self.nlist.builds:
            if not np.any(self._unk & (self._row < 0)):
                return self._row, self._rows
        self._numbered_at = self.nlist.builds
        kind = self.kind
        keep = (kind == K.FLUID) | self._near  # self._near: from the last neighbour-list build
        if self.timbers is not None:
            keep |= kind == K.TIMBER
        if self.inflow is not None:  # the soluble wall's particles up to a margin beyond its reach
            keep |= self.inflow.active_mask(margin=self._inflow_margin) & (kind == K.INFLOW)
        row = self._row
        if row is None or np.any(self._unk & (row < 0)) or (due and np.any(~keep & (row >= 0))):
            row = np.empty(self.n, np.int64)
            km.number_rows(keep | self._unk, row)
            self._row, self._rows = row, np.flatnonzero(row >= 0)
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

        # 1. explicit: viscosity and gravity
        vstar = self._vstar
        if self.sps is None:
            km.viscosity_gravity(pos, vel, kind, start, nbr, self.re_lap, self.method.visc_coef, self._g, dt, vstar)
        else:  # plus the SPS eddy viscosity (turbulence.model = "smagorinsky")
            self.sps.explicit(pos, vel, kind, start, nbr, self.g, dt, vstar)
        if self._eddy_coef:  # the side walls' eddy viscosity among the water (scene.friction.side_walls)
            km.eddy_viscosity_fluid(pos, vel, kind, start, nbr, self.re_lap, self._eddy_coef, dt, vstar)
        if self.friction is not None:  # Manning bed resistance (a channel; with side_walls on the walls too)
            self.friction.apply(vstar, dt)
        km.advance_mobile(pos, vstar, kind, dt)
        tm.lap("explicit")
        start, nbr = self._neighbours()
        tm.lap("neighbours")

        # 2. collision
        co = cfg.collision
        if co.enabled:
            km.collision(pos, vstar, kind, self.body, self.rho_i, start, nbr, co.distance * self.l0,
                           co.restitution, self._dv, self._dx)
            km.apply_collision(pos, vstar, self._dv, self._dx, dt, co.separate)
            tm.lap("collision")

        # 3. number density n* and free surface (Gotoh et al. (2002) eqs. 7, 9)
        km.number_density(pos, start, nbr, self.re_n, self._nd_rows, self.n_star, self.count)
        fs = cfg.free_surface
        km.surface_flags(kind, self.n_star, self.count, self.n0, fs.beta, self.count0, fs.count_ratio,
                         self._fs_mode, self._centroid, 0.0, self.surface)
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
            row_of, rows = self._numbering(start, nbr)
        else:
            km.number_rows(unk, self.idx)
            row_of, rows = self.idx, np.flatnonzero(unk)
        lap_a = self.method.lap_a
        src, diag_add = self._ppe_source(pos, vstar, kind, start, nbr, dt)
        A, b, x0 = self._ppe.assemble(pos, kind, row_of, rows, unk, start, nbr, self.re_lap, lap_a,
                                      diag_add, lap_a * self.n0_lap + diag_add, src, self._warm_start(dt))
        tm.lap("assembly")
        self._solve(A, b, x0, rows, unk, m, dt)
        tm.start()

        # 5. pressure gradient correction (Gotoh et al. (2002) eq. 3)
        self.gradient(start, nbr, dt, self._dv)
        km.apply_correction(pos, vel, vstar, self._dv, dt)
        tm.lap("correction")

        # 6. rigid timbers (Gotoh et al. (2002) eqs. 10-14 in 3-D)
        if self.timbers is not None:
            self.timbers.update(dt, self.t)
            tm.lap("bodies")

        # 7. walls: fluid that tunnelled into a wall or box is put back; over the top of an open tank, removed;
        # a channel's soluble wall moves on (its outflow removes at the neighbour-list rebuilds)
        if self.channel:
            self.guard_corrections += kg.guard_boxes(pos, vel, kind, self._guard_depth, self._boxes)
            if self._cyls.shape[0]:
                self.guard_corrections += kg.guard_cylinders(pos, vel, kind, self._guard_depth, self._cyls)
            # spray over a side wall's top, outside the channel: removed and counted as escaped
            gone = _over_walls(pos, kind, -math.inf, math.inf, self._side_top, 0.0, self._width)
            if gone.size:
                self._remove(gone)
                self._escaped += int(gone.size)
            if self.inflow is not None:
                self.inflow.advance(dt)
        else:
            self._tank_walls(pos, vel, kind)
        tm.lap("boundaries")
        self.t += dt
        self.steps += 1

    def _tank_walls(self, pos, vel, kind) -> None:
        x0_, x1_, top, z0_, z1_ = self._box
        self.guard_corrections += kg.guard_tank(pos, vel, kind, x1_, top, z1_, not self._open_top,
                                                  self._guard_depth, self._boxes)
        if self._open_top:
            gone = _over_walls(pos, kind, x0_, x1_, top, z0_, z1_)
            if gone.size:
                self._remove(gone)
                self.removed += gone.size

    def _remove(self, gone) -> None:
        self.kind[gone] = K.REMOVED
        self.vel[gone] = 0.0
        self.p[gone] = 0.0
        self.nlist.invalidate()
        self._row = None

    @property
    def n_escaped(self) -> int:
        """A tank: the fluid particles removed after leaving over the top of an open tank (``n_removed`` in the 3-D
        file), read where the 2-D model's ``n_escaped`` is. A channel: as 2-D, the fluid removed after a splash out
        of the domain."""
        return self._escaped if self.channel else self.removed

    @n_escaped.setter
    def n_escaped(self, v: int) -> None:
        self._escaped = int(v)

    @property
    def n_removed(self) -> int:
        """Particles removed: over the walls of an open tank, or at a channel's outflow."""
        return self.outflow.removed if self.outflow is not None else self.removed

    def checkpoint_counts(self) -> tuple[int, int, int]:
        """(removed over the walls of an open tank, escaped from a channel, removed at the outflow): what a
        checkpoint keeps beside the particles (mpsflood.output.netcdf3d)."""
        return self.removed, self._escaped, self.outflow.removed if self.outflow is not None else 0

    def restore(self, ck: dict) -> None:
        """Set the state from a checkpoint of a 3-D file (mpsflood.output.netcdf.read_checkpoint: the particles,
        ``state`` = (t, steps, converted, record, removed, escaped, outflow removed, probe samples), ``body`` =
        (centroid, quaternion, velocity, angular velocity) per timber)."""
        self._restore_particles(ck)
        st = ck["state"]
        self.removed, self._escaped = int(st[4]), int(st[5])
        if self.outflow is not None:
            self.outflow.removed = int(st[6])
        if self.timbers is not None:
            for b, row in zip(self.timbers.bodies, ck["body"], strict=True):
                b.centre, b.quat = row[0:3].copy(), row[3:7].copy()
                b.vel, b.omega = row[7:10].copy(), row[10:13].copy()
        self.reset_caches()


def _over_walls(pos, kind, x0, x1, top, z0, z1) -> np.ndarray:
    """Fluid particles above the walls' top and outside the tank's footprint (they went over a wall)."""
    buf = np.empty(pos.shape[0], np.int64)
    return buf[: kg.over_walls(pos, kind, x0, x1, top, z0, z1, buf)]

