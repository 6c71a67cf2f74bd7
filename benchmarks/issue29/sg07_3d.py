"""configs/sg07_3d.toml: where each timber goes and when, whether one blocks the section, the jam, the backwater
1 m upstream of the deck and the forces on the deck and piers; side and plan snapshots, the timbers' x and yaw,
and a plan-view animation.

    python benchmarks/issue29/sg07_3d.py --run     # the run into out/sg07_3d.nc (about 30 min on 2 cores), then:
    python benchmarks/issue29/sg07_3d.py           # the summary and figures from the run already there

Writes benchmarks/results/sg07_3d.json, benchmarks/figures/sg07_3d_{side,plan,logs}.png and sg07_3d_plan.gif.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
from pier_jam_3d import FIG, RES, fates, snapshots  # noqa: E402

CFG = ROOT / "configs" / "sg07_3d.toml"
RUN = ROOT / "out" / "sg07_3d.nc"


def summary(path: Path) -> dict:
    with netCDF4.Dataset(path) as ds:
        t = ds["time"][:]
        res = {"t_end_s": float(t[-1]), "particles": int(ds.dimensions["particle"].size),
               "steps": int(ds["steps"][-1]), "fates": fates(ds)}
        for k in ("jam", "blocked", "overtopped"):
            if k in ds.variables:
                res[k] = bool(ds[k][...])
                v = float(ds[f"{k}_time"][...])
                res[f"{k}_time_s"] = v if np.isfinite(v) else None
        if "peak_backwater" in ds.variables:
            res["peak_backwater_m"] = float(ds["peak_backwater"][...])
        yaw = np.degrees(np.unwrap(ds["timber_yaw"][:], axis=0))
        res["yaw_max_abs_deg"] = [float(v) for v in np.abs(yaw).max(axis=0)]
        pt, pv = ds["probe_time"][:], ds["probe_upstream"][:]
        parts = ds.bridge_parts.split()
        fx = ds["bridge_part_force_x"][:]
        windows = []
        for a in np.arange(0.0, float(t[-1]) - 1e-9, 1.0):
            w = (pt >= a) & (pt < a + 1.0)
            r = (t >= a) & (t < a + 1.0)
            span = [float(a), min(float(a + 1.0), float(t[-1]))]
            windows.append({"t_s": span, "gauge_upstream_mean_m": float(pv[w].mean()),
                            "gauge_upstream_max_m": float(pv[w].max()),
                            "force_x_kN": {p: float(fx[r, i].mean()) / 1e3 for i, p in enumerate(parts)}})
        res["windows"] = windows
        res["n_escaped"] = int(np.ma.masked_invalid(ds["n_escaped"][:]).compressed()[-1])
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", action="store_true", help="run configs/sg07_3d.toml first (into out/sg07_3d.nc)")
    ap.add_argument("--file", type=Path, default=RUN, help="the run's file (default out/sg07_3d.nc)")
    ap.add_argument("--wall", type=float, default=None,
                    help="the wall time (s) of the run that made --file, as its completion line printed")
    args = ap.parse_args()
    exe = Path(sys.executable).with_name("mpsflood")  # the CLI of the environment running this script
    wall = args.wall
    if args.run:
        args.file.parent.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        subprocess.run([str(exe), "run", str(CFG), "-o", str(args.file), "--overwrite"], check=True)
        wall = time.perf_counter() - t0
    res = summary(args.file)
    if wall is not None:
        res["wall_s"] = round(wall, 1)
    RES.mkdir(parents=True, exist_ok=True)
    (RES / "sg07_3d.json").write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps(res, indent=2))
    for p in snapshots(args.file, CFG, "sg07_3d", (0.0, 2.0, 4.0, res["t_end_s"]), 1.5):
        print("wrote", p)
    gif = FIG / "sg07_3d_plan.gif"
    subprocess.run([str(exe), "animate", str(args.file), "-o", str(gif), "--view", "plan", "--color", "speed",
                    "--every", "2", "--size", "720x200", "--no-progress"], check=True)
    print("wrote", gif)


if __name__ == "__main__":
    main()
