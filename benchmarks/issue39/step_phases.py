"""The phases of a run's first steps (ms a step, %), the neighbour lists built, the particles active, the PPE's
unknowns and CG iterations: any config from its start, with ``--set``-style overrides.

    NUMBA_NUM_THREADS=2 python benchmarks/issue39/step_phases.py configs/pier_jam_3d.toml 60 [KEY=VALUE ...]

3 steps of warm-up (compilation on a cold cache) are not counted. To time an older tree beside this one on the same
machine: ``git archive OLD mpsflood | tar -x -C /tmp/old`` and run the same with ``PYTHONPATH=/tmp/old
NUMBA_CACHE_DIR=/tmp/nc_old``.
"""

from __future__ import annotations

import sys


def main(argv=None) -> None:
    from mpsflood import config
    from mpsflood.bench.throughput import timed_steps
    from mpsflood.simulation import Simulation

    argv = sys.argv[1:] if argv is None else argv
    if len(argv) < 2:
        raise SystemExit(__doc__)
    cfg = config.load(argv[0], overrides=argv[2:])
    steps = int(argv[1])
    m = Simulation(cfg).model
    timed_steps(m, 3, warmup=0)
    b0 = m.nlist.builds
    r = timed_steps(m, steps, warmup=0)
    print(f"{argv[0]} {' '.join(argv[2:])}: t = {m.t:.3f} s: {r['step_ms']:.1f} ms a step over {steps} steps, "
          f"{m.nlist.builds - b0} lists built, {m.n_active} particles active, {m.ppe_unknowns} PPE unknowns, "
          f"{r['ppe_iterations_mean']:.1f} CG iterations a solve")
    tot = sum(r["phase_ms"].values())
    for k, v in sorted(r["phase_ms"].items(), key=lambda kv: -kv[1]):
        print(f"  {k:15s} {v:7.1f} ms  {100 * v / tot:5.1f} %")


if __name__ == "__main__":
    main()
