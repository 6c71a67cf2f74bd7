"""Bench section ``output``: file size and write time of a run's records with and without ``output.compress``.

The records of one sg07 run are written again through :class:`mpsflood.output.netcdf.Writer`, once per setting,
so every setting writes exactly the same values; the time is the wall time of ``Writer.write`` (the HDF5 write
and flush of one record), the size that of the finished file.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

SETTINGS = (("off", False, 1), ("zlib 1", True, 1), ("zlib 4", True, 4), ("zlib 9", True, 9))


def _records(path):
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        n = len(ds.dimensions["time"])
        names = [v for v, var in ds.variables.items() if var.dimensions and var.dimensions[0] == "time"]
        for k in range(n):
            yield {name: np.asarray(ds[name][k]) for name in names}


def output_costs(config_path, end: float, workdir=None) -> list[dict]:
    """Run ``config_path`` to ``end`` s once, then rewrite its records per setting; one row per setting."""
    own = workdir is None
    tmp = Path(workdir or tempfile.mkdtemp(prefix="mpsflood-output-"))
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        return _costs(config_path, end, tmp)
    finally:
        if own:
            shutil.rmtree(tmp, ignore_errors=True)


def _costs(config_path, end, tmp: Path) -> list[dict]:
    from ..config import load
    from ..output.netcdf import Writer
    from ..scene import build
    from ..simulation import Simulation

    src = tmp / "source.nc"
    cfg = load(config_path, [f"time.end={end}"])
    sim = Simulation(cfg)
    w = Writer(src, cfg, sim.scene, len(sim.scene.bodies), True)
    try:
        sim.run(w)
    finally:
        w.close()
    rows = []
    scene = build(cfg)
    for label, on, level in SETTINGS:
        cfg_s = load(config_path, [f"time.end={end}", f"output.compress={'true' if on else 'false'}",
                                   f"output.complevel={level}"])
        path = tmp / f"out_{label.replace(' ', '')}.nc"
        w = Writer(path, cfg_s, scene, len(scene.bodies), True)
        spent, n = 0.0, 0
        for rec in _records(src):
            t0 = time.perf_counter()
            w.write(rec)
            spent += time.perf_counter() - t0
            n += 1
        w.close()
        rows.append({"setting": label, "records": n, "particles": len(scene.pos),
                     "size_mb": os.path.getsize(path) / 1e6, "write_ms_per_record": 1e3 * spent / n})
        path.unlink()
    src.unlink()
    return rows


def markdown(rows) -> str:
    if not rows:
        return ""
    base = rows[0]
    out = [f"sg07 records ({base['records']} records of {base['particles']} particles), written again per setting:",
           "", "| output.compress | file (MB) | size vs off | write (ms/record) |", "|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['setting']} | {r['size_mb']:.1f} | {r['size_mb'] / base['size_mb']:.2f} | "
                   f"{r['write_ms_per_record']:.1f} |")
    return "\n".join(out)
