"""The paper's three cases as placement ensembles per pressure setting (``mpsflood bench --only paper_cases``).

One run of a channel case is a draw: its outcome turns on centimetres (a timber's top clears the deck by about
2 cm) and on the pressure spikes of timber-deck contacts, so a scheme is judged here by how often its members
show what Gotoh, Sakai & Hayashi (2002) show. Each setting of :data:`SETTINGS` runs the config's own
``[ensemble]`` (each timber's x drawn within +-0.1 m, the same draws for every setting) of ``sg07``, ``sg05``
and ``sg07_jam`` (bridge force every 0.01 s for the load's noise), without per-particle output, and counts per
member (:func:`member_outcome`):

- sg07 (paper Fig. 2): all four timbers pass under the deck (past its upstream face and below its underside at
  the end, never on top; the slow test's check) and the deck is overtopped ("some lump of water ... runs up
  onto the bridge" during 4.2-6.2 s);
- sg05 (Fig. 4): the section under the deck is blocked at 2.70 s (within 0.05 s, the paper's time);
- sg07_jam (Fig. 3): timbers 3 and 4 carried onto the deck (centre over it and above its top at a 0.1 s
  record, the slow test's check), and the bridge force's noise (:func:`mpsflood.bench.noise`) over 3-4 s under
  half its mean (issue 15's target), from the record step's force and, beside it, from the interval mean
  (``bridge_force_mean_x``: the force averaged over the steps since the last record).
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

CASES = ("sg07", "sg05", "sg07_jam")
SETTINGS = (
    ("incompressible (default)", ("pressure.sound_speed_factor=0",)),
    ("c = 4.2 sqrt(2 g H)", ("pressure.sound_speed_factor=4.2",)),
    ("c = 4.2 sqrt(2 g H), mean reference", ("pressure.sound_speed_factor=4.2", "pressure.compression_reference=mean")),
    ("c = 8 sqrt(2 g H), mean reference", ("pressure.sound_speed_factor=8", "pressure.compression_reference=mean")),
)
CASE_EXTRA = {"sg07_jam": ("time.output_interval=0.01",)}
PAPER_BLOCK_TIME = 2.70  # s, sg05: the second timber blocks the section under the deck (paper, Fig. 4)


def member_outcome(path) -> dict:
    """What one member's run file shows (see the module's list); ``status`` other than 'completed' leaves the
    rest out."""
    import netCDF4

    from ..config import from_embedded
    from ..ensemble.stats import read_member
    from ..scene import channel_layout
    from .common import noise

    m = read_member(path)  # status, events, event times and peaks, as the ensemble summary reads them
    out = {"status": m["status"]}
    if out["status"] != "completed":
        return out
    cfg = from_embedded(m["config_toml"])
    x0, x1, y0, y1 = channel_layout(cfg)["bridge"]
    with netCDF4.Dataset(path) as ds:
        t = np.ma.filled(ds["time"][:], np.nan)
        tx, ty, ang, fx = (np.ma.filled(ds[k][:], np.nan)
                           for k in ("timber_x", "timber_y", "timber_angle", "bridge_force_x"))
        # the force averaged over the steps since the last record (a run file from before it: the record's own)
        fm = np.ma.filled(ds["bridge_force_mean_x"][:], np.nan) if "bridge_force_mean_x" in ds.variables else fx
    on = (tx > x0) & (tx < x1) & (ty > y1)  # centre over the deck and above its top
    tenth = np.abs(t * 10 - np.round(t * 10)) < 1e-6  # the 0.1 s records (the slow tests' record times)
    window = (t >= 3.0 - 1e-9) & (t <= 4.0 + 1e-9)
    fx, fm = fx[window], fm[window]
    dense = fx.size > 5 and np.median(np.diff(t)) <= 0.02 + 1e-9
    out.update({
        "through": bool(((tx[-1] > x0) & (ty[-1] < y0)).all() and not on.any()),
        "onto_deck": [bool(v) for v in on[tenth].any(axis=0)],
        "jam": m["jam"] > 0.5, "blocked_time": m["blocked_time"],
        "overtopped": m["overtopped"] > 0.5, "overtopped_time": m["overtopped_time"],
        "peak_backwater": m["peak_backwater"], "peak_bridge_force": m["peak_bridge_force"],
        "pitch_deg": float(np.degrees(np.median(np.nanmax(np.abs(ang), axis=0)))),
        "force_mean": float(np.mean(fx)) if fx.size else math.nan,
        # the noise needs records a few steps apart (the jam's 0.01 s); 0.1 s records would alias it
        "force_noise": noise(fx) if dense else math.nan,
        # the same from the interval mean (stop 48's series): what the record step's sampling adds is left out
        "force_mean_mean": float(np.mean(fm)) if fm.size else math.nan,
        "force_mean_noise": noise(fm) if dense else math.nan,
    })
    return out


def paper_match(case: str, o: dict) -> bool:
    """Does the member show the paper's picture of ``case`` (the module's list)?"""
    if o.get("status") != "completed":
        return False
    if case == "sg07":
        return o["through"] and not o["jam"] and o["overtopped"]
    if case == "sg05":
        return abs(o["blocked_time"] - PAPER_BLOCK_TIME) < 0.05
    return o["onto_deck"][2] and o["onto_deck"][3]


def paper_case_ensembles(cases=CASES, settings=SETTINGS, members=None, extra=(), workers=None, log=print) -> list:
    """Per (case, setting): the members' outcomes and the counts of the module's list. ``extra``: overrides for
    every run (the smoke slice shortens them)."""
    from ..ensemble.run import run_ensemble
    from ..ensemble.spec import plan
    from .common import ROOT_CONFIGS

    rows = []
    for case in cases:
        text = (ROOT_CONFIGS / f"{case}.toml").read_text(encoding="utf-8")
        for label, ov in settings:
            t0 = time.perf_counter()
            ovs = [*ov, *CASE_EXTRA.get(case, ()), "output.particles=false", *extra]
            pl = plan(text, ovs, f"{case}.toml", members)
            with tempfile.TemporaryDirectory(prefix=f"mpsflood-{case}-") as tmp:
                run_ensemble(pl, tmp, workers=workers, log=lambda s: None)
                outs = [member_outcome(Path(tmp) / f"{m.name}.nc") for m in pl.members]
            done = [o for o in outs if o["status"] == "completed"]
            ratios = [o["force_noise"] / o["force_mean"] for o in done
                      if math.isfinite(o["force_noise"]) and o["force_mean"] > 0]
            ratios_m = [o["force_mean_noise"] / o["force_mean_mean"] for o in done
                        if math.isfinite(o["force_mean_noise"]) and o["force_mean_mean"] > 0]
            row = {"case": case, "setting": label, "overrides": list(ov), "members": len(outs),
                   "completed": len(done), "paper": sum(paper_match(case, o) for o in done),
                   "through": sum(o["through"] for o in done), "jam": sum(o["jam"] for o in done),
                   "blocked": sum(math.isfinite(o["blocked_time"]) for o in done),
                   "overtopped": sum(o["overtopped"] for o in done),
                   "onto_deck": [sum(o["onto_deck"][k] for o in done) for k in range(4)],
                   "noise_under_half": sum(r < 0.5 for r in ratios),
                   "noise_ratio_mean": float(np.mean(ratios)) if ratios else math.nan,
                   "noise_under_half_interval_mean": sum(r < 0.5 for r in ratios_m),
                   "noise_ratio_interval_mean": float(np.mean(ratios_m)) if ratios_m else math.nan,
                   "wall_s": time.perf_counter() - t0, "outcomes": outs}
            rows.append(row)
            if log is not None:
                log(f"  {case:9s} {label:38s} paper's picture in {row['paper']} / {row['completed']}  "
                    f"[{row['wall_s']:.0f} s]")
    return rows


def _times(outs, key):
    v = sorted(o[key] for o in outs if o.get("status") == "completed" and math.isfinite(o[key]))
    return ", ".join(f"{x:.1f}" for x in v) if v else "never"


def markdown(rows) -> str:
    out = ["| case | setting | paper's picture | outcomes (members) | bridge force 3-4 s: noise / mean (record "
           "step) | the same, interval mean |",
           "|---|---|---|---|---|---|"]
    what = {"sg07": "through, overtopped", "sg05": "blocked at 2.70 s", "sg07_jam": "timbers 3 and 4 onto deck"}
    for r in rows:
        outs = r["outcomes"]
        if r["case"] == "sg07":
            desc = (f"all through {r['through']}, jam {r['jam']}, overtopped {r['overtopped']}; peak backwater "
                    f"{_q(outs, 'peak_backwater', '.2f')} m, median pitch {_q(outs, 'pitch_deg', '.0f')} deg")
        elif r["case"] == "sg05":
            when = _times(outs, "blocked_time")
            desc = f"blocked {r['blocked']}" + (f" (at {when} s)" if r["blocked"] else "") + f", jam {r['jam']}"
        else:
            desc = (f"jam {r['jam']}, overtopped {r['overtopped']}; timber 3 onto deck {r['onto_deck'][2]}, "
                    f"4 {r['onto_deck'][3]}")
        load = (f"{r['noise_ratio_mean']:.2f} (under 0.5 in {r['noise_under_half']})"
                if math.isfinite(r["noise_ratio_mean"]) and r["case"] == "sg07_jam" else "")
        nm = r.get("noise_ratio_interval_mean", math.nan)
        load_m = (f"{nm:.2f} (under 0.5 in {r['noise_under_half_interval_mean']})"
                  if math.isfinite(nm) and r["case"] == "sg07_jam" else "")
        out.append(f"| {r['case']} | {r['setting']} | {what[r['case']]}: {r['paper']} / {r['completed']} | {desc} | "
                   f"{load} | {load_m} |")
    return "\n".join(out)


def _q(outs, key, fmt):
    v = [o[key] for o in outs if o.get("status") == "completed" and math.isfinite(o[key])]
    return f"{min(v):{fmt}}-{max(v):{fmt}}" if v else "-"


TITLE = "paper cases: sg07, sg05 and sg07_jam as placement ensembles per pressure setting:"


def section(smoke: bool) -> list:
    """The bench section: every case and setting, or (smoke) one sg05 member per setting to 0.5 s, when no timber
    has reached the deck yet."""
    if smoke:
        return paper_case_ensembles(("sg05",), members=1, extra=["time.end=0.5"], workers=1)
    return paper_case_ensembles()
