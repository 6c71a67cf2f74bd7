"""The run of a config in two or three dimensions: :class:`Simulation` builds the scene and the model
(:class:`mpsflood.physics.step.Model`) and runs the time loop (adaptive dt, output schedule, progress, stop and
blow-up criteria), writing a record of the series the scene has (:func:`flow_series`, :func:`force_series`, the
timbers' state and the probes) at every output time.

Probes (``[[output.probes]]``, either dimension) are sampled by the loop after every step (``output.probe_interval``
= 0) or every interval, buffered, and written with each record.
"""

from __future__ import annotations

import math
import signal
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from . import diagnostics as dg
from . import kinds as K
from .kernels import mps as km


class SimulationError(RuntimeError):
    """A run that blew up: ``check`` names the detector, the message says when, where and which particles."""

    def __init__(self, check: str, message: str):
        self.check = check
        super().__init__(message)


@dataclass
class Summary:
    steps: int = 0
    wall: float = 0.0
    particle_steps: float = 0.0
    records: int = 0
    t: float = 0.0
    path: str = ""
    status: str = "completed"
    phases: dict = field(default_factory=dict)
    compile_wall: float = 0.0
    relax_wall: float = 0.0  # [initial] relaxation before t = 0 (compile included), not part of wall
    relax_steps: int = 0

    @property
    def rate(self) -> float:
        w = self.wall - self.compile_wall
        return self.particle_steps / w if w > 0 else float("nan")


def configure_threads():
    """Pin BLAS to one thread: numba threads and a multi-threaded BLAS fight (performance_notes.md)."""
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover
        pass


def flow_series(m, scene, station_dx) -> dict:
    """The flow's record series of either dimension: ``depth`` at the stations (2-D: the fluid area per station
    width; 3-D: the fluid volume per station bin over its bed area, the width-mean depth, m), ``depth_total``
    (with the timbers' particles) and ``depth_mean_u`` where there are stations; a channel's ``discharge_in``
    0.5-1.5 m below the inflow line and ``discharge_under`` / ``discharge_over`` the deck at its middle (1 m column),
    per metre of width (3-D: the section's discharge over the width W, m^2/s)."""
    W = scene.info.get("width") if m.dim == 3 else None  # 3-D: a channel's width (a tank has no stations)
    st = scene.stations
    rec = {}
    if len(st):
        rec["depth"] = dg.depth_profile(m.pos, m.kind, st, station_dx, m.l0, width=W)
        if m.timbers is not None:
            rec["depth_total"] = dg.depth_profile(m.pos, m.kind, st, station_dx, m.l0, with_timbers=True, width=W)
        rec["depth_mean_u"] = dg.depth_mean_velocity(m.pos, m.vel, m.kind, st, station_dx)
    if scene.open_domain:
        rec.update(dg.channel_discharges(m.pos, m.vel, m.kind, m.l0, m.inflow.x if m.inflow is not None else None,
                                         scene.info.get("bridge"), width=W))
    return rec


def part_contact(m, n_parts: int) -> np.ndarray:
    """(n_parts, 3) the timbers' contact force on each bridge part (N): the momentum they gave it by collisions and
    the rigid guards since the last record over the time since it (:class:`mpsflood.physics.bodies.PartContact`;
    the sums restart here). Zeros at the first record (a relaxation's contacts dropped) and without timbers; NaN
    where the contact is not counted (collision.enabled = false)."""
    if m.timbers is None:
        return np.zeros((n_parts, 3))
    c = m.timbers.drain_contact()
    if c is None:
        return np.full((n_parts, 3), 0.0 if m.steps == 0 else np.nan)
    return np.zeros((n_parts, 3)) if m.steps == 0 else c["parts"]


def bridge_force_2d(m, scene) -> tuple[float, float]:
    """A 2-D channel's pressure force on its bridge now, per metre of width (N/m): the deck's face particles' and
    every drawn bridge part's (``bridge_part``), summed."""
    fx, fy = dg.bridge_force(m.p, scene.bridge_index, scene.bridge_normal, m.l0)
    for sd in scene.polygons:
        if sd.bridge:
            ax, ay = dg.solid_force(m.p, sd.faces, m.rho, m.g)
            fx, fy = fx + ax, fy + ay
    return fx, fy


def bridge_pressure_forces(m, scene) -> np.ndarray:
    """The bridge's pressure force now in either dimension: (n_parts, 3) N per 3-D part, (1, 2) N/m in 2-D."""
    if m.dim == 3:
        return part_pressure_forces(m, scene)
    return np.array([bridge_force_2d(m, scene)], float)


def part_pressure_forces(m, scene) -> np.ndarray:
    """A 3-D channel's pressure force on each bridge part now, (n_parts, 3) N
    (:func:`mpsflood.scene.common3d.part_forces`)."""
    from .scene.common3d import part_forces

    info = scene.info
    return part_forces(m.p, info["force_parts"], m.l0, info.get("part_offsets"), m.rho, m.g)


def force_series(m, scene) -> dict:
    """The forces on the scene's solids: in 2-D the bridge's (its deck's and every drawn bridge part's pressure
    force per metre of width, ``bridge_force_x/y``) and each drawn solid's with ``force = true``
    (``<name>_force_x/y``); in 3-D each bridge part's (deck, pier_1, ...) pressure force, the timbers' contact on it
    and their sum (``bridge_part_force/contact/total_x/y/z``, N)."""
    rec = {}
    if m.dim == 3:
        parts = scene.info.get("force_parts")
        if parts:
            f = part_pressure_forces(m, scene)
            c = part_contact(m, len(parts))
            for name, v in (("force", f), ("contact", c), ("total", f + c)):
                rec[f"bridge_part_{name}_x"], rec[f"bridge_part_{name}_y"], rec[f"bridge_part_{name}_z"] = v.T
        return rec
    if scene.open_domain:
        rec["bridge_force_x"], rec["bridge_force_y"] = bridge_force_2d(m, scene)
    for sd in scene.polygons:
        if sd.force:
            rec[f"{sd.name}_force_x"], rec[f"{sd.name}_force_y"] = dg.solid_force(m.p, sd.faces, m.rho, m.g)
    return rec


class Simulation:
    """``Simulation(cfg, progress=False, log=None)``: the run of ``cfg`` in its dimension (``scene.dimension``):
    scene, model and the time loop (stepping, checks, records); call ``.run()`` on it."""

    _after_step = None  # a callable run after every step's checks (the probes), or None

    def __init__(self, cfg, progress: bool = False, log=None):
        from .physics.step import Model
        from .scene import build

        self.cfg = cfg
        self.scene = build(cfg)
        self.model = Model(cfg, self.scene)
        if self.model.timbers is not None:
            for tr in cfg.scene.trap:
                self.model.timbers.add_trap(tr.time, list(tr.timbers))
        self._relax_pending = cfg.initial.relax_time > 0.0
        if self._relax_pending and (self.model.inflow is not None or self.model.supply is not None
                                    or self.model.timbers is not None or cfg.scene.trap):
            from .config import ConfigError

            raise ConfigError("initial.relax_time", "needs a closed scene: no inflow, drift supply, timbers or "
                              "trap rules")
        self.progress = progress
        self.log = log or (lambda s: print(s, file=sys.stderr))
        self._stop_signal = None
        self._remove_escapes = cfg.escapes.action == "remove"
        self._escaped_seen = 0  # m.n_escaped when the escapes were last looked at
        st = self.scene.stations
        self.station_dx = float(st[1] - st[0]) if len(st) > 1 else cfg.output.station_dx
        self._init_probes()
        # the bridge's pressure force summed over the steps since the last record (its mean is a 3-D channel's
        # bridge_part_force_mean per part, a 2-D one's bridge_force_mean), and the time they span
        if self.model.dim == 3:
            parts = self.scene.info.get("force_parts")
            self._force_sum = np.zeros((len(parts), 3)) if parts else None
            self._force_names = "bridge_part_force_{}", "bridge_part_force_mean_{}", "xyz"
        else:
            self._force_sum = (np.zeros((1, 2)) if self.scene.open_domain and self.scene.info.get("bridge") is not None
                               else None)
            self._force_names = "bridge_force_{}", "bridge_force_mean_{}", "xy"
        self._force_span = 0.0

    def _add_part_forces(self, dt: float) -> None:
        """Add the bridge's pressure force at the end of a step of ``dt`` to the record's sum."""
        self._force_sum += dt * bridge_pressure_forces(self.model, self.scene)
        self._force_span += dt

    def _part_force_mean(self, rec: dict) -> None:
        """``bridge_part_force_mean_x/y/z`` (3-D, per part) or ``bridge_force_mean_x/y`` (2-D): the pressure
        force's mean over the steps since the last record (the record's own value at the first record, which has
        no steps before it; a resume restarts the sum at its checkpoint's record, so the next record's mean is
        the uninterrupted run's), then the sum restarts."""
        now, mean_name, axes = self._force_names
        if self._force_sum is None or now.format("x") not in rec:
            return
        if self._force_span > 0.0:
            mean = self._force_sum / self._force_span
        else:
            mean = np.column_stack([np.atleast_1d(rec[now.format(ax)]) for ax in axes])
        for i, ax in enumerate(axes):
            rec[mean_name.format(ax)] = mean[:, i].copy() if self.model.dim == 3 else float(mean[0, i])
        self._force_sum[:] = 0.0
        self._force_span = 0.0

    def _init_probes(self) -> None:
        """``[[output.probes]]`` (either dimension): sampled by the loop after every step (``output.probe_interval``
        = 0) or every interval, buffered, and written with each record (:mod:`mpsflood.output.probes`)."""
        from .output.probes import Probes

        self.probes = Probes(self.cfg, self.model) if self.cfg.output.probes else None
        if self.probes is not None:
            self._after_step = self.probes.maybe_sample

    def _probe_record(self, rec: dict) -> None:
        """The probe samples buffered since the last record (the initial state's at the first)."""
        if self.probes is not None:
            if self.model.steps == 0 and not self.probes.times:  # the loop samples after each step
                self.probes.maybe_sample()
            rec["probe_series"] = self.probes.drain()

    # --- records -------------------------------------------------------------------------------------------
    def particle_record(self) -> dict:
        """What every record holds in 2-D and 3-D: the time, the step's solver figures, the removed fluid and the
        particles (x, y[, z], u, v[, w], p, kind)."""
        m = self.model
        d = m.pos.shape[1]
        rec = {
            "time": m.t,
            "dt": getattr(self, "_dt", 0.0),
            "ppe_iterations": m.last_iters,
            "ppe_residual": m.last_residual,
            "n_fluid": int(np.count_nonzero(m.kind == K.FLUID)),
            "steps": m.steps,
        }
        rec.update({ax: m.pos[:, i] for i, ax in enumerate("xyz"[:d])})
        rec.update({c: m.vel[:, i] for i, c in enumerate("uvw"[:d])})
        rec["p"] = m.p
        rec["kind"] = m.kind
        return rec

    def record(self) -> dict:
        """One record: the particles, the flow's and the forces' series the scene has, the timbers' state and the
        probe samples since the last record."""
        m = self.model
        rec = self.particle_record()
        rec["n_escaped"] = m.n_escaped  # 3-D tank: those over its walls (= n_removed); a channel: over a side wall
        if self.scene.open_domain or m.dim == 3:
            rec["n_removed"] = m.n_removed
        rec.update(flow_series(m, self.scene, self.station_dx))
        rec.update(force_series(m, self.scene))
        self._part_force_mean(rec)
        if m.timbers is not None:
            rec.update(m.timbers.state())
        self._probe_record(rec)
        return rec

    def restore(self, ck: dict) -> None:
        """Continue from a checkpoint (:func:`mpsflood.output.netcdf.read_checkpoint`). Its state is already
        relaxed (record 0's checkpoint is written after the relaxation), so there is no relaxation again."""
        self.model.restore(ck)
        self._escaped_seen = self.model.n_escaped
        self._relax_pending = False
        if self.probes is not None:
            self.probes.restart(self.model.t)

    # --- initial relaxation ---------------------------------------------------------------------------------
    def relax(self) -> int:
        """``[initial] relax_time``: run the model for relax_time with the fluid velocities multiplied by
        (1 - relax_damping) after every step, then set them to zero and the clock and step count back to 0; the
        particle arrangement (and the pressure, the next solve's first guess) is what the scheme settled into.
        Done once, before the first record. Returns the steps it took."""
        cfg = self.cfg.initial
        m = self.model
        keep = 1.0 - cfg.relax_damping
        fluid = m.kind == K.FLUID
        t = 0.0
        n = 0
        while t < cfg.relax_time - 1e-12:
            dt = min(m.stable_dt(), cfg.relax_time - t)
            m.step(dt)
            self.check(dt)
            m.vel[fluid] *= keep
            t += dt
            n += 1
        m.vel[fluid] = 0.0
        m.t = 0.0
        m.steps = 0
        m.reset_caches()
        self._relax_pending = False
        return n

    # --- checks --------------------------------------------------------------------------------------------
    def check(self, step_dt: float) -> None:
        """The blow-up detectors after a step: non-finite values, the pressure solve, particles out of the domain
        (an open channel: not through its outflow; a tank or a 3-D scene: through a wall; a 2-D tank's splash over
        its walls' top removed or fatal by ``escapes.action``), the time step, the number density."""
        m = self.model
        three = m.dim == 3
        if three:
            x0, x1, y0, _, z0, z1 = self.scene.info["bounds3d"]
        else:
            (x0, x1, y0, _), z0, z1 = self.scene.bounds, 0.0, 0.0  # z0, z1 unused in 2-D
        any_bad, any_out, nmax = km.mobile_health(m.pos, m.vel, m.kind, m.n_star, x0, x1, y0, z0, z1)
        mob = None
        if any_bad or any_out or nmax > 5.0 * m.n0:
            mob = (m.kind == K.FLUID) | (m.kind == K.TIMBER)
        if any_bad:
            bad = ~np.isfinite(m.pos[mob]).all(axis=1) | ~np.isfinite(m.vel[mob]).all(axis=1)
            ids = np.flatnonzero(mob)[bad][:5]
            raise SimulationError("nan", f"non-finite position or velocity at t = {m.t:.6g} s, step {m.steps}, "
                                  f"particles {ids.tolist()}")
        if not m.last_converged:
            raise SimulationError("ppe", f"pressure solve did not converge at t = {m.t:.6g} s, step {m.steps}: "
                                  f"{m.last_iters} iterations, relative residual {m.last_residual:.3g} "
                                  f"(pressure.tol = {self.cfg.pressure.tol:g}, maxiter = {self.cfg.pressure.maxiter})")
        if not three and m.outflow is not None and m.outflow.escaped.size:  # 3-D: the walls' check below
            ids = m.outflow.escaped[:5]
            raise SimulationError("domain", f"particles left the domain without passing the outflow at "
                                  f"t = {m.t:.6g} s, step {m.steps}: {ids.tolist()} at "
                                  f"{np.round(m.pos[ids], 3).tolist()}")
        if not three and m.outflow is not None and m.n_escaped > self._escaped_seen:  # removed at its last pass
            self._escaped(m.outflow.splashed, "above the domain's top", "domain")
        if any_out and (three or not self.scene.open_domain):
            p = m.pos[mob]
            out = (p[:, 0] < x0) | (p[:, 0] > x1) | (p[:, 1] < y0)
            if three:
                out |= (p[:, 2] < z0) | (p[:, 2] > z1)
            if out.any():
                oi = np.flatnonzero(mob)[out]
                # 3-D: the model's wall guard removes the water over an open tank's top itself (n_removed)
                top = math.inf if three else self.scene.info.get("tank_height", math.inf)
                over = m.pos[oi, 1] > top
                ids = oi[~over][:5]
                if ids.size:
                    raise SimulationError("wall", f"particles through a wall at t = {m.t:.6g} s, step {m.steps}: "
                                          f"{ids.tolist()} at {np.round(m.pos[ids], 4).tolist()}")
                splash = oi[m.kind[oi] == K.FLUID] if self._remove_escapes else oi[:0]
                if splash.size < oi.size:  # a timber over the top, or escapes.action = 'fail'
                    ids = oi[:5]
                    raise SimulationError("overtop", f"particles left the tank over the top of a wall at "
                                          f"t = {m.t:.6g} s, step {m.steps}: {ids.tolist()} at "
                                          f"{np.round(m.pos[ids], 4).tolist()} (walls end at scene.tank.height = "
                                          f"{top:g} m; raise it to keep the splash in)")
                m.kind[splash] = K.REMOVED  # frozen where they left, out of every kernel from the next step on
                m.vel[splash] = 0.0
                m.p[splash] = 0.0
                m.n_escaped += int(splash.size)
                m.nlist.invalidate()  # the active set changes at a rebuild only
                self._escaped(splash, f"over the top of a wall (scene.tank.height = {top:g} m)", "overtop")
        if step_dt < self.cfg.time.dt_min:
            raise SimulationError("dt", f"time step {step_dt:.3g} s fell below time.dt_min = "
                                  f"{self.cfg.time.dt_min:g} s at t = {m.t:.6g} s (max speed {m.max_speed():.3g} m/s)")
        if nmax > 5.0 * m.n0:
            i = int(np.flatnonzero(mob)[np.argmax(m.n_star[mob])])
            raise SimulationError("density", f"number density blow-up at t = {m.t:.6g} s: n* = {nmax:.3g} "
                                  f"(n0 = {m.n0:.3g}) at particle {i}, {np.round(m.pos[i], 4).tolist()}")

    def _escaped(self, ids, where: str, check: str) -> None:
        """Fluid particles ``ids`` escaped (already marked removed): one line on the log for the first escape,
        and the run stops once the escaped exceed escapes.max_fraction of the fluid."""
        m = self.model
        first = self._escaped_seen == 0
        self._escaped_seen = m.n_escaped
        removed = int(np.count_nonzero(m.kind == K.REMOVED))
        fluid = int(np.count_nonzero(m.kind == K.FLUID)) + removed  # every fluid particle so far
        limit = self.cfg.escapes.max_fraction
        shown = np.asarray(ids)[:5]
        at = f"{shown.tolist()} at {np.round(m.pos[shown], 3).tolist()}"
        if m.n_escaped > limit * fluid:
            raise SimulationError(check, f"particles left {where} at t = {m.t:.6g} s, step {m.steps}: {at}; "
                                  f"{m.n_escaped} escaped of {fluid} fluid particles, more than "
                                  f"escapes.max_fraction = {limit:g} of them")
        if first:
            self.log(f"t = {m.t:.6g} s: fluid particles left {where}, removed and counted in n_escaped "
                     f"(escapes.action = 'remove'): {at}")

    # --- loop ----------------------------------------------------------------------------------------------
    def _on_signal(self, signum, frame):
        self._stop_signal = signum

    @property
    def stop_signal(self):
        """The signal (SIGINT / SIGTERM) that stopped the last run, or None."""
        return self._stop_signal

    def run(self, writer=None, t_end: float | None = None, on_record=None) -> Summary:
        configure_threads()
        cfg = self.cfg
        m = self.model
        t_end = cfg.time.end if t_end is None else t_end
        interval = cfg.time.output_interval
        every = cfg.output.checkpoint_every
        summ = Summary(path=getattr(writer, "path", ""))
        old = {}
        for s in (signal.SIGINT, signal.SIGTERM):
            try:
                old[s] = signal.signal(s, self._on_signal)
            except ValueError:  # not the main thread
                pass
        if self._relax_pending and m.steps == 0 and m.t == 0.0:
            tr = time.perf_counter()
            summ.relax_steps = self.relax()
            summ.relax_wall = time.perf_counter() - tr
        t_wall0 = time.perf_counter()
        krec = round(m.t / interval)  # output times are krec * interval, computed the same way after a resume
        next_out = (krec + 1) * interval
        if writer is not None and writer.n == 0:
            writer.write(self.record())
            writer.checkpoint(m, 0)
            summ.records += 1
        m.reset_caches()
        bar = ProgressBar(t_end, m.t, m.steps) if self.progress else None  # a resume's start: rate, ETA of its own
        try:
            while m.t < t_end - 1e-9 * interval:
                dt = m.stable_dt()
                # an end time on the output grid is the grid time itself, so a resumed run meets the same times
                target = next_out if next_out <= t_end + 1e-9 * interval else t_end
                remaining = target - m.t
                nsub = max(math.ceil(remaining / dt - 1e-9), 1)
                dt = remaining / nsub
                self._dt = dt
                ts = time.perf_counter()
                m.step(dt)
                if m.steps == 1:
                    summ.compile_wall = time.perf_counter() - ts
                summ.particle_steps += m.n_active if m.steps > 1 else 0
                self.check(dt)
                if self._force_sum is not None:
                    self._add_part_forces(dt)
                if self._after_step is not None:
                    self._after_step()
                if m.t >= target - 1e-12:
                    m.t = target
                    # a checkpoint on the grid of output.checkpoint_every records; the caches are rebuilt there only
                    # (a resume rebuilds them too), so a resumed run makes the same steps as the uninterrupted one
                    ckpt = target == next_out and (krec + 1) % every == 0
                    if writer is not None:
                        tw = time.perf_counter()
                        writer.write(self.record())
                        if ckpt:
                            writer.checkpoint(m, writer.n - 1)
                        m.timers.total["output"] += time.perf_counter() - tw
                    if ckpt:
                        m.reset_caches()
                    summ.records += 1
                    if on_record is not None:
                        on_record(self)
                    krec += 1
                    next_out = (krec + 1) * interval
                if bar is not None:
                    bar.update(m.t, m.steps, time.perf_counter() - t_wall0)
                if self._stop_signal is not None:
                    summ.status = "interrupted"
                    break
        finally:
            for s, h in old.items():
                signal.signal(s, h)
            if bar is not None:
                bar.close()
        summ.steps = m.steps
        summ.t = m.t
        summ.wall = time.perf_counter() - t_wall0
        summ.phases = dict(m.timers.total)
        return summ


class ProgressBar:
    """A one-line progress bar on a terminal: simulated time, steps/s, ETA.

    The bar shows the whole run (t / t_end); the rate and the ETA count only what this process did since ``t0``
    and ``steps0`` (a resumed run's start: the steps before the resume took no time here)."""

    def __init__(self, t_end, t0: float = 0.0, steps0: int = 0):
        self.t_end = t_end
        self.t0 = t0
        self.steps0 = steps0
        self.last = 0.0
        self.stream = sys.stderr

    def line(self, t, steps, wall) -> str:
        """The bar's text at simulated time ``t`` after ``steps`` steps in all, ``wall`` s into this process' part."""
        frac = min(t / self.t_end, 1.0) if self.t_end > 0 else 1.0
        rate = (steps - self.steps0) / wall if wall > 0 else 0.0
        span = self.t_end - self.t0
        done = min((t - self.t0) / span, 1.0) if span > 0 else 1.0  # of what this process has to do
        eta = wall * (1 - done) / done if done > 0 else float("inf")
        n = int(30 * frac)
        return (f"\r[{'#' * n}{'.' * (30 - n)}] t = {t:8.4f} / {self.t_end:g} s  "
                f"{rate:6.1f} steps/s  ETA {eta:6.0f} s ")

    def update(self, t, steps, wall):
        if wall - self.last < 0.5:
            return
        self.last = wall
        self.stream.write(self.line(t, steps, wall))
        self.stream.flush()

    def close(self):
        self.stream.write("\n")
        self.stream.flush()
