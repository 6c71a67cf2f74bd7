"""The bench's work-precision section: wall time against error for the dam break (fronts against Koshizuka & Oka's
MPS and the experiment), the still tank (bottom pressure), the channel and sg07 (depths against a tight run), with
their Pareto fronts plotted."""

from __future__ import annotations

import math

import numpy as np

from .common import dambreak_point, guarded, timed_run


# --- work-precision -----------------------------------------------------------------------------------------
def hydrostatic_point(overrides, t_end=1.5):
    from .. import kinds as K

    ps = []

    def rec(sim):
        m = sim.model
        if m.t >= 0.5:
            W = sim.cfg.scene.tank.width
            bot = (m.kind == K.WALL) & (np.abs(m.pos[:, 1] + 0.5 * m.l0) < 1e-9) & (m.pos[:, 0] > 0.25 * W) & (
                m.pos[:, 0] < 0.75 * W)
            ps.append(m.p[bot].mean())

    sim, summ, h = timed_run("hydrostatic.toml", [f"time.end={t_end}", "time.output_interval=0.01"] + overrides,
                             rec)
    c = sim.cfg
    pref = c.physics.rho * c.physics.g * c.scene.tank.fluid_height
    p = np.array(ps) / pref
    return {"case": "hydrostatic", "overrides": overrides, "config_hash": h, "particles": sim.model.n,
            "wall_s": summ.wall - summ.compile_wall, "compile_s": summ.compile_wall, "steps": summ.steps,
            "mean_error": float(abs(p.mean() - 1)), "rms_fluctuation": float(p.std())}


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


def plot_work_precision(points, err_key, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    points = [r for r in points if math.isfinite(r[err_key])]
    for r in points:
        ax.loglog(r["wall_s"], max(r[err_key], 1e-5), "o", c="#3a7bd5")
        label = " ".join(o.split("=", 1)[0].split(".")[-1] + "=" + o.split("=", 1)[1] for o in r["overrides"])
        label = label or "default"
        ax.annotate(label, (r["wall_s"], max(r[err_key], 1e-5)), fontsize=6)
    fr = pareto(points, err_key)
    ax.loglog([r["wall_s"] for r in fr], [max(r[err_key], 1e-5) for r in fr], "-", c="#d62728", label="Pareto front")
    ax.set_xlabel("wall time (s, compile excluded)")
    ax.set_ylabel(ERROR_LABELS.get(err_key, err_key.replace("_", " ")))
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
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
