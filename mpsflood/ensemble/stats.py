"""Ensemble statistics and the ``ensemble.nc`` summary file.

Per member: the drawn values, ``status`` and the outcomes of :mod:`mpsflood.events` read from its run file. Per
grid point: ``p_jam``, ``p_blocked``, ``p_overtopped`` over the completed members with 95 % Wilson score bounds
(``_low`` / ``_high``), and quantiles of ``peak_backwater``, ``peak_bridge_force`` (and ``peak_bridge_force_mean``,
from the force's interval mean) and (a 3-D channel with piers)
``peak_pier_force``: the largest over the piers of a member's ``peak_part_force_total`` (the water's pressure plus
the timbers' contact, N; ``peak_pier_force_mean`` the same from the pressure's interval mean), beside it the
member's ``peak_part_force`` (the largest over every part, the deck's too). A member run before the interval-mean
outcomes existed has NaN for them, and the quantiles are over the members that have them. The file holds each
dimension's own force peaks: a 2-D ensemble's ``peak_bridge_force`` (N m-1), a 3-D one's pier and part forces (N);
files written before December 25, 2026 hold all of them, NaN where they do not apply.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

STATUSES = ("completed", "failed", "interrupted", "not_run")
EVENTS = ("jam", "blocked", "overtopped")
PEAKS = (("peak_backwater", "m"), ("peak_bridge_force", "N m-1"), ("peak_bridge_force_mean", "N m-1"),
         ("peak_pier_force", "N"), ("peak_pier_force_mean", "N"))
# per member only (no quantiles): the largest peak total force over every bridge part of a 3-D channel
PART_PEAKS = (("peak_part_force", "N"),)
PEAK_NAMES = {
    "peak_pier_force": "largest over the piers of the peak total force on a pier, the water's pressure plus the "
                       "timbers' contact (peak_part_force_total of the member's run; NaN: no piers)",
    "peak_pier_force_mean": "peak_pier_force from the water's pressure averaged over each record's interval "
                            "(peak_part_force_total_mean of the member's run: a one-step pressure spike at a "
                            "record does not set it; NaN: no piers, or a run without bridge_part_force_mean)",
    "peak_part_force": "largest over the bridge's parts (deck, piers) of the peak total force on a part, the "
                       "water's pressure plus the timbers' contact (peak_part_force_total of the member's run)",
}
TIMES = ("jam_time", "blocked_time", "overtopped_time")
QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
Z95 = 1.959963984540054  # two-sided 95 % normal quantile


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float, float]:
    """Proportion k/n with its Wilson score interval (low, high); NaNs for n = 0."""
    if n == 0:
        return math.nan, math.nan, math.nan
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # exact at the ends: 0 of n has low 0 and n of n high 1 (centre - half rounds to 3e-17 at 0 of 6, above p)
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return p, low, high


def read_member(path) -> dict:
    """Status, diagnosis and outcomes of one member's run file ({'status': 'not_run'} when there is none)."""
    import netCDF4

    path = Path(path)
    if not path.is_file():
        return {"status": "not_run"}
    try:
        with netCDF4.Dataset(path) as ds:
            out = {"status": str(getattr(ds, "status", "interrupted")), "failure": str(getattr(ds, "failure", "")),
                   "failure_check": str(getattr(ds, "failure_check", "")), "t": math.nan,
                   "config_toml": str(getattr(ds, "config_toml", ""))}
            out["run_wall_s"] = float(getattr(ds, "run_wall_s", math.nan))  # its runs' wall time, resumes summed
            if out["status"] == "running":  # killed mid-run: resumable from its checkpoint
                out["status"] = "interrupted"
            n = len(ds.dimensions["time"])
            if n:
                out["t"] = float(np.ma.filled(ds["time"][n - 1], np.nan))
                if "n_escaped" in ds.variables:
                    out["n_escaped"] = float(np.ma.filled(ds["n_escaped"][n - 1], np.nan))
            for name in EVENTS + TIMES + tuple(p for p, _ in PEAKS):
                if name in ds.variables:
                    out[name] = float(np.ma.filled(ds[name][...], np.nan))
            out.update(_part_peaks(ds))
            for name in ("timber_fate", "timber_deck_time"):
                if name in ds.variables:
                    out[name] = np.ma.filled(ds[name][:].astype(float), np.nan)
            return out
    except OSError as e:
        return {"status": "interrupted", "failure": f"unreadable: {e}"}


def _part_peaks(ds) -> dict:
    """A 3-D channel's ``peak_part_force_total`` (N per bridge part) as the largest over the piers
    (``peak_pier_force``) and over every part (``peak_part_force``); NaN where there is none."""
    if "peak_part_force_total" not in ds.variables:
        return {}
    names = str(getattr(ds, "bridge_parts", "")).split()

    def read(name):
        return np.asarray(np.ma.filled(ds[name][:].astype(float), np.nan), float)

    def top(a):
        a = a[np.isfinite(a)]
        return float(a.max()) if len(a) else math.nan

    v = read("peak_part_force_total")
    piers = np.array([n.startswith("pier_") for n in names], bool) if len(names) == len(v) else np.zeros(len(v), bool)
    out = {"peak_pier_force": top(v[piers]), "peak_part_force": top(v), "peak_pier_force_mean": math.nan}
    if "peak_part_force_total_mean" in ds.variables:
        out["peak_pier_force_mean"] = top(read("peak_part_force_total_mean")[piers])
    return out


def point_stats(rows: list[dict]) -> dict:
    """Probabilities with Wilson bounds and peak quantiles over the completed members of one grid point."""
    done = [r for r in rows if r["status"] == "completed"]
    st = {"n_members": len(rows), "n_completed": len(done),
          "n_failed": sum(r["status"] == "failed" for r in rows)}
    for ev in EVENTS:
        vals = [r.get(ev, math.nan) for r in done]
        ok = [v for v in vals if np.isfinite(v)]
        p, lo, hi = wilson(int(sum(v > 0.5 for v in ok)), len(ok))
        st[f"p_{ev}"], st[f"p_{ev}_low"], st[f"p_{ev}_high"] = p, lo, hi
    for name, _ in PEAKS:
        vals = np.array([r.get(name, math.nan) for r in done], float)
        vals = vals[np.isfinite(vals)]
        st[f"{name}_q"] = np.quantile(vals, QUANTILES) if len(vals) else np.full(len(QUANTILES), np.nan)
    return st


def _units(key: str) -> str:
    from ..config import SCHEMA

    node = SCHEMA
    for part in key.split("."):
        if isinstance(node, list):
            node = node[0]
            if part.isdigit():
                continue
        node = node.get(part) if isinstance(node, dict) else None
        if node is None:
            return "1"
    units = getattr(node, "units", "") or "1"
    return {"m/s": "m s-1", "m/s^2": "m s-2"}.get(units, units)


def gap_over_length(cfg) -> float:
    """The clear gap between two neighbouring piers over the log length, for a 3-D channel with two piers or more
    and a timber (the smallest gap; the first timber's length, or the middle of the drift supply's length range):
    the ratio a jam at piers scales with (docs/ensembles.md). NaN for any other scene."""
    s = cfg.scene
    if s.dimension != 3 or s.type != "channel" or len(s.bridge.piers) < 2:
        return math.nan
    if s.timbers:
        length = s.timbers[0].length
    elif s.timber_supply.times:
        length = 0.5 * (s.timber_supply.length[0] + s.timber_supply.length[1])
    else:
        return math.nan
    spans = sorted((p.z - 0.5 * p.width, p.z + 0.5 * p.width) for p in s.bridge.piers)
    gap = min(b[0] - a[1] for a, b in zip(spans[:-1], spans[1:], strict=True))
    return gap / length if length > 0 else math.nan


def _point_gap_over_length(pl) -> list[float]:
    """:func:`gap_over_length` of each grid point: the mean over its members (they agree unless a draw changes the
    length or the piers)."""
    from .spec import member_config

    vals: dict[int, list[float]] = {}
    for m in pl.members:
        vals.setdefault(m.point, []).append(gap_over_length(member_config(pl, m)))
    return [float(np.mean(vals[p])) if vals.get(p) else math.nan for p in range(len(pl.points))]


def write_summary(path, pl, rows: list[dict]) -> dict:
    """Write ``ensemble.nc`` for the plan ``pl`` and the member rows (in member order); returns the per-point
    statistics."""
    import netCDF4

    os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")
    stats = [point_stats([r for m, r in zip(pl.members, rows, strict=True) if m.point == p])
             for p in range(len(pl.points))]
    tmp = Path(str(path) + ".tmp")
    with netCDF4.Dataset(tmp, "w", format="NETCDF4") as ds:
        from .. import __version__

        ds.Conventions = "CF-1.8"
        ds.title = f"ensemble: {pl.base.title}"
        ds.source = f"mpsflood {__version__} ensemble"
        ds.config_toml = pl.base.text
        ds.config_source = pl.base.source
        ds.seed = pl.seed
        ds.members_per_point = pl.members_per_point
        ds.swept_keys = " ".join(pl.sweeps)
        ds.drawn_keys = " ".join(v.key for v in pl.varies if v.values is None)
        nm, npnt = len(pl.members), len(pl.points)
        ds.createDimension("member", nm)
        ds.createDimension("point", npnt)
        ds.createDimension("quantile", len(QUANTILES))

        swept_coords = " ".join(k for k in pl.sweeps if all(
            isinstance(pt[k], (int, float)) and not isinstance(pt[k], bool) for pt in pl.points))

        def var(name, dtype, dims, units, long_name, values, **kw):
            v = ds.createVariable(name, dtype, dims, **kw)
            v.units = units
            v.long_name = long_name
            if dims and dims[0] == "point" and swept_coords and name not in pl.sweeps and name != "point":
                v.coordinates = swept_coords  # xarray: p_jam.plot(x="scene.bridge.clearance")
            v[:] = values
            return v

        var("member", "i4", ("member",), "1", "member number (its run file is member_NNNN.nc)",
            [m.index for m in pl.members])
        var("point", "i4", ("point",), "1", "grid point of the sweeps", np.arange(npnt))
        var("quantile", "f8", ("quantile",), "1", "quantile level of the peak distributions", QUANTILES)
        var("member_point", "i4", ("member",), "1", "grid point of each member", [m.point for m in pl.members])
        for key in pl.sweeps:
            vals = [pt[key] for pt in pl.points]
            if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
                var(key, "f8", ("point",), _units(key), f"swept value of {key}", vals)
            else:  # booleans and strings, as text
                sv = ds.createVariable(key, str, ("point",))
                sv.units = "1"
                sv.long_name = f"swept value of {key}"
                for j, val in enumerate(vals):
                    sv[j] = ("true" if val else "false") if isinstance(val, bool) else str(val)
        for v in pl.varies:
            if v.values is None:
                var(v.key, "f8", ("member",), _units(v.key), f"drawn value of {v.key} ({v.perturb}, {v.mode})",
                    [m.drawn[v.key] for m in pl.members])
        sv = var("status", "i1", ("member",), "1", "member run status",
                 [STATUSES.index(r["status"]) if r["status"] in STATUSES else 2 for r in rows])
        sv.flag_values = np.arange(len(STATUSES), dtype=np.int8)
        sv.flag_meanings = " ".join(STATUSES)
        fv = ds.createVariable("failure", str, ("member",))
        fv.units = "1"
        fv.long_name = "diagnosis of a failed member (empty otherwise)"
        for i, r in enumerate(rows):
            fv[i] = r.get("failure", "") if r["status"] == "failed" else ""
        for ev in EVENTS:
            e = var(ev, "i1", ("member",), "1", f"{ev} in the member's run (-1: no outcome)",
                    [int(r[ev]) if np.isfinite(r.get(ev, math.nan)) else -1 for r in rows])
            e.flag_values = np.array([-1, 0, 1], np.int8)
            e.flag_meanings = "none false true"
        for name in TIMES:
            var(name, "f8", ("member",), "s", f"{name.replace('_', ' ')} in the member's run (NaN: never)",
                [r.get(name, math.nan) for r in rows])
        three = int(pl.base.scene.dimension) == 3
        # each dimension's own peaks: the 2-D deck's force per metre; a 3-D channel's force on each part (N)
        own = [(n, u) for n, u in PEAKS + PART_PEAKS if (u == "N") == three or n == "peak_backwater"]
        for name, units in own:
            var(name, "f8", ("member",), units, PEAK_NAMES.get(name, f"{name.replace('_', ' ')} of the member's run"),
                [r.get(name, math.nan) for r in rows])
        var("n_escaped", "f8", ("member",), "1", "fluid particles of the member's run removed after a splash out "
            "of the domain, at its last record (NaN: no record; escapes.action)", [r.get("n_escaped", math.nan)
                                                                                  for r in rows])
        var("run_wall_s", "f8", ("member",), "s", "wall time of the member's run (its resumed parts summed, each "
            "to its end or newest checkpoint; compile included; NaN: not run, or from an older mpsflood)",
            [r.get("run_wall_s", math.nan) for r in rows])
        nt = max((len(r["timber_fate"]) for r in rows if "timber_fate" in r), default=0)
        if nt:
            from ..events import FATES

            ds.createDimension("timber", nt)
            var("timber", "i4", ("timber",), "1", "timber number (1-based)", np.arange(1, nt + 1))
            fate = np.full((nm, nt), -1, np.int8)
            deck = np.full((nm, nt), np.nan)
            for i, r in enumerate(rows):
                if "timber_fate" in r:
                    fate[i] = np.where(np.isfinite(r["timber_fate"]), r["timber_fate"], -1)
                    deck[i] = r["timber_deck_time"]
            f = var("timber_fate", "i1", ("member", "timber"), "1", "fate of each timber per member (-1: none)", fate)
            f.flag_values = np.arange(-1, len(FATES), dtype=np.int8)
            f.flag_meanings = "none " + " ".join(FATES)
            var("timber_deck_time", "f8", ("member", "timber"), "s", "time each timber first reaches the deck face",
                deck)
        if not math.isnan(gap_over_length(pl.base)):
            var("gap_over_length", "f8", ("point",), "1", "clear gap between neighbouring piers over the log "
                "length at the grid point (the smallest gap; the first timber or the supply's mean length)",
                _point_gap_over_length(pl))
        var("n_completed", "i4", ("point",), "1", "completed members at the grid point",
            [s["n_completed"] for s in stats])
        var("n_failed", "i4", ("point",), "1", "failed members at the grid point", [s["n_failed"] for s in stats])
        for ev in EVENTS:
            var(f"p_{ev}", "f8", ("point",), "1", f"probability of {ev} (fraction of completed members)",
                [s[f"p_{ev}"] for s in stats])
            for side in ("low", "high"):
                var(f"p_{ev}_{side}", "f8", ("point",), "1", f"95 % Wilson score bound ({side}) of p_{ev}",
                    [s[f"p_{ev}_{side}"] for s in stats])
        for name, units in [(n, u) for n, u in own if (n, u) in PEAKS]:
            var(f"{name}_q", "f8", ("point", "quantile"), units, f"quantiles of {name} over completed members",
                np.array([s[f"{name}_q"] for s in stats]))
    os.replace(tmp, path)
    return {"points": stats}
