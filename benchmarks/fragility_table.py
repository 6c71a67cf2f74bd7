"""The docs' table of a fragility ensemble's summary (docs/ensembles.md, "Fragility in 3-D"), as Markdown.

    python benchmarks/fragility_table.py benchmarks/results/fragility_piers_3d_ensemble.nc

One row per grid point: gap / log length, the log's length, completed members (of those run), P(jam),
P(blocked) and P(overtopped) with their Wilson 95 % intervals, the peak backwater and the peak force on a pier
(median, min-max over the completed members) and the logs' fates; then the members' wall times. Everything is
read from the summary that `mpsflood ensemble` writes; nothing is recomputed but the medians.
"""

from __future__ import annotations

import sys

import netCDF4
import numpy as np


def table(path) -> str:
    with netCDF4.Dataset(path) as ds:
        g = np.asarray(ds["gap_over_length"][:])
        length = np.asarray(ds["scene.timber_supply.length"][:])
        point = np.asarray(ds["member_point"][:])
        status = np.asarray(ds["status"][:])
        back = np.asarray(ds["peak_backwater"][:], float)
        force = np.asarray(ds["peak_pier_force"][:], float) / 1e3
        fate_var = ds["timber_fate"]
        names = dict(zip(fate_var.flag_values.tolist(), fate_var.flag_meanings.split(), strict=True))
        fate = np.asarray(fate_var[:])
        wall = np.asarray(ds["run_wall_s"][:], float) if "run_wall_s" in ds.variables else np.full(len(status), np.nan)
        p = {k: np.asarray(ds[k][:], float) for k in ds.variables if k.startswith("p_")}
        done = np.asarray(ds["n_completed"][:])
        failed = np.asarray(ds["n_failed"][:])

    def pct(e, i):
        lo, hi = p[f"p_{e}_low"][i], p[f"p_{e}_high"][i]
        return f"{100 * p['p_' + e][i]:.0f} % [{100 * lo:.0f}-{100 * hi:.0f}]"

    def spread(a, f):
        return f"{np.median(a):{f}} ({a.min():{f}}-{a.max():{f}})" if a.size else "-"

    out = ["| gap / log length | log | completed (failed) | P(jam) [Wilson 95 %] | P(blocked) | P(overtopped) | "
           "peak backwater m, median (min-max) | peak pier force kN, median (min-max) | fates of the logs |",
           "|---|---|---|---|---|---|---|---|---|"]
    for i in range(len(g)):
        sel = (point == i) & (status == 0)
        kinds, counts = np.unique(fate[sel].ravel(), return_counts=True)
        fates = ", ".join(f"{names[int(k)]} {c}" for k, c in zip(kinds, counts, strict=True) if k >= 0) or "-"
        out.append(f"| {g[i]:.2f} | {length[i]:g} m | {int(done[i])} ({int(failed[i])}) | {pct('jam', i)} | "
                   f"{pct('blocked', i)} | {pct('overtopped', i)} | {spread(back[sel], '.3f')} | "
                   f"{spread(force[sel], '.2f')} | {fates} |")
    ok = np.isfinite(wall) & (status == 0)
    if ok.any():
        w = wall[ok]
        out.append(f"\nWall time of the {ok.sum()} members that record it: median {np.median(w):.0f} s, "
                   f"{w.min():.0f}-{w.max():.0f} s, {w.sum() / 3600:.1f} h in all (run_wall_s).")
    return "\n".join(out)


if __name__ == "__main__":
    print(table(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results/fragility_piers_3d_ensemble.nc"))
