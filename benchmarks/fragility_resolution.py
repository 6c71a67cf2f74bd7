"""How fine is fine enough for the fragility answer (issue 39, item 2): the same draws at several spacings.

Reads the member files of one or more ensemble folders, or ensemble summaries (``ensemble.nc``, which hold each
member's drawn values and outcomes): configs/fragility_piers_3d.toml at l0 = 0.125 m (its committed summary) and
benchmarks/issue39/fragility_resolution_3d.toml at 1/10 and 1/12 m, spacings that divide the 1 m depth; both
draw slot j's yaw, place across and release point from the same seed. It pairs members by their draws (the log's
length and its supply seed), so a spacing is compared with another on the same logs. Prints, per gap / length and
spacing: the members completed, P(jam) with its Wilson 95 % interval, the median peak backwater and pier force
(the events' peak, and beside it the same from the pressure's interval mean, where the members have it); then,
against the finest spacing, over the draws completed at both: jams that differ, the difference of the median
backwaters and the ratio of the median pier forces (medians over the shared draws, both sides); then the rule.

The spacings were first 0.133, 0.1 and 0.08 m. The first two 0.133 m members read a peak backwater 0.15 m above
the 0.125 m run's: 0.133 and 0.08 m do not divide the 1 m depth, and the water is laid in whole layers (8 of
0.133 m: a 1.064 m stream). They were replaced by 1/10 and 1/12 m before any member at 0.1 m was read; the rule
below is unchanged. The rule, fixed before any run at the new spacings: a spacing agrees with the finest when,
at every gap / length, (a) its jam differs from the finest's on at most 1 member in 8 (12.5 %) of the shared
draws, (b) its median peak backwater is within 0.02 m (2 % of the 1 m depth) of the finest's and (c) its median
peak pier force within 10 % of the finest's. The answer is the coarsest spacing that agrees, with every finer one
agreeing too.

    python benchmarks/fragility_resolution.py benchmarks/results/fragility_piers_3d_ensemble.nc \
        benchmarks/results/issue39/fragility_resolution_3d

The members of the finer spacings are committed as they finish (benchmarks/compact_members.py: each completed
member file without its checkpoint), so that the study outlives a session: copied into the ensemble's folder,
they are skipped by the next `mpsflood ensemble` of the same command, which runs the rest. With ``--baseline
benchmarks/results/issue39/choke_baseline_resolution.txt`` it adds an exploratory table beside the rule (chosen
after the absolute backwater was seen to carry the stream's own resolution error): the log's backwater, each
member's less the stream's own at 3 s at that spacing. With ``--finer DIR`` (the members of
benchmarks/issue39/fragility_resolution_3d_finer.toml: slot 0 at 1/15 m) it adds, also beside the rule, the
rule's finest spacing against that finer one, draw by draw (:func:`finer_check`). Before all 8 draws are run it
names the answer only where the next spacing to the finest fails whatever the remaining draws take
(:func:`decided_fail`: the differing jams already more than 1 in 8, or every median the remaining draws could
give outside the tolerance).
"""

from __future__ import annotations

import re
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
DRAWS = 8  # the rule is answered over 8 shared draws at every gap / length and spacing; before that, not at all


def member_values(text: str) -> tuple[float, float, int]:
    """(l0, log length, supply seed) a member ran with: its run file's config with its recorded ``--set``
    overrides applied (:func:`mpsflood.config.from_embedded`)."""
    cfg = config.from_embedded(text)
    sup = cfg.scene.timber_supply
    length = sup.length
    return float(cfg.particles.l0), float(length[0] if isinstance(length, (list, tuple)) else length), sup.seed


def summary_members(path) -> list[tuple[float, float, int, dict]]:
    """(l0, log length, supply seed, record) of each completed member in an ensemble summary (``ensemble.nc``:
    the members' drawn values and outcomes; l0 swept per point or the config's)."""
    import netCDF4

    from mpsflood.ensemble.stats import STATUSES

    out = []
    with netCDF4.Dataset(path) as ds:
        cfg = config.from_embedded(str(ds.config_toml))
        point = np.asarray(ds["member_point"][:], int)

        def per_member(key, default):
            if key not in ds.variables:
                return np.full(len(point), default, float)
            v = np.asarray(ds[key][:], float)
            return v[point] if ds[key].dimensions == ("point",) else v

        l0 = per_member("particles.l0", float(cfg.particles.l0))
        length = per_member("scene.timber_supply.length", float(cfg.scene.timber_supply.length[0]))
        seed = per_member("scene.timber_supply.seed", float(cfg.scene.timber_supply.seed))
        status = np.asarray(ds["status"][:], int)
        for m in range(len(point)):
            if STATUSES[status[m]] != "completed":
                continue
            r = {"path": f"{path} member {m}"}
            for name in ("jam", "peak_backwater", "peak_pier_force", "peak_pier_force_mean"):
                r[name] = float(np.ma.filled(ds[name][m], np.nan)) if name in ds.variables else np.nan
            out.append((float(l0[m]), float(length[m]), int(seed[m]), r))
    return out


def folder_members(folder) -> list[tuple[float, float, int, dict]]:
    """The same from a folder of member files (``member_NNNN.nc``)."""
    out = []
    for path in sorted(Path(folder).glob("member_*.nc")):
        r = read_member(path)
        if r["status"] == "completed":
            r["path"] = path
            out.append((*member_values(r["config_toml"]), r))
    return out


def collect(sources) -> dict:
    """{(l0, length): {seed: member record}} over the completed members of every source: a folder of member
    files or an ensemble summary file."""
    runs: dict = defaultdict(dict)
    for src in sources:
        members = summary_members(src) if Path(src).is_file() else folder_members(src)
        for l0, length, seed, r in members:
            key = (round(l0, 6), round(length, 6))
            if seed in runs[key]:
                sys.exit(f"{r['path']}: the same draw at the same spacing as {runs[key][seed]['path']}; give "
                         "sources that differ in particles.l0 only")
            runs[key][seed] = r
    return runs


def _median(rs, name, scale=1.0):
    v = np.array([r.get(name, np.nan) for r in rs], float)
    return float(np.median(v)) / scale if np.isfinite(v).all() and len(v) else np.nan


def median_bounds(values, draws: int = DRAWS) -> tuple[float, float]:
    """The least and the greatest the median over ``draws`` draws can be, given the ``values`` known and the rest
    anything at all (the unknown draws all below the known ones, or all above)."""
    k = np.sort(np.asarray(values, float))
    m = draws - len(k)  # the draws not yet run
    lo = [-np.inf] * m + list(k)
    hi = list(k) + [np.inf] * m
    mid = draws // 2
    if draws % 2:
        return lo[mid], hi[mid]
    return 0.5 * (lo[mid - 1] + lo[mid]), 0.5 * (hi[mid - 1] + hi[mid])


def decided_fail(mine, theirs, differ: int) -> list[str]:
    """The parts of the rule a spacing fails at one point whatever the draws not yet run: the jams that differ
    already exceed the rule's share of ``DRAWS``, or every median the remaining draws could give lies outside the
    tolerance (the unknown draws taking any values at all, on either side). Empty: not decided."""
    out = []
    if differ > JAM_DIFFER * DRAWS:
        out.append(f"jams differ in {differ} draws, more than the rule's {JAM_DIFFER * DRAWS:.0f} in {DRAWS}")
    for name, test in (("peak_backwater", "backwater"), ("peak_pier_force", "force")):
        a = [r.get(name, np.nan) for r in mine]
        b = [r.get(name, np.nan) for r in theirs]
        if not (np.isfinite(a).all() and np.isfinite(b).all()):
            continue
        (a0, a1), (b0, b1) = median_bounds(a), median_bounds(b)
        if test == "backwater":
            d0, d1 = a0 - b1, a1 - b0
            if d1 < -BACKWATER_TOL or d0 > BACKWATER_TOL:
                out.append(f"the median backwater difference can only be {d0:+.3f} to {d1:+.3f} m, outside "
                           f"+-{BACKWATER_TOL} m")
        elif b0 > 0 and np.isfinite(b0):
            r0, r1 = a0 / b1 if np.isfinite(b1) else 0.0, a1 / b0
            if r1 < 1 - FORCE_TOL or r0 > 1 + FORCE_TOL:
                out.append(f"the median pier force ratio can only be {r0:.2f} to {r1:.2f}, outside "
                           f"1 +- {FORCE_TOL:.2f}")
    return out


def study(runs) -> tuple[list, float, list]:
    """(spacings, finest to coarsest; the finest; the study's log lengths, longest first: those the finest spacing
    runs, the 0.125 m summary having three more)."""
    l0s = sorted({k[0] for k in runs})
    return l0s, l0s[0], sorted({k[1] for k in runs if k[0] == l0s[0]}, reverse=True)


def report(sources) -> str:
    runs = collect(sources)
    l0s, finest, lengths = study(runs)
    lines = ["| gap / length | l0 m | particles across the log | completed | P(jam) [Wilson 95 %] | peak backwater m, "
             "median | peak pier force kN, median | the same, interval mean | jams differing from the finest | "
             "backwater - finest m | pier force / finest | interval mean / finest |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    agrees = {l0: True for l0 in l0s}
    decided: dict = defaultdict(list)  # l0: the rule's parts it fails whatever the draws not yet run
    short = []  # (l0, gap / length, shared draws) short of DRAWS
    for length in lengths:
        ref = runs.get((finest, length), {})
        for l0 in l0s:
            rs = runs.get((l0, length))
            if not rs:
                if l0 != finest:  # a spacing with no member at this point has not agreed here
                    short.append((l0, GAP / length, 0))
                    agrees[l0] = False
                continue
            k = sum(bool(r["jam"]) for r in rs.values())
            p, lo, hi = wilson(k, len(rs))
            bw, pf = _median(rs.values(), "peak_backwater"), _median(rs.values(), "peak_pier_force", 1e3)
            pm = _median(rs.values(), "peak_pier_force_mean", 1e3)
            shared = sorted(set(rs) & set(ref))
            if l0 != finest and len(shared) < DRAWS:
                short.append((l0, GAP / length, len(shared)))
            cmp = "-"
            if l0 != finest and shared:
                mine, theirs = [rs[s] for s in shared], [ref[s] for s in shared]
                differ = sum(bool(rs[s]["jam"]) != bool(ref[s]["jam"]) for s in shared)
                dbw = _median(mine, "peak_backwater") - _median(theirs, "peak_backwater")
                fr = _median(mine, "peak_pier_force") / _median(theirs, "peak_pier_force")
                fm = _median(mine, "peak_pier_force_mean") / _median(theirs, "peak_pier_force_mean")
                ok = differ <= JAM_DIFFER * len(shared) and abs(dbw) <= BACKWATER_TOL and abs(fr - 1) <= FORCE_TOL
                if len(shared) < DRAWS:
                    decided[l0] += [f"at {GAP / length:.2f}: {why}" for why in decided_fail(mine, theirs, differ)]
                agrees[l0] &= ok
                cmp = f"{differ} of {len(shared)} | {dbw:+.3f} | {fr:.2f} | " + (f"{fm:.2f}" if np.isfinite(fm)
                                                                                 else "-")
            elif l0 != finest:
                agrees[l0] = False
                cmp = "no shared draws | - | - | -"
            else:
                cmp = "(finest) | - | - | -"
            mean = f"{pm:.2f}" if np.isfinite(pm) else "-"
            lines.append(f"| {GAP / length:.2f} | {l0:g} | {0.4 / l0:.1f} | {len(rs)} | {100 * p:.0f} % "
                         f"[{100 * lo:.0f}-{100 * hi:.0f}] | {bw:.3f} | {pf:.2f} | {mean} | {cmp} |")
    if short and len(l0s) > 1 and decided[l0s[1]]:
        # the next spacing to the finest fails whatever the rest: no coarser one can be the answer either (the
        # answer needs every finer spacing agreeing too)
        nxt = l0s[1]
        lines.append(f"\nthe rule is answered before all {DRAWS} draws are run: {nxt:g} m cannot agree with the finest "
                     f"({finest:g} m), whatever the remaining draws: " + "; ".join(decided[nxt])
                     + f". So no spacing coarser than {finest:g} m agrees: the answer is {finest:g} m, "
                     f"{0.4 / finest:.1f} particles across the 0.4 m log and {GAP / finest:.1f} across the {GAP} m "
                     "gap, itself not checked against a finer spacing. Beside it, the coarser spacings' own "
                     "decided failures: " + ("; ".join(f"{l0:g} m {why}" for l0 in l0s[2:] for why in decided[l0])
                                             or "none decided yet"))
        return "\n".join(lines)
    if short or len(l0s) < 2:
        lines.append(f"\nthe rule is not answered yet: it needs {DRAWS} draws shared with the finest spacing "
                     f"({finest:g} m) at every gap / length; short: " + (", ".join(
                         f"{l0:g} m at {g:.2f} ({k} of {DRAWS})" for l0, g, k in short) or "no coarser spacing"))
        return "\n".join(lines)
    coarsest = finest
    for l0 in l0s[1:]:
        if not agrees[l0]:
            break
        coarsest = l0
    lines.append(f"\nthe coarsest spacing that agrees with the finest ({finest:g} m), every finer one agreeing too: "
                 f"{coarsest:g} m, {0.4 / coarsest:.1f} particles across the 0.4 m log and {GAP / coarsest:.1f} across "
                 f"the {GAP} m gap (rule: jams differ on at most {100 * JAM_DIFFER:.1f} % of the shared draws, median "
                 f"backwater within {BACKWATER_TOL} m, median pier force within {100 * FORCE_TOL:.0f} %; the "
                 "differences are over the shared draws; the interval-mean pier force is reported beside the rule, "
                 "not in it)")
    return "\n".join(lines)


def baselines(path) -> dict:
    """{l0: the stream's reach-mean depth at 3 s without a log} from benchmarks/choke_resolution.py's output."""
    out = {}
    for line in Path(path).read_text().splitlines():
        m = re.match(r"l0 ([0-9.]+) m at 3\.0 s: reach-mean depth ([0-9.]+) m", line)
        if m:
            out[round(float(m.group(1)), 4)] = float(m.group(2))
    return out


def log_share(sources, baseline_file) -> str:
    """Exploratory, chosen after the absolute backwater was seen to carry the stream's own resolution error (the
    jump forms sooner on a finer lattice, with or without a log): the log's backwater, each member's peak
    backwater (its depth at 3 s: every member peaks at its last record) less the stream's own at 3 s at that
    spacing, median over the draws shared with the finest spacing. Reported beside the rule, not in it."""
    runs = collect(sources)
    base = baselines(baseline_file)
    l0s, finest, lengths = study(runs)
    lines = ["| gap / length | l0 m | the stream's own at 3 s, m | the log's backwater, median over the shared "
             "draws, m | the finest's, same draws, m | difference, m |", "|---|---|---|---|---|---|"]
    for length in lengths:
        ref = runs.get((finest, length), {})
        for l0 in l0s:
            rs = runs.get((l0, length), {})
            shared = sorted(set(rs) & set(ref))
            b, bf = base.get(round(l0, 4)), base.get(round(finest, 4))
            if not shared or b is None or bf is None:
                continue
            mine = _median([rs[s] for s in shared], "peak_backwater") - b
            theirs = _median([ref[s] for s in shared], "peak_backwater") - bf
            lines.append(f"| {GAP / length:.2f} | {l0:g} | {b:.3f} | {mine:+.3f} ({len(shared)} draws) | "
                         f"{theirs:+.3f} | {mine - theirs:+.3f} |")
    return "\n".join(lines)


def finer_check(sources, finer, baseline_file=None) -> str:
    """Beside the rule: the rule's finest spacing against a finer one (``--finer DIR``:
    benchmarks/issue39/fragility_resolution_3d_finer.toml, 1/15 m, slot 0 only), draw by draw. A single draw is
    one story (a member's pier force carries about 10 % of round-off spread between machines, its backwater about
    0.003 m), so this reads the finest spacing's backwater and fate on the draws run, not a rule. With the
    stream's own depth at 3 s per spacing (``--baseline``), a column of the log's backwater (the member's less the
    stream's at its spacing), as :func:`log_share`."""
    runs, fine = collect(sources), collect([finer])
    base = baselines(baseline_file) if baseline_file else {}
    _, finest, lengths = study(runs)
    lines = ["| gap / length | draw (supply seed) | l0 m | jam | peak backwater m | the log's own m | "
             "peak pier force kN | interval mean kN |", "|---|---|---|---|---|---|---|---|"]
    diffs = []
    for length in lengths:
        ref = runs.get((finest, length), {})
        for (l0, ln), rs in sorted(fine.items()):
            if abs(ln - length) > 1e-9:
                continue
            for seed in sorted(set(rs) & set(ref)):
                for sp, r in ((finest, ref[seed]), (l0, rs[seed])):
                    pm = r.get("peak_pier_force_mean", np.nan)
                    own = base.get(round(sp, 4))
                    own = f"{r['peak_backwater'] - own:+.3f}" if own is not None else "-"
                    lines.append(f"| {GAP / length:.2f} | {seed} | {sp:.4g} | {'yes' if r['jam'] else 'no'} | "
                                 f"{r['peak_backwater']:.3f} | {own} | {r['peak_pier_force'] / 1e3:.2f} | "
                                 + (f"{pm / 1e3:.2f} |" if np.isfinite(pm) else "- |"))
                a, b = ref[seed], rs[seed]
                diffs.append(f"at {GAP / length:.2f}, draw {seed}: {l0:.4g} m less {finest:.4g} m: backwater "
                             f"{b['peak_backwater'] - a['peak_backwater']:+.3f} m, pier force x"
                             f"{b['peak_pier_force'] / a['peak_pier_force']:.2f}, jam "
                             + ("the same" if bool(a['jam']) == bool(b['jam']) else "differs"))
    return "\n".join(lines + [""] + diffs) if diffs else "no draw run at both the finest and the finer spacing"


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args:
        sys.exit(__doc__)
    base = finer = None
    if "--baseline" in args:
        k = args.index("--baseline")
        base = args[k + 1]
        del args[k:k + 2]
    if "--finer" in args:
        k = args.index("--finer")
        finer = args[k + 1]
        del args[k:k + 2]
    print(report(args))
    if finer:
        print(f"\nbeside the rule: its finest spacing against a finer one, draw by draw ({finer})\n")
        print(finer_check(args, finer, base))
    if base:
        print("\nexploratory (beside the rule): the log's backwater, against the stream's own at each spacing "
              f"({base})\n")
        print(log_share(args, base))
