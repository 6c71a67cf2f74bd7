"""3-D throughput (``mpsflood bench --only throughput3d``; also with --full and --smoke): particle-steps per second
of the 3-D step by size and thread count, on SPHERIC test 2 (configs/spheric_test2.toml) at spacings that give
about 20 k, 36 k (the default l0 = 0.04 m) and 100 k particles, with the phase table and the PPE's iterations.

Each point runs the dam break from rest for a number of steps after the first (which compiles), in a process of
its own for each thread count (numba's thread count is fixed per process), and reports the fluid and the wall
particles apart (in 3-D the walls and dummies outnumber the water).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

TITLE = "3-D throughput (SPHERIC test 2 dam break from rest; ms per step by phase):"
ROOT_CONFIGS = Path(__file__).resolve().parents[2] / "configs"
SPACINGS = (0.05, 0.04, 0.025)  # about 21 k, 36 k, 108 k particles


def point(l0: float, steps: int) -> dict:
    """One size in this process: the mean of ``steps`` steps after the first."""
    import numba
    import numpy as np

    from .. import config
    from ..simulation import Simulation

    cfg = config.load(ROOT_CONFIGS / "spheric_test2.toml", [f"particles.l0={l0}", "output.particles=false"])
    sim = Simulation(cfg)
    m = sim.model
    r = timed_steps(sim, steps)
    nf = int(np.count_nonzero(m.kind == 0))
    return {"l0": l0, "particles": m.n, "fluid": nf, "threads": numba.get_num_threads(), "steps": steps,
            "first_step_s": r["first_step_s"], "step_ms": r["step_ms"],
            "particle_steps_per_s": m.n_active * steps / r["wall_s"], "fluid_steps_per_s": nf * steps / r["wall_s"],
            "ppe_unknowns": m.ppe_unknowns, "ppe_iterations_mean": r["ppe_iterations_mean"],
            "phase_ms": r["phase_ms"]}


def timed_steps(sim, steps: int) -> dict:
    """Advance ``sim`` one step (which compiles on a cold cache), then ``steps`` more timed, with the run's checks
    and probes: the first step's s, the wall s and ms a step of the rest, their PPE iterations a solve and the
    ms a step of each phase."""
    import time

    m = sim.model
    t0 = time.perf_counter()
    m.step(m.stable_dt())
    first = time.perf_counter() - t0
    m.timers.total.clear()
    it0, s0 = m.solver.iterations, m.solver.solves
    t0 = time.perf_counter()
    for _ in range(steps):
        m.step(m.stable_dt())
        sim.check(0.001)
        if sim.probes is not None:
            sim.probes.maybe_sample()
    wall = time.perf_counter() - t0
    return {"first_step_s": first, "wall_s": wall, "step_ms": 1e3 * wall / steps,
            "ppe_iterations_mean": (m.solver.iterations - it0) / max(m.solver.solves - s0, 1),
            "phase_ms": {k: 1e3 * v / steps for k, v in m.timers.total.items()}}


def section(smoke: bool = False, threads=(1, 2)) -> list[dict]:
    spacings, steps = ((0.05,), 3) if smoke else (SPACINGS, 15)
    rows = []
    for th in threads:
        for l0 in spacings:
            code = ("import json, sys; from mpsflood.bench.throughput3d import point; "
                    f"print('RESULT', json.dumps(point({l0}, {steps})))")
            env = {**__import__("os").environ, "NUMBA_NUM_THREADS": str(th)}
            p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
            line = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
            if p.returncode or not line:
                rows.append({"l0": l0, "threads": th, "status": "failed", "detail": p.stderr[-300:]})
                print(f"  l0 = {l0:g} m, {th} thread(s): failed")
                continue
            r = json.loads(line[0][7:])
            r["status"] = "ok"
            rows.append(r)
            print(f"  l0 = {l0:g} m, {r['particles']:7d} particles ({r['fluid']} fluid), {th} thread(s): "
                  f"{r['step_ms']:7.1f} ms/step, {r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s "
                  f"({r['fluid_steps_per_s'] / 1e6:.3f} M fluid), PPE {r['ppe_iterations_mean']:.1f} iterations; "
                  + " ".join(f"{k}={v:.1f}" for k, v in sorted(r["phase_ms"].items())))
    return rows


def markdown(rows: list[dict]) -> str:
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
