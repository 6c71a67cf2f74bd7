"""ParaView and spreadsheet export of a run's particle records.

VTK: one XML PolyData file (``.vtp``, written by VTK's own ``vtkXMLPolyDataWriter``, binary, zlib) per record,
with one vertex cell per particle, and a ``.pvd`` collection listing the files with their times, so ParaView
opens the whole run as one time series. Point data: ``kind`` (flag values as in the NetCDF file), ``body``
(timber number, -1 for none), ``pressure`` (Pa), ``velocity`` (m/s, a 3-vector with z = 0), ``speed`` (m/s).
Points lie in the bed-aligned frame (x down the bed, y normal to it, z = 0; a 3-D run: z across, the velocity's
third component w). Timbers and walls are told apart
by ``kind`` and ``body`` (ParaView: Threshold on ``kind``).

CSV: one file per record, columns x, y, u, v, speed, p, kind, body; a 3-D run's with z after y and w after v.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import kinds as K
from .reader import Run

FORMATS = ("vtk", "csv")
CSV_COLUMNS = ("x_m", "y_m", "u_m_s", "v_m_s", "speed_m_s", "p_Pa", "kind", "body")
CSV_COLUMNS_3D = ("x_m", "y_m", "z_m", "u_m_s", "v_m_s", "w_m_s", "speed_m_s", "p_Pa", "kind", "body")


def _polydata(rec: dict, body: np.ndarray):
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData

    n = len(rec["x"])
    xyz = np.zeros((n, 3))
    xyz[:, 0] = rec["x"]
    xyz[:, 1] = rec["y"]
    if "z" in rec:  # a 3-D run
        xyz[:, 2] = rec["z"]
    pts = vtkPoints()
    pts.SetData(numpy_to_vtk(xyz, deep=True))
    verts = vtkCellArray()
    offsets = numpy_to_vtkIdTypeArray(np.arange(n + 1, dtype=np.int64), deep=True)
    conn = numpy_to_vtkIdTypeArray(np.arange(n, dtype=np.int64), deep=True)
    verts.SetData(offsets, conn)
    poly = vtkPolyData()
    poly.SetPoints(pts)
    poly.SetVerts(verts)
    vel = np.zeros((n, 3))
    vel[:, 0] = rec["u"]
    vel[:, 1] = rec["v"]
    if "w" in rec:
        vel[:, 2] = rec["w"]
    fields = {
        "kind": rec["kind"].astype(np.int8),
        "body": body.astype(np.int16),
        "pressure": rec["p"].astype(np.float32),
        "velocity": vel.astype(np.float32),
        "speed": rec["speed"].astype(np.float32),
    }
    pd = poly.GetPointData()
    for name, arr in fields.items():
        va = numpy_to_vtk(np.ascontiguousarray(arr), deep=True)
        va.SetName(name)
        pd.AddArray(va)
    pd.SetActiveScalars("pressure")
    pd.SetActiveVectors("velocity")
    return poly


def _write_vtp(poly, path: Path) -> None:
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    w = vtkXMLPolyDataWriter()
    w.SetFileName(str(path))
    w.SetInputData(poly)
    w.SetDataModeToAppended()
    w.SetCompressorTypeToZLib()
    if not w.Write():
        raise OSError(f"VTK could not write {path}")


def clean_digits(times) -> int:
    """The fewest decimals (at most 9) that give every time within 1e-9 s of itself: the output interval's
    precision (records every 0.1 s print as 0.3, not 0.30000000000000004)."""
    for d in range(10):
        if all(abs(round(float(t), d) - float(t)) <= 1e-9 * max(1.0, abs(float(t))) for t in times):
            return d
    return 12


def _write_pvd(entries: list[tuple[float, str]], path: Path) -> None:
    """The collection file ParaView reads as a time series (a list of file names and times)."""
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    d = clean_digits([t for t, _ in entries])
    for t, name in entries:
        ET.SubElement(coll, "DataSet", timestep=repr(round(float(t), d)), group="", part="0", file=name)
    ET.indent(root)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def _write_csv(rec: dict, body: np.ndarray, path: Path) -> None:
    names = CSV_COLUMNS_3D if "z" in rec else CSV_COLUMNS
    cols = np.column_stack([rec[c.split("_")[0] if c != "p_Pa" else "p"] for c in names[:-2]] + [rec["kind"], body])
    kinds = ", ".join(f"{c} {n}" for c, n in enumerate(K.NAMES))
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"# mpsflood record, t = {rec['time']:.6g} s; kind: {kinds}; body: timber number (0-based), -1 none\n")
        f.write(",".join(names) + "\n")
        np.savetxt(f, cols, fmt=["%.7g"] * (len(names) - 2) + ["%d", "%d"], delimiter=",")


def export(run: Run, outdir, indices: list[int], fmt: str = "vtk",
           progress: Callable[[int], None] | None = None) -> list[Path]:
    """Write the records ``indices`` of ``run`` into ``outdir``; returns the files written (the .pvd last)."""
    if fmt not in FORMATS:
        raise ValueError(f"format {fmt!r}: allowed is one of {', '.join(FORMATS)}")
    run.require_particles("export")
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    stem = Path(run.path).stem
    body = run.body
    files: list[Path] = []
    entries: list[tuple[float, str]] = []
    width = max(4, len(str(max(indices, default=0))))
    for k in indices:
        rec = run.record(k)
        if fmt == "vtk":
            path = out / f"{stem}_{k:0{width}d}.vtp"
            _write_vtp(_polydata(rec, body), path)
            entries.append((rec["time"], path.name))
        else:
            path = out / f"{stem}_{k:0{width}d}.csv"
            _write_csv(rec, body, path)
        files.append(path)
        if progress is not None:
            progress(1)
    if fmt == "vtk":
        pvd = out / f"{stem}.pvd"
        _write_pvd(entries, pvd)
        files.append(pvd)
    return files
