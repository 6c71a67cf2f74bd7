"""Do the half-cost radii (2.1 l0) give the channel's 3.1 l0 answers at the resolution study's spacing, 1/12 m?
(issue 39, items 1 and 2)

Pairs the members of benchmarks/issue39/radii_resolution_3d.toml (radii 2.1 l0, l0 = 1/12 m, the resolution
ensemble's slots 0-4 at gap / length 0.5 and 1.0) with the resolution study's members at 1/12 m (radii 3.1 l0) by
their draws (the log's length and its supply seed), and prints member by member the jam, the peak backwater and
the peak pier force (the interval mean's, and the events' beside it), then the rule the config fixed before any
member ran: the radii agree when, at each gap / length, over the shared draws, (a) no jam differs, (b) the median
peak backwater is within 0.02 m and (c) the median peak pier force by the interval mean is within 10 %.

    python benchmarks/radii_resolution.py OUT_DIR benchmarks/results/issue39/fragility_resolution_3d

The verdict is named once all 5 draws are in at both lengths, or before where a jam already differs (no draw
not yet run can undo it); otherwise the table says how many are in.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fragility_resolution import BACKWATER_TOL, FORCE_TOL, GAP, folder_members  # noqa: E402

from mpsflood import config  # noqa: E402

L0 = 1 / 12
DRAWS = 5


def by_draw(folder, radius: float | None) -> dict:
    """{(length, seed): record} of the completed members at l0 = 1/12 m, with re_n = ``radius`` if given."""
    out = {}
    for l0, length, seed, r in folder_members(folder):
        if abs(l0 - L0) > 1e-9:
            continue
        re_n = float(config.from_embedded(r["config_toml"]).kernel.re_n)
        if radius is not None and abs(re_n - radius) > 1e-9:
            continue
        out[(round(length, 6), seed)] = r
    return out


def report(new_dir, ref_dir) -> str:
    new, ref = by_draw(new_dir, 2.1), by_draw(ref_dir, 3.1)
    lines = ["| gap / length | draw (supply seed) | jam 3.1 / 2.1 | peak backwater m 3.1 / 2.1 | "
             "pier force kN, interval mean 3.1 / 2.1 | the events' peak 3.1 / 2.1 | wall s 3.1 / 2.1 |",
             "|---|---|---|---|---|---|---|"]
    verdicts, complete = [], True
    for length in sorted({k[0] for k in ref}, reverse=True):
        shared = sorted(s for (ln, s) in new if ln == length and (ln, s) in ref)
        if len(shared) < DRAWS:
            complete = False
        for s in shared:
            a, b = ref[(length, s)], new[(length, s)]
            lines.append(
                f"| {GAP / length:.2f} | {s} | {'yes' if a['jam'] else 'no'} / {'yes' if b['jam'] else 'no'} | "
                f"{a['peak_backwater']:.3f} / {b['peak_backwater']:.3f} | "
                f"{a['peak_pier_force_mean'] / 1e3:.2f} / {b['peak_pier_force_mean'] / 1e3:.2f} | "
                f"{a['peak_pier_force'] / 1e3:.2f} / {b['peak_pier_force'] / 1e3:.2f} | "
                f"{a.get('run_wall_s', np.nan):.0f} / {b.get('run_wall_s', np.nan):.0f} |")
        if not shared:
            continue
        A = [ref[(length, s)] for s in shared]
        B = [new[(length, s)] for s in shared]
        differ = sum(bool(x["jam"]) != bool(y["jam"]) for x, y in zip(A, B))
        dbw = np.median([y["peak_backwater"] for y in B]) - np.median([x["peak_backwater"] for x in A])
        fm = np.median([y["peak_pier_force_mean"] for y in B]) / np.median([x["peak_pier_force_mean"] for x in A])
        fe = np.median([y["peak_pier_force"] for y in B]) / np.median([x["peak_pier_force"] for x in A])
        ok = differ == 0 and abs(dbw) <= BACKWATER_TOL and abs(fm - 1) <= FORCE_TOL
        verdicts.append(
            f"gap / length {GAP / length:.2f} ({len(shared)} of {DRAWS} draws): jams differing {differ}; median "
            f"backwater 2.1 less 3.1 {dbw:+.3f} m (tolerance {BACKWATER_TOL} m); median pier force 2.1 / 3.1, interval "
            f"mean {fm:.2f} (tolerance {FORCE_TOL:.0%}), the events' peak {fe:.2f} (beside the rule): "
            + ("agrees" if ok else "differs"))
    decided = [v.split(" (")[0] for v in verdicts if "jams differing 0;" not in v]
    if decided and not complete:  # a differing jam cannot be undone by the draws not yet run
        verdict = ("the rule: decided before all draws: the radii at 2.1 l0 do not agree with 3.1 l0 at 1/12 m, "
                   "whatever the remaining draws (a jam differs at " + ", ".join(decided) + ")")
    elif complete:
        verdict = "the rule: " + ("the radii at 2.1 l0 agree with 3.1 l0 at 1/12 m" if all(
            v.endswith("agrees") for v in verdicts) else "they do not agree")
    else:
        verdict = f"the rule: not answered until all {DRAWS} draws are in at both lengths"
    return "\n".join(lines + [""] + verdicts + ["", verdict])


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    print(report(sys.argv[1], sys.argv[2]))
