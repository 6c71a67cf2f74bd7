"""How much of an ensemble's peak pier force is single-record pressure spikes (issue 39; exploratory, chosen after
the spikes were seen in a run's series).

A 3-D channel writes each bridge part's pressure force at the record's step (``bridge_part_force``), and the
timbers' contact as its mean since the last record (``bridge_part_contact``); the events' peak is the largest
magnitude of their sum after a trailing moving average over ``events.average_window`` (0.3 s: 3 records). An MPS
pressure spike at a record's step then sets the peak. This reads each completed member's peak as the events do,
and again with the pressure series' single-record spikes removed (a 3-point running median of each component,
the contact left as it is), and prints their ratio and the medians by jam.

    python benchmarks/pier_force_spikes.py out/frag3d
"""

from __future__ import annotations

import glob
import os
import sys

import netCDF4
import numpy as np
from scipy.signal import medfilt

from mpsflood.events import peak_part_forces


def peaks(path, window=0.3, t_end=None):
    """(peak pier force, the same without the pressure's single-record spikes, jam) of one run file (N), over its
    records up to ``t_end`` (default: all); the events' peak (:func:`mpsflood.events.peak_part_forces`) of the
    total, and of the despiked pressure plus the contact."""
    with netCDF4.Dataset(path) as ds:
        t = np.asarray(ds["time"][:], float)
        keep = t <= (t[-1] if t_end is None else t_end) + 1e-9
        piers = [k for k, name in enumerate(str(ds.bridge_parts).split()) if name.startswith("pier_")]
        total = [np.asarray(ds[f"bridge_part_total_{a}"][:], float)[keep][:, piers] for a in "xyz"]
        press = [np.asarray(ds[f"bridge_part_force_{a}"][:], float)[keep][:, piers] for a in "xyz"]
        jam = float(ds["jam"][...])
    clean = [np.apply_along_axis(medfilt, 0, p, 3) + (f - p) for p, f in zip(press, total, strict=True)]
    raw = peak_part_forces(t[keep], *total, window)[0]
    return float(raw.max()), float(peak_part_forces(t[keep], *clean, window)[0].max()), jam


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    rows = []
    for f in sorted(glob.glob(os.path.join(argv[0], "member_*.nc"))):
        with netCDF4.Dataset(f) as ds:
            if getattr(ds, "status", "") != "completed":
                continue
        rows.append(peaks(f))
    r = np.array(rows)
    ratio = r[:, 0] / r[:, 1]
    print(f"{len(r)} members: peak pier force / the same without the pressure's single-record spikes: median "
          f"{np.median(ratio):.3f}, above 1.1 in {(ratio > 1.1).sum()}, above 1.3 in {(ratio > 1.3).sum()}, "
          f"largest {ratio.max():.2f}")
    for j, name in ((0, "log passed"), (1, "log held")):
        s = r[r[:, 2] == j]
        if len(s):
            print(f"  {name} ({len(s)}): median peak {np.median(s[:, 0]) / 1e3:.2f} kN, without the spikes "
                  f"{np.median(s[:, 1]) / 1e3:.2f} kN")


if __name__ == "__main__":
    main()
