"""The piers' choke in the fragility scene's records against mpsflood.hydraulics.contraction's estimate (the pool's
depth, the jump's speed up the approach). The measures were fixed before the records were read:

- the front at time t: the upstream end of the run of stations, from the deck's upstream face back, whose
  width-mean depth (``depth``) exceeds the midpoint of the approach's depth and the estimated pool's;
- the pool's depth at t: the mean of those stations' depths;
- the jump's speed: the least-squares slope of the front's x over the records in [1.5, 3.0] s (upstream positive).

    python benchmarks/choke_front.py out/frag3d [CONFIG]               # an ensemble's folder of members
    python benchmarks/choke_front.py out/choke_baseline_3d.nc [CONFIG]  # one run: also the front and pool each second

Prints the median (min-max) over the members of the pool at the last record and of the speed, beside the
estimate. CONFIG (default: the run's own config for one run, configs/fragility_piers_3d.toml for a folder) gives
the stream, the piers and the deck.
"""

from __future__ import annotations

import glob
import os
import sys

import netCDF4
import numpy as np


def front_and_pool(xs, depth, x_deck, mid):
    """(front x, pool depth) of one record; (nan, nan) when the station before the deck is not above ``mid``."""
    up = np.flatnonzero(xs < x_deck)[::-1]  # stations upstream of the deck, nearest first
    run = []
    for k in up:
        if depth[k] > mid:
            run.append(k)
        else:
            break
    if not run:
        return np.nan, np.nan
    return float(xs[run[-1]]), float(np.mean(depth[run]))


def main(argv=None) -> None:
    from mpsflood import config
    from mpsflood.config.checks import pier_contraction

    argv = sys.argv[1:] if argv is None else argv
    single = argv[0].endswith(".nc")
    if len(argv) > 1:
        cfg = config.load(argv[1])
    elif single:
        with netCDF4.Dataset(argv[0]) as ds:
            cfg = config.from_embedded(ds.getncattr("config_toml"))
    else:
        cfg = config.load("configs/fragility_piers_3d.toml")
    s = cfg.scene
    est = pier_contraction(cfg)[2]
    mid = 0.5 * (s.channel.depth + est["pool"])
    pools, speeds = [], []
    files = [argv[0]] if single else sorted(glob.glob(os.path.join(argv[0], "member_*.nc")))
    for f in files:
        with netCDF4.Dataset(f) as ds:
            if getattr(ds, "status", "") != "completed" and not single:
                continue
            t = np.asarray(ds["time"][:], float)
            xs = np.asarray(ds["x_station"][:], float)
            dep = np.asarray(ds["depth"][:], float)
        fp = np.array([front_and_pool(xs, dep[k], s.bridge.x, mid) for k in range(len(t))])
        pools.append(fp[-1, 1])
        sel = (t >= 1.5 - 1e-9) & (t <= 3.0 + 1e-9) & np.isfinite(fp[:, 0])
        if sel.sum() >= 3:
            speeds.append(-np.polyfit(t[sel], fp[sel, 0], 1)[0])
        if single:  # the front and the pool each second, and the jump's speed over each second
            for k in np.flatnonzero(np.isclose(t % 1.0, 0.0, atol=1e-6) | np.isclose(t % 1.0, 1.0, atol=1e-6)):
                w = (t > t[k] - 1.0 - 1e-9) & (t <= t[k] + 1e-9) & np.isfinite(fp[:, 0])
                c = -np.polyfit(t[w], fp[w, 0], 1)[0] if w.sum() >= 3 else np.nan
                print(f"t = {t[k]:4.1f} s: front x = {fp[k, 0]:6.2f} m, pool {fp[k, 1]:.3f} m, "
                      f"jump over the second before {c:.2f} m/s")

    def q(v, unit):
        v = np.asarray(v, float)
        v = v[np.isfinite(v)]
        return f"{np.median(v):.3g} {unit} ({v.min():.3g}-{v.max():.3g}), {len(v)} members" if len(v) else "none"

    print(f"estimate (level, frictionless): pool {est['pool']:.3f} m, jump {est['surge']:.3f} m/s upstream; "
          f"front where the depth exceeds {mid:.3f} m")
    print(f"pool at the last record: {q(pools, 'm')}")
    print(f"jump's speed over 1.5-3.0 s: {q(speeds, 'm/s')}")


if __name__ == "__main__":
    main()
