"""A rigid timber's particles in either dimension: the body record, the body-frame lattice of a rectangular or
round timber (2-D), of a box or a round log (3-D), and the 3-D rotations (matrices, unit quaternions, yaw / pitch /
roll).

One body for both dimensions: a 2-D body is a 3-D one turning about the one axis z (out of the x-y plane), so its
orientation is the angle about z (``angle``, counter-clockwise from the bed direction) and its angular velocity the
z component (``omega``, a number); a 3-D body carries a unit quaternion (``quat``) and the vector ``omega``.

3-D axes: x along the tank, y up, z across. Body frame: a box has its length along body x, its thickness along
body y and its width along body z; a round log is a cylinder whose axis is body z (``axis = "z"``: across the flow,
as the 2-D disk) or body x (``axis = "x"``). The orientation is R = R_y(yaw) R_z(pitch) R_x(roll): roll about x
first, then pitch about z (the 2-D ``angle``, counter-clockwise from the bed direction seen from +z), then yaw
about y. For R: pitch = asin(R[1, 0]), yaw = atan2(-R[2, 0], R[0, 0]), roll = atan2(-R[1, 2], R[1, 1]) (the
heading, elevation and twist of the body x axis). Quaternions are (w, x, y, z), unit, with R(q) q0 the world
offset of a body-frame offset q0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class Body:
    """A rigid timber: particle indices, body-frame offsets, centroid, orientation and velocities. 2-D: ``angle``
    (rad, counter-clockwise from the bed direction) and ``omega`` (rad/s, about z); 3-D: ``quat`` (unit quaternion
    (w, x, y, z), body frame to world) and ``omega`` (3,) (rad/s, world frame). ``vel`` (d,) m/s defaults to rest."""

    index: np.ndarray  # int64 particle indices
    q0: np.ndarray  # (n, d) body-frame offsets from the centroid, m
    centre: np.ndarray  # (d,) m
    sg: float  # specific gravity sigma / rho
    angle: float = 0.0  # 2-D orientation, rad
    quat: np.ndarray | None = None  # 3-D orientation
    vel: np.ndarray | None = None  # (d,) m/s
    omega: float | np.ndarray = 0.0  # 2-D: rad/s about z; 3-D: (3,) rad/s
    axis: int = 0  # 3-D: the body axis of a round log (0: x, 2: z); the length axis of a box (0)
    trapped: bool = False
    held: bool = False  # a supplied timber not yet released (its particles DORMANT)

    def __post_init__(self):
        d = len(self.centre)
        if self.vel is None:
            self.vel = np.zeros(d)
        if d == 3:
            if self.quat is None:
                self.quat = np.array([1.0, 0.0, 0.0, 0.0])
            if np.ndim(self.omega) == 0:
                self.omega = np.zeros(3)

    @property
    def dim(self) -> int:
        return len(self.centre)

def round_offsets(diameter, l0):
    """Body-frame offsets of a round timber: the points of an l0 grid centred on the disk (a particle at the
    centre when round(D / l0) is odd, else the centre between four) that lie within D / 2 of it."""
    n = max(int(round(diameter / l0)), 1) + 2
    xi = (np.arange(n) - (n - 1) / 2) * l0
    XI, ETA = np.meshgrid(xi, xi, indexing="ij")
    q0 = np.column_stack([XI.ravel(), ETA.ravel()])
    return q0[np.hypot(q0[:, 0], q0[:, 1]) <= 0.5 * diameter + 1e-9 * l0]


def timber_particles(tb, l0, u0):
    """A timber's particles at its place: (positions, body-frame offsets, centroid, velocity)."""
    if tb.shape == "round":
        q0 = round_offsets(tb.diameter, l0)
    else:
        nx = max(int(round(tb.length / l0)), 1)
        ny = max(int(round(tb.thickness / l0)), 1)
        xi = (np.arange(nx) - (nx - 1) / 2) * l0
        eta = (np.arange(ny) - (ny - 1) / 2) * l0
        XI, ETA = np.meshgrid(xi, eta, indexing="ij")
        q0 = np.column_stack([XI.ravel(), ETA.ravel()])
    c, s = math.cos(tb.angle), math.sin(tb.angle)
    rot = np.array([[c, -s], [s, c]])
    centre = np.array([tb.x, tb.y], float)
    pos = centre + q0 @ rot.T
    u = u0 if tb.u is None else tb.u
    return pos, q0, centre, np.array([u, tb.v], float)


# --- 3-D: rotations and the lattice of a box or a round log -------------------------------------------------------
def euler_matrix(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """R = R_y(yaw) R_z(pitch) R_x(roll)."""
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return ry @ rz @ rx


def matrix_euler(r: np.ndarray) -> tuple[float, float, float]:
    """(yaw, pitch, roll) of a rotation matrix, the inverse of :func:`euler_matrix` (pitch in [-pi/2, pi/2])."""
    pitch = math.asin(max(-1.0, min(1.0, float(r[1, 0]))))
    yaw = math.atan2(-float(r[2, 0]), float(r[0, 0]))
    roll = math.atan2(-float(r[1, 2]), float(r[1, 1]))
    return yaw, pitch, roll


def quat_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def matrix_quat(r: np.ndarray) -> np.ndarray:
    """The unit quaternion (w >= 0) of a rotation matrix (Shepperd's branch on the largest diagonal term)."""
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = np.array([0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 1e-300))
        q = np.empty(4)
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product a b (the rotation b, then a)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])


def rotate_quat(q: np.ndarray, omega: np.ndarray, dt: float) -> np.ndarray:
    """q turned by the world-frame angular velocity omega over dt (the exact rotation of angle |omega| dt about
    omega / |omega|, applied on the left), normalised."""
    a = float(np.linalg.norm(omega)) * dt
    if a == 0.0:
        return q / np.linalg.norm(q)
    axis = omega / np.linalg.norm(omega)
    dq = np.concatenate([[math.cos(0.5 * a)], math.sin(0.5 * a) * axis])
    out = quat_mul(dq, q)
    return out / np.linalg.norm(out)


def _line(n: int, l0: float) -> np.ndarray:
    return (np.arange(n) - (n - 1) / 2) * l0


def log_axis(tb) -> str:
    """A round log's axis before the rotations, 'z' (the default) or 'x'."""
    return tb.axis or "z"


def body_offsets(tb, l0) -> tuple[np.ndarray, int]:
    """Body-frame offsets (n, 3) of a 3-D timber on a cubic l0 lattice centred on the centroid, and its axis
    (0: body x, 2: body z). A box: round(length / l0) x round(thickness / l0) x round(width / l0) particles; a
    round log: the 2-D disk of :func:`~mpsflood.scene.timbers.round_offsets` in the plane normal to its axis,
    repeated round(length / l0) times along it."""
    if tb.shape == "round":
        disk = round_offsets(tb.diameter, l0)
        ax = _line(max(int(round(tb.length / l0)), 1), l0)
        A, k = np.repeat(ax, len(disk)), np.tile(np.arange(len(disk)), len(ax))
        if log_axis(tb) == "z":
            return np.column_stack([disk[k, 0], disk[k, 1], A]), 2
        return np.column_stack([A, disk[k, 0], disk[k, 1]]), 0
    w = tb.thickness if tb.width is None else tb.width
    X, Y, Z = np.meshgrid(*(_line(max(int(round(s / l0)), 1), l0) for s in (tb.length, tb.thickness, w)),
                          indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel(), Z.ravel()]), 0


def half_sizes(tb, l0) -> np.ndarray:
    """Body-frame half sizes (3,) of the timber at its particle extent (whole particles of l0)."""
    n = lambda s: max(int(round(s / l0)), 1) * l0  # noqa: E731
    if tb.shape == "round":
        d = tb.diameter
        return 0.5 * (np.array([n(tb.length), d, d]) if log_axis(tb) == "x" else np.array([d, d, n(tb.length)]))
    w = tb.thickness if tb.width is None else tb.width
    return 0.5 * np.array([n(tb.length), n(tb.thickness), n(w)])


def orientation(tb) -> np.ndarray:
    """The timber's initial rotation matrix from its yaw, angle (pitch) and roll."""
    return euler_matrix(tb.yaw or 0.0, tb.angle, tb.roll or 0.0)


def inside(tb, l0, centre, rot, pts, grow: float = 0.0) -> np.ndarray:
    """Which points lie inside the timber's solid placed at centre with rotation rot, grown by ``grow`` (m) on
    every side: its particle extent (whole particles of ``l0``), or with ``l0 = None`` its nominal sizes."""
    d = (pts - centre) @ rot  # body-frame coordinates
    h = half_sizes(tb, l0) if l0 is not None else nominal_half_sizes(tb)
    if tb.shape == "round":
        ax = 2 if log_axis(tb) == "z" else 0
        rest = [a for a in range(3) if a != ax]
        return ((np.hypot(d[:, rest[0]], d[:, rest[1]]) < 0.5 * tb.diameter + grow)
                & (np.abs(d[:, ax]) < h[ax] + grow))
    return np.all(np.abs(d) < h + grow, axis=1)


def nominal_half_sizes(tb) -> np.ndarray:
    """Body-frame half sizes (3,) of the timber as configured (its length, thickness, width or diameter)."""
    if tb.shape == "round":
        d = tb.diameter
        return 0.5 * (np.array([tb.length, d, d]) if log_axis(tb) == "x" else np.array([d, d, tb.length]))
    w = tb.thickness if tb.width is None else tb.width
    return 0.5 * np.array([tb.length, tb.thickness, w])


def timber_particles3d(tb, l0, centre):
    """A timber's particles at its place: (positions (n, 3), body-frame offsets, rotation, axis)."""
    q0, ax = body_offsets(tb, l0)
    rot = orientation(tb)
    return centre + q0 @ rot.T, q0, rot, ax
