"""Do the half-cost radii (2.1 l0), or a Courant number of 0.4, give the channel's shipped answers (3.1 l0, CFL 0.2)
at the resolution study's spacing, 1/12 m? (issue 39, items 1 and 2)

Pairs the members of benchmarks/issue39/radii_resolution_3d.toml (radii 2.1 l0, l0 = 1/12 m, the resolution
ensemble's slots 0-4 at gap / length 0.5 and 1.0) with the resolution study's members at 1/12 m (radii 3.1 l0) by
their draws (the log's length and its supply seed), and prints member by member the jam, the peak backwater and
the peak pier force (the interval mean's, and the events' beside it), then the rule the config fixed before any
member ran: the radii agree when, at each gap / length, over the shared draws, (a) no jam differs, (b) the median
peak backwater is within 0.02 m and (c) the median peak pier force by the interval mean is within 10 %.

    python benchmarks/radii_resolution.py OUT_DIR benchmarks/results/issue39/fragility_resolution_3d

OUT_DIR holds the members of benchmarks/issue39/radii_resolution_3d.toml or cfl_resolution_3d.toml (the same draws,
with time.cfl = 0.4: the rule is the same); the columns are labelled with the setting that differs.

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


SHIPPED = (3.1, 0.2)  # the channel's radii (l0) and Courant number


def settings(r) -> tuple[float, float]:
    """(re_n in l0, time.cfl) a member ran with."""
    cfg = config.from_embedded(r["config_toml"])
    return float(cfg.kernel.re_n), float(cfg.time.cfl)


def by_draw(folder, shipped: bool) -> tuple[dict, tuple]:
    """{(length, seed): record} of the completed members at l0 = 1/12 m run with the shipped settings
    (``shipped``) or with another (the one the folder holds), and those settings."""
    out, seen = {}, set()
    for l0, length, seed, r in folder_members(folder):
        if abs(l0 - L0) > 1e-9:
            continue
        st = settings(r)
        if (st == SHIPPED) != shipped:
            continue
        seen.add(st)
        out[(round(length, 6), seed)] = r
    if len(seen) > 1:
        sys.exit(f"{folder}: members with several settings {sorted(seen)}; give one study's folder")
    return out, (seen.pop() if seen else SHIPPED)


def label(st) -> str:
    """The setting that differs from the shipped one, as a column label."""
    parts = ([f"re {st[0]:g} l0"] if st[0] != SHIPPED[0] else []) + ([f"CFL {st[1]:g}"] if st[1] != SHIPPED[1] else [])
    return ", ".join(parts) or "shipped"


def report(new_dir, ref_dir) -> str:
    (new, st), (ref, _) = by_draw(new_dir, False), by_draw(ref_dir, True)
    ab = f"shipped / {label(st)}"
    lines = [f"| gap / length | draw (supply seed) | jam {ab} | peak backwater m {ab} | "
             f"pier force kN, interval mean {ab} | the events' peak {ab} | wall s {ab} |",
             "|---|---|---|---|---|---|---|"]
    verdicts, complete = [], True
    jam_differs, agrees = [], []  # the lengths where a jam differs; each length's verdict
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
        differ = sum(bool(x["jam"]) != bool(y["jam"]) for x, y in zip(A, B, strict=True))
        dbw = np.median([y["peak_backwater"] for y in B]) - np.median([x["peak_backwater"] for x in A])
        fm = np.median([y["peak_pier_force_mean"] for y in B]) / np.median([x["peak_pier_force_mean"] for x in A])
        fe = np.median([y["peak_pier_force"] for y in B]) / np.median([x["peak_pier_force"] for x in A])
        ok = differ == 0 and abs(dbw) <= BACKWATER_TOL and abs(fm - 1) <= FORCE_TOL
        agrees.append(ok)
        if differ:
            jam_differs.append(f"gap / length {GAP / length:.2f}")
        verdicts.append(
            f"gap / length {GAP / length:.2f} ({len(shared)} of {DRAWS} draws): jams differing {differ}; median "
            f"backwater {label(st)} less shipped {dbw:+.3f} m (tolerance {BACKWATER_TOL} m); median pier force "
            f"{label(st)} / shipped, interval mean {fm:.2f} (tolerance {FORCE_TOL:.0%}), the events' peak {fe:.2f} "
            "(beside the rule): "
            + ("agrees" if ok else "differs"))
    if jam_differs and not complete:  # a differing jam cannot be undone by the draws not yet run
        verdict = (f"the rule: decided before all draws: {label(st)} does not agree with the shipped settings at "
                   "1/12 m, whatever the remaining draws (a jam differs at " + ", ".join(jam_differs) + ")")
    elif complete:
        verdict = "the rule: " + (f"{label(st)} agrees with the shipped settings at 1/12 m" if all(agrees)
                               else "they do not agree")
    else:
        verdict = f"the rule: not answered until all {DRAWS} draws are in at both lengths"
    return "\n".join(lines + [""] + verdicts + ["", verdict])


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    print(report(sys.argv[1], sys.argv[2]))
