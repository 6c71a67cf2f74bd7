"""The fragility scene's stream without a log at several spacings, read at one time (issue 39, item 2): per run
file, the reach-mean depth upstream of the deck (events.backwater_reach, as ``peak_backwater``), the jump's front
and the pool behind it (:mod:`choke_front`), and the peak pier force over the records up to that time, as the
events read it and without the pressure's single-record spikes (:mod:`pier_force_spikes`).

    python benchmarks/choke_resolution.py 3.0 out/choke_l0_0.125.nc out/choke_l0_0.1.nc out/choke_l0_0.0833.nc
"""

from __future__ import annotations

import sys

import netCDF4
import numpy as np
from choke_front import front_and_pool  # benchmarks/, the script's own folder
from fragility_log_effect import series
from pier_force_spikes import peaks

from mpsflood.config.checks import pier_contraction


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    at = float(argv[0])
    for path in argv[1:]:
        t, h, _, cfg = series(path)
        k = int(np.argmin(np.abs(t - at)))
        with netCDF4.Dataset(path) as ds:
            xs = np.asarray(ds["x_station"][:], float)
            depth = np.asarray(ds["depth"][k], float)
            steps = int(ds["steps"][k])
            wall = float(getattr(ds, "run_wall_s", np.nan))
            n = ds.dimensions["particle"].size
        mid = 0.5 * (cfg.scene.channel.depth + pier_contraction(cfg)[2]["pool"])
        front, pool = front_and_pool(xs, depth, cfg.scene.bridge.x, mid)
        raw, clean, _ = peaks(path, cfg.events.average_window, t[k])
        print(f"l0 {cfg.particles.l0:.4g} m at {t[k]:.1f} s: reach-mean depth {h[k]:.3f} m; front x {front:.2f} m, "
              f"pool {pool:.3f} m; peak pier force {raw / 1e3:.2f} kN, without single-record spikes "
              f"{clean / 1e3:.2f} kN; particles {n}, steps {steps}, wall {wall:.0f} s")


if __name__ == "__main__":
    main()
