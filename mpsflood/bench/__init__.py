"""``mpsflood bench``: throughput by phase, work-precision, and the stability map.

Results go to ``outdir`` as JSON (machine, versions, config hash per point) and CSV, with PNG plots. Wall
times exclude compilation: the first step of each run (which compiles or loads the numba cache) is timed apart.
Thread counts are set per subprocess (numba reads NUMBA_NUM_THREADS at start-up).
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .. import __version__
from .common import ROOT_CONFIGS, dambreak_impact_point, dambreak_point, guarded, load_config, noise, timed_run


def _machine():
    import numba
    import pyamg
    import scipy

    return {"python": platform.python_version(), "machine": platform.machine(), "cpus": os.cpu_count(),
            "processor": platform.processor(), "numpy": np.__version__, "numba": numba.__version__,
            "scipy": scipy.__version__, "pyamg": pyamg.__version__, "mpsflood": __version__,
            "date": time.strftime("%Y-%m-%d %H:%M:%S")}


# --- one throughput measurement (runs in a subprocess with a fixed thread count) ------------------------------
def throughput_point(name: str, overrides: list[str], steps: int) -> dict:
    from ..physics.step import Model
    from ..scene import build
    from ..simulation import configure_threads

    configure_threads()
    cfg, h = load_config(name, overrides)
    t0 = time.perf_counter()
    m = Model(cfg, build(cfg))
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    m.step(m.stable_dt())
    t_first = time.perf_counter() - t0
    for _ in range(3):  # warm-up: AMG and caches
        m.step(m.stable_dt())
    m.timers.total.clear()
    npart = int(np.count_nonzero(m.active()))
    t0 = time.perf_counter()
    its = []
    for _ in range(steps):
        m.step(m.stable_dt())
        its.append(m.last_iters)
    wall = time.perf_counter() - t0
    phases = {k: 1e3 * v / steps for k, v in m.timers.total.items()}
    spmv_ms = _spmv_ms(m.last_matrix)
    it_ms = phases.get("solve", 0.0) / max(float(np.mean(its)), 1e-9)
    h_ = m.solver.hierarchy
    return {"case": name, "overrides": overrides, "config_hash": h, "particles": npart,
            "ppe_unknowns": m.ppe_unknowns, "ppe_iterations_mean": float(np.mean(its)),
            "ppe_nnz": int(m.last_matrix.nnz), "spmv_ms": spmv_ms, "cg_iteration_ms": it_ms,
            "cg_iteration_spmv": it_ms / spmv_ms if spmv_ms > 0 else float("nan"),
            "amg_levels": h_.levels if h_ is not None else 0,
            "amg_complexity": h_.complexity if h_ is not None else float("nan"),
            "threads": int(os.environ.get("NUMBA_NUM_THREADS", os.cpu_count() or 1)),
            "scene_build_s": t_build, "first_step_s": t_first, "step_ms": 1e3 * wall / steps,
            "particle_steps_per_s": npart * steps / wall, "phase_ms": phases}


def _spmv_ms(A, repeat=50) -> float:
    """Wall time of one product with the PPE matrix (the compiled kernel the CG uses), ms."""
    from ..kernels import linalg as la

    ip, ii = A.indptr.view(np.uint32), A.indices.view(np.uint32)
    x = np.ones(A.shape[0])
    y = np.empty_like(x)
    la.spmv(ip, ii, A.data, x, y)
    t0 = time.perf_counter()
    for _ in range(repeat):
        la.spmv(ip, ii, A.data, x, y)
    return 1e3 * (time.perf_counter() - t0) / repeat


def _sub_throughput(name, overrides, steps, threads):
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads), OPENBLAS_NUM_THREADS="1")
    code = ("import json,sys; from mpsflood.bench import throughput_point as f; "
            f"print(json.dumps(f({name!r}, {overrides!r}, {steps})))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=3600)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-2000:])
    return json.loads(r.stdout.strip().splitlines()[-1])


def dambreak_l0(n_particles: int) -> float:
    """l0 of the Koshizuka & Oka dam break with about ``n_particles`` in all: 2 a^2 fluid particles and about 50 a
    wall and dummy particles, a = L / l0 (L = 0.146 m; within 1 % from 5 k to 160 k)."""
    a = (-50.0 + math.sqrt(2500.0 + 8.0 * n_particles)) / 4.0
    return 0.146 / a


def run_throughput(sizes, threads, steps, repeats=1):
    """Each (size, thread count) point ``repeats`` times in fresh processes, the rounds one after the other (so a
    slow stretch of a shared machine hits one round, not all repeats of a point), and the fastest kept: the runs
    are deterministic, the same steps with the same work, so the fastest is the one least disturbed
    (``step_ms_runs`` lists them all)."""
    best: dict = {}
    runs: dict = {}
    for rep in range(repeats):
        for n in sizes:
            for th in threads:
                ov = [f"particles.l0={dambreak_l0(n):.6g}"]
                r = _sub_throughput("dambreak.toml", ov, steps, th)
                r["target_particles"] = n
                runs.setdefault((n, th), []).append(r["step_ms"])
                if (n, th) not in best or r["step_ms"] < best[(n, th)]["step_ms"]:
                    best[(n, th)] = r
                print(f"  throughput N={r['particles']:7d} threads={th}: {r['step_ms']:8.2f} ms/step "
                      f"{r['particle_steps_per_s'] / 1e6:6.3f} M particle-steps/s (first step "
                      f"{r['first_step_s']:.2f} s)" + (f"  [round {rep + 1} of {repeats}]" if repeats > 1 else ""))
    return [dict(best[(n, th)], step_ms_runs=runs[(n, th)]) for n in sizes for th in threads]


def growth_exponents(rows):
    """Fit time ~ N^k per phase (log-log least squares), per thread count; ``step_per_nnz``: the step against the
    PPE's non-zeros instead of the particle count (the work: in this scene the fluid's share, and with it the
    pairs per particle, grows with N, as the walls' three layers are a shrinking part of a finer lattice)."""
    out = {}
    for th in sorted({r["threads"] for r in rows}):
        rs = [r for r in rows if r["threads"] == th]
        if len(rs) < 2:
            continue
        n = np.log([r["particles"] for r in rs])
        ex = {}
        for ph in rs[0]["phase_ms"]:
            t = np.array([r["phase_ms"].get(ph, 0.0) for r in rs])
            if np.all(t > 0):
                ex[ph] = float(np.polyfit(n, np.log(t), 1)[0])
        ex["step"] = float(np.polyfit(n, np.log([r["step_ms"] for r in rs]), 1)[0])
        ex["step_per_nnz"] = float(np.polyfit(np.log([r["ppe_nnz"] for r in rs]),
                                              np.log([r["step_ms"] for r in rs]), 1)[0])
        out[str(th)] = ex
    return out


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


# --- stability map ------------------------------------------------------------------------------------------
def stability_case(label, name, overrides, perturb=0.0, replace=()):
    from ..simulation import Simulation, SimulationError

    cfg, h = load_config(name, overrides, replace)
    sim = Simulation(cfg)
    if perturb > 0:  # hard start: overlapping particles at t = 0
        from .. import kinds as K

        rng = np.random.default_rng(0)
        fl = sim.model.kind == K.FLUID
        sim.model.pos[fl] += rng.uniform(-perturb, perturb, size=(int(fl.sum()), 2)) * sim.model.l0
    t0 = time.perf_counter()
    try:
        summ = sim.run(None)
        status, detail = "stable", f"t = {summ.t:.3g} s, {summ.steps} steps"
    except SimulationError as e:
        status, detail = f"failed ({e.check})", str(e)
    return {"label": label, "case": name, "overrides": overrides, "config_hash": h, "status": status,
            "detail": detail, "wall_s": time.perf_counter() - t0, "max_speed": sim.model.max_speed()}


def stability_cases(smoke: bool, full: bool):
    db = ["particles.l0=0.0073", "time.end=0.2", "time.dt_max=0.002"]
    cases = [("dam break, CFL 0.5", "dambreak.toml", db + ["time.cfl=0.5"], 0.0, ()),
             ("overlapping start (+-0.45 l0)", "dambreak.toml", db + ["time.end=0.1"], 0.45, ())]
    if smoke:
        return cases
    cases += [(f"dam break, CFL {c}", "dambreak.toml", db + [f"time.cfl={c}"], 0.0, ()) for c in (0.1, 0.3, 0.4)]
    # a column five times taller than wide collapsing onto the far wall
    cases += [("tall column (1.0 m) onto the far wall", "dambreak.toml",
               ["particles.l0=0.0073", "scene.tank.height=1.2", "scene.tank.fluid_height=1.0", "time.end=0.4",
                "time.dt_max=0.002"], 0.0, ())]
    arch = ["time.end=1.5"]
    for sg in (0.3, 0.5, 0.95):
        cases.append((f"timber sg {sg}", "archimedes.toml", arch, 0.0,
                      [("specific_gravity = 0.7", f"specific_gravity = {sg}")]))
    cases.append(("timber touching the side wall", "archimedes.toml", arch, 0.0, [("x = 3.0", "x = 1.05")]))
    ch = ["time.end=1.0", "scene.channel.length=30", "scene.bridge.x=20", "scene.inflow.block_length=10"]
    for f in (1.0, 1.5, 2.0):
        cases.append((f"channel inflow {f:g}x", "channel.toml", ch + [f"scene.channel.velocity={3.6 * f:g}"],
                      0.0, ()))
    if full:
        cases += [(f"channel l0 {l0}", "channel.toml", ch + [f"particles.l0={l0}"], 0.0, ()) for l0 in (0.05, 0.2)]
    return cases


# --- what a scene pays for ----------------------------------------------------------------------------------
def scene_costs(t_end: float = 0.5) -> list[dict]:
    """Per-phase time of short runs of scenes with and without each optional part, and of sg07 with the far
    part of the soluble-wall block kept in the neighbour search (the saving that switching it off buys)."""
    from ..simulation import Simulation

    rows = []
    cases = [("dam break (no timbers, inflow, outflow)", "dambreak.toml", ["time.end=0.1"], False),
             ("channel (inflow, outflow, bed resistance)", "channel.toml", [f"time.end={t_end}"], False),
             ("sg07 (+ 4 timbers)", "sg07.toml", [f"time.end={t_end}"], False),
             ("sg07, whole soluble-wall block searched", "sg07.toml", [f"time.end={t_end}"], True)]
    for label, name, ov, all_active in cases:
        cfg, h = load_config(name, ov)
        sim = Simulation(cfg)
        if all_active and sim.model.inflow is not None:
            sim.model.inflow.reach = 1e9  # every block particle stays in the neighbour search
        summ = sim.run(None)
        rows.append({"label": label, "case": name, "overrides": ov, "config_hash": h, "steps": summ.steps,
                     "wall_s": summ.wall - summ.compile_wall,
                     "ms_per_step": {k: 1e3 * v / max(summ.steps, 1) for k, v in summ.phases.items()}})
        print(f"  {label:44s} {1e3 * (summ.wall - summ.compile_wall) / max(summ.steps, 1):6.1f} ms/step  "
              + " ".join(f"{k}={1e3 * v / max(summ.steps, 1):.1f}" for k, v in sorted(summ.phases.items())))
    return rows


# --- the suite ----------------------------------------------------------------------------------------------
SECTIONS = ("throughput", "work_precision", "variants", "scene_costs", "stability", "output", "timestep",
            "sound_speed", "paper_cases", "throughput3d")
# run with --full, --smoke or --only only (the ensembles take minutes)
ON_REQUEST = ("timestep", "sound_speed", "paper_cases", "throughput3d")
# run with --only only: the paper's cases as ensembles per pressure setting take about 40 minutes on 2 cores
ONLY = ("paper_cases",)
# run with --full or --only, not in --smoke (the CI slice): the 3-D sizes take minutes
NOT_SMOKE = ("throughput3d",)
# the sections that are modules of their own (mpsflood/bench/<name>.py), run after the others in this order
ENSEMBLE_SECTIONS = ("timestep", "sound_speed", "paper_cases", "throughput3d")


def check_sections(names) -> list[str]:
    """The named bench sections, or ValueError naming the unknown ones and the allowed ones."""
    bad = [s for s in names if s not in SECTIONS]
    if bad:
        raise ValueError(f"unknown section(s) {', '.join(bad)}; allowed: {', '.join(SECTIONS)}")
    return list(names)


def run_bench(outdir, full=False, smoke=False, threads=None, only=None):
    """Run the suite (or the ``only`` sections, merged into an existing results.json in ``outdir``)."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    sections = check_sections(only) if only else [s for s in SECTIONS
                                                   if (full or smoke or s not in ON_REQUEST) and s not in ONLY
                                                   and not (smoke and s in NOT_SMOKE)]
    res = {}
    if only and (out / "results.json").exists():
        res = json.loads((out / "results.json").read_text())
    res["machine"] = _machine()
    res.setdefault("mode_by_section", {})
    mode = "smoke" if smoke else ("full" if full else "quick")
    res["mode"] = mode
    for s in sections:
        res["mode_by_section"][s] = mode
    threads = threads or [1, 2]

    def save():  # after every section, so an interrupted suite keeps what it measured
        res["total_wall_s"] = time.perf_counter() - t_start
        (out / "results.json").write_text(json.dumps(res, indent=1, default=float))
        md = summary_markdown(res)
        (out / "summary.md").write_text("\n\n".join(md.values()) + "\n")

    if "throughput" in sections:
        if smoke:
            sizes, steps, repeats = [5000], 5, 1
        elif full:
            sizes, steps, repeats = [5000, 10000, 20000, 40000, 80000, 160000], 20, 3
        else:
            sizes, steps, repeats = [10000, 20000, 40000], 15, 2
        print(f"throughput (dam break, Koshizuka & Oka 1996 geometry; the fastest of {repeats} runs a point):")
        res["throughput"] = run_throughput(sizes, threads, steps, repeats)
        res["growth_exponents"] = growth_exponents(res["throughput"])
        with (out / "throughput.csv").open("w", newline="") as f:
            w = csv.writer(f)
            phases = sorted({p for r in res["throughput"] for p in r["phase_ms"]})
            w.writerow(["particles", "threads", "step_ms", "particle_steps_per_s", "first_step_s", "ppe_iterations",
                        "ppe_nnz", "spmv_ms", "cg_iteration_ms", "cg_iteration_spmv", "amg_levels", "amg_complexity"]
                       + [f"{p}_ms" for p in phases])
            for r in res["throughput"]:
                w.writerow([r["particles"], r["threads"], f"{r['step_ms']:.3f}", f"{r['particle_steps_per_s']:.0f}",
                            f"{r['first_step_s']:.3f}", f"{r['ppe_iterations_mean']:.1f}", r["ppe_nnz"],
                            f"{r['spmv_ms']:.4f}", f"{r['cg_iteration_ms']:.3f}", f"{r['cg_iteration_spmv']:.1f}",
                            r["amg_levels"], f"{r['amg_complexity']:.2f}"]
                           + [f"{r['phase_ms'].get(p, 0.0):.3f}" for p in phases])

    save()
    if "work_precision" in sections:
        _work_precision(res, out, smoke, full)

    save()
    if "variants" in sections:
        print("pressure-scheme variants (still tank; dam break 20 x 40 with far-wall impact pressure"
              + ("; sg07 bridge force" if full else "") + "):")
        res["variants"] = variant_points(smoke=smoke, with_sg07=full)
        try:
            plot_variants(res["variants"], out / "variants.png")
        except ImportError:  # pragma: no cover
            pass

    save()
    if "scene_costs" in sections and not smoke:
        print("what each scene pays for (ms per step by phase):")
        res["scene_costs"] = scene_costs()

    save()
    if "stability" in sections:
        print("stability map:")
        res["stability"] = []
        for label, name, ov, pert, rep in stability_cases(smoke, full):
            r = stability_case(label, name, ov, pert, rep)
            res["stability"].append(r)
            print(f"  {label:34s} {r['status']:14s} {r['detail'][:70]}")
    save()
    if "output" in sections:
        from .output import markdown, output_costs

        print("output: file size and write time per output.compress setting (sg07 records):")
        res["output"] = output_costs(ROOT_CONFIGS / "sg07.toml", 0.5 if smoke else 6.2)
        for r in res["output"]:
            print(f"  {r['setting']:8s} {r['size_mb']:7.1f} MB  {r['write_ms_per_record']:6.1f} ms/record")
        save()
        (out / "output.md").write_text(markdown(res["output"]) + "\n")
    from . import paper_cases, sound_speed, timestep

    modules = {"timestep": timestep, "sound_speed": sound_speed, "paper_cases": paper_cases}
    for name in ENSEMBLE_SECTIONS:  # each module: TITLE, section(smoke) -> rows, markdown(rows)
        if name in sections:
            mod = modules[name]
            print(mod.TITLE)
            res[name] = mod.section(smoke)
            save()
            (out / f"{name}.md").write_text(mod.markdown(res[name]) + "\n")
    print(f"results in {out} ({res['total_wall_s']:.0f} s)")
    return res


RADII_KO = ["kernel.re_n=2.1", "kernel.re_grad=2.1", "kernel.re_lap=4.0"]  # Koshizuka & Oka (1996)
RADII_4 = ["kernel.re_n=4.0", "kernel.re_grad=4.0", "kernel.re_lap=4.0"]


def _work_precision(res, out, smoke, full):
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


def summary_markdown(res) -> dict:
    """Markdown table rows of a results dict (used for the README's Performance section)."""
    cols = ["solve", "assembly", "neighbours", "correction", "amg_setup", "explicit", "number_density"]
    rows = []
    for r in res.get("throughput", []):
        ph = r["phase_ms"]
        head = f"| {r['particles']} | {r['threads']} | {r['step_ms']:.1f} | {r['particle_steps_per_s'] / 1e6:.3f} | "
        solver = (f" | {r.get('ppe_iterations_mean', float('nan')):.1f} | {r.get('spmv_ms', float('nan')):.3f} | "
                  f"{r.get('cg_iteration_spmv', float('nan')):.1f}")
        rows.append(head + " | ".join(f"{ph.get(c, 0.0):.1f}" for c in cols) + solver + " |")
    g = res.get("growth_exponents", {}).get("1", {})
    growth = ", ".join(f"{k} {v:.2f}" for k, v in g.items())
    wp = []
    for r in res.get("dambreak", []):
        wp.append(f"| dam break | {' '.join(r['overrides']) or 'default'} | {r['wall_s']:.1f} | "
                  f"{100 * r['err_ko_mps']:.2f} % vs K&O MPS, {100 * r['err_experiment']:.1f} % vs experiment |")
    for r in res.get("channel", []) + res.get("sg07", []):
        wp.append(f"| {r['case']} | {' '.join(r['overrides']) or 'default'} | {r['wall_s']:.1f} | "
                  f"RMS depth difference {100 * r['depth_rms_diff']:.2f} cm from the tight run |")
    for r in res.get("hydrostatic", []):
        wp.append(f"| hydrostatic | {' '.join(r['overrides']) or 'default'} | {r['wall_s']:.1f} | "
                  f"mean {100 * r['mean_error']:.2f} %, RMS {100 * r['rms_fluctuation']:.2f} % |")
    var = []
    for r in res.get("variants", []):
        hs, db, sg = r["hydrostatic"], r.get("dambreak"), r.get("sg07")
        cells = [r["label"], f"{1e3 * hs.get('rms_speed_max', math.nan):.1f}", f"{100 * hs['mean_error']:.2f} %",
                 f"{100 * hs['rms_fluctuation']:.2f} %", f"{hs.get('cost_ratio', math.nan):.2f}"]
        cells += ([f"{100 * db['err_ko_mps']:.2f} %", f"{db['impact_peak']:.2f}", f"{db['impact_noise']:.3f}",
                   f"{db['wall_s']:.1f}"] if db else ["", "", "", ""])
        cells += ([f"{sg['force_x_mean']:.0f}", f"{sg['force_x_noise']:.0f}", f"{sg['wall_s']:.0f}"] if sg
                  else ["", "", ""])
        var.append("| " + " | ".join(cells) + " |")
    return {"BENCH_ROWS": "\n".join(rows), "GROWTH": growth, "WP_ROWS": "\n".join(wp),
            "VARIANT_ROWS": "\n".join(var)}
