"""SPS turbulence off and on: the uniform approach flow and the dam-break front (docs/validation.md, SPS table).

    NUMBA_NUM_THREADS=1 python benchmarks/sps_compare.py channel [CS ...]   # configs/channel.toml to 6.2 s
    NUMBA_NUM_THREADS=1 python benchmarks/sps_compare.py dambreak [CS ...]  # configs/dambreak.toml to 0.27 s
    python benchmarks/sps_compare.py channel3d [CS ...]                     # configs/channel_3d.toml to 3 s

CS values (default 0.15); 0 runs with SPS off (turbulence.model = "none"), so `channel 0 0.15` gives both rows.
Arguments with '=' are config overrides for every run (e.g. scene.friction.manning_n=0.045).

channel: as tests/test_channel.py::test_uniform_approach_flow_without_timbers measures it: at every 0.2 s record
the depth (fluid area over 0.5 m stations) and the depth-mean velocity of the stations from 10 m below the inflow
to the bridge, averaged over 2 m (four stations). Reported: the worst deviation from 1.0 m and 3.6 m/s over the
run (what the test bounds, 0.05 m and 0.2 m/s), the mean depth h and velocity U over the stations and the
records from t = 2 s, and the Manning n that holds that flow uniform, n = h^(2/3) S^(1/2) / U (wide channel,
hydraulic radius = h; S = sin(atan(physics.slope)), the friction slope of the tilted gravity). The paper's
h = 1.0 m, U = 3.6 m/s give n = 0.0507 with this S (the paper's n = 0.051).

channel3d: the 3-D approach flow, 1.0 m wide: at every 0.2 s record the depth (the fluid volume over the bed's
area) and the mean velocity of the fluid from x = 6 to 12 m; worst deviations, h, U (from t = 1.5 s) and n as
above.

dambreak: the front (diagnostics.surge_front) to T = t sqrt(2 g / L) = 3, mean relative error against Koshizuka
& Oka's (1996) MPS curve and Koshizuka et al.'s (1995) experiment (validation.front_error), as tests/test_physics.py.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

EXTRA: list[str] = []


def _overrides(cs: float) -> list[str]:
    sps = ["turbulence.model=none"] if cs == 0 else ["turbulence.model=smagorinsky", f"turbulence.cs={cs}"]
    return sps + EXTRA


def _flow_run(sim, cs, rec, worst, late_h, late_u, extra=dict) -> dict:
    """Run ``sim`` with the record callback ``rec`` (which fills worst, late_h, late_u) and report the uniform
    flow: the worst deviations, the late means h and U, the Manning n of that flow, ``extra()`` (read after the
    run) and the run's cost."""
    t0 = time.perf_counter()
    sim.run(None, on_record=rec)
    wall = time.perf_counter() - t0
    h, u = float(np.mean(late_h)), float(np.mean(late_u))
    S = math.sin(math.atan(sim.cfg.physics.slope))
    return {"cs": cs, "worst_h": worst["h"], "worst_u": worst["u"], "h": h, "U": u,
            "n": h ** (2 / 3) * math.sqrt(S) / u, **extra(), "capped": _capped(sim.model),
            "steps": sim.model.steps, "wall_s": wall}


def channel(cs: float) -> dict:
    from mpsflood import config, resources
    from mpsflood import diagnostics as dg
    from mpsflood import kinds as K
    from mpsflood.simulation import Simulation

    cfg = config.load(resources.configs() / "channel.toml", ["time.output_interval=0.2", *_overrides(cs)])
    sim = Simulation(cfg)
    worst = {"h": 0.0, "u": 0.0}
    late_h, late_u, nu_t = [], [], []

    def rec(sim):
        m = sim.model
        st = sim.scene.stations
        sel = (st >= 10.0) & (st <= sim.cfg.scene.bridge.x)
        h = dg.depth_profile(m.pos, m.kind, st, sim.station_dx, m.l0)[sel]
        u = dg.depth_mean_velocity(m.pos, m.vel, m.kind, st, sim.station_dx)[sel]
        k = len(h) // 4 * 4
        h = h[:k].reshape(-1, 4).mean(axis=1)
        u = u[:k].reshape(-1, 4).mean(axis=1)
        worst["h"] = max(worst["h"], float(np.abs(h - 1.0).max()))
        worst["u"] = max(worst["u"], float(np.abs(u - 3.6).max()))
        if m.t >= 2.0 - 1e-9:
            late_h.append(h.mean())
            late_u.append(u.mean())
            if m.sps is not None:
                f = m.kind == K.FLUID
                nu_t.append(float(m.sps.nu_t[f].mean()))

    return _flow_run(sim, cs, rec, worst, late_h, late_u,
                     extra=lambda: {"mean_nu_t": float(np.mean(nu_t)) if nu_t else 0.0})


def channel3d(cs: float) -> dict:
    from mpsflood import config, resources
    from mpsflood import kinds as K
    from mpsflood.simulation import Simulation

    cfg = config.load(resources.configs() / "channel_3d.toml", _overrides(cs))
    sim = Simulation(cfg)
    worst = {"h": 0.0, "u": 0.0}
    late_h, late_u = [], []
    W, l0 = cfg.scene.channel.width, cfg.particles.l0

    def rec(sim):
        m = sim.model
        f = (m.kind == K.FLUID) & (m.pos[:, 0] >= 6.0) & (m.pos[:, 0] < 12.0)
        h = f.sum() * l0 ** 3 / (6.0 * W)
        u = float(m.vel[f, 0].mean())
        worst["h"] = max(worst["h"], abs(h - 1.0))
        worst["u"] = max(worst["u"], abs(u - 3.6))
        if m.t >= 1.5 - 1e-9:
            late_h.append(h)
            late_u.append(u)

    return _flow_run(sim, cs, rec, worst, late_h, late_u)


def dambreak(cs: float) -> dict:
    from mpsflood import config, resources
    from mpsflood import diagnostics as dg
    from mpsflood import validation as V
    from mpsflood.simulation import Simulation

    cfg = config.load(resources.configs() / "dambreak.toml", ["time.end=0.27", *_overrides(cs)])
    sim = Simulation(cfg)
    ts, xs = [], []

    def rec(sim):
        m = sim.model
        ts.append(m.t)
        xs.append(dg.surge_front(m.pos, m.kind, m.l0))

    t0 = time.perf_counter()
    sim.run(None, on_record=rec)
    wall = time.perf_counter() - t0
    t, x = np.array(ts), np.array(xs)
    L = cfg.scene.tank.fluid_width
    return {"cs": cs, "err_mps": V.front_error(t, x, L, 9.81, V.load_front("koshizuka_oka_1996_mps_front")),
            "err_exp": V.front_error(t, x, L, 9.81, V.load_front("koshizuka_1995_dambreak_front")),
            "capped": _capped(sim.model), "steps": sim.model.steps, "wall_s": wall}


def _capped(model) -> int:
    """Particle steps at which nu_t was at its cap (the explicit limit), 0 with SPS off."""
    return model.sps.capped if model.sps is not None else 0


def main(argv: list[str]) -> None:
    case = argv[0] if argv else "channel"
    EXTRA.extend(a for a in argv[1:] if "=" in a)
    values = [float(v) for v in argv[1:] if "=" not in v] or [0.15]
    fn = {"channel": channel, "channel3d": channel3d, "dambreak": dambreak}[case]
    for cs in values:
        r = fn(cs)
        print(case, " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()),
              flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
