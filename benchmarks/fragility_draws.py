"""What the draws of a 3-D pier ensemble did, member by member (exploratory, read beside the fragility table; not
a measure chosen for scoring): each completed member's log length, its release heading (the angle between its
axis and the stream, 0-90 deg), its place across, how far across it reaches at release (centre +- L/2 sin(angle))
against the piers' faces, and whether it jammed. Then P(jam) by how the released log lies against the piers:
spanning the gap (it reaches past both piers' inner faces), reaching one pier, or clear of both.

    python benchmarks/fragility_draws.py /work/runs/fragility_piers_3d
"""

from __future__ import annotations

import sys
from pathlib import Path

import netCDF4
import numpy as np

from mpsflood import config
from mpsflood.ensemble.stats import read_member, wilson


def rows(folder):
    out = []
    for f in sorted(Path(folder).glob("member_*.nc")):
        r = read_member(f)
        if r["status"] != "completed":
            continue
        cfg = config.from_embedded(r["config_toml"])
        piers = [(p.z - 0.5 * p.width, p.z + 0.5 * p.width) for p in cfg.scene.bridge.piers]
        with netCDF4.Dataset(f) as ds:
            z0 = float(ds["timber_z"][0, 0])
            yaw = float(ds["timber_yaw"][0, 0])
        length = float(cfg.scene.timber_supply.length[0])
        angle = np.degrees(abs(np.arcsin(abs(np.sin(yaw)))))  # 0: along the stream, 90: across
        a = 0.5 * length * abs(np.sin(yaw))
        lo, hi = z0 - a, z0 + a
        inner = sorted(piers)
        gap = (inner[0][1], inner[1][0])  # the two piers' inner faces
        if lo < gap[0] and hi > gap[1]:
            how = "spans the gap"
        elif any(lo < p1 and hi > p0 for p0, p1 in piers):
            how = "reaches a pier"
        else:
            how = "clear of both"
        out.append(dict(member=f.stem, length=length, angle=angle, z=z0, lo=lo, hi=hi, how=how, jam=bool(r["jam"])))
    return out


def report(folder) -> str:
    rs = rows(folder)
    lines = ["| member | log m | angle to the stream deg | centre across m | reach across m | at release | jam |",
             "|---|---|---|---|---|---|---|"]
    for r in rs:
        lines.append(f"| {r['member'][-4:]} | {r['length']:g} | {r['angle']:.0f} | {r['z']:.2f} | "
                     f"{r['lo']:.2f}-{r['hi']:.2f} | {r['how']} | {'yes' if r['jam'] else 'no'} |")
    lines.append("")
    for how in ("spans the gap", "reaches a pier", "clear of both"):
        sel = [r for r in rs if r["how"] == how]
        if sel:
            k = sum(r["jam"] for r in sel)
            p, lo, hi = wilson(k, len(sel))
            lines.append(f"- {how}: {k} of {len(sel)} jammed ({100 * p:.0f} % [{100 * lo:.0f}-{100 * hi:.0f}])")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(sys.argv[1] if len(sys.argv) > 1 else "/work/runs/fragility_piers_3d"))
