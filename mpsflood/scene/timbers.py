"""A rigid timber's particles: the body record and the body-frame lattice of a rectangular or round timber."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Body:
    """A rigid timber: particle indices, body-frame offsets, centroid, angle and velocities."""

    index: np.ndarray  # int64 particle indices
    q0: np.ndarray  # (n, 2) body-frame offsets from the centroid, m
    centre: np.ndarray  # (2,) m
    angle: float  # rad, counter-clockwise from the bed direction
    sg: float  # specific gravity sigma / rho
    vel: np.ndarray = field(default_factory=lambda: np.zeros(2))  # m/s
    omega: float = 0.0  # rad/s
    trapped: bool = False
    held: bool = False  # a supplied timber not yet released (its particles DORMANT)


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
