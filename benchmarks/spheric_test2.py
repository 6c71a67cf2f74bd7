"""SPHERIC test 2 (Kleefsman et al. 2005): mpsflood's probe errors against the experiment, and its speed.

    .venv/bin/python benchmarks/spheric_test2.py score RUN.nc [--records] [--json OUT.json]
        the errors of a run of configs/spheric_test2.toml (mpsflood.validation.spheric_test2_scores): H2 and H4
        mean absolute errors over 0-6 s, P1's first time above 1 kPa, P1 and P3 peaks and 1-6 s means, each beside
        the experiment's. --records also recomputes the heights from the particle records (every
        time.output_interval) with each gauge method ('column', 'top': PySPH's measure in the issue, the top of the
        fluid within 1.5 dx of the line; 'volume'; 'fraction': where the water fraction along the line falls
        below one half).
    NUMBA_NUM_THREADS=N .venv/bin/python benchmarks/spheric_test2.py speed [--end 1.0] [--set KEY=VALUE ...]
        wall seconds per simulated second over the first END s (no output file; probes sampled every step; the
        first step, which compiles, left out), with the phase table and the PPE's iterations.

The peer side by side (PySPH's dam_break_3d, then mpsflood): benchmarks/pysph_3d_side_by_side.sh.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def gauges_from_records(path, l0=None) -> dict:
    """H2 and H4 from the particle records of a run file, by each gauge method: {method: {"time", "H2", "H4"}}."""
    import netCDF4

    from mpsflood import config
    from mpsflood.kernels import probes as kp

    with netCDF4.Dataset(path) as ds:
        cfg = config.from_embedded(ds.config_toml)
        l0 = cfg.particles.l0
        pbs = {pb.name: pb for pb in cfg.output.probes if pb.type == "gauge"}
        t = np.asarray(ds["time"][:], float)
        methods = ("column", "top", "volume", "fraction")
        out = {m: {"time": t, "H2": np.zeros(len(t)), "H4": np.zeros(len(t))} for m in methods}
        one = np.zeros(1)
        for k in range(len(t)):
            pos = np.column_stack([np.asarray(ds[a][k], float) for a in "xyz"])
            kind = np.asarray(ds["kind"][k], np.int8)
            for name in ("H2", "H4"):
                pb = pbs[name]
                g = np.array([[pb.x, pb.z]])
                for code, m in enumerate(methods[:3]):
                    kp.gauge_height(pos, kind, g, (pb.radius or 1.5) * l0, 0.0, l0, code,
                                      (pb.gap or 2.0) * l0, one)
                    out[m][name][k] = one[0]
                kp.gauge_fraction(pos, kind, g, 2.0 * l0, 0.0, l0, 0.5, one)
                out["fraction"][name][k] = one[0]
    return out


def score(args) -> dict:
    from mpsflood import validation as V
    from mpsflood.output.probes import read_probes

    res = V.spheric_test2_scores(read_probes(args.run))
    print(f"{args.run}: probe series to t = {res['t_end']:.3g} s")
    for h in ("H2", "H4"):
        print(f"  {h} mean absolute error {res[h + '_mae']:.4f} m (mean {res[h + '_mean']:.3f} m, experiment "
              f"{res[h + '_ref_mean']:.3f} m)")
    print(f"  P1 first above 1 kPa at {res['P1_first_1kPa']:.4f} s (experiment {res['P1_first_1kPa_ref']:.4f} s)")
    for pn in ("P1", "P3"):
        print(f"  {pn} peak {res[pn + '_peak'] / 1e3:.2f} kPa at {res[pn + '_peak_time']:.3f} s (experiment "
              f"{res[pn + '_peak_ref'] / 1e3:.2f} kPa at {res[pn + '_peak_time_ref']:.3f} s); 10 ms running mean's "
              f"peak {res[pn + '_peak_filtered'] / 1e3:.2f} kPa (experiment "
              f"{res[pn + '_peak_filtered_ref'] / 1e3:.2f}); mean from 1 s {res[pn + '_mean_1s'] / 1e3:.2f} kPa "
              f"(experiment {res[pn + '_mean_1s_ref'] / 1e3:.2f})")
    if args.records:
        rec = gauges_from_records(args.run)
        res["records"] = {}
        for m, d in rec.items():
            s = V.spheric_test2_scores(d)
            res["records"][m] = {h: s[h + "_mae"] for h in ("H2", "H4")}
            print(f"  from the records (every {np.median(np.diff(d['time'])):.3g} s), gauge method {m!r}: "
                  f"H2 MAE {s['H2_mae']:.4f} m, H4 MAE {s['H4_mae']:.4f} m")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))
    return res


def speed(args) -> dict:
    import numba

    from mpsflood import config
    from mpsflood.simulation import Simulation

    cfg = config.load(ROOT / "configs" / "spheric_test2.toml",
                      [f"time.end={args.end}", "output.particles=false", *args.set])
    import time

    sim = Simulation(cfg)
    c0 = time.process_time()
    s = sim.run(None)
    cpu = time.process_time() - c0  # all threads' CPU time, compile included: a figure less sensitive to load
    m = sim.model
    w = s.wall - s.compile_wall
    per = w / s.t  # the first step (compile) left out of the wall time; its ~1 ms of flow kept in t (0.1 %)
    nf = int(np.count_nonzero(m.kind == 0))
    res = {"threads": numba.get_num_threads(), "l0": cfg.particles.l0, "particles": m.n, "fluid": nf,
           "steps": s.steps, "t": s.t, "wall_s": s.wall, "first_step_s": s.compile_wall,
           "wall_s_per_sim_s": per, "ms_per_step": 1e3 * w / max(s.steps - 1, 1),
           "particle_steps_per_s": s.rate, "ppe_iterations_per_solve": m.solver.iterations / max(m.solver.solves, 1),
           "amg_setups": m.solver.setups, "phases": s.phases, "cpu_s": cpu, "cpu_s_per_sim_s": cpu / s.t}
    print(f"SPHERIC test 2, l0 = {cfg.particles.l0:g} m, {m.n} particles ({nf} fluid), {numba.get_num_threads()} "
          f"thread(s): {s.steps} steps to t = {s.t:.3g} s in {s.wall:.1f} s (first step {s.compile_wall:.1f} s): "
          f"{per:.1f} wall s per simulated s, {res['ms_per_step']:.1f} ms a step, {s.rate / 1e6:.3f} M "
          f"particle-steps/s; PPE {res['ppe_iterations_per_solve']:.1f} iterations a solve, {m.solver.setups} AMG "
          f"setups; CPU {cpu:.1f} s (all threads, first step included)")
    tot = sum(s.phases.values())
    for k, v in sorted(s.phases.items(), key=lambda kv: -kv[1]):
        print(f"  {k:15s} {v:7.2f} s {100 * v / tot:5.1f} %")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("score")
    a.add_argument("run")
    a.add_argument("--records", action="store_true")
    a.add_argument("--json")
    b = sub.add_parser("speed")
    b.add_argument("--end", type=float, default=1.0)
    b.add_argument("--set", action="append", default=[])
    b.add_argument("--json")
    args = ap.parse_args(argv)
    return score(args) if args.cmd == "score" else speed(args)


if __name__ == "__main__":
    main(sys.argv[1:])
