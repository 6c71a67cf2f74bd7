"""Open-channel boundaries: soluble moving wall inflow, outflow removal and Manning bed resistance."""

from __future__ import annotations

import numpy as np

from .. import kinds as K
from ..kernels.mps import any_inside


class Inflow:
    """Soluble moving wall (Gotoh, Shibahara & Sakai 2000, as Gotoh, Sakai & Hayashi 2002 describe it).

    A block of wall particles, the inflow depth high, moves downstream at the inflow speed; each particle that
    crosses the inflow line x = x_in becomes fluid and keeps its velocity. Block particles farther upstream
    than the interaction reach are left out of the neighbour search (they cannot touch any fluid).

    With ``spec["profile"]`` = (z, u) (a 3-D channel's ``scene.inflow.lateral_profile``) each particle of the block
    moves at u(z) of its column across instead of one speed: the columns slide past each other as the developed
    stream's do.
    """

    def __init__(self, spec, state):
        self.state = state
        self.x = spec["x"]
        self.u = spec["u"]
        self.h = spec["h"]
        self.reach = spec["reach"]
        self.profile = spec.get("profile")
        self.block = np.flatnonzero(state.kind == K.INFLOW)
        self.converted = 0  # particles turned into fluid since the start
        self._speed = self._speed_of = None  # with a profile: the block's speeds, and the block they are for

    def active_mask(self, margin: float = 0.0) -> np.ndarray:
        """False for the block particles farther upstream than the reach (plus ``margin``, m)."""
        m = self.state
        a = np.ones(m.n, bool)
        blk = self.block
        a[blk] = m.pos[blk, 0] > self.x - self.reach - margin
        return a

    def advance(self, dt: float) -> None:
        m = self.state
        blk = self.block
        if blk.size == 0:
            return
        u = self.u if self.profile is None else self._speeds(blk)
        m.pos[blk, 0] += u * dt
        m.vel[blk, 0] = u
        m.vel[blk, 1] = 0.0
        cross = m.pos[blk, 0] >= self.x
        if cross.any():
            new = blk[cross]
            m.kind[new] = K.FLUID
            self.converted += int(new.size)
            self.block = blk[~cross]
            if self.profile is not None:  # the speeds of the particles that stay in the block
                self._speed, self._speed_of = self._speed[~cross], self.block

    def _speeds(self, blk):
        """u(z) of the block's particles, kept until the block changes (a conversion or a restore)."""
        if self._speed_of is not blk:
            self._speed = np.interp(self.state.pos[blk, 2], *self.profile)
            self._speed_of = blk
        return self._speed


class Outflow:
    """Particles that pass the outflow line ``x_remove`` (the downstream end of the domain box, or a line in the
    tank past the weir: ``scene.outflow.removal``) are marked REMOVED (never dropped) and leave every kernel. A
    particle leaving the box anywhere else (through the bed, upstream, or far above) did not pass an outflow: it
    is reported in ``escaped`` and the run stops with a diagnosis; with ``remove_escapes`` a fluid particle above
    the box's top (a splash) is marked REMOVED as well: :meth:`remove` returns how many, which the model counts in
    its ``n_escaped`` instead."""

    def __init__(self, bounds, state, x_remove=None, remove_escapes=False, drop=None):
        self.state = state
        self.bounds = bounds
        self.x_remove = bounds[1] if x_remove is None else min(x_remove, bounds[1])
        # (x, y): what is past x and below y has passed the outflow too (a 3-D channel's weir without its tank)
        self.drop = drop
        self.removed = 0
        self.escaped = np.zeros(0, np.int64)
        self.remove_escapes = remove_escapes
        self.splashed = np.zeros(0, np.int64)  # the fluid particles escaped at the last removal

    def remove(self, vstar=None) -> int:
        """Mark the particles past the outflow removed (velocity, predicted velocity ``vstar`` if given, and
        pressure set to 0); returns the number of splashed fluid particles removed (``remove_escapes``)."""
        m = self.state
        splashed = 0
        x0, _, y0, y1 = self.bounds
        p = m.pos
        live = (m.kind == K.FLUID) | (m.kind == K.TIMBER)  # walls past a line in the tank stay
        passed = live & (p[:, 0] > self.x_remove)
        if self.drop is not None:
            passed |= live & (p[:, 0] > self.drop[0]) & (p[:, 1] < self.drop[1])
        if passed.any():
            ids = np.flatnonzero(passed)
            m.kind[ids] = K.REMOVED
            m.vel[ids] = 0.0
            if vstar is not None:
                vstar[ids] = 0.0
            m.p[ids] = 0.0
            self.removed += int(ids.size)
        out = live & ~passed & ((p[:, 0] < x0) | (p[:, 1] < y0) | (p[:, 1] > y1))
        if self.remove_escapes and out.any():
            splash = out & (m.kind == K.FLUID) & (p[:, 1] > y1) & (p[:, 0] >= x0)
            if splash.any():
                ids = np.flatnonzero(splash)
                m.kind[ids] = K.REMOVED
                m.vel[ids] = 0.0
                if vstar is not None:
                    vstar[ids] = 0.0
                m.p[ids] = 0.0
                splashed = int(ids.size)
                self.splashed = ids
                out &= ~splash
        self.escaped = np.flatnonzero(out)
        return splashed


class BedResistance:
    """Manning bed resistance spread over the depth as a body force (Chow 1959, Open-Channel Hydraulics).

    Each fluid particle in the channel reach feels a_x = -g n^2 |u| u / h^(4/3), the bed shear
    tau_b = rho g n^2 |u| u / h^(1/3) of Manning's formula divided over the local depth h, as in depth-averaged
    shallow-water models. Uniform flow then holds where g sin(theta) = g n^2 U^2 / h^(4/3), i.e. at Manning's
    U = h^(2/3) S^(1/2) / n (3.6 m/s at h = 1 m, S = 1/30, n = 0.051). The local depth is the fluid area per
    column of width ``bin`` divided by the bin width (3-D: the fluid volume per bin across the channel's width,
    divided by the bin's plan area). Applied semi-implicitly (unconditionally stable).
    A laminar MPS flow cannot carry a near-bed shear up through the depth, so the stress is spread directly.

    ``side_walls`` (a 3-D channel, ``scene.friction.side_walls``): each side wall's Manning shear
    tau_w = rho g n^2 |u| u / h^(1/3) acts on the water next to it, the fluid particles within l0 of the wall's
    face (mass rho l0 per m^2 of wall): a_x = -g n^2 |u| u / (h^(1/3) l0), semi-implicit as the bed's. The eddy
    viscosity ``nu_t`` (m^2/s) that carries the slower water across the width is applied by the 3-D model's
    explicit stage (:func:`mpsflood.kernels.mps.eddy_viscosity_fluid`).
    """

    def __init__(self, spec, state, g, l0: float):
        self.state = state
        self.l0 = l0
        self.x0, self.x1 = spec["x0"], spec["x1"]
        self.n = spec["n"]
        self.bin = spec["bin"]
        self.min_depth = spec["min_depth"]
        self.nbins = max(int(np.ceil((self.x1 - self.x0) / self.bin)), 1)
        self.g = float(np.hypot(g[0], g[1]))  # (3-D: g[2] = 0)
        self.width = spec.get("width")  # 3-D: the channel's width (a column is a bin across the whole width)
        self.side_walls = bool(spec.get("side_walls", False))
        self.nu_t = float(spec.get("nu_t", 0.0))

    def depth(self) -> tuple[np.ndarray, np.ndarray]:
        m = self.state
        fl = np.flatnonzero((m.kind == K.FLUID) & (m.pos[:, 0] >= self.x0) & (m.pos[:, 0] < self.x1))
        b = ((m.pos[fl, 0] - self.x0) / self.bin).astype(np.int64)
        cnt = np.bincount(b, minlength=self.nbins)[: self.nbins]
        if self.width is None:
            return fl, b, cnt * self.l0 ** 2 / self.bin
        return fl, b, cnt * self.l0 ** 3 / (self.bin * self.width)

    def apply(self, vstar: np.ndarray, dt: float) -> None:
        fl, b, h = self.depth()
        if fl.size == 0:
            return
        hh = np.maximum(h[b], self.min_depth)
        u = vstar[fl]
        speed = np.sqrt(u[:, 0] ** 2 + u[:, 1] ** 2)
        k = self.g * self.n ** 2 * speed / hh ** (4.0 / 3.0)
        if self.side_walls:
            z = self.state.pos[fl, 2]
            near = (z < self.l0) | (z > self.width - self.l0)
            k = k + np.where(near, self.g * self.n ** 2 * speed / (hh ** (1.0 / 3.0) * self.l0), 0.0)
        vstar[fl] = u / (1.0 + dt * k)[:, None]


class WallGuard:
    """Keeps fluid out of solid walls: a fluid particle found inside a solid rectangle (a fast particle that
    tunnelled through the wall layers) is put back on the nearest open face and loses its velocity into the
    wall. Inside a wall only dummy particles surround it, which exert no pressure, so without this it would
    sink through the wall. ``corrections`` counts the particles put back."""

    def __init__(self, rects, state, l0: float, depth: float = 0.25):
        self.state = state
        # a particle counts as inside once it is more than depth * l0 past a face (closer than 0.25 l0 to the
        # first wall layer); ordinary impacts that bring fluid a little nearer than 0.5 l0 are left to pressure
        e = depth * l0
        r = np.array(rects, float).reshape(-1, 4)
        self.rects = r + np.array([e, -e, e, -e])
        self.corrections = 0

    def _inside(self, p, r):
        return (p[:, 0] > r[0]) & (p[:, 0] < r[1]) & (p[:, 1] > r[2]) & (p[:, 1] < r[3])

    def apply(self) -> None:
        m = self.state
        if not any_inside(m.pos, m.kind, self.rects):  # the usual case, found in one compiled pass
            return
        fl = np.flatnonzero(m.kind == K.FLUID)
        if fl.size == 0:
            return
        for _ in range(2):  # a second pass settles particles pushed from one rectangle into a neighbour
            moved = False
            for r in self.rects:
                p = m.pos[fl]
                ins = self._inside(p, r)
                if not ins.any():
                    continue
                ids = fl[ins]
                q = m.pos[ids]
                # distances to the four faces; leave through the nearest one that is not inside another solid
                d = np.column_stack([q[:, 0] - r[0], r[1] - q[:, 0], q[:, 1] - r[2], r[3] - q[:, 1]])
                out = np.repeat(q[:, None, :], 4, axis=1)
                out[:, 0, 0] = r[0]
                out[:, 1, 0] = r[1]
                out[:, 2, 1] = r[2]
                out[:, 3, 1] = r[3]
                for k in range(4):
                    blocked = np.zeros(len(ids), bool)
                    for r2 in self.rects:
                        blocked |= self._inside(out[:, k] + (out[:, k] - q) * 1e-6, r2)
                    d[blocked, k] = np.inf
                face = np.argmin(d, axis=1)
                m.pos[ids] = out[np.arange(len(ids)), face]
                axis = np.where(face < 2, 0, 1)
                sign = np.where(face % 2 == 0, -1.0, 1.0)  # outward normal of the chosen face
                vn = m.vel[ids, axis] * sign
                m.vel[ids, axis] = np.where(vn < 0, 0.0, m.vel[ids, axis])
                self.corrections += int(ids.size)
                moved = True
            if not moved:
                break


class PolygonGuard:
    """WallGuard for the user's polygon solids (``[[scene.solids]]``): a fluid particle found more than
    ``depth`` l0 inside a polygon is put back on the nearest point of its boundary and loses its velocity into
    the solid (the outward normal of that edge)."""

    def __init__(self, polygons, state, l0: float, depth: float = 0.25):
        self.state = state
        self.polys = [np.asarray(s.vertices, float) for s in polygons]
        self.boxes = [(v[:, 0].min(), v[:, 0].max(), v[:, 1].min(), v[:, 1].max()) for v in self.polys]
        self.depth = depth * l0
        self.corrections = 0

    def apply(self) -> None:
        from ..scene import geometry as geo

        m = self.state
        p = m.pos
        for v, (x0, x1, y0, y1) in zip(self.polys, self.boxes, strict=True):
            cand = np.flatnonzero((m.kind == K.FLUID) & (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0)
                                  & (p[:, 1] <= y1))
            if cand.size == 0:
                continue
            q = p[cand]
            ins = geo.inside(v, q)
            if not ins.any():
                continue
            ids, q = cand[ins], q[ins]
            deep = geo.boundary_distance(v, q) > self.depth
            if not deep.any():
                continue
            ids, q = ids[deep], q[deep]
            face, nrm = geo.nearest_on_boundary(v, q)
            m.pos[ids] = face
            vn = np.sum(m.vel[ids] * nrm, axis=1)
            m.vel[ids] -= np.minimum(vn, 0.0)[:, None] * nrm
            self.corrections += int(ids.size)


class BoxGuard:
    """The 3-D scenes' walls (:mod:`mpsflood.kernels.guards`): fluid more than a quarter spacing past a face of a
    tank's walls, a box (a channel's bed, side walls, weir, deck and square piers) or a round pier is put back;
    over the top of an open tank, or spray over a channel's side walls outside it, removed. ``apply`` returns
    (particles put back, particles removed over the walls)."""

    def __init__(self, info, l0: float):
        self.channel = bool(info.get("channel3d", False))
        self.depth = 0.25 * l0
        self.boxes = np.array([[*b[0], *b[1], *b[2]] for b in info.get("boxes", [])], float).reshape(-1, 6)
        self.cylinders = np.array(info.get("cylinders", []), float).reshape(-1, 5)  # (x_c, z_c, r, y0, y1)
        self.open_top = bool(info.get("open_top", False))
        self.side_top = info.get("side_top", np.inf)  # a channel: its side walls' top and width
        self.width = info.get("width", 0.0)
        self.box = None if self.channel else (0.0, info["tank_width"], info["tank_height"], 0.0, info["tank_span"])

    def faces(self):
        """What the timbers' rigid guard needs (x1, top, z1, lid, depth, boxes; a channel: boxes only):
        :mod:`mpsflood.physics.bodies`."""
        if self.channel:
            return (None, None, None, False, self.depth, self.boxes)
        return (self.box[1], self.box[2], self.box[4], not self.open_top, self.depth, self.boxes)

    def apply(self, pos, vel, kind) -> tuple[int, np.ndarray]:
        from ..kernels import guards as kg

        if self.channel:
            n = kg.guard_boxes(pos, vel, kind, self.depth, self.boxes)
            if self.cylinders.shape[0]:
                n += kg.guard_cylinders(pos, vel, kind, self.depth, self.cylinders)
            return n, _over_walls(pos, kind, -np.inf, np.inf, self.side_top, 0.0, self.width)
        x0, x1, top, z0, z1 = self.box
        n = kg.guard_tank(pos, vel, kind, x1, top, z1, not self.open_top, self.depth, self.boxes)
        gone = _over_walls(pos, kind, x0, x1, top, z0, z1) if self.open_top else np.zeros(0, np.int64)
        return n, gone


def _over_walls(pos, kind, x0, x1, top, z0, z1) -> np.ndarray:
    """Fluid particles above the walls' top and outside the footprint x0 < x < x1, z0 < z < z1."""
    from ..kernels import guards as kg

    buf = np.empty(pos.shape[0], np.int64)
    return buf[: kg.over_walls(pos, kind, x0, x1, top, z0, z1, buf)]
