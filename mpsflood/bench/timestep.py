"""The time step's cost in accuracy, measured as ensembles (``mpsflood bench --only timestep``).

One dam-break run is a rough function of its numerical settings: a front error moves by 0.1-0.2 % when the
early steps are cut differently, with no trend. So a Courant number is judged by an ensemble of runs that differ
only in settings that should not matter:
- the peer case (``configs/dambreak_pysph.toml``, 1 x 2 m column, l0 = 0.02 m, to 0.7 s), over PPE tolerances:
  the front's mean absolute error in units of L against the Koshizuka et al. (1995) experiment, as
  ``../shared/peers/pysph/side_by_side.sh`` measures it (the leading fluid particle's x + l0 / 2 at each record);
- the work-precision dam break (``configs/dambreak.toml``, 40 x 80 particles, to 0.27 s), over ``time.dt_max``
  (the early steps, held at dt_max until the flow is fast enough for the Courant limit, then take 3 to 7 steps a
  5 ms record): the front's mean relative error against Koshizuka & Oka's MPS curve and the experiment
  (:func:`mpsflood.bench.dambreak_point`). The PPE tolerance does not move this case, the time step does.
"""

from __future__ import annotations

import time

import numpy as np

PEER_TOLS = (1e-6, 7e-7, 1.4e-6, 5e-7, 2e-6)
WP_DT_MAX = (1e-3, 7.2e-4, 8.34e-4, 1.25e-3, 1.67e-3)


def peer_front_point(overrides: list[str]) -> dict:
    """The peer case with ``overrides``: front error (L) against the experiment, steps, wall time."""
    from .. import kinds as K
    from .. import validation as V
    from . import _timed_run

    ts, zs = [], []

    def rec(sim):
        m = sim.model
        ts.append(m.t)
        zs.append(float(m.pos[m.kind == K.FLUID, 0].max()) + 0.5 * m.l0)

    sim, summ, h = _timed_run("dambreak_pysph.toml", overrides, rec)
    L = sim.cfg.scene.tank.fluid_width
    t = np.array([0.0] + ts)  # at t = 0 the column's face is at x = L (particle centres l0 / 2 inside it)
    z = np.array([L] + zs) / L
    Tr, Zr = V.load_front("koshizuka_1995_dambreak_front")
    T = t * np.sqrt(2 * 9.81 / L)
    sel = (Zr < 3.95) & (Tr <= T.max())
    mae = float(np.mean(np.abs(np.interp(Tr[sel], T, z) - Zr[sel])))
    return {"case": "peer", "overrides": overrides, "config_hash": h, "steps": summ.steps,
            "wall_s": summ.wall - summ.compile_wall, "front_mae_L": mae}


def _stats(v):
    a = np.asarray(v, float)
    return {"mean": float(a.mean()), "sd": float(a.std(ddof=1)) if a.size > 1 else 0.0, "min": float(a.min()),
            "max": float(a.max())}


def timestep_ensembles(cfls=(0.2, 0.3, 0.35), peer_tols=PEER_TOLS, wp_dt_max=WP_DT_MAX, peer_extra=(),
                       wp_extra=(), log=print) -> list[dict]:
    """Per Courant number: the peer ensemble (one member per PPE tolerance) and the work-precision ensemble (one
    per dt_max), each as mean, sample standard deviation, min and max, with the members themselves."""
    from . import dambreak_point

    rows = []
    for c in cfls:
        t0 = time.perf_counter()
        peer = [peer_front_point([f"time.cfl={c}", f"pressure.tol={tol}", *peer_extra]) for tol in peer_tols]
        wp = [dambreak_point([f"time.cfl={c}", f"time.dt_max={dm}", *wp_extra]) for dm in wp_dt_max]
        row = {"cfl": c, "peer_front_mae_L": _stats([p["front_mae_L"] for p in peer]),
               "peer_steps": float(np.mean([p["steps"] for p in peer])),
               "peer_wall_s": float(np.mean([p["wall_s"] for p in peer])),
               "wp_err_ko_mps": _stats([w["err_ko_mps"] for w in wp]),
               "wp_err_experiment": _stats([w["err_experiment"] for w in wp]),
               "wp_steps": float(np.mean([w["steps"] for w in wp])), "peer": peer, "wp": wp}
        rows.append(row)
        if log is not None:
            p, k, e = row["peer_front_mae_L"], row["wp_err_ko_mps"], row["wp_err_experiment"]
            log(f"  CFL {c:<5g} peer front {p['mean']:.4f} +- {p['sd']:.4f} L ({row['peer_steps']:.0f} steps) | "
                f"40 x 80 vs K&O MPS {100 * k['mean']:.3f} +- {100 * k['sd']:.3f} %, vs experiment "
                f"{100 * e['mean']:.2f} +- {100 * e['sd']:.2f} % ({row['wp_steps']:.0f} steps)  "
                f"[{time.perf_counter() - t0:.0f} s]")
    return rows


def markdown(rows) -> str:
    head = ("| CFL | peer front (L), mean +- sd (min-max) | peer steps | 40 x 80 front vs K&O MPS | vs experiment | "
            "40 x 80 steps |\n|---|---|---|---|---|---|")
    out = [head]
    for r in rows:
        p, k, e = r["peer_front_mae_L"], r["wp_err_ko_mps"], r["wp_err_experiment"]
        out.append(f"| {r['cfl']:g} | {p['mean']:.4f} +- {p['sd']:.4f} ({p['min']:.4f}-{p['max']:.4f}) | "
                   f"{r['peer_steps']:.0f} | {100 * k['mean']:.3f} +- {100 * k['sd']:.3f} % ({100 * k['min']:.3f}-"
                   f"{100 * k['max']:.3f}) | {100 * e['mean']:.2f} +- {100 * e['sd']:.2f} % | {r['wp_steps']:.0f} |")
    return "\n".join(out)
