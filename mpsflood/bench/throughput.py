"""The bench's throughput sections, one timing loop for both dimensions: particle-steps per second and the phase
table by size and thread count, each point in a fresh process (numba reads NUMBA_NUM_THREADS at start-up), the
first step (compilation or the cache) timed apart.

- ``throughput``: the Koshizuka & Oka dam break (2-D), with the growth of each phase with N;
- ``throughput3d`` (``mpsflood bench --only throughput3d``; also with --full): SPHERIC test 2
  (configs/spheric_test2.toml) at spacings giving about 21 k, 36 k (the default l0 = 0.04 m) and 108 k particles,
  the fluid and the wall particles apart (in 3-D the walls and dummies outnumber the water). Its section API
  (TITLE, section, markdown) is :data:`THROUGHPUT3D`.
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
from types import SimpleNamespace

import numpy as np

from .. import __version__
from .common import load_config


def machine():
    import numba
    import pyamg
    import scipy

    return {"python": platform.python_version(), "machine": platform.machine(), "cpus": os.cpu_count(),
            "processor": platform.processor(), "numpy": np.__version__, "numba": numba.__version__,
            "scipy": scipy.__version__, "pyamg": pyamg.__version__, "mpsflood": __version__,
            "date": time.strftime("%Y-%m-%d %H:%M:%S")}


# --- one throughput measurement (runs in a subprocess with a fixed thread count) ------------------------------
def timed_steps(m, steps: int, warmup: int = 3) -> dict:
    """Advance the model ``m`` one step (which compiles on a cold cache), ``warmup`` more (the AMG's and the
    caches'), then ``steps`` timed: the first step's s, the wall s and ms a step of the timed ones, their PPE
    iterations a solve and the ms a step of each phase."""
    t0 = time.perf_counter()
    m.step(m.stable_dt())
    first = time.perf_counter() - t0
    for _ in range(warmup):
        m.step(m.stable_dt())
    m.timers.total.clear()
    its = []
    t0 = time.perf_counter()
    for _ in range(steps):
        m.step(m.stable_dt())
        its.append(m.last_iters)
    wall = time.perf_counter() - t0
    return {"first_step_s": first, "wall_s": wall, "step_ms": 1e3 * wall / steps,
            "ppe_iterations_mean": float(np.mean(its)),
            "phase_ms": {k: 1e3 * v / steps for k, v in m.timers.total.items()}}


def throughput_point(name: str, overrides: list[str], steps: int) -> dict:
    from ..physics.step import Model
    from ..scene import build
    from ..simulation import configure_threads

    configure_threads()
    cfg, h = load_config(name, overrides)
    t0 = time.perf_counter()
    m = Model(cfg, build(cfg))
    t_build = time.perf_counter() - t0
    r = timed_steps(m, steps)
    active = m.active()
    npart = int(np.count_nonzero(active))
    nfluid = int(np.count_nonzero(active & (m.kind == 0)))
    spmv_ms = _spmv_ms(m.last_matrix)
    it_ms = r["phase_ms"].get("solve", 0.0) / max(r["ppe_iterations_mean"], 1e-9)
    h_ = m.solver.hierarchy
    return {"case": name, "overrides": overrides, "config_hash": h, "dimension": cfg.scene.dimension,
            "particles": npart, "fluid": nfluid,
            "ppe_unknowns": m.ppe_unknowns, "ppe_iterations_mean": r["ppe_iterations_mean"],
            "ppe_nnz": int(m.last_matrix.nnz), "spmv_ms": spmv_ms, "cg_iteration_ms": it_ms,
            "cg_iteration_spmv": it_ms / spmv_ms if spmv_ms > 0 else float("nan"),
            "amg_levels": h_.levels if h_ is not None else 0,
            "amg_complexity": h_.complexity if h_ is not None else float("nan"),
            "threads": int(os.environ.get("NUMBA_NUM_THREADS", os.cpu_count() or 1)),
            "scene_build_s": t_build, "first_step_s": r["first_step_s"], "step_ms": r["step_ms"],
            "particle_steps_per_s": npart * steps / r["wall_s"], "fluid_steps_per_s": nfluid * steps / r["wall_s"],
            "phase_ms": r["phase_ms"]}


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
    code = ("import json,sys; from mpsflood.bench.throughput import throughput_point as f; "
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


def write_csv(rows, path) -> None:
    """The throughput points as CSV: one row per (size, thread count), the phases in ms as columns."""
    phases = sorted({p for r in rows for p in r["phase_ms"]})
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["particles", "threads", "step_ms", "particle_steps_per_s", "first_step_s", "ppe_iterations",
                    "ppe_nnz", "spmv_ms", "cg_iteration_ms", "cg_iteration_spmv", "amg_levels", "amg_complexity"]
                   + [f"{p}_ms" for p in phases])
        for r in rows:
            w.writerow([r["particles"], r["threads"], f"{r['step_ms']:.3f}", f"{r['particle_steps_per_s']:.0f}",
                        f"{r['first_step_s']:.3f}", f"{r['ppe_iterations_mean']:.1f}", r["ppe_nnz"],
                        f"{r['spmv_ms']:.4f}", f"{r['cg_iteration_ms']:.3f}", f"{r['cg_iteration_spmv']:.1f}",
                        r["amg_levels"], f"{r['amg_complexity']:.2f}"]
                       + [f"{r['phase_ms'].get(p, 0.0):.3f}" for p in phases])


# --- the 3-D section: SPHERIC test 2 by spacing and thread count ------------------------------------------------
SPHERIC_SPACINGS = (0.05, 0.04, 0.025)  # about 21 k, 36 k, 108 k particles


def spheric_section(smoke: bool = False, threads=(1, 2)) -> list[dict]:
    """SPHERIC test 2 from rest at each spacing and thread count (each point a fresh process; a failed point is
    a row with its status and the end of its stderr, the others go on)."""
    spacings, steps = ((0.05,), 3) if smoke else (SPHERIC_SPACINGS, 15)
    rows = []
    for th in threads:
        for l0 in spacings:
            try:
                r = _sub_throughput("spheric_test2.toml", [f"particles.l0={l0}", "output.particles=false"], steps,
                                    th)
            except RuntimeError as e:
                rows.append({"l0": l0, "threads": th, "status": "failed", "detail": str(e)[-300:]})
                print(f"  l0 = {l0:g} m, {th} thread(s): failed")
                continue
            r.update(l0=l0, status="ok", steps=steps)
            rows.append(r)
            print(f"  l0 = {l0:g} m, {r['particles']:7d} particles ({r['fluid']} fluid), {th} thread(s): "
                  f"{r['step_ms']:7.1f} ms/step, {r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s "
                  f"({r['fluid_steps_per_s'] / 1e6:.3f} M fluid), PPE {r['ppe_iterations_mean']:.1f} iterations; "
                  + " ".join(f"{k}={v:.1f}" for k, v in sorted(r["phase_ms"].items())))
    return rows


def spheric_markdown(rows: list[dict]) -> str:
    ok = [r for r in rows if r.get("status") == "ok"]
    phases = sorted({p for r in ok for p in r["phase_ms"]})
    head = ("| l0 m | particles | fluid | threads | ms/step | M particle-steps/s | M fluid-steps/s | PPE its | "
            + " | ".join(phases) + " |")
    lines = ["### 3-D throughput (SPHERIC test 2 from rest)", "", head, "|" + "---|" * (8 + len(phases))]
    for r in ok:
        lines.append(f"| {r['l0']:g} | {r['particles']} | {r['fluid']} | {r['threads']} | {r['step_ms']:.1f} | "
                     f"{r['particle_steps_per_s'] / 1e6:.3f} | {r['fluid_steps_per_s'] / 1e6:.3f} | "
                     f"{r['ppe_iterations_mean']:.1f} | "
                     + " | ".join(f"{r['phase_ms'].get(p, 0.0):.1f}" for p in phases) + " |")
    return "\n".join(lines)


THROUGHPUT3D = SimpleNamespace(
    TITLE="3-D throughput (SPHERIC test 2 dam break from rest; ms per step by phase):",
    section=spheric_section, markdown=spheric_markdown)
