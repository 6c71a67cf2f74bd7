"""Two ensembles of the same draws, member by member (issue 39: do the channel's radii at 2.1 l0 give the logs'
fates of 3.1 l0?). Reads the member files of two folders that share member numbers (the same config, seed and
grid; one run with --set overrides) and prints, per member present and completed in both: the grid point, jam
in each, the logs' fates, the peak backwater and the peak pier force; then the count of members whose jam
outcome differs, with its Wilson 95 % interval, and the mean and largest differences of the peaks.

    python benchmarks/compare_ensembles.py /work/runs/fragility_piers_3d /work/runs/fragility_piers_3d_r21
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from mpsflood.ensemble.stats import read_member, wilson
from mpsflood.events import FATES


def compare(a_dir, b_dir) -> str:
    a_dir, b_dir = Path(a_dir), Path(b_dir)
    lines = ["| member | jam A | jam B | fates A | fates B | backwater A / B m | pier force A / B kN |",
             "|---|---|---|---|---|---|---|"]
    differ, n, db, df = 0, 0, [], []
    for fb in sorted(b_dir.glob("member_*.nc")):
        fa = a_dir / fb.name
        if not fa.exists():
            continue
        ra, rb = read_member(fa), read_member(fb)
        if ra["status"] != "completed" or rb["status"] != "completed":
            continue
        n += 1
        ja, jb = bool(ra["jam"]), bool(rb["jam"])
        differ += ja != jb
        ba, bb = float(ra["peak_backwater"]), float(rb["peak_backwater"])
        pa, pb = float(ra["peak_pier_force"]) / 1e3, float(rb["peak_pier_force"]) / 1e3
        db.append(bb - ba)
        df.append(pb - pa)
        fates = [" ".join(FATES[int(f)] for f in r.get("timber_fate", []) if f >= 0) for r in (ra, rb)]
        lines.append(f"| {fb.stem[-4:]} | {'yes' if ja else 'no'} | {'yes' if jb else 'no'} | {fates[0]} | "
                     f"{fates[1]} | {ba:.3f} / {bb:.3f} | {pa:.2f} / {pb:.2f} |")
    if n:
        p, lo, hi = wilson(differ, n)
        lines.append(f"\n{differ} of {n} members differ in jam ({100 * p:.0f} % [{100 * lo:.0f}-{100 * hi:.0f}], "
                     f"Wilson 95 %); backwater B - A: mean {np.mean(db):+.3f} m, largest {max(db, key=abs):+.3f} m; "
                     f"pier force B - A: mean {np.mean(df):+.2f} kN, largest {max(df, key=abs):+.2f} kN")
    return "\n".join(lines)


if __name__ == "__main__":
    print(compare(sys.argv[1], sys.argv[2]))
