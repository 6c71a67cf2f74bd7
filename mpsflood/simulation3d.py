"""The run loop of a 3-D scene: :class:`~mpsflood.simulation2d.Simulation2D`'s loop (adaptive dt, output schedule,
progress, stop) with the 3-D model, records with z and w, the blow-up checks in 3-D, and the probes.

``Simulation(cfg)`` with ``scene.dimension = 3`` gives a :class:`Simulation3D`. Probes (``[[output.probes]]``) are
output objects sampled by the loop after every step (``output.probe_interval`` = 0) or every interval, buffered,
and written with each record (:class:`mpsflood.output.netcdf3d.Writer3D`).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from . import kinds as K
from .kernels import mps as km
from .output.probes import GAUGE_METHODS, Probes  # noqa: F401  (the probes of either dimension)
from .simulation2d import Simulation2D, SimulationError


def channel_series(m, scene, station_dx) -> dict:
    """A 3-D channel's record series, as the 2-D channel's but over the width W: ``depth`` at the stations (the
    fluid volume per station bin over its bed area, the width-mean depth, m), ``discharge_in`` 0.5-1.5 m below
    the inflow line, ``discharge_under`` and ``discharge_over`` the deck at its middle (1 m column), each the
    section's discharge over W (m^2/s)."""
    from . import diagnostics as dg

    W = scene.info["width"]
    rec = {"depth": dg.depth_profile(m.pos, m.kind, scene.stations, station_dx, m.l0, width=W)}
    rec.update(dg.channel_discharges(m.pos, m.vel, m.kind, m.l0, m.inflow.x if m.inflow is not None else None,
                                     scene.info.get("bridge"), width=W))
    return rec


def part_contact(m, n_parts: int) -> np.ndarray:
    """(n_parts, 3) the timbers' contact force on each bridge part (N): the momentum they gave it by collisions and
    the rigid guards since the last record over the time since it (:class:`mpsflood.physics.bodies3d.PartContact`;
    the sums restart here). Zeros at the first record (a relaxation's contacts dropped) and without timbers; NaN
    where the contact is not counted (collision.enabled = false)."""
    if m.timbers is None:
        return np.zeros((n_parts, 3))
    c = m.timbers.drain_contact()
    if c is None:
        return np.full((n_parts, 3), 0.0 if m.steps == 0 else np.nan)
    return np.zeros((n_parts, 3)) if m.steps == 0 else c["parts"]


class Simulation3D(Simulation2D):
    def __init__(self, cfg, progress: bool = False, log=None):
        from .physics.step import Model
        from .scene import build

        self.cfg = cfg
        self.scene = build(cfg)
        self.model = Model(cfg, self.scene)
        self._relax_pending = cfg.initial.relax_time > 0.0
        self.progress = progress
        self.log = log or (lambda s: print(s, file=sys.stderr))
        self._stop_signal = None
        self.station_dx = cfg.output.station_dx
        self._init_probes()

    def record(self) -> dict:
        m = self.model
        rec = self.particle_record()
        rec["n_removed"] = m.n_removed
        rec["n_escaped"] = m.n_escaped  # a tank: those over its walls (= n_removed); a channel: over a side wall
        if self.scene.info.get("channel3d"):
            rec.update(channel_series(m, self.scene, self.station_dx))
        parts = self.scene.info.get("force_parts")
        if parts:  # a 3-D channel's deck and piers
            from .scene.channel3d import part_forces

            f = part_forces(m.p, parts, m.l0)
            rec["bridge_part_force_x"], rec["bridge_part_force_y"], rec["bridge_part_force_z"] = f.T
            c = part_contact(m, len(parts))
            rec["bridge_part_contact_x"], rec["bridge_part_contact_y"], rec["bridge_part_contact_z"] = c.T
            rec["bridge_part_total_x"], rec["bridge_part_total_y"], rec["bridge_part_total_z"] = (f + c).T
        if m.timbers is not None:
            rec.update(m.timbers.state())
        self._probe_record(rec)
        return rec

    def check(self, step_dt: float) -> None:
        m = self.model
        x0, x1, y0, y1, z0, z1 = self.scene.info["bounds3d"]
        bad, out, nmax = km.mobile_health(m.pos, m.vel, m.kind, m.n_star, x0, x1, y0, z0, z1)
        mob = None
        if bad or out or nmax > 5.0 * m.n0 or (math.isfinite(y1) and out):
            mob = (m.kind == K.FLUID) | (m.kind == K.TIMBER)
        if bad:
            ok = np.isfinite(m.pos).all(axis=1) & np.isfinite(m.vel).all(axis=1)
            ids = np.flatnonzero(mob & ~ok)[:5]
            raise SimulationError("nan", f"non-finite position or velocity at t = {m.t:.6g} s, step {m.steps}, "
                                  f"particles {ids.tolist()}")
        if not m.last_converged:
            raise SimulationError("ppe", f"pressure solve did not converge at t = {m.t:.6g} s, step {m.steps}: "
                                  f"{m.last_iters} iterations, relative residual {m.last_residual:.3g} "
                                  f"(pressure.tol = {self.cfg.pressure.tol:g}, maxiter = {self.cfg.pressure.maxiter})")
        if out:
            p = m.pos
            o = mob & ((p[:, 0] < x0) | (p[:, 0] > x1) | (p[:, 1] < y0) | (p[:, 2] < z0) | (p[:, 2] > z1))
            ids = np.flatnonzero(o)[:5]
            if ids.size:
                raise SimulationError("wall", f"particles through a wall at t = {m.t:.6g} s, step {m.steps}: "
                                      f"{ids.tolist()} at {np.round(m.pos[ids], 4).tolist()}")
        if step_dt < self.cfg.time.dt_min:
            raise SimulationError("dt", f"time step {step_dt:.3g} s fell below time.dt_min = "
                                  f"{self.cfg.time.dt_min:g} s at t = {m.t:.6g} s (max speed {m.max_speed():.3g} m/s)")
        if nmax > 5.0 * m.n0:
            i = int(np.flatnonzero(mob)[np.argmax(m.n_star[mob])])
            raise SimulationError("density", f"number density blow-up at t = {m.t:.6g} s: n* = {nmax:.3g} "
                                  f"(n0 = {m.n0:.3g}) at particle {i}, {np.round(m.pos[i], 4).tolist()}")

    def restore(self, ck: dict) -> None:
        """Continue from a checkpoint: the model's state, and the probes' schedule from its time (the samples
        after it are written again)."""
        self.model.restore(ck)
        self._relax_pending = False
        if self.probes is not None:
            self.probes.restart(self.model.t)
