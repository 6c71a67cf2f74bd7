"""Passively moving solids: drift timbers as rigid bodies (Koshizuka, Nobe & Oka 1998; Gotoh et al. (2002) eqs. 10-14).

Timber particles go through the predictor and the pressure solve as fluid particles do; their pressure-gradient
correction uses the timber density sigma (du = -(dt / sigma) grad p), while the PPE matrix uses the water
density rho (a modelling choice, see mps_methods.md section 3; Archimedes is tested). Then, per body k,
T = mean u_i (eq. 10), omega = sum (q_i x u_i) / sum |q_i|^2 (eqs. 11, 13), and the body moves rigidly:
centre += dt T, angle += dt omega, r_i = centre + R(angle) q0_i, u_i = T + omega x q_i (eq. 14). The shape
never drifts because positions are rebuilt from the body-frame offsets q0.
"""

from __future__ import annotations

import numpy as np


class Timbers:
    """The scene's timbers (``bodies``) on the particle ``state``: sets their particles' density sg rho (kg/m^3)
    and moves them rigidly at every step (:meth:`update`)."""

    def __init__(self, bodies, state, rho: float):
        self.bodies = bodies
        self.particles = state
        self.traps: list[tuple[float, list[int]]] = []
        for b in bodies:
            state.density[b.index] = b.sg * rho

    def add_trap(self, time: float, numbers: list[int]):
        self.traps.append((time, [n - 1 for n in numbers]))

    def update(self, dt: float, t: float) -> None:
        """The step from time t (s) to t + dt: scripted traps due by t + dt hold their timbers; each free timber
        moves rigidly (eqs. 10-14)."""
        for t_trap, ids in self.traps:
            if t + dt >= t_trap - 1e-12:
                for k in ids:
                    self.bodies[k].trapped = True
        pos, vel = self.particles.pos, self.particles.vel
        for b in self.bodies:
            if b.held:  # a supplied timber not yet released
                continue
            idx = b.index
            if b.trapped:
                b.vel[:] = 0.0
                b.omega = 0.0
            else:
                u = vel[idx]
                c, s = np.cos(b.angle), np.sin(b.angle)
                q = b.q0 @ np.array([[c, s], [-s, c]])  # R(angle) q0
                b.vel = u.mean(axis=0)
                b.omega = float(np.sum(q[:, 0] * u[:, 1] - q[:, 1] * u[:, 0]) / np.sum(q * q))
                b.centre = b.centre + dt * b.vel
                b.angle = float(b.angle + dt * b.omega)
            c, s = np.cos(b.angle), np.sin(b.angle)
            q = b.q0 @ np.array([[c, s], [-s, c]])
            pos[idx] = b.centre + q
            vel[idx, 0] = b.vel[0] - b.omega * q[:, 1]
            vel[idx, 1] = b.vel[1] + b.omega * q[:, 0]

    def state(self):
        """Arrays (n_timber,) of x, y, angle, u, v, omega, trapped; NaN (trapped 0) for a supplied timber not yet
        released."""
        bs = self.bodies
        out = {
            "timber_x": np.array([b.centre[0] for b in bs]),
            "timber_y": np.array([b.centre[1] for b in bs]),
            "timber_angle": np.array([b.angle for b in bs]),
            "timber_u": np.array([b.vel[0] for b in bs]),
            "timber_v": np.array([b.vel[1] for b in bs]),
            "timber_omega": np.array([b.omega for b in bs]),
            "timber_trapped": np.array([int(b.trapped) for b in bs], np.int8),
        }
        held = np.array([b.held for b in bs])
        if held.any():
            for name in ("timber_x", "timber_y", "timber_angle", "timber_u", "timber_v", "timber_omega"):
                out[name][held] = np.nan
            out["timber_trapped"][held] = 0
        return out

    def checkpoint_rows(self) -> list:
        """One checkpoint row per timber: x, y, angle, u, v, omega, trapped (:meth:`restore` reads it)."""
        return [[b.centre[0], b.centre[1], b.angle, b.vel[0], b.vel[1], b.omega, float(b.trapped)]
                for b in self.bodies]

    def restore(self, rows) -> None:
        """Set the bodies from a checkpoint's rows (x, y, angle, u, v, omega, trapped) per timber."""
        for b, row in zip(self.bodies, rows, strict=True):
            b.centre = row[:2].copy()
            b.angle = float(row[2])
            b.vel = row[3:5].copy()
            b.omega = float(row[5])
            b.trapped = bool(row[6])
