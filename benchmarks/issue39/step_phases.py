"""The phases of a run's first steps (ms a step, %), the neighbour lists built, the particles active, the PPE's
unknowns and CG iterations: any config from its start, with ``--set``-style overrides.

    NUMBA_NUM_THREADS=2 python benchmarks/issue39/step_phases.py configs/pier_jam_3d.toml 60 [KEY=VALUE ...]

3 steps of warm-up (compilation on a cold cache) are not counted. To time an older tree beside this one on the same
machine: ``git archive OLD mpsflood | tar -x -C /tmp/old`` and run the same with ``PYTHONPATH=/tmp/old
NUMBA_CACHE_DIR=/tmp/nc_old``.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "issue29"))
from profile_3d import report  # noqa: E402  (benchmarks/issue29: the same phase table, from a checkpoint)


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
    print(f"{argv[0]} {' '.join(argv[2:])}: " + report(m, r, steps, f"{m.nlist.builds - b0} lists built, "))


if __name__ == "__main__":
    main()
