"""Passively moving solids in 3-D: drift timbers as rigid bodies (Koshizuka, Nobe & Oka 1998; Gotoh et al. (2002) eqs.
10-14 with the angular velocity a vector).

As in 2-D (:mod:`mpsflood.physics.bodies`), timber particles go through the predictor, the collisions and the
pressure solve as fluid particles do; their pressure-gradient correction uses the timber density sigma (the PPE
matrix the water density rho). Then, per body, with r_i = R(q) q0_i its particles' offsets at the start of the
step and u_i their velocities after the correction:

    T = mean u_i (eq. 10),   L = sum r_i x u_i,   I = sum (|r_i|^2 E - r_i r_i^T),   omega = I^-1 L (eqs. 11-13)

(the particle mass, sigma l0^3, is the same for every particle of a body and cancels). The centroid moves by
dt T, the unit quaternion q turns by the rotation of angle |omega| dt about omega (then normalised), and the
particles are put back rigidly: x_i = centroid + R(q) q0_i, u_i = T + omega x r_i (eq. 14). The shape never
drifts because the positions are rebuilt from the body-frame offsets q0.

Contacts with the tank or the channel: the wall particles push on a timber through the pressure and the collisions,
as on the water; a timber that still gets more than the guard depth (l0 / 4, the water's wall guard) past the floor,
a wall, the lid or into a box (a channel: its bed, side walls, weir, deck and piers) is moved back as a whole
(:func:`rigid_guard`: a translation, so it stays rigid) and loses its velocity into that face, after the rigid
update and before the water's wall guard. A round pier (a vertical cylinder) pushes it out radially
(:func:`cylinder_guard`) and takes the velocity along the push that points into the pier.
"""

from __future__ import annotations

import numpy as np

from ..scene.timbers3d import matrix_euler, quat_matrix, rotate_quat


def rigid_motion(r: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, omega) of particles at offsets r (n, 3) from their centroid moving with velocities u (n, 3): the mean
    velocity and the angular velocity I^-1 L of the particles' angular momentum L about the centroid, with the
    inertia tensor I of unit point masses. Exact for a rigid motion u = T + omega x r."""
    t = u.mean(axis=0)
    ang = np.cross(r, u - t).sum(axis=0)
    inertia = np.einsum("ij,ij->", r, r) * np.eye(3) - r.T @ r
    return t, np.linalg.solve(inertia, ang)


def rigid_guard(pts: np.ndarray, x1: float, y1: float, z1: float, lid: bool, e: float,
                boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The translation (3,) that brings a rigid body's particles ``pts`` (n, 3) back to at most ``e`` past the
    tank's inner faces (x = 0, x1; z = 0, z1; the floor y = 0; the lid y = y1 when ``lid``) and out of each box
    (x0, x1, y0, y1, z0, z1) of ``boxes`` (less e on every side) through the face that needs the least motion
    (not the bottom of a box on the floor); and the outward normals' signs (3,) of the faces it was pushed off
    (+1: pushed towards +axis, -1: towards -axis, 0: none). ``x1 = None``: no tank, only the boxes (a 3-D channel,
    whose bed, side walls, weir, deck and piers are boxes)."""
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
    for _ in range(2):  # a second pass: a box the first move pushed the body into
        moved = False
        for bx in boxes:
            q = pts + shift
            b0 = bx[0::2] + e
            b1 = bx[1::2] - e
            ins = np.all((q > b0) & (q < b1), axis=1)
            if not ins.any():
                continue
            qi = q[ins]
            best, move = np.inf, None
            for a in range(3):
                for sign, need in ((-1.0, qi[:, a].max() - b0[a]), (1.0, b1[a] - qi[:, a].min())):
                    if a == 1 and sign < 0 and bx[2] <= 0.0:
                        continue  # a box standing on the floor is not left through its bottom
                    if need < best:
                        best, move = need, (a, sign)
            a, sign = move
            shift[a] += sign * best
            push[a] = sign
            moved = True
        if not moved:
            break
    return shift, push


def cylinder_guard(pts: np.ndarray, e: float, cyls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The translation (3,) that moves a rigid body's particles ``pts`` (n, 3) out of each vertical cylinder (x_c,
    z_c, r, y0, y1) of ``cyls`` to at least r - e from its axis, horizontally along the mean direction from the
    axis to the particles inside; and the unit direction (3,) of the last push (zeros: none)."""
    shift = np.zeros(3)
    push = np.zeros(3)
    for xc, zc, r, y0, y1 in cyls:
        q = pts + shift
        re_ = r - e
        dx, dz = q[:, 0] - xc, q[:, 2] - zc
        ins = (q[:, 1] > y0) & (q[:, 1] < y1) & (dx * dx + dz * dz < re_ * re_)
        if not ins.any():
            continue
        d = np.array([dx[ins].mean(), dz[ins].mean()])
        nd = np.hypot(*d)
        nx, nz = (d / nd) if nd > 1e-12 else (-1.0, 0.0)
        # the least s >= 0 that puts every inside particle at re_: |(dx, dz) + s (nx, nz)| = re_
        b = dx[ins] * nx + dz[ins] * nz
        s = np.max(-b + np.sqrt(np.maximum(b * b - (dx[ins] ** 2 + dz[ins] ** 2) + re_ * re_, 0.0)))
        shift += s * np.array([nx, 0.0, nz])
        push = np.array([nx, 0.0, nz])
    return shift, push


class Timbers3D:
    """The scene's 3-D timbers on the particle ``state``: their particles' density sg rho (kg/m^3), their rigid
    motion at every step, kept inside the tank by ``faces`` = (x1, top, z1, lid, depth, boxes) (see
    :func:`rigid_guard`; a channel: boxes only) and out of the round piers ``cylinders`` (m, 5)
    (:func:`cylinder_guard`)."""

    def __init__(self, bodies, state, rho: float, faces, cylinders=None):
        self.bodies = bodies
        self.particles = state
        self.faces = faces
        self.cylinders = cylinders if cylinders is not None and len(cylinders) else None
        self.corrections = 0  # rigid guard moves (body-steps)
        for b in bodies:
            state.density[b.index] = b.sg * rho

    def update(self, dt: float, t: float = 0.0) -> None:
        pos, vel = self.particles.pos, self.particles.vel
        x1, top, z1, lid, e, boxes = self.faces
        for b in self.bodies:
            idx = b.index
            r = b.q0 @ quat_matrix(b.quat).T
            b.vel, b.omega = rigid_motion(r, vel[idx])
            b.centre = b.centre + dt * b.vel
            b.quat = rotate_quat(b.quat, b.omega, dt)
            r = b.q0 @ quat_matrix(b.quat).T
            pos[idx] = b.centre + r
            shift, push = rigid_guard(pos[idx], x1, top, z1, lid, e, boxes)
            if push.any():
                b.centre = b.centre + shift
                pos[idx] += shift
                b.vel = np.where(push * b.vel < 0.0, 0.0, b.vel)  # no velocity into the face
                self.corrections += 1
            if self.cylinders is not None:
                shift, nrm = cylinder_guard(pos[idx], e, self.cylinders)
                if nrm.any():
                    b.centre = b.centre + shift
                    pos[idx] += shift
                    b.vel = b.vel - min(float(b.vel @ nrm), 0.0) * nrm  # no velocity into the pier
                    self.corrections += 1
            vel[idx] = b.vel + np.cross(b.omega, r)

    def axis_tilt(self, k: int) -> float:
        """The angle (rad) between body k's axis (a round log's, a box's length) and the horizontal plane."""
        b = self.bodies[k]
        a = quat_matrix(b.quat)[:, b.axis]
        return float(np.arcsin(min(1.0, abs(a[1]))))

    def state(self) -> dict:
        """Arrays per timber: centroid, velocity, angular velocity, yaw / pitch / roll and the quaternion."""
        bs = self.bodies
        c = np.array([b.centre for b in bs]).reshape(-1, 3)
        v = np.array([b.vel for b in bs]).reshape(-1, 3)
        w = np.array([b.omega for b in bs]).reshape(-1, 3)
        e = np.array([matrix_euler(quat_matrix(b.quat)) for b in bs]).reshape(-1, 3)
        out = {"timber_x": c[:, 0], "timber_y": c[:, 1], "timber_z": c[:, 2],
               "timber_u": v[:, 0], "timber_v": v[:, 1], "timber_w": v[:, 2],
               "timber_omega_x": w[:, 0], "timber_omega_y": w[:, 1], "timber_omega_z": w[:, 2],
               "timber_yaw": e[:, 0], "timber_pitch": e[:, 1], "timber_roll": e[:, 2],
               "timber_q": np.array([b.quat for b in bs]).reshape(-1, 4)}
        return out
