"""The bridge's peak force by the record's step and by the interval mean, run by run (issue 39).

A run writes the pressure force on the bridge at the record's step (2-D ``bridge_force_x/y``, 3-D
``bridge_part_force_x/y/z``) and, from December 24, 2026, its mean over the steps since the previous record
(``bridge_force_mean_x/y``, ``bridge_part_force_mean_x/y/z``). The outcomes take each one's peak after the
events' moving average (``peak_bridge_force`` and ``peak_bridge_force_mean``; in 3-D ``peak_part_force_total`` and
``_total_mean``, the contact added to both). This prints both peaks of each run file and their ratio; for a 2-D
run also the largest single record of each series and the median over the records (most of a run the deck is
dry, and the record's step misses touches between records that the mean catches).

    for c in sg07 sg07_jam sg05; do mpsflood run configs/$c.toml -o out/$c.nc; done
    python benchmarks/bridge_force_mean.py out/sg07.nc out/sg07_jam.nc out/sg05.nc
"""

from __future__ import annotations

import sys
from pathlib import Path

import netCDF4
import numpy as np


def row(path) -> str:
    with netCDF4.Dataset(path) as ds:
        if "peak_bridge_force_mean" in ds.variables:  # 2-D
            pf, pm = (float(ds[n][...]) / 1e3 for n in ("peak_bridge_force", "peak_bridge_force_mean"))
            f, m = (np.hypot(np.asarray(ds[f"{n}_x"][:], float), np.asarray(ds[f"{n}_y"][:], float)) / 1e3
                    for n in ("bridge_force", "bridge_force_mean"))
            return (f"| {Path(path).stem} | 2-D, kN/m | {pf:.1f} | {pm:.1f} | {pf / pm:.2f} | {f.max():.1f} / "
                    f"{m.max():.1f} | {np.median(f):.2f} / {np.median(m):.2f} |")
        if "peak_part_force_total_mean" in ds.variables:  # 3-D: the largest over the piers (else every part)
            names = str(ds.bridge_parts).split()
            piers = [k for k, n in enumerate(names) if n.startswith("pier_")] or list(range(len(names)))
            pf, pm = (float(np.max(np.asarray(ds[n][:], float)[piers])) / 1e3
                      for n in ("peak_part_force_total", "peak_part_force_total_mean"))
            return f"| {Path(path).stem} | 3-D piers, kN | {pf:.2f} | {pm:.2f} | {pf / pm:.2f} | - | - |"
    return f"| {Path(path).stem} | no interval mean in this file | - | - | - | - | - |"


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print("| run | force | peak, record's step | peak, interval mean | ratio | largest record, step / mean | "
          "median record, step / mean |\n|---|---|---|---|---|---|---|")
    for p in sys.argv[1:]:
        print(row(p))
