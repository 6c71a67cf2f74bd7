"""Passively moving solids in either dimension: drift timbers as rigid bodies (Koshizuka, Nobe & Oka 1998; Gotoh
et al. (2002) eqs. 10-14).

Timber particles go through the predictor, the collisions and the pressure solve as fluid particles do; their
pressure-gradient correction uses the timber density sigma (du = -(dt / sigma) grad p), while the PPE matrix uses
the water density rho (a modelling choice, see mps_methods.md section 3; Archimedes is tested). Then, per body,
with r_i = R q0_i its particles' offsets at the start of the step and u_i their velocities after the correction:

    T = mean u_i (eq. 10),   omega = I^-1 L,   L = sum r_i x u_i,   I = sum (|r_i|^2 E - r_i r_i^T)  (eqs. 11-13)

(the particle mass, sigma l0^d, is the same for every particle of a body and cancels). In 2-D the body turns
about z only: L and I are numbers, omega = sum (r_i x u_i) / sum |r_i|^2, and the orientation is the angle about z;
in 3-D the unit quaternion turns by the rotation of angle |omega| dt about omega (then normalised). The centroid
moves by dt T and the particles are put back rigidly: x_i = centroid + R q0_i, u_i = T + omega x r_i (eq. 14). The
shape never drifts because the positions are rebuilt from the body-frame offsets q0.

Scripted traps (``[[scene.trap]]``) hold a timber fixed from their time on. Contacts with the 3-D tank or channel:
the wall particles push on a timber through the pressure and the collisions, as on the water; a timber that still
gets more than the guard depth (l0 / 4, the water's wall guard) past the floor, a wall, the lid or into a box (a
channel: its bed, side walls, weir, deck and piers) is moved back as a whole (:func:`rigid_guard`: a translation,
so it stays rigid) and loses its velocity into that face, after the rigid update and before the water's wall
guard. A round pier (a vertical cylinder) pushes it out radially (:func:`cylinder_guard`) and takes the velocity
along the push that points into the pier. (A 2-D timber meets its walls through the pressure and the collisions
alone.)
"""

from __future__ import annotations

import numpy as np

from ..scene.timbers import matrix_euler, quat_matrix, rotate_quat


def rigid_motion(r: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray | float]:
    """(T, omega) of particles at offsets r (n, d) from their centroid moving with velocities u (n, d): the mean
    velocity and the angular velocity of the particles' angular momentum about the centroid, with unit point
    masses: in 3-D I^-1 L with the inertia tensor I, in 2-D (a number, about z) sum (r x u) / sum |r|^2. Exact for a
    rigid motion u = T + omega x r."""
    t = u.mean(axis=0)
    if r.shape[1] == 2:
        return t, float(np.sum(r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0]) / np.sum(r * r))
    ang = np.cross(r, u - t).sum(axis=0)
    inertia = np.einsum("ij,ij->", r, r) * np.eye(3) - r.T @ r
    return t, np.linalg.solve(inertia, ang)


def rotation(b) -> np.ndarray:
    """The body's rotation matrix R (d, d), body frame to world: R(angle) about z in 2-D, R(quat) in 3-D."""
    if b.quat is None:
        c, s = np.cos(b.angle), np.sin(b.angle)
        return np.array([[c, -s], [s, c]])
    return quat_matrix(b.quat)


def spin(b, r: np.ndarray) -> np.ndarray:
    """omega x r (n, d) of body b at offsets r: in 2-D omega about z, (-omega r_y, omega r_x)."""
    if b.quat is None:
        return np.column_stack([-b.omega * r[:, 1], b.omega * r[:, 0]])
    return np.cross(b.omega, r)


def _box_exit(q: np.ndarray, bx: np.ndarray, e: float):
    """(need, axis, sign) of the least move that takes the points ``q`` (n, 3) out of the box ``bx`` (x0, x1, y0, y1,
    z0, z1) less e on every side (not through the bottom of a box on the floor); None when none is inside."""
    b0 = bx[0::2] + e
    b1 = bx[1::2] - e
    ins = np.all((q > b0) & (q < b1), axis=1)
    if not ins.any():
        return None
    qi = q[ins]
    best, move = np.inf, None
    for a in range(3):
        for sign, need in ((-1.0, qi[:, a].max() - b0[a]), (1.0, b1[a] - qi[:, a].min())):
            if a == 1 and sign < 0 and bx[2] <= 0.0:
                continue  # a box standing on the floor is not left through its bottom
            if need < best:
                best, move = need, (a, sign)
    return best, *move


def rigid_guard(pts: np.ndarray, x1: float, y1: float, z1: float, lid: bool, e: float,
                boxes: np.ndarray, depths: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The translation (3,) that brings a rigid body's particles ``pts`` (n, 3) back to at most ``e`` past the
    tank's inner faces (x = 0, x1; z = 0, z1; the floor y = 0; the lid y = y1 when ``lid``) and out of each box
    (x0, x1, y0, y1, z0, z1) of ``boxes`` (less e on every side) through the face that needs the least motion
    (not the bottom of a box on the floor); and the outward normals' signs (3,) of the faces it was pushed off
    (+1: pushed towards +axis, -1: towards -axis, 0: none). ``x1 = None``: no tank, only the boxes (a 3-D channel,
    whose bed, side walls, weir, deck and piers are boxes). ``depths`` (n_box, 3), when given: set to how far
    (m) each box would push the body along each axis on its own, looked at after the tank's faces and before any
    box's move, or as far as it pushed it (0: not at all); which boxes share a push along an axis."""
    shift = np.zeros(3)
    push = np.zeros(3)
    lo = pts.min(axis=0)
    hi = pts.max(axis=0)
    for a, top in (() if x1 is None else ((0, x1), (1, y1 if lid else np.inf), (2, z1))):
        if lo[a] < -e:
            shift[a] = -e - lo[a]
            push[a] = 1.0
        elif hi[a] > top + e:
            shift[a] = top + e - hi[a]
            push[a] = -1.0
    if depths is not None:
        depths[:] = 0.0
        for ib, bx in enumerate(boxes):
            ex = _box_exit(pts + shift, bx, e)
            if ex is not None:
                depths[ib, ex[1]] = ex[0]
    for _ in range(2):  # a second pass: a box the first move pushed the body into
        moved = False
        for ib, bx in enumerate(boxes):
            ex = _box_exit(pts + shift, bx, e)
            if ex is None:
                continue
            best, a, sign = ex
            shift[a] += sign * best
            push[a] = sign
            if depths is not None:
                depths[ib, a] = max(depths[ib, a], best)
            moved = True
        if not moved:
            break
    return shift, push


def _cylinder_exit(q: np.ndarray, cyl, e: float):
    """(s, nx, nz): the least move s >= 0 horizontally along (nx, nz), the mean direction from the axis to the points
    ``q`` (n, 3) inside the vertical cylinder ``cyl`` (x_c, z_c, r, y0, y1), that puts them at r - e from its
    axis; None when none is inside."""
    xc, zc, r, y0, y1 = cyl
    re_ = r - e
    dx, dz = q[:, 0] - xc, q[:, 2] - zc
    ins = (q[:, 1] > y0) & (q[:, 1] < y1) & (dx * dx + dz * dz < re_ * re_)
    if not ins.any():
        return None
    d = np.array([dx[ins].mean(), dz[ins].mean()])
    nd = np.hypot(*d)
    nx, nz = (d / nd) if nd > 1e-12 else (-1.0, 0.0)
    # the least s >= 0 that puts every inside particle at re_: |(dx, dz) + s (nx, nz)| = re_
    b = dx[ins] * nx + dz[ins] * nz
    s = np.max(-b + np.sqrt(np.maximum(b * b - (dx[ins] ** 2 + dz[ins] ** 2) + re_ * re_, 0.0)))
    return s, nx, nz


def cylinder_guard(pts: np.ndarray, e: float, cyls: np.ndarray,
                   depths: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The translation (3,) that moves a rigid body's particles ``pts`` (n, 3) out of each vertical cylinder (x_c,
    z_c, r, y0, y1) of ``cyls`` to at least r - e from its axis, horizontally along the mean direction from the
    axis to the particles inside; and the unit direction (3,) of the last push (zeros: none). ``depths`` (n_cyl,),
    when given: set to how far (m) each cylinder would push the body on its own, looked at before any move, or
    as far as it pushed it (0: not at all)."""
    shift = np.zeros(3)
    push = np.zeros(3)
    if depths is not None:
        depths[:] = 0.0
        for ic, cyl in enumerate(cyls):
            ex = _cylinder_exit(pts, cyl, e)
            if ex is not None:
                depths[ic] = ex[0]
    for ic, cyl in enumerate(cyls):
        ex = _cylinder_exit(pts + shift, cyl, e)
        if ex is None:
            continue
        s, nx, nz = ex
        shift += s * np.array([nx, 0.0, nz])
        push = np.array([nx, 0.0, nz])
        if depths is not None:
            depths[ic] = max(depths[ic], s)
    return shift, push


class PartContact:
    """The momentum the timbers give the solids by contact, per body and per part of the bridge, summed between two
    :meth:`drain` calls (N s), and the time they span; the force is their quotient (N), the mean over the span.

    Rows: the scene's bridge parts (``info["force_parts"]``: deck, pier_1, ..., a 3-D channel's), then one for every
    other solid (the bed, the side walls, the weir; a tank's walls and boxes). Contact is (1) the collisions
    (:func:`mpsflood.kernels.mps.collision`) of a body's particles with the part's wall and dummy particles
    (``info["wall_part"]``, :func:`mpsflood.scene.channel3d.wall_parts`), -m_i dv_i summed over the pairs
    (:func:`mpsflood.kernels.mps.part_impulses`), and (2) the rigid guards' removal of the body's velocity into a
    box or a round pier (:func:`rigid_guard`, :func:`cylinder_guard`; ``info["box_part"]``,
    ``info["cylinder_part"]``): M dv, M the body's mass. Beside it, per body, the momentum it got from everything
    else (the water's pressure and viscosity, gravity, the collisions with water and other timbers): its momentum
    change over the step plus what it gave by contact. A push shared by two solids (a log across two piers) is
    split in proportion to how far each pushed it. The sums live between records only: a run resumed from a
    checkpoint (written at a record) starts them afresh, as the uninterrupted run did there."""

    def __init__(self, info: dict, l0: float, n_bodies: int, n_particles: int):
        parts = info.get("force_parts") or []
        self.names = [name for name, _, _ in parts]
        rest = len(parts)
        self.rest = rest

        def rows(a, n):  # -1 (no part), or nothing given: the row of the other solids
            a = np.asarray(a if a is not None else np.full(n, -1), np.int64)
            return np.where(a >= 0, a, rest)

        self.part = rows(info.get("wall_part"), n_particles).astype(np.int32)
        self.box_part = rows(info.get("box_part"), len(info.get("boxes", ())))
        self.cylinder_part = rows(info.get("cylinder_part"), len(info.get("cylinders", ())))
        self.volume = l0 ** 3  # one particle's, m^3
        self.impulse = np.zeros((n_bodies, rest + 1, 3))  # N s given by each body to each row
        self.guarded = np.zeros((n_bodies, rest + 1, 3))  # N s of it by the rigid guards
        self.other = np.zeros((n_bodies, 3))  # N s each body got from everything but contact
        self.span = 0.0  # s
        self.step = np.zeros((n_bodies, rest + 1, 3))  # this step's collisions: -sum sigma dv (kg m^-2 s^-1)

    def guard(self, k: int, p: np.ndarray, depths: np.ndarray) -> None:
        """Body k gave the momentum ``p`` (3,) (N s) to the solids the rigid guard pushed it off: along each axis to
        the boxes that pushed it along that axis, in proportion to their ``depths`` (:func:`rigid_guard`); to the
        other solids' row where none did (a tank's face)."""
        for a in np.flatnonzero(p):
            w = depths[:, a]
            tot = w.sum()
            if tot > 0.0:
                np.add.at(self.guarded[k, :, a], self.box_part, p[a] * w / tot)
            else:
                self.guarded[k, self.rest, a] += p[a]

    def guard_cylinders(self, k: int, p: np.ndarray, depths: np.ndarray) -> None:
        """Body k gave the momentum ``p`` (3,) (N s) to the round piers that pushed it, in proportion to their
        ``depths`` (:func:`cylinder_guard`)."""
        tot = depths.sum()
        if tot > 0.0:
            for ic in np.flatnonzero(depths):
                self.guarded[k, self.cylinder_part[ic]] += p * depths[ic] / tot

    def drain(self) -> dict:
        """The mean forces since the last drain (N; zeros over no time), and the sums restarted: ``parts`` (n_part,
        3) on each bridge part from all the timbers, ``guard`` (n_part, 3) the rigid guards' share of it, ``rest``
        (3,) on the other solids, ``bodies`` (n_body, n_part + 1, 3) from each body on each row, ``other`` (n_body,
        3) the force on each body besides contact, ``span`` the time (s)."""
        inv = 1.0 / self.span if self.span > 0 else 0.0
        f = (self.impulse + self.guarded) * inv
        out = {"parts": f[:, :self.rest].sum(axis=0), "guard": self.guarded[:, :self.rest].sum(axis=0) * inv,
               "rest": f[:, self.rest].sum(axis=0), "bodies": f, "other": self.other * inv, "span": self.span}
        self.impulse[:] = 0.0
        self.guarded[:] = 0.0
        self.other[:] = 0.0
        self.span = 0.0
        return out


class Timbers:
    """The scene's timbers (``bodies``, in either dimension) on the particle ``state``: their particles' density sg
    rho (kg/m^3), the scripted traps (:meth:`add_trap`) and their rigid motion at every step (:meth:`update`). In
    3-D, kept inside the tank by ``faces`` = (x1, top, z1, lid, depth, boxes) (see :func:`rigid_guard`; a channel:
    boxes only) and out of the round piers ``cylinders`` (m, 5) (:func:`cylinder_guard`); ``contact``: their contact
    with the solids (:class:`PartContact`), counted from the first :meth:`collided` (None before it, in a run
    without collisions, and in 2-D)."""

    def __init__(self, bodies, state, rho: float, faces=None, cylinders=None):
        self.bodies = bodies
        self.particles = state
        self.faces = faces
        self.cylinders = cylinders if cylinders is not None and len(cylinders) else None
        self.traps: list[tuple[float, list[int]]] = []
        self.corrections = 0  # rigid guard moves (body-steps)
        self.contact = None
        for b in bodies:
            state.density[b.index] = b.sg * rho

    def add_trap(self, time: float, numbers: list[int]):
        self.traps.append((time, [n - 1 for n in numbers]))

    def collided(self, info: dict, co, l0: float, pos, vstar, dv, dx, start, nbr, dt: float) -> None:
        """Count the step's collisions of the timbers with the fixed particles, per body and part: called by the
        step right after :func:`mpsflood.kernels.mps.apply_collision` with its arrays (``pos``, ``vstar``
        after it, the collision's ``dv`` and ``dx``), the scene's ``info`` (the parts), the ``[collision]``
        config ``co`` and the spacing ``l0``."""
        st = self.particles
        c = self.contact
        if c is None:
            c = self.contact = PartContact(info, l0, len(self.bodies), st.n)
        from ..kernels import mps as km

        step = c.step
        for k, b in enumerate(self.bodies):
            step[k] = 0.0
            if b.held:
                continue
            km.part_impulses(pos, vstar, dv, dx, dt, co.separate, st.kind, c.part, st.density, b.index, start, nbr,
                             co.distance * l0, co.restitution, step[k])

    def update(self, dt: float, t: float = 0.0) -> None:
        """The step from time t (s) to t + dt: scripted traps due by t + dt hold their timbers; each free timber
        moves rigidly (eqs. 10-14), then in 3-D the rigid guards put it back out of the solids."""
        for t_trap, ids in self.traps:
            if t + dt >= t_trap - 1e-12:
                for k in ids:
                    self.bodies[k].trapped = True
        pos, vel = self.particles.pos, self.particles.vel
        c = self.contact
        for k, b in enumerate(self.bodies):
            if b.held:  # a supplied timber not yet released (DORMANT)
                continue
            idx = b.index
            if b.trapped:
                b.vel[:] = 0.0
                b.omega = 0.0 if b.quat is None else np.zeros(3)
            else:
                r = b.q0 @ rotation(b).T
                v0 = b.vel
                b.vel, b.omega = rigid_motion(r, vel[idx])
                if c is not None:  # the step's collisions with the solids, and the rest of the momentum change
                    mass = self.particles.density[idx[0]] * c.volume * len(idx)
                    hit = c.step[k] * c.volume  # N s
                    c.impulse[k] += hit
                    c.other[k] += mass * (b.vel - v0) + hit.sum(axis=0)
                    c.step[k] = 0.0
                b.centre = b.centre + dt * b.vel
                if b.quat is None:
                    b.angle = float(b.angle + dt * b.omega)
                else:
                    b.quat = rotate_quat(b.quat, b.omega, dt)
            r = b.q0 @ rotation(b).T
            pos[idx] = b.centre + r
            if self.faces is not None:
                self._guard(k, b, pos, c)
            vel[idx] = b.vel + spin(b, r)
        if c is not None:
            c.span += dt

    def _guard(self, k, b, pos, c) -> None:
        """A 3-D body's rigid guards: out of the tank's faces and the boxes, then out of the round piers."""
        idx = b.index
        x1, top, z1, lid, e, boxes = self.faces
        mass = self.particles.density[idx[0]] * c.volume * len(idx) if c is not None else 0.0
        depth = np.zeros((len(boxes), 3)) if c is not None else None
        shift, push = rigid_guard(pos[idx], x1, top, z1, lid, e, boxes, depth)
        if push.any():
            b.centre = b.centre + shift
            pos[idx] += shift
            into = push * b.vel < 0.0
            if c is not None:
                c.guard(k, mass * np.where(into, b.vel, 0.0), depth)
            b.vel = np.where(into, 0.0, b.vel)  # no velocity into the face
            self.corrections += 1
        if self.cylinders is not None:
            cdepth = np.zeros(len(self.cylinders)) if c is not None else None
            shift, nrm = cylinder_guard(pos[idx], e, self.cylinders, cdepth)
            if nrm.any():
                b.centre = b.centre + shift
                pos[idx] += shift
                gone = min(float(b.vel @ nrm), 0.0) * nrm
                if c is not None:
                    c.guard_cylinders(k, mass * gone, cdepth)
                b.vel = b.vel - gone  # no velocity into the pier
                self.corrections += 1

    def drain_contact(self) -> dict | None:
        """:meth:`PartContact.drain` (None when the contact is not counted: before the first step, without
        collisions, or in 2-D)."""
        return self.contact.drain() if self.contact is not None else None

    def axis_tilt(self, k: int) -> float:
        """The angle (rad) between 3-D body k's axis (a round log's, a box's length) and the horizontal plane."""
        b = self.bodies[k]
        a = quat_matrix(b.quat)[:, b.axis]
        return float(np.arcsin(min(1.0, abs(a[1]))))

    def state(self) -> dict:
        """Arrays per timber, NaN for a supplied timber not yet released: 2-D x, y, angle, u, v, omega, trapped (0
        for one not released); 3-D the centroid, velocity, angular velocity, yaw / pitch / roll and the
        quaternion, and in both whether a trap holds it."""
        bs = self.bodies
        held = np.array([b.held for b in bs], bool)
        if bs and bs[0].quat is not None:
            c = np.array([b.centre for b in bs]).reshape(-1, 3)
            v = np.array([b.vel for b in bs]).reshape(-1, 3)
            w = np.array([b.omega for b in bs]).reshape(-1, 3)
            e = np.array([matrix_euler(quat_matrix(b.quat)) for b in bs]).reshape(-1, 3)
            out = {"timber_x": c[:, 0], "timber_y": c[:, 1], "timber_z": c[:, 2],
                   "timber_u": v[:, 0], "timber_v": v[:, 1], "timber_w": v[:, 2],
                   "timber_omega_x": w[:, 0], "timber_omega_y": w[:, 1], "timber_omega_z": w[:, 2],
                   "timber_yaw": e[:, 0], "timber_pitch": e[:, 1], "timber_roll": e[:, 2],
                   "timber_q": np.array([b.quat for b in bs]).reshape(-1, 4)}
            if held.any():
                for val in out.values():
                    val[held] = np.nan
            out["timber_trapped"] = np.array([int(b.trapped and not b.held) for b in bs], np.int8)
            return out
        out = {
            "timber_x": np.array([b.centre[0] for b in bs]),
            "timber_y": np.array([b.centre[1] for b in bs]),
            "timber_angle": np.array([b.angle for b in bs]),
            "timber_u": np.array([b.vel[0] for b in bs]),
            "timber_v": np.array([b.vel[1] for b in bs]),
            "timber_omega": np.array([b.omega for b in bs]),
            "timber_trapped": np.array([int(b.trapped) for b in bs], np.int8),
        }
        if held.any():
            for name in ("timber_x", "timber_y", "timber_angle", "timber_u", "timber_v", "timber_omega"):
                out[name][held] = np.nan
            out["timber_trapped"][held] = 0
        return out

    def checkpoint_rows(self) -> list:
        """One checkpoint row per timber (:meth:`restore` reads it): 2-D x, y, angle, u, v, omega, trapped; 3-D the
        centroid x, y, z, the quaternion w, x, y, z, the velocity, the angular velocity and trapped."""
        if self.bodies and self.bodies[0].quat is not None:
            return [[*b.centre, *b.quat, *b.vel, *b.omega, float(b.trapped)] for b in self.bodies]
        return [[b.centre[0], b.centre[1], b.angle, b.vel[0], b.vel[1], b.omega, float(b.trapped)]
                for b in self.bodies]

    def restore(self, rows) -> None:
        """Set the bodies from a checkpoint's rows (:meth:`checkpoint_rows`)."""
        for b, row in zip(self.bodies, rows, strict=True):
            if b.quat is not None:
                b.centre, b.quat = row[0:3].copy(), row[3:7].copy()
                b.vel, b.omega = row[7:10].copy(), row[10:13].copy()
                b.trapped = bool(row[13]) if len(row) > 13 else False  # a file before 3-D traps: free
            else:
                b.centre = row[:2].copy()
                b.angle = float(row[2])
                b.vel = row[3:5].copy()
                b.omega = float(row[5])
                b.trapped = bool(row[6])
