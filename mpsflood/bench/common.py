"""What the bench's sections share: loading a stored config, a timed run, the guard that records a stopped run,
and the dam-break probes the tests reuse. Imports no section (the sections and ``mpsflood.bench`` import it)."""

from __future__ import annotations

import hashlib
import math
import time

import numpy as np

from ..resources import configs

ROOT_CONFIGS = configs()  # the shipped configs (package data: found in an installed wheel too)


def load_config(name, overrides, replace=()):
    """Load a stored config with overrides; ``replace`` is a list of (old, new) text edits (for arrays of
    tables, which --set cannot reach)."""
    from ..config import loads

    text = (ROOT_CONFIGS / name).read_text()
    for old, new in replace:
        text = text.replace(old, new)
    cfg = loads(text, overrides, source=str(ROOT_CONFIGS / name))
    return cfg, hashlib.sha256(cfg.text.encode()).hexdigest()[:12]


def timed_run(name, overrides, on_record):
    from ..simulation import Simulation

    cfg, h = load_config(name, overrides)
    sim = Simulation(cfg)
    summ = sim.run(None, on_record=on_record)
    return sim, summ, h


def dambreak_point(overrides):
    from .. import diagnostics as dg
    from .. import validation as V

    ts, xs = [], []

    def rec(sim):
        ts.append(sim.model.t)
        xs.append(dg.surge_front(sim.model.pos, sim.model.kind, sim.model.l0))

    sim, summ, h = timed_run("dambreak.toml", ["time.end=0.27"] + overrides, rec)
    L = sim.cfg.scene.tank.fluid_width
    t, x = np.array(ts), np.array(xs)
    return {"case": "dambreak", "overrides": overrides, "config_hash": h, "particles": sim.model.n,
            "wall_s": summ.wall - summ.compile_wall, "compile_s": summ.compile_wall, "steps": summ.steps,
            "err_ko_mps": V.front_error(t, x, L, 9.81, V.load_front("koshizuka_oka_1996_mps_front")),
            "err_experiment": V.front_error(t, x, L, 9.81, V.load_front("koshizuka_1995_dambreak_front"))}


def noise(series, window=5):
    """RMS of a series about its centred moving average over ``window`` samples (the high-frequency part)."""
    s = np.asarray(series, float)
    if s.size <= window:
        return float("nan")
    k = np.ones(window) / window
    smooth = np.convolve(s, k, mode="valid")
    h = window // 2
    return float(np.sqrt(np.mean((s[h:h + smooth.size] - smooth) ** 2)))


def dambreak_impact_point(overrides, t_end=0.6):
    """Dam break (20 x 40 particles) with a pressure probe on the far wall: front error against K&O's MPS curve
    and the experiment, and the impact pressure history (mean wall pressure below y = L / 4, every 2 ms) as its
    peak and its noise, both in units of rho g H."""
    from .. import diagnostics as dg
    from .. import kinds as K
    from .. import validation as V

    ts, xs, tp, pp = [], [], [], []

    def rec(sim):
        m = sim.model
        c = sim.cfg.scene.tank
        if m.t <= 0.27 + 1e-9:
            ts.append(m.t)
            xs.append(dg.surge_front(m.pos, m.kind, m.l0))
        probe = (m.kind == K.WALL) & (np.abs(m.pos[:, 0] - c.width - 0.5 * m.l0) < 0.1 * m.l0) & (
            m.pos[:, 1] > 0) & (m.pos[:, 1] < 0.25 * c.fluid_width)
        tp.append(m.t)
        pp.append(m.p[probe].mean())

    # walls 1 m high: the run-up on the far wall splashes over the 0.4 m walls of dambreak.toml
    ov = ["particles.l0=0.0073", "time.dt_max=0.002", f"time.end={t_end}", "time.output_interval=0.002",
          "scene.tank.height=1.0"]
    sim, summ, h = timed_run("dambreak.toml", ov + overrides, rec)
    c = sim.cfg
    L, H = c.scene.tank.fluid_width, c.scene.tank.fluid_height
    pref = c.physics.rho * c.physics.g * H
    p = np.array(pp) / pref
    hit = np.flatnonzero(p > 0.05)
    after = p[hit[0]:] if hit.size else p
    t, x = np.array(ts), np.array(xs)
    return {"case": "dambreak_impact", "overrides": overrides, "config_hash": h, "particles": sim.model.n,
            "wall_s": summ.wall - summ.compile_wall, "compile_s": summ.compile_wall, "steps": summ.steps,
            "err_ko_mps": V.front_error(t, x, L, 9.81, V.load_front("koshizuka_oka_1996_mps_front")),
            "err_experiment": V.front_error(t, x, L, 9.81, V.load_front("koshizuka_1995_dambreak_front")),
            "impact_time_s": float(tp[hit[0]]) if hit.size else float("nan"),
            "impact_peak": float(after.max()), "impact_noise": noise(after),
            "probe_t": [float(v) for v in tp], "probe_p": [float(v) for v in p]}


def guarded(fn, ov, case, err_keys):
    """One work-precision point; a run the simulator's detectors stop is recorded as failed (error = inf)."""
    from ..simulation import SimulationError

    t0 = time.perf_counter()
    try:
        r = fn(ov)
        r["status"] = "ok"
    except SimulationError as e:
        r = {"case": case, "overrides": ov, "wall_s": time.perf_counter() - t0, "status": f"failed ({e.check})",
             "detail": str(e)}
        r.update({k: math.inf for k in err_keys})
    return r
