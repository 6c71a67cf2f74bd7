"""The time step's cost in accuracy, measured as ensembles (``mpsflood bench --only timestep``).

One dam-break run is a rough function of its numerical settings: a front error moves (by 0.1-0.3 % in the
40 x 80 case, by up to 0.006 L in the peer case) when the early steps are cut differently, with no trend. So a
Courant number is judged by an ensemble of runs that differ only in a setting that should not matter,
``time.dt_max`` (the early steps are held at dt_max until the flow is fast enough for the Courant limit; 1 ms,
the configs' value, is the first member). The PPE tolerance moves the fronts far less (0.0001-0.0007 L over 5e-7
to 2e-6 in the peer case, nothing in the 40 x 80 case).
- the peer case (``configs/dambreak_pysph.toml``, 1 x 2 m column, l0 = 0.02 m, to 0.7 s): the front's mean
  absolute error in units of L against the Koshizuka et al. (1995) experiment
  (``mpsflood/reference_data``), measured as ``../shared/peers/pysph/side_by_side.sh`` does (the leading fluid
  particle's x + l0 / 2 at each record; that script's own digitization of the experiment reads 0.0023 L higher);
- the work-precision dam break (``configs/dambreak.toml``, 40 x 80 particles, to 0.27 s): the front's mean
  relative error against Koshizuka & Oka's MPS curve and the experiment (:func:`mpsflood.bench.dambreak_point`).
"""

from __future__ import annotations

import math
import time

import numpy as np

DT_MAX = (1e-3, 7.2e-4, 8.34e-4, 1.25e-3, 1.67e-3)  # s; 5 ms records of the 40 x 80 case in 5, 7, 6, 4, 3 steps


def peer_front_point(overrides: list[str]) -> dict:
    """The peer case with ``overrides``: front error (L) against the experiment, steps, wall time."""
    from .. import kinds as K
    from .. import validation as V
    from .common import timed_run

    ts, zs = [], []

    def rec(sim):
        m = sim.model
        ts.append(m.t)
        zs.append(float(m.pos[m.kind == K.FLUID, 0].max()) + 0.5 * m.l0)

    sim, summ, h = timed_run("dambreak_pysph.toml", overrides, rec)
    L = sim.cfg.scene.tank.fluid_width
    t = np.array([0.0] + ts)  # at t = 0 the column's face is at x = L (particle centres l0 / 2 inside it)
    x = np.array([L] + zs)
    mae = V.front_error(t, x, L, 9.81, V.load_front("koshizuka_1995_dambreak_front"), T_max=math.inf,
                        relative=False)
    return {"case": "peer", "overrides": overrides, "config_hash": h, "steps": summ.steps,
            "wall_s": summ.wall - summ.compile_wall, "front_mae_L": mae}


def spread(v):
    """Mean, sample sd, min and max of the finite values (a member the detectors stopped has an infinite error) and
    how many were left out."""
    a = np.asarray(v, float)
    ok = a[np.isfinite(a)]
    if ok.size == 0:
        return {"mean": math.inf, "sd": math.nan, "min": math.inf, "max": math.inf, "failed": int(a.size)}
    return {"mean": float(ok.mean()), "sd": float(ok.std(ddof=1)) if ok.size > 1 else 0.0, "min": float(ok.min()),
            "max": float(ok.max()), "failed": int(a.size - ok.size)}


def timestep_ensembles(cfls=(0.2, 0.3, 0.35), dt_max=DT_MAX, peer_extra=(), wp_extra=(), log=print) -> list[dict]:
    """Per Courant number: the peer and the work-precision ensembles (one member per ``dt_max``), each as mean,
    sample standard deviation, min and max, with the members themselves; steps of the first member."""
    from .common import dambreak_point, guarded

    rows = []
    for c in cfls:
        t0 = time.perf_counter()
        peer = [guarded(peer_front_point, [f"time.cfl={c}", f"time.dt_max={dm}", *peer_extra], "peer",
                        ("front_mae_L", "steps")) for dm in dt_max]
        wp = [guarded(dambreak_point, [f"time.cfl={c}", f"time.dt_max={dm}", *wp_extra], "dambreak",
                      ("err_ko_mps", "err_experiment", "steps")) for dm in dt_max]
        row = {"cfl": c, "peer_front_mae_L": spread([p["front_mae_L"] for p in peer]),
               "peer_steps": peer[0]["steps"], "peer_wall_s": peer[0]["wall_s"],
               "wp_err_ko_mps": spread([w["err_ko_mps"] for w in wp]),
               "wp_err_experiment": spread([w["err_experiment"] for w in wp]),
               "wp_steps": wp[0]["steps"], "peer": peer, "wp": wp}
        rows.append(row)
        if log is not None:
            p, k, e = row["peer_front_mae_L"], row["wp_err_ko_mps"], row["wp_err_experiment"]
            log(f"  CFL {c:<5g} peer front {p['mean']:.4f} +- {p['sd']:.4f} L ({row['peer_steps']:.0f} steps) | "
                f"40 x 80 vs K&O MPS {100 * k['mean']:.3f} +- {100 * k['sd']:.3f} %, vs experiment "
                f"{100 * e['mean']:.2f} +- {100 * e['sd']:.2f} % ({row['wp_steps']:.0f} steps)  "
                f"[{time.perf_counter() - t0:.0f} s]")
    return rows


def markdown(rows) -> str:
    head = ("| CFL | peer front (L), mean +- sd (min-max) | peer steps (first member) | 40 x 80 front vs K&O MPS | "
            "vs experiment | 40 x 80 steps |\n|---|---|---|---|---|---|")
    out = [head]
    for r in rows:
        p, k, e = r["peer_front_mae_L"], r["wp_err_ko_mps"], r["wp_err_experiment"]
        fp = f", {p['failed']} failed" if p["failed"] else ""
        fk = f", {k['failed']} failed" if k["failed"] else ""
        out.append(f"| {r['cfl']:g} | {p['mean']:.4f} +- {p['sd']:.4f} ({p['min']:.4f}-{p['max']:.4f}{fp}) | "
                   f"{r['peer_steps']:.0f} | {100 * k['mean']:.3f} +- {100 * k['sd']:.3f} % ({100 * k['min']:.3f}-"
                   f"{100 * k['max']:.3f}{fk}) | {100 * e['mean']:.2f} +- {100 * e['sd']:.2f} % | "
                   f"{r['wp_steps']:.0f} |")
    return "\n".join(out)


TITLE = "time step: Courant number against the dam-break fronts, as ensembles (mean +- sd):"


def section(smoke: bool) -> list[dict]:
    """The bench section: every Courant number, or (smoke) two on coarse lattices."""
    if smoke:
        return timestep_ensembles((0.2, 0.35), (4e-3, 3e-3), peer_extra=["particles.l0=0.05", "time.end=0.4"],
                                  wp_extra=["particles.l0=0.0146", "time.end=0.15"])
    return timestep_ensembles()
