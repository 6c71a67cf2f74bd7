"""The bench's 3-D work-precision section (``mpsflood bench --only work_precision3d``; issue 39): wall time
against error in 3-D for the time step's two settings, the Courant number ``time.cfl`` and ``time.dt_max``, beside
the spacing and the kernel radii, on three cases each measured against an independent value:

- SPHERIC test 2 (configs/spheric_test2.toml, l0 0.04 m, to 1.5 s; the impact and the first run-up): the H2 and
  H4 mean absolute errors against the experiment (the config's gauges) and P1's first time above 1 kPa
  (:func:`mpsflood.validation.spheric_test2_scores`); the error plotted is the mean of the two gauges' errors;
- the 3-D still tank (configs/hydrostatic_3d.toml, to 3 s): the bottom row's pressure over 1 s to the end, its
  mean and RMS deviation from rho g H (:func:`mpsflood.diagnostics.still_tank3d`); the error plotted is the RMS;
- the 3-D approach flow (configs/channel_3d.toml, to 2 s): over x = 4-12 m and the records from 1 s to the end,
  the depth (the fluid volume over the bed's area) against the inflow's 1.0 m and the mean velocity against
  Manning's for that depth; the error plotted is the largest of the two relative errors.

The measures, the settings and the rule below were fixed (and committed) before any full run.

The rule: a setting may replace the shipped one where it is cheaper and keeps every case within its acceptance --
the still tank's mean within 1 % and RMS within 2 % (tests/test_3d.py's limits); SPHERIC's H2 and H4 errors each
at most 1.1 times the shipped config's and P1's first time within 0.03 s of the experiment's; the approach flow's
depth and velocity each within 3 % (tests/test_channel3d.py's limits) -- and a setting that fails any case is not
taken for any case (one set of time-step defaults for tanks and channels). Where none qualifies, the shipped
settings stay.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from .common import guarded, load_config

TITLE = "3-D work-precision (SPHERIC test 2, the 3-D still tank, the 3-D approach flow; wall against error):"

# the settings: each beside the config as shipped ([]); the Courant number (0.2 by default) and dt_max, which
# binds in SPHERIC's first steps (0.002 s as shipped) and always in the still tank (1 ms: its water does not move)
SPHERIC_SETS = ([], ["time.cfl=0.1"], ["time.cfl=0.3"], ["time.cfl=0.3", "time.dt_max=0.004"],
                ["time.cfl=0.4", "time.dt_max=0.004"], ["time.dt_max=0.001"], ["particles.l0=0.05"])
TANK_SETS = ([], ["time.dt_max=0.0005"], ["time.dt_max=0.002"], ["time.dt_max=0.004"])
CHANNEL_SETS = ([], ["time.cfl=0.3"], ["time.cfl=0.4"],
                ["kernel.re_n=2.1", "kernel.re_grad=2.1", "kernel.re_lap=2.1"])
# the smoke slice: coarse and short, the same measures
SMOKE = {"spheric": (([], ["time.cfl=0.3", "time.dt_max=0.004"]), ["particles.l0=0.1"], 0.5),
         "tank": (([], ["time.dt_max=0.002"]), ["particles.l0=0.04"], 1.5),
         "channel": (([], ["time.cfl=0.3"]), ["particles.l0=0.2"], 1.5)}
FULL = {"spheric": (SPHERIC_SETS, [], 1.5), "tank": (TANK_SETS, [], 3.0), "channel": (CHANNEL_SETS, [], 2.0)}
ERROR_KEY = {"spheric": "gauge_mae", "tank": "rms", "channel": "flow_error"}


def _run(name, overrides, on_record=None, t_end=None):
    """One run of a shipped config into a scratch file; its summary, config, and probe series."""
    from ..output.probes import read_probes
    from ..runner import run_to_file

    cfg, h = load_config(name, ([f"time.end={t_end}"] if t_end else []) + ["output.particles=false", *overrides])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run.nc"
        if on_record is None:
            res = run_to_file(cfg, path)
            if res.status != "completed":
                from ..simulation import SimulationError

                raise SimulationError(res.failure_check or "run", res.failure or res.status)
            return res.summary, cfg, h, read_probes(path)
    from ..simulation import Simulation

    sim = Simulation(cfg)
    summ = sim.run(None, on_record=on_record)
    return summ, cfg, h, None


def _row(case, overrides, summ, h):
    return {"case": case, "overrides": list(overrides), "config_hash": h, "wall_s": summ.wall - summ.compile_wall,
            "compile_s": summ.compile_wall, "steps": summ.steps}


def spheric_point(overrides, t_end=1.5) -> dict:
    from ..validation import spheric_test2_scores

    summ, _, h, probes = _run("spheric_test2.toml", overrides, t_end=t_end)
    sc = spheric_test2_scores(probes, t_end=t_end)
    return {**_row("spheric", overrides, summ, h), "H2_mae": sc["H2_mae"], "H4_mae": sc["H4_mae"],
            "gauge_mae": 0.5 * (sc["H2_mae"] + sc["H4_mae"]), "P1_first_1kPa": sc["P1_first_1kPa"],
            "P1_first_1kPa_ref": sc["P1_first_1kPa_ref"], "P1_peak_filtered": sc["P1_peak_filtered"]}


def tank_point(overrides, t_end=3.0, t_first=1.0) -> dict:
    from ..diagnostics import still_tank3d

    recs = []

    def rec(sim):
        m, s = sim.model, sim.cfg.scene
        if m.t >= t_first - 1e-9:
            ncol = round(s.tank.fluid_width / m.l0) * round((s.tank3d.fluid_span or s.tank3d.span) / m.l0)
            recs.append(still_tank3d(m.pos, m.vel, m.p, m.kind, m.l0, s.tank.width, s.tank3d.span, ncol)[0])

    summ, cfg, h, _ = _run("hydrostatic_3d.toml", [*overrides, "time.output_interval=0.02"], rec, t_end)
    p = np.array(recs) / (cfg.physics.rho * cfg.physics.g * cfg.scene.tank.fluid_height)
    return {**_row("tank", overrides, summ, h), "mean": float(p.mean() - 1),
            "rms": float(np.sqrt(np.mean((p - 1) ** 2)))}


def channel_point(overrides, t_end=2.0, t_first=1.0, x0=4.0, x1=12.0) -> dict:
    from .. import kinds as K

    recs = []

    def rec(sim):
        m = sim.model
        if m.t >= t_first - 1e-9:
            f = (m.kind == K.FLUID) & (m.pos[:, 0] > x0) & (m.pos[:, 0] < x1)
            width = sim.cfg.scene.channel.width
            recs.append((f.sum() * m.l0 ** 3 / ((x1 - x0) * width), m.vel[f, 0].mean()))

    summ, cfg, h, _ = _run("channel_3d.toml", [*overrides, "time.output_interval=0.1"], rec, t_end)
    depth, u = np.array(recs).T
    c = cfg.scene
    slope = math.sin(math.atan(cfg.physics.slope))
    hm = float(depth.mean())
    # Manning's U for the measured depth, the hydraulic radius taken as the depth (the model's bed friction, as
    # `mpsflood check` states it; the side walls are slip walls)
    u_manning = hm ** (2 / 3) * math.sqrt(slope) / c.friction.manning_n
    row = {**_row("channel", overrides, summ, h), "depth_m": hm, "u_m_s": float(u.mean()),
           "u_manning_m_s": u_manning, "depth_error": abs(hm / c.channel.depth - 1),
           "u_error": abs(float(u.mean()) / u_manning - 1)}
    row["flow_error"] = max(row["depth_error"], row["u_error"])
    return row


POINTS = {"spheric": spheric_point, "tank": tank_point, "channel": channel_point}


def accepted(rows: list[dict]) -> dict:
    """The rule of the module's docstring: per setting (its overrides, but the spacing and radii that only one case
    takes), whether every case that ran it is within its acceptance; the shipped config's SPHERIC errors are the
    reference for the 1.1 factor."""
    ref = next((r for r in rows if r["case"] == "spheric" and not r["overrides"] and r["status"] == "ok"), None)
    out = {}
    for r in rows:
        if r["status"] != "ok":
            ok = False
        elif r["case"] == "tank":
            ok = abs(r["mean"]) <= 0.01 and r["rms"] <= 0.02
        elif r["case"] == "channel":
            ok = r["depth_error"] <= 0.03 and r["u_error"] <= 0.03
        else:
            ok = (ref is not None and r["H2_mae"] <= 1.1 * ref["H2_mae"] and r["H4_mae"] <= 1.1 * ref["H4_mae"]
                  and abs(r["P1_first_1kPa"] - r["P1_first_1kPa_ref"]) <= 0.03)
        r["accepted"] = bool(ok)
        key = " ".join(r["overrides"]) or "as shipped"
        out[key] = out.get(key, True) and ok
    return out


def section(smoke: bool) -> list[dict]:
    plan = SMOKE if smoke else FULL
    rows = []
    for case, (sets, extra, t_end) in plan.items():
        for ov in sets:
            r = guarded(lambda o, c=case, t=t_end, e=extra: POINTS[c]([*e, *o], t_end=t), ov, case, (ERROR_KEY[case],))
            r["overrides"] = list(ov)
            rows.append(r)
            err = r.get(ERROR_KEY[case], math.nan)
            print(f"  {case:8s} {' '.join(ov) or 'as shipped':38s} wall {r['wall_s']:7.1f} s  steps "
                  f"{r.get('steps', 0):5d}  {ERROR_KEY[case]} {err:.4g}  {r['status']}", flush=True)
    accepted(rows)
    return rows


def plot(rows: list[dict], out) -> None:
    """Wall time against error per case (three panels, linear axes from zero: each case's points lie within a
    factor of a few), the Pareto front of each in red."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .work_precision import pareto

    cases = [c for c in ERROR_KEY if any(r["case"] == c for r in rows)]
    fig, axes = plt.subplots(1, len(cases), figsize=(5 * len(cases), 4.2), squeeze=False)
    labels = {"spheric": "SPHERIC: mean of H2, H4 MAE (m)", "tank": "still tank: bottom p RMS / (rho g H)",
              "channel": "approach flow: max(depth, U) relative error"}
    for ax, case in zip(axes[0], cases, strict=True):
        key = ERROR_KEY[case]
        pts = [r for r in rows if r["case"] == case and math.isfinite(r.get(key, math.inf))]
        for r in pts:
            ax.plot(r["wall_s"], r[key], "o", c="#3a7bd5" if r.get("accepted") else "#999999")
            ax.annotate(" ".join(o.split("=")[0].split(".")[-1] + "=" + o.split("=", 1)[1] for o in r["overrides"])
                        or "as shipped",
                        (r["wall_s"], r[key]), fontsize=6)
        fr = pareto(pts, key)
        ax.plot([r["wall_s"] for r in fr], [r[key] for r in fr], "-", c="#d62728", label="Pareto front")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("wall time (s, compile excluded)")
        ax.set_ylabel(labels[case])
        ax.legend(fontsize=7)
    fig.suptitle("3-D work-precision (grey: outside the acceptance)", fontsize=9)
    fig.tight_layout()
    fig.savefig(Path(out) / "work_precision3d.png", dpi=130)
    plt.close(fig)


def markdown(rows: list[dict]) -> str:
    verdict = accepted(rows)
    lines = ["### 3-D work-precision", "",
             "| case | setting | wall s | steps | measures | within the acceptance |", "|---|---|---|---|---|---|"]
    for r in rows:
        s = " ".join(r["overrides"]) or "as shipped"
        if r["status"] != "ok":
            m = r["status"]
        elif r["case"] == "spheric":
            m = (f"H2 {1e3 * r['H2_mae']:.1f} mm, H4 {1e3 * r['H4_mae']:.1f} mm, P1 > 1 kPa at "
                 f"{r['P1_first_1kPa']:.3f} s (exp. {r['P1_first_1kPa_ref']:.3f}), P1 peak "
                 f"{r['P1_peak_filtered'] / 1e3:.2f} kPa")
        elif r["case"] == "tank":
            m = f"bottom p mean {100 * r['mean']:+.2f} %, RMS {100 * r['rms']:.2f} %"
        else:
            m = (f"depth {r['depth_m']:.3f} m ({100 * r['depth_error']:.1f} %), U {r['u_m_s']:.3f} m/s against "
                 f"Manning's {r['u_manning_m_s']:.3f} ({100 * r['u_error']:.1f} %)")
        lines.append(f"| {r['case']} | {s} | {r['wall_s']:.1f} | {r.get('steps', '')} | {m} | "
                     f"{'yes' if r.get('accepted') else 'no'} |")
    ran = {}
    for r in rows:
        ran.setdefault(" ".join(r["overrides"]) or "as shipped", []).append(r["case"])
    lines += ["", "Settings within the acceptance on every case that ran them (the cases in brackets): "
              + (", ".join(f"{k} ({', '.join(ran[k])})" for k, v in verdict.items() if v) or "none")]
    return "\n".join(lines)
