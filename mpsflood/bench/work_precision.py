"""The bench's work-precision sections: wall time against error with their Pareto fronts plotted.

``work_precision`` (2-D): the dam break (fronts against Koshizuka & Oka's MPS and the experiment), the still tank
(bottom pressure), the channel and sg07 (depths against a tight run).

``work_precision3d`` (:data:`WORK_PRECISION3D`; ``mpsflood bench --only work_precision3d``; issue 39): the time
step's two settings, the Courant number ``time.cfl`` and ``time.dt_max``, beside the spacing and the kernel radii,
on three 3-D cases each measured against an independent value:

- SPHERIC test 2 (configs/spheric_test2.toml, l0 0.04 m, to 1.5 s; the impact and the first run-up): the H2 and
  H4 mean absolute errors against the experiment (the config's gauges) and P1's first time above 1 kPa
  (:func:`mpsflood.validation.spheric_test2_scores`); the error plotted is the mean of the two gauges' errors;
- the 3-D still tank (configs/hydrostatic_3d.toml, to 3 s): the bottom row's pressure over 1 s to the end, its
  mean and RMS deviation from rho g H (:func:`hydrostatic_point`, as the 2-D tank's); the error plotted is the RMS;
- the 3-D approach flow (configs/channel_3d.toml, to 2 s): over x = 4-12 m and the records from 1 s to the end,
  the depth (the fluid volume over the bed's area) against the inflow's 1.0 m and the mean velocity against
  Manning's for that depth; the error plotted is the largest of the two relative errors.

The 3-D measures, settings and rule were fixed (and committed) before any full run. The rule: a setting may
replace the shipped one where it is cheaper and keeps every case within its acceptance -- the still tank's mean
within 1 % and RMS within 2 % (tests/test_3d.py's limits); SPHERIC's H2 and H4 errors each at most 1.1 times the
shipped config's and P1's first time within 0.03 s of the experiment's; the approach flow's depth and velocity
each within 3 % (tests/test_channel3d.py's limits) -- and a setting that fails any case is not taken for any case
(one set of time-step defaults for tanks and channels). Where none qualifies, the shipped settings stay.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .common import dambreak_point, guarded, load_config, timed_run


# --- work-precision -----------------------------------------------------------------------------------------
def hydrostatic_point(overrides, t_end=1.5, name="hydrostatic.toml", t_first=0.5, record_every=0.01):
    """A still tank (2-D, or 3-D by ``name``) from ``t_first`` to ``t_end``: its bottom row's middle pressure over
    rho g H (:func:`mpsflood.diagnostics.bottom_pressure`), as ``mean_error`` (|mean - 1|) and
    ``rms_fluctuation`` (the samples' standard deviation), ``mean`` (signed) and ``rms`` (about 1)."""
    from ..diagnostics import bottom_pressure

    ps = []

    def rec(sim):
        m, s = sim.model, sim.cfg.scene
        if m.t >= t_first - 1e-9:
            span = s.tank3d.span if m.pos.shape[1] == 3 else None
            ps.append(bottom_pressure(m.pos, m.kind, m.p, m.l0, s.tank.width, span))

    sim, summ, h = timed_run(name, [f"time.end={t_end}", f"time.output_interval={record_every}"] + overrides, rec)
    c = sim.cfg
    pref = c.physics.rho * c.physics.g * c.scene.tank.fluid_height
    p = np.array(ps) / pref
    return {"case": "hydrostatic", "overrides": overrides, "config_hash": h, "particles": sim.model.n,
            "wall_s": summ.wall - summ.compile_wall, "compile_s": summ.compile_wall, "steps": summ.steps,
            "mean_error": float(abs(p.mean() - 1)), "rms_fluctuation": float(p.std()),
            "mean": float(p.mean() - 1), "rms": float(np.sqrt(np.mean((p - 1) ** 2)))}


def channel_profiles(overrides, t_end=2.0, name="channel.toml"):
    """Depth profiles (every 0.1 s, stations 10 m below the inflow to the bridge) of a channel scene (with the
    timbers' thickness counted in when the scene has timbers)."""
    from .. import diagnostics as dg

    prof = []

    def rec(sim):
        m = sim.model
        st = sim.scene.stations
        sel = (st >= 10.0) & (st <= sim.cfg.scene.bridge.x)
        prof.append(dg.depth_profile(m.pos, m.kind, st, sim.station_dx, m.l0, with_timbers=True)[sel])

    sim, summ, h = timed_run(name, [f"time.end={t_end}", "time.output_interval=0.1"] + overrides, rec)
    return np.array(prof), summ, h


def channel_points(sets, ref_overrides, t_end=2.0, name="channel.toml"):
    """Work-precision of a channel scene: RMS depth difference from a tighter reference run (CFL 0.1, PPE
    1e-8). Coarser runs (another l0) have the same stations, so the profiles compare point by point."""
    case = name.removesuffix(".toml")
    ref, _, _ = channel_profiles(ref_overrides, t_end, name)
    out = []
    for ov in sets:
        prof, summ, h = channel_profiles(ov, t_end, name)
        err = float(np.sqrt(np.mean((prof - ref) ** 2)))
        out.append({"case": case, "overrides": ov, "config_hash": h, "wall_s": summ.wall - summ.compile_wall,
                    "compile_s": summ.compile_wall, "steps": summ.steps, "depth_rms_diff": err,
                    "depth_max_dev_from_1m": float(np.abs(prof - 1.0).max())})
        print(f"  {case} {' '.join(ov) or 'default':47s} wall {out[-1]['wall_s']:7.1f} s  RMS depth diff from "
              f"reference {100 * err:5.2f} cm")
    return out


def pareto(points, err_key):
    pts = sorted(points, key=lambda r: r["wall_s"])
    best = math.inf
    front = []
    for r in pts:
        if r[err_key] < best:
            best = r[err_key]
            front.append(r)
    return front


ERROR_LABELS = {
    "depth_rms_diff": "RMS depth difference from the tight run (m)",
    "err_experiment": "front position: mean relative error against the experiment (1)",
    "rms_fluctuation": "bottom-pressure RMS / (rho g h)",
}


def _draw_work_precision(ax, points, err_key, label, log=True, colour=lambda r: "#3a7bd5", blank="default"):
    """One work-precision panel: each point (finite error) annotated with its overrides (``blank`` for none) and
    coloured by ``colour(row)``, the Pareto front in red; log-log, or linear from zero (``log=False``: points within
    a factor of a few)."""
    points = [r for r in points if math.isfinite(r.get(err_key, math.inf))]
    floor = 1e-5 if log else 0.0
    for r in points:
        ax.plot(r["wall_s"], max(r[err_key], floor), "o", c=colour(r))
        text = " ".join(o.split("=", 1)[0].split(".")[-1] + "=" + o.split("=", 1)[1] for o in r["overrides"])
        ax.annotate(text or blank, (r["wall_s"], max(r[err_key], floor)), fontsize=6)
    fr = pareto(points, err_key)
    ax.plot([r["wall_s"] for r in fr], [max(r[err_key], floor) for r in fr], "-", c="#d62728", label="Pareto front")
    if log:
        ax.set_xscale("log")
        ax.set_yscale("log")
    else:
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
    ax.set_xlabel("wall time (s, compile excluded)")
    ax.set_ylabel(label)
    ax.legend(fontsize=7)


def plot_work_precision(points, err_key, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    _draw_work_precision(ax, points, err_key, ERROR_LABELS.get(err_key, err_key.replace("_", " ")))
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


RADII_KO = ["kernel.re_n=2.1", "kernel.re_grad=2.1", "kernel.re_lap=4.0"]  # Koshizuka & Oka (1996)


RADII_4 = ["kernel.re_n=4.0", "kernel.re_grad=4.0", "kernel.re_lap=4.0"]


def section(res, out, smoke, full):
    print("work-precision:")
    if smoke:
        db_sets = [["particles.l0=0.0146", "time.dt_max=0.003"]]
        hs_sets = [["particles.l0=0.04"]]
    else:
        db_sets = [["particles.l0=0.0073", "time.dt_max=0.002"], ["particles.l0=0.00487", "time.dt_max=0.0015"],
                   [], ["time.cfl=0.3"], ["pressure.tol=1e-8"], ["kernel.re_lap=2.1"], ["pressure.amg_reuse=1"],
                   RADII_KO, RADII_4]
        hs_sets = [["particles.l0=0.04"], ["particles.l0=0.0267"], [], ["kernel.re_lap=2.1"],
                   ["pressure.tol=1e-8"], ["time.dt_max=0.002"], RADII_KO, RADII_4]
        if full:
            db_sets += [["particles.l0=0.002433", "time.dt_max=0.0008"], ["kernel.re_lap=4.0"], ["time.cfl=0.1"],
                        ["pressure.source=mixed"]]
    res["dambreak"] = []
    for ov in db_sets:
        r = guarded(dambreak_point, ov, "dambreak", ("err_ko_mps", "err_experiment"))
        res["dambreak"].append(r)
        print(f"  dam break {' '.join(ov) or 'default':45s} wall {r['wall_s']:7.1f} s  err vs K&O MPS "
              f"{100 * r['err_ko_mps']:5.2f} %  vs experiment {100 * r['err_experiment']:5.2f} %  {r['status']}")
    res["hydrostatic"] = []
    for ov in hs_sets:
        r = guarded(lambda o: hydrostatic_point(o, t_end=1.0 if smoke else 1.5), ov, "hydrostatic",
                    ("mean_error", "rms_fluctuation"))
        res["hydrostatic"].append(r)
        print(f"  hydrostatic {' '.join(ov) or 'default':43s} wall {r['wall_s']:7.1f} s  mean error "
              f"{100 * r['mean_error']:5.2f} %  rms {100 * r['rms_fluctuation']:5.2f} %  {r['status']}")
    if not smoke:
        tight = ["time.cfl=0.1", "pressure.tol=1e-8"]
        if full:  # the channel without timbers: the same flow as sg07's to 2 s, so only in the long suite
            res["channel"] = channel_points([["particles.l0=0.2", "time.dt_max=0.02"], [], ["time.cfl=0.3"],
                                             ["pressure.amg_reuse=1"]], tight)
        # sg07 with its timbers, to 2.0 s (they reach the deck at 2.2 s; afterwards the runs part chaotically)
        res["sg07"] = channel_points([[], ["time.cfl=0.3"], ["pressure.tol=1e-5"]], tight, name="sg07.toml")
    try:
        if res.get("channel"):
            plot_work_precision(res["channel"], "depth_rms_diff", out / "work_precision_channel.png",
                                "channel: RMS depth difference from a CFL 0.1, tol 1e-8 run (0-2 s)")
        if res.get("sg07"):
            plot_work_precision(res["sg07"], "depth_rms_diff", out / "work_precision_sg07.png",
                                "sg07 (timbers): RMS depth difference from a CFL 0.1, tol 1e-8 run (0-2 s)")
        plot_work_precision(res["dambreak"], "err_experiment", out / "work_precision_dambreak.png",
                            "dam break: front error vs the Koshizuka et al. 1995 experiment")
        plot_work_precision(res["hydrostatic"], "rms_fluctuation", out / "work_precision_hydrostatic.png",
                            "hydrostatic tank: bottom-pressure RMS fluctuation")
    except ImportError:  # pragma: no cover
        print("  (matplotlib missing: no plots)")


# --- work-precision in 3-D (WORK_PRECISION3D; the rule in the module's docstring) --------------------------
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


def _row(case, overrides, summ, h):
    return {"case": case, "overrides": list(overrides), "config_hash": h, "wall_s": summ.wall - summ.compile_wall,
            "compile_s": summ.compile_wall, "steps": summ.steps}


def spheric_point(overrides, t_end=1.5) -> dict:
    """SPHERIC test 2 to ``t_end`` into a scratch file (its gauges sample every step), scored against the
    experiment."""
    from ..output.probes import read_probes
    from ..runner import run_to_file
    from ..simulation import SimulationError
    from ..validation import spheric_test2_scores

    cfg, h = load_config("spheric_test2.toml", [f"time.end={t_end}", "output.particles=false", *overrides])
    with tempfile.TemporaryDirectory() as tmp:
        res = run_to_file(cfg, Path(tmp) / "run.nc")
        if res.status != "completed":
            raise SimulationError(res.failure_check or "run", res.failure or res.status)
        probes = read_probes(Path(tmp) / "run.nc")
    summ = res.summary
    sc = spheric_test2_scores(probes, t_end=t_end)
    return {**_row("spheric", overrides, summ, h), "H2_mae": sc["H2_mae"], "H4_mae": sc["H4_mae"],
            "gauge_mae": 0.5 * (sc["H2_mae"] + sc["H4_mae"]), "P1_first_1kPa": sc["P1_first_1kPa"],
            "P1_first_1kPa_ref": sc["P1_first_1kPa_ref"], "P1_peak_filtered": sc["P1_peak_filtered"]}


def tank_point(overrides, t_end=3.0) -> dict:
    """The 3-D still tank: :func:`hydrostatic_point` on configs/hydrostatic_3d.toml from 1 s, records every 0.02 s."""
    r = hydrostatic_point(overrides, t_end, "hydrostatic_3d.toml", t_first=1.0, record_every=0.02)
    return {"case": "tank", **{k: r[k] for k in ("overrides", "config_hash", "wall_s", "compile_s", "steps", "mean",
                                                "rms")}}


def channel_point(overrides, t_end=2.0, t_first=1.0, x0=4.0, x1=12.0) -> dict:
    from .. import kinds as K

    recs = []

    def rec(sim):
        m = sim.model
        if m.t >= t_first - 1e-9:
            f = (m.kind == K.FLUID) & (m.pos[:, 0] > x0) & (m.pos[:, 0] < x1)
            width = sim.cfg.scene.channel.width
            recs.append((f.sum() * m.l0 ** 3 / ((x1 - x0) * width), m.vel[f, 0].mean()))

    sim, summ, h = timed_run("channel_3d.toml", [f"time.end={t_end}", "time.output_interval=0.1", *overrides], rec)
    cfg = sim.cfg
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
    """The 3-D rule of the module's docstring: per setting (its overrides, but the spacing and radii that only one case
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


def section3d(smoke: bool) -> list[dict]:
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


LABELS3D = {"spheric": "SPHERIC: mean of H2, H4 MAE (m)", "tank": "still tank: bottom p RMS / (rho g H)",
            "channel": "approach flow: max(depth, U) relative error"}


def plot3d(rows: list[dict], out) -> None:
    """``work_precision3d.png``: a panel per case (linear axes from zero: each case's points lie within a factor of
    a few), grey where a point is outside the acceptance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = [c for c in ERROR_KEY if any(r["case"] == c for r in rows)]
    fig, axes = plt.subplots(1, len(cases), figsize=(5 * len(cases), 4.2), squeeze=False)
    for ax, case in zip(axes[0], cases, strict=True):
        _draw_work_precision(ax, [r for r in rows if r["case"] == case], ERROR_KEY[case], LABELS3D[case], log=False,
                             colour=lambda r: "#3a7bd5" if r.get("accepted") else "#999999", blank="as shipped")
    fig.suptitle("3-D work-precision (grey: outside the acceptance)", fontsize=9)
    fig.tight_layout()
    fig.savefig(Path(out) / "work_precision3d.png", dpi=130)
    plt.close(fig)


def markdown3d(rows: list[dict]) -> str:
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


WORK_PRECISION3D = SimpleNamespace(
    TITLE="3-D work-precision (SPHERIC test 2, the 3-D still tank, the 3-D approach flow; wall against error):",
    section=section3d, markdown=markdown3d, plot=plot3d)
