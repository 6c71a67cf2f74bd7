"""The bridge from a drawing against the same bridge from boxes (issue 38, item 1): runs
configs/mesh_bridge_3d.toml (its piers read from configs/meshes/two_piers.stl) and pier_jam_3d.toml without timbers
and with square piers (the bridge the drawing is of), each in a process of its own, then compares the water depth at
the two gauges, the width-mean depth 1 m upstream of the deck, the deck's force and the piers' total force (the
mesh's one part against the boxes' two piers: pier_0 + pier_1 in files before December 25, 2026, pier_1 + pier_2
since) over the records:

    NUMBA_NUM_THREADS=1 python benchmarks/issue38/mesh_vs_boxes.py [L0] [END] [OUTDIR]   (default 0.1 m, 1.0 s)

Prints a table and writes OUTDIR/mesh_vs_boxes.json (default benchmarks/results/issue38)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
CFG = ROOT / "mpsflood" / "configs"


def run(label, config, sets, out):
    cmd = [sys.executable, "-m", "mpsflood.cli", "run", str(config), "-o", str(out), "--overwrite", "--no-progress"]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode:
        raise SystemExit(f"{label}: exit {p.returncode}\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    return time.perf_counter() - t0


def series(path):
    with netCDF4.Dataset(path) as ds:
        parts = ds.bridge_parts.split()
        tot = np.asarray(ds["bridge_part_total_x"][:])
        pt = np.asarray(ds["probe_time"][:])
        return {"time": np.asarray(ds["time"][:]), "parts": parts,
                "deck_x": tot[:, parts.index("deck")],
                "piers_x": tot[:, [k for k, n in enumerate(parts) if n != "deck"]].sum(axis=1),
                "depth_mean": np.asarray(ds["depth"][:])[:, int(np.argmin(np.abs(np.asarray(ds["x_station"][:])
                                                                                     - 6.0)))],
                "probe_time": pt, "upstream": np.asarray(ds["probe_upstream"][:]),
                "approach": np.asarray(ds["probe_approach"][:]), "n": len(ds.dimensions["particle"])}


def main(argv=None):
    """``--compare`` as the first argument: compare the files already in OUTDIR without running."""
    argv = sys.argv[1:] if argv is None else argv
    only_compare = bool(argv) and argv[0] == "--compare"
    argv = argv[1:] if only_compare else argv
    l0 = float(argv[0]) if argv else 0.1
    end = float(argv[1]) if len(argv) > 1 else 1.0
    outdir = Path(argv[2]) if len(argv) > 2 else ROOT / "benchmarks" / "results" / "issue38"
    outdir.mkdir(parents=True, exist_ok=True)
    common = [f"particles.l0={l0}", f"time.end={end}", "output.particles=false"]
    walls = {"mesh": float("nan"), "boxes": float("nan")} if only_compare else {
        "mesh": run("mesh", CFG / "mesh_bridge_3d.toml", common, outdir / "mesh.nc"),
        "boxes": run("boxes", CFG / "pier_jam_3d.toml", common + [
            "scene.timbers=[]", "scene.bridge.piers.1.shape=rectangle", "scene.bridge.piers.2.shape=rectangle"],
            outdir / "boxes.nc")}
    a, b = series(outdir / "mesh.nc"), series(outdir / "boxes.nc")
    late = a["time"] >= 0.5 * end - 1e-9
    plate = a["probe_time"] >= 0.5 * end - 1e-9
    rows = {}
    for key in ("upstream", "approach"):  # the probes sample every step, and the two runs' steps differ
        b[key] = np.interp(a["probe_time"], b["probe_time"], b[key])
    for key, sel in (("upstream", plate), ("approach", plate), ("depth_mean", late), ("deck_x", late),
                     ("piers_x", late)):
        d = np.abs(a[key][sel] - b[key][sel])
        rows[key] = {"mesh_mean": float(a[key][sel].mean()), "boxes_mean": float(b[key][sel].mean()),
                     "max_abs_difference": float(d.max())}
    res = {"l0": l0, "end": end, "window": f"t >= {0.5 * end:g} s", "wall_s": walls, "parts_mesh": a["parts"],
           "parts_boxes": b["parts"], "rows": rows}
    (outdir / "mesh_vs_boxes.json").write_text(json.dumps(res, indent=1))
    print(f"l0 = {l0} m, to {end} s; over t >= {0.5 * end:g} s (wall {walls['mesh']:.0f} s and {walls['boxes']:.0f} s)")
    print(f"parts: mesh {a['parts']}, boxes {b['parts']}")
    print("| quantity | mesh | boxes | largest difference |\n|---|---|---|---|")
    units = {"upstream": "m", "approach": "m", "depth_mean": "m", "deck_x": "N", "piers_x": "N"}
    for k, r in rows.items():
        print(f"| {k} ({units[k]}) | {r['mesh_mean']:.4g} | {r['boxes_mean']:.4g} | {r['max_abs_difference']:.3g} |")


if __name__ == "__main__":
    main()
