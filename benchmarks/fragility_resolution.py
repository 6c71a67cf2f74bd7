"""How fine is fine enough for the fragility answer (issue 39, item 2): the same draws at several spacings.

Reads the member files of one or more ensemble folders (configs/fragility_piers_3d.toml at l0 = 0.125 m and
benchmarks/issue39/fragility_resolution_3d.toml at 1/10 and 1/12 m, spacings that divide the 1 m depth; both
draw slot j's yaw, place across and release point from the same seed) and pairs members by their draws (the
log's length and its supply seed), so a spacing is compared with another on the same logs. Prints, per gap /
length and spacing: the members completed, P(jam) with its Wilson 95 % interval, the median peak backwater and
pier force; then, against the finest spacing, over the draws completed at both: jams that differ, the median
backwater difference and the median pier force ratio; then the rule.

The spacings were first 0.133, 0.1 and 0.08 m. The first two 0.133 m members read a peak backwater 0.15 m above
the 0.125 m run's: 0.133 and 0.08 m do not divide the 1 m depth, and the water is laid in whole layers (8 of
0.133 m: a 1.064 m stream). They were replaced by 1/10 and 1/12 m before any member at 0.1 m was read; the rule
below is unchanged. The rule, fixed before any run at the new spacings: a spacing agrees with the finest when,
at every gap / length, (a) its jam differs from the finest's on at most 1 member in 8 (12.5 %) of the shared
draws, (b) its median peak backwater is within 0.02 m (2 % of the 1 m depth) of the finest's and (c) its median
peak pier force within 10 % of the finest's. The answer is the coarsest spacing that agrees, with every finer one
agreeing too.

    python benchmarks/fragility_resolution.py /work/runs/fragility_piers_3d /work/runs/fragility_resolution_3d
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from mpsflood import config
from mpsflood.ensemble.stats import read_member, wilson

GAP = 1.2  # m, the clear gap between the two piers' inner faces
JAM_DIFFER = 0.125  # at most this share of the shared draws may differ in jam
BACKWATER_TOL = 0.02  # m, median peak backwater
FORCE_TOL = 0.10  # relative, median peak pier force


def member_values(text: str) -> tuple[float, float, int]:
    """(l0, log length, supply seed) a member ran with: its run file's config with its recorded ``--set``
    overrides applied (:func:`mpsflood.config.from_embedded`)."""
    cfg = config.from_embedded(text)
    sup = cfg.scene.timber_supply
    length = sup.length
    return float(cfg.particles.l0), float(length[0] if isinstance(length, (list, tuple)) else length), sup.seed


def collect(folders) -> dict:
    """{(l0, length): {seed: member record}} over the completed members of every folder."""
    runs: dict = defaultdict(dict)
    for folder in folders:
        for path in sorted(Path(folder).glob("member_*.nc")):
            r = read_member(path)
            if r["status"] != "completed":
                continue
            l0, length, seed = member_values(r["config_toml"])
            key = (round(l0, 6), round(length, 6))
            if seed in runs[key]:
                sys.exit(f"{path}: the same draw at the same spacing as {runs[key][seed]['path']}; give folders "
                         "that differ in particles.l0 only")
            r["path"] = path
            runs[key][seed] = r
    return runs


def _median(rs, name, scale=1.0):
    return float(np.median([r[name] for r in rs])) / scale


def report(folders) -> str:
    runs = collect(folders)
    l0s = sorted({k[0] for k in runs})
    lengths = sorted({k[1] for k in runs}, reverse=True)
    finest = l0s[0]
    lines = ["| gap / length | l0 m | particles across the log | completed | P(jam) [Wilson 95 %] | peak backwater m, "
             "median | peak pier force kN, median | jams differing from the finest | backwater - finest m | "
             "pier force / finest |", "|---|---|---|---|---|---|---|---|---|---|"]
    agrees = {l0: True for l0 in l0s}
    for length in lengths:
        ref = runs.get((finest, length), {})
        for l0 in l0s:
            rs = runs.get((l0, length))
            if not rs:
                continue
            k = sum(bool(r["jam"]) for r in rs.values())
            p, lo, hi = wilson(k, len(rs))
            bw, pf = _median(rs.values(), "peak_backwater"), _median(rs.values(), "peak_pier_force", 1e3)
            shared = sorted(set(rs) & set(ref))
            cmp = "-"
            if l0 != finest and shared:
                differ = sum(bool(rs[s]["jam"]) != bool(ref[s]["jam"]) for s in shared)
                dbw = bw - _median([ref[s] for s in shared], "peak_backwater")
                fr = pf / _median([ref[s] for s in shared], "peak_pier_force", 1e3)
                ok = differ <= JAM_DIFFER * len(shared) and abs(dbw) <= BACKWATER_TOL and abs(fr - 1) <= FORCE_TOL
                agrees[l0] &= ok
                cmp = f"{differ} of {len(shared)} | {dbw:+.3f} | {fr:.2f}"
            elif l0 != finest:
                agrees[l0] = False
                cmp = "no shared draws | - | -"
            else:
                cmp = "(finest) | - | -"
            lines.append(f"| {GAP / length:.2f} | {l0:g} | {0.4 / l0:.1f} | {len(rs)} | {100 * p:.0f} % "
                         f"[{100 * lo:.0f}-{100 * hi:.0f}] | {bw:.3f} | {pf:.2f} | {cmp} |")
    coarsest = finest
    for l0 in l0s[1:]:
        if not agrees[l0]:
            break
        coarsest = l0
    lines.append(f"\nthe coarsest spacing that agrees with the finest ({finest:g} m), every finer one agreeing too: "
                 f"{coarsest:g} m, {0.4 / coarsest:.1f} particles across the 0.4 m log and {GAP / coarsest:.1f} across "
                 f"the {GAP} m gap (rule: jams differ on at most {100 * JAM_DIFFER:.1f} % of the shared draws, median "
                 f"backwater within {BACKWATER_TOL} m, median pier force within {100 * FORCE_TOL:.0f} %)")
    return "\n".join(lines)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print(report(sys.argv[1:]))
