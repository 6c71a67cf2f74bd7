"""Keep an ensemble's finished members past the session: each completed member file copied without its checkpoint.

A 3-D member's run file holds its checkpoint (every particle's state, twice: some 27 MB at l0 = 0.1 m) beside its
series and outcomes (some hundred kB). This copies each completed ``member_NNNN.nc`` of SRC into DST without the
checkpoint's variables (``ckpt_*``) and writes its outcomes again with this mpsflood (so that outcomes added since
the member ran, such as the interval-mean pier force, are in it). Copied back into the ensemble's folder, such a
file is a completed member: the next ``mpsflood ensemble`` of the same command skips it and runs the rest, and
``benchmarks/fragility_resolution.py`` reads it. Members already in DST are left as they are. (A new ensemble
can drop its members' checkpoints as they complete: ``mpsflood ensemble ... --drop-checkpoints``.)

    python benchmarks/compact_members.py /work/runs/fragility_resolution_3d \\
        benchmarks/results/issue39/fragility_resolution_3d
    cp benchmarks/results/issue39/fragility_resolution_3d/member_*.nc /work/runs/fragility_resolution_3d/  # resume
"""

from __future__ import annotations

import sys
from pathlib import Path

import netCDF4

from mpsflood import config
from mpsflood.ensemble.stats import read_member
from mpsflood.output.netcdf import drop_checkpoint, write_run_events


def compact(src: Path, dst: Path) -> None:
    """Copy ``src`` to ``dst`` without the checkpoint (:func:`mpsflood.output.netcdf.drop_checkpoint`), then detect
    and write its outcomes again (into the copy; ``dst`` appears only once whole)."""
    tmp = dst.with_name(dst.name + ".part")
    drop_checkpoint(src, tmp)
    with netCDF4.Dataset(tmp, "a") as ds:
        write_run_events(ds, config.from_embedded(str(ds.config_toml)))
    tmp.replace(dst)


def main(src: str, dst: str) -> None:
    out = Path(dst)
    out.mkdir(parents=True, exist_ok=True)
    for path in sorted(Path(src).glob("member_*.nc")):
        target = out / path.name
        if target.exists() or read_member(path)["status"] != "completed":
            continue
        compact(path, target)
        row = read_member(target)
        if row["status"] != "completed":
            sys.exit(f"{target}: reads back as {row['status']}")
        pf, pm = (row.get(k, float("nan")) / 1e3 for k in ("peak_pier_force", "peak_pier_force_mean"))
        print(f"{path.name}: {path.stat().st_size / 1e6:.1f} MB -> {target.stat().st_size / 1e3:.0f} kB, peak pier "
              f"force {pf:.2f} kN (interval mean {pm:.2f})")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(*sys.argv[1:])
