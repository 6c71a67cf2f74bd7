"""The bench's pressure-scheme variants: each named set of options on the still tank (speed, pressure mean and
RMS), the dam break (front error, impact peak and noise) and, with --full, sg07's bridge force; their cost."""

from __future__ import annotations

import math

import numpy as np

from .common import dambreak_impact_point, guarded, load_config, noise, timed_run

# --- pressure-scheme variants (issue: improved schemes) and stabilisers (issue 15) -----------------------------
QUIET = ["pressure.gradient=corrected", "stabilization.ds=true", "shifting.scheme=ops", "pressure.source=mixed"]


# the quietest set that keeps the dam-break front (issue 15), and with the initial relaxation (closed scenes only)
STILL = QUIET + ["free_surface.pressure=extrapolated", "stabilization.ds_distance=0.9", "pressure.min_radius=1.2"]


# the weakly compressible PPE at the sound speed that halves the dam-break impact noise (issue 15)
WEAK = ["pressure.sound_speed_factor=4.2"]


VARIANTS = [
    ("standard", []),
    ("standard + hl", ["pressure.laplacian=hl"]),
    ("mixed", ["pressure.source=mixed"]),
    ("hs", ["pressure.source=hs"]),
    ("hs_ecs", ["pressure.source=hs_ecs"]),
    ("cmps", ["pressure.gradient=cmps"]),
    ("cmps + hs", ["pressure.gradient=cmps", "pressure.source=hs"]),
    ("cmps + hs_ecs + hl", ["pressure.gradient=cmps", "pressure.source=hs_ecs", "pressure.laplacian=hl"]),
    ("neighbour-count surface", ["free_surface.criterion=neighbour_count"]),
    ("centroid surface", ["free_surface.criterion=centroid"]),
    ("corrected", ["pressure.gradient=corrected"]),
    ("ds", ["stabilization.ds=true"]),
    ("shifting lind", ["shifting.scheme=lind"]),
    ("shifting ops", ["shifting.scheme=ops"]),
    ("ds + ops", ["stabilization.ds=true", "shifting.scheme=ops"]),
    ("corrected + ds", ["pressure.gradient=corrected", "stabilization.ds=true"]),
    ("corrected + ds + lind", ["pressure.gradient=corrected", "stabilization.ds=true", "shifting.scheme=lind"]),
    ("corrected + ds + ops", ["pressure.gradient=corrected", "stabilization.ds=true", "shifting.scheme=ops"]),
    ("corrected + ds + ops + mixed", ["pressure.gradient=corrected", "stabilization.ds=true", "shifting.scheme=ops",
                                      "pressure.source=mixed"]),
    ("ds, full restoration", ["stabilization.ds=true", "stabilization.ds_restoration=1"]),
    ("quiet + extrapolated surface", QUIET + ["free_surface.pressure=extrapolated"]),
    ("quiet + extrapolated, ds 0.9 l0", QUIET + ["free_surface.pressure=extrapolated",
                                                 "stabilization.ds_distance=0.9"]),
    ("quiet + extrapolated, ds 1.0 l0", QUIET + ["free_surface.pressure=extrapolated",
                                                 "stabilization.ds_distance=1.0"]),
    ("quiet + extrapolated, ds 0.9 l0, min 1.2 l0", QUIET + ["free_surface.pressure=extrapolated",
                                                             "stabilization.ds_distance=0.9",
                                                             "pressure.min_radius=1.2"]),
    ("quiet + extrapolated, ds 1.0 l0, min 1.2 l0", QUIET + ["free_surface.pressure=extrapolated",
                                                             "stabilization.ds_distance=1.0",
                                                             "pressure.min_radius=1.2"]),
    ("still-water set, relaxed 2 s", STILL + ["initial.relax_time=2"]),
    ("weakly compressible (c = 4.2 sqrt(2 g H))", WEAK),
    ("still-water set, weakly compressible", STILL + WEAK),
]


def still_tank_point(overrides, t_end=10.0, window=1.0, t_first=1.0):
    """The still tank (configs/hydrostatic.toml, 20 x 40 particles) to ``t_end``, sampled every 0.02 s, in
    windows of ``window`` s from ``t_first`` on: the RMS speed of all fluid particles, and the bottom fluid row's
    pressure against rho g (H - y) (H the fluid height), its mean error and its RMS error, and its mean error
    against rho g (y_s - y) with y_s the surface particles' centres (median column top, where p = 0 is imposed:
    l0 / 2 below H at rest), per window; the worst window of each; and the cost per step (wall time / steps,
    compile excluded)."""
    from .. import kinds as K
    from ..diagnostics import column_top

    rows = []

    def rec(sim):
        m = sim.model
        f = m.kind == K.FLUID
        c = sim.cfg
        bot = f & (m.pos[:, 1] < m.l0)
        ref = c.physics.rho * c.physics.g * (c.scene.tank.fluid_height - m.pos[bot, 1])
        top = column_top(m.pos, m.kind, m.l0)  # the surface particles' centres, where p = 0 is imposed
        ref_top = c.physics.rho * c.physics.g * (top - m.pos[bot, 1])
        rows.append((m.t, float(np.mean(m.vel[f, 0] ** 2 + m.vel[f, 1] ** 2)), float(np.mean(m.p[bot] / ref)),
                     float(np.mean(m.p[bot] / ref_top))))

    sim, summ, h = timed_run("hydrostatic.toml", [f"time.end={t_end}", "time.output_interval=0.02"] + overrides,
                             rec)
    a = np.array(rows)
    wins = []
    t0 = t_first
    while t0 + window <= t_end + 1e-9:
        s = (a[:, 0] > t0 + 1e-9) & (a[:, 0] <= t0 + window + 1e-9)
        if s.any():
            e = a[s, 2] - 1.0
            wins.append({"t0": t0, "rms_speed": float(np.sqrt(a[s, 1].mean())), "p_mean_error": float(e.mean()),
                         "p_rms_error": float(np.sqrt(np.mean(e ** 2))),
                         "p_mean_error_top": float(a[s, 3].mean() - 1.0)})
        t0 += window
    wall = summ.wall - summ.compile_wall
    worst = (lambda k: max(abs(w[k]) for w in wins)) if wins else (lambda k: float("nan"))
    return {"case": "still_tank", "overrides": overrides, "config_hash": h, "particles": sim.model.n,
            "wall_s": wall, "compile_s": summ.compile_wall, "steps": summ.steps, "t_end": t_end,
            "ms_per_step": 1e3 * wall / max(summ.steps, 1), "windows": wins,
            "relax_s": summ.relax_wall, "relax_steps": summ.relax_steps,
            "rms_speed_max": worst("rms_speed"), "mean_error": worst("p_mean_error"),
            "rms_fluctuation": worst("p_rms_error"), "mean_error_top": worst("p_mean_error_top")}


def variant_costs(labels, t_end=0.6, repeats=3):
    """Cost per step of each variant of :data:`VARIANTS` named in ``labels`` as a ratio to the default's: the
    still tank to ``t_end``, the default and the variants alternated ``repeats`` times in one process after a
    warm-up run each (compile excluded), the median of each; returns {label: (ms per step, ratio)}."""
    from ..simulation import Simulation

    sets = dict(VARIANTS)
    names = ["standard"] + [n for n in labels if n != "standard"]

    def one(ov):
        cfg, _ = load_config("hydrostatic.toml", [f"time.end={t_end}", f"time.output_interval={t_end}"] + ov)
        summ = Simulation(cfg).run(None)
        return 1e3 * (summ.wall - summ.compile_wall) / max(summ.steps, 1)

    for n in names:
        one(sets[n])
    ms = {n: [] for n in names}
    for _ in range(repeats):
        for n in names:
            ms[n].append(one(sets[n]))
    base = float(np.median(ms["standard"]))
    return {n: (float(np.median(ms[n])), float(np.median(ms[n])) / base) for n in names}


IMPACT_VARIANTS = ("standard", "standard + hl", "mixed", "hs", "hs_ecs", "cmps", "cmps + hs", "corrected", "ds",
                   "shifting ops", "ds + ops", "corrected + ds", "corrected + ds + lind", "corrected + ds + ops",
                   "corrected + ds + ops + mixed", "ds, full restoration", "quiet + extrapolated surface",
                   "quiet + extrapolated, ds 0.9 l0", "quiet + extrapolated, ds 1.0 l0",
                   "quiet + extrapolated, ds 0.9 l0, min 1.2 l0", "quiet + extrapolated, ds 1.0 l0, min 1.2 l0",
                   "weakly compressible (c = 4.2 sqrt(2 g H))", "still-water set, weakly compressible")


SG07_VARIANTS = ("standard", "standard + hl", "mixed", "hs_ecs", "cmps", "corrected + ds + ops + mixed",
                 "quiet + extrapolated surface", "quiet + extrapolated, ds 0.9 l0",
                 "quiet + extrapolated, ds 0.9 l0, min 1.2 l0", "weakly compressible (c = 4.2 sqrt(2 g H))")


def sg07_force_point(overrides, t_end=4.0, t0=3.0):
    """sg07_jam (sg07's flow with timbers 1 and 2 fixed at the deck from 2.2 s) to ``t_end`` with the bridge
    force sampled every 0.01 s: its mean and its noise (RMS about the 0.05 s moving average, N/m) over
    t0..t_end, while the backwater builds against the jam and water and timbers 3 and 4 hit the deck. (In sg07
    itself the water never reaches the deck's upstream face, so F_x is zero there.)"""
    from .. import diagnostics as dg

    ts, fx, fy = [], [], []

    def rec(sim):
        m = sim.model
        if m.t >= t0 - 1e-9:
            a, b = dg.bridge_force(m.p, sim.scene.bridge_index, sim.scene.bridge_normal, m.l0)
            ts.append(m.t)
            fx.append(a)
            fy.append(b)

    sim, summ, h = timed_run("sg07_jam.toml", [f"time.end={t_end}", "time.output_interval=0.01"] + overrides,
                             rec)
    return {"case": "sg07_force", "overrides": overrides, "config_hash": h, "particles": sim.model.n,
            "wall_s": summ.wall - summ.compile_wall, "compile_s": summ.compile_wall, "steps": summ.steps,
            "force_x_mean": float(np.mean(fx)), "force_y_mean": float(np.mean(fy)),
            "force_x_noise": noise(fx), "force_y_noise": noise(fy), "force_t": ts, "force_x": fx, "force_y": fy}


def variant_points(smoke=False, with_sg07=False):
    """Each pressure-scheme variant and stabiliser on the still tank over 10 s (per 1 s window from 1 s on, the
    worst window reported; cost per step as a ratio to the default's), the dam break with its far-wall impact
    pressure, and (``with_sg07``) the bridge force of the jam."""
    out = []
    names = VARIANTS[:2] if smoke else VARIANTS
    base_ms = None
    for label, ov in names:
        hs = guarded(lambda o: still_tank_point(o, t_end=2.0 if smoke else 10.0), ov, "still_tank",
                     ("mean_error", "rms_fluctuation", "rms_speed_max", "ms_per_step"))
        if base_ms is None:
            base_ms = hs["ms_per_step"]
        hs["cost_ratio"] = hs["ms_per_step"] / base_ms if math.isfinite(hs["ms_per_step"]) else math.inf
        db = None
        if not smoke and label in IMPACT_VARIANTS:
            db = guarded(dambreak_impact_point, ov, "dambreak_impact",
                         ("err_ko_mps", "err_experiment", "impact_peak", "impact_noise"))
        sg = None
        if with_sg07 and label in SG07_VARIANTS:
            sg = guarded(sg07_force_point, ov, "sg07_force",
                         ("force_x_mean", "force_y_mean", "force_x_noise", "force_y_noise"))
        row = {"label": label, "overrides": ov, "hydrostatic": hs, "dambreak": db, "sg07": sg}
        out.append(row)
        line = (f"  {label:30s} still tank speed {1e3 * hs['rms_speed_max']:6.1f} mm/s p mean "
                f"{100 * hs['mean_error']:5.2f} % rms {100 * hs['rms_fluctuation']:5.2f} % cost "
                f"{hs['cost_ratio']:.2f} ({hs['wall_s']:.1f} s) {hs['status']}")
        if db:
            line += (f" | dam break front {100 * db['err_ko_mps']:5.2f} % impact peak {db['impact_peak']:.2f} "
                     f"noise {db['impact_noise']:.3f} rho g H ({db['wall_s']:.1f} s) {db['status']}")
        if sg:
            line += (f" | jam F_x {sg['force_x_mean']:.0f} N/m noise {sg['force_x_noise']:.0f} ({sg['wall_s']:.0f} s)"
                     f" {sg['status']}")
        print(line, flush=True)
    return out


def plot_variants(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 2, figsize=(11, 4.2))
    for r in rows:
        hs = r["hydrostatic"]
        if not math.isfinite(hs["rms_fluctuation"]):
            continue
        axs[0].loglog(hs["wall_s"], max(hs["rms_fluctuation"], 1e-4), "o")
        axs[0].annotate(r["label"], (hs["wall_s"], max(hs["rms_fluctuation"], 1e-4)), fontsize=6)
        if r["dambreak"] and "probe_t" in r["dambreak"]:
            axs[1].plot(r["dambreak"]["probe_t"], r["dambreak"]["probe_p"], lw=0.8, label=r["label"])
    axs[0].set_xlabel("wall time (s, compile excluded)")
    axs[0].set_ylabel("still-tank bottom-pressure RMS error, worst 1 s window")
    axs[0].set_title("pressure schemes and stabilisers: still tank 1-10 s", fontsize=9)
    axs[1].set_xlabel("time (s)")
    axs[1].set_ylabel("far-wall pressure below L/4 / (rho g H)")
    axs[1].set_title("dam break (20 x 40): impact pressure on the far wall", fontsize=9)
    axs[1].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
