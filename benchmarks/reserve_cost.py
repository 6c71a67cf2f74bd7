"""Cost per record of the room reserved on disk before each write (mpsflood.output.space, issue 27).

The first record of CONFIG is written 60 times through :class:`mpsflood.output.netcdf.Writer` (x jittered, so
the compressed chunks differ; a checkpoint every 10 records), once with the reserve and once with it replaced
by a no-op, three times over; prints the best of the three medians of each, and the time of ``reserve()`` alone.

    NUMBA_NUM_THREADS=1 python benchmarks/reserve_cost.py configs/sg07.toml
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def main(path: str) -> None:
    from mpsflood import config
    from mpsflood.output import netcdf, space
    from mpsflood.simulation import Simulation

    cfg = config.load(path, ["time.end=0.1"])
    sim = Simulation(cfg)
    rec = sim.record()
    rng = np.random.default_rng(0)
    real = space.reserve
    best = {}
    with tempfile.TemporaryDirectory(prefix="mpsflood-reserve-") as tmp:
        try:
            for _ in range(3):
                for label in ("reserve", "none"):
                    netcdf.reserve = real if label == "reserve" else (lambda *a, **k: None)
                    f = Path(tmp) / f"{label}.nc"
                    w = netcdf.Writer(f, cfg, sim.scene, len(sim.scene.bodies), True)
                    times = []
                    for k in range(60):
                        r = dict(rec, time=0.01 * k, x=rec["x"] + 1e-4 * rng.random(len(rec["x"])))
                        t0 = time.perf_counter()
                        w.write(r)
                        if k % 10 == 0:
                            w.checkpoint(sim.model, k)
                        times.append(time.perf_counter() - t0)
                    w.close()
                    best[label] = min(best.get(label, np.inf), float(np.median(times)))
        finally:
            netcdf.reserve = real
        t0 = time.perf_counter()
        for _ in range(200):
            real(Path(tmp) / "reserve.nc", 2 ** 20)
        alone = (time.perf_counter() - t0) / 200
    print(f"{path}: {len(rec['x'])} particles; a record's write (median, best of 3): with the reserve "
          f"{1e3 * best['reserve']:.2f} ms, without {1e3 * best['none']:.2f} ms; reserve() alone {1e6 * alone:.0f} us")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "configs/sg07.toml")
