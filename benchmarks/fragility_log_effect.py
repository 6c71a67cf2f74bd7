"""What the log adds to the stream's own rise at the choked piers (issue 39): each fragility member against the
same scene without a log (benchmarks/issue39/choke_baseline_3d.toml), over the members' window, 0-3 s.

The measures were fixed before the baseline was read: the log's backwater is the member's width-mean depth over
the reach upstream of the deck (``events.backwater_reach``, as ``peak_backwater``) at the members' last record
(3 s, where every member's peak lies) minus the baseline's at the same time; the log's pier force is the member's
peak pier force (the larger pier's total, the water's pressure and the log's contact, after the events' moving
average) minus the baseline's over the same window. Printed per gap / length and fate: the members, and the
median (min-max) of each.

    python benchmarks/fragility_log_effect.py out/choke_baseline_3d.nc out/frag3d
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import netCDF4
import numpy as np
from fragility_resolution import GAP, member_values  # benchmarks/, the script's own folder

from mpsflood import config
from mpsflood.events import peak_part_forces


def series(path, t_end=None):
    """(t, reach-mean depth, peak pier force over [0, t_end], config) of one run file."""
    with netCDF4.Dataset(path) as ds:
        cfg = config.from_embedded(ds.getncattr("config_toml"))
        t = np.asarray(ds["time"][:], float)
        xs = np.asarray(ds["x_station"][:], float)
        dep = np.asarray(ds["depth"][:], float)
        names = str(ds.bridge_parts).split()
        f = [np.asarray(ds[f"bridge_part_total_{a}"][:], float) for a in "xyz"]
    x0, reach = cfg.scene.bridge.x, cfg.events.backwater_reach
    sel = (xs >= x0 - reach - 1e-9) & (xs < x0)
    h = dep[:, sel].mean(axis=1)
    keep = t <= (t[-1] if t_end is None else t_end) + 1e-9
    peaks, _ = peak_part_forces(t[keep], *(a[keep] for a in f), cfg.events.average_window)
    piers = [k for k, n in enumerate(names) if n.startswith("pier_")]
    return t, h, float(np.nanmax(peaks[piers])), cfg


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    base, folder = argv[0], argv[1]
    rows = defaultdict(list)
    t_end = None
    for path in sorted(Path(folder).glob("member_*.nc")):
        with netCDF4.Dataset(path) as ds:
            if getattr(ds, "status", "") != "completed":
                continue
            jam = float(ds["jam"][...])
            length = member_values(ds.getncattr("config_toml"))[1]
        t, h, force, _ = series(path)
        t_end = t[-1] if t_end is None else t_end
        rows[(round(GAP / length, 3), "held" if jam > 0.5 else "passed")].append((t[-1], h[-1], force))
    tb, hb, fb, _ = series(base, t_end)
    k = int(np.argmin(np.abs(tb - t_end)))
    print(f"baseline (no log) at {tb[k]:.1f} s: reach-mean depth {hb[k]:.3f} m; peak pier force over 0-{t_end:.1f} s "
          f"{fb / 1e3:.2f} kN")
    print("| gap / length | fate | members | the log's backwater at 3 s, m: median (min-max) | "
          "the log's peak pier force, kN: median (min-max) |")
    print("|---|---|---|---|---|")
    for key in sorted(rows):
        v = np.array(rows[key])
        dh, df = v[:, 1] - hb[k], (v[:, 2] - fb) / 1e3
        print(f"| {key[0]:.2f} | {key[1]} | {len(v)} | {np.median(dh):+.3f} ({dh.min():+.3f} to {dh.max():+.3f}) | "
              f"{np.median(df):+.2f} ({df.min():+.2f} to {df.max():+.2f}) |")


if __name__ == "__main__":
    main()
