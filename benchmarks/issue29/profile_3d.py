"""The phases of a 3-D run's step, resumed from the newest checkpoint of its file (ms per step, %), with the
particles active, the PPE's unknowns and CG iterations:

    NUMBA_NUM_THREADS=2 python benchmarks/issue29/profile_3d.py configs/sg07_3d.toml out/sg07_3d.nc [STEPS]

The first step after the restore (which compiles on a cold cache) is not counted.
"""

from __future__ import annotations

import sys

import netCDF4


def report(m, r: dict, steps: int, extra: str = "") -> str:
    """The phases of ``timed_steps``' result ``r`` over ``steps`` steps of model ``m``, as this script prints them
    (``extra``: more of the first line)."""
    lines = [f"t = {m.t:.3f} s: {r['step_ms']:.1f} ms a step over {steps} steps, {extra}{m.n_active} particles "
             f"active, {m.ppe_unknowns} PPE unknowns, {r['ppe_iterations_mean']:.1f} CG iterations a solve"]
    tot = sum(r["phase_ms"].values())
    for k, v in sorted(r["phase_ms"].items(), key=lambda kv: -kv[1]):
        lines.append(f"  {k:15s} {v:7.1f} ms  {100 * v / tot:5.1f} %")
    return "\n".join(lines)


def main(argv=None) -> None:
    from mpsflood import config
    from mpsflood.bench.throughput import timed_steps
    from mpsflood.output.netcdf import read_checkpoint
    from mpsflood.simulation import Simulation

    argv = sys.argv[1:] if argv is None else argv
    cfg = config.load(argv[0])
    steps = int(argv[2]) if len(argv) > 2 else 30
    sim = Simulation(cfg)
    with netCDF4.Dataset(argv[1]) as ds:
        ck = read_checkpoint(ds)
    if ck is None:
        raise SystemExit(f"{argv[1]}: no checkpoint")
    sim.restore(ck)
    m = sim.model
    r = timed_steps(m, steps, warmup=0)
    print(report(m, r, steps))


if __name__ == "__main__":
    main()
