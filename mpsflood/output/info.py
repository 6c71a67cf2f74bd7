"""``mpsflood info``: what a run file holds, as a few lines of text."""

from __future__ import annotations

import os

import numpy as np

from .reader import Run, var_values


def _size(nbytes: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if nbytes < 1000 or unit == "GB":
            return f"{nbytes:.0f} {unit}" if unit == "B" else f"{nbytes:.1f} {unit}"
        nbytes /= 1000
    return ""  # pragma: no cover


def _flag_text(var, vals) -> list[str]:
    meanings = str(getattr(var, "flag_meanings", "")).split()
    flags = list(np.atleast_1d(getattr(var, "flag_values", [])))
    out = []
    for v in np.atleast_1d(vals):
        out.append(meanings[flags.index(v)] if v in flags and len(meanings) == len(flags) else f"{v}")
    return out


def _events(run: Run) -> list[str]:
    """Scalar, per-timber and per-bridge-part variables that are not coordinates: the run's outcomes, where it has
    them (a part's value after its name, from the attribute ``bridge_parts``)."""
    ds = run.ds
    lines = []
    parts = str(getattr(ds, "bridge_parts", "")).split()
    for name, var in ds.variables.items():
        dims = set(var.dimensions)
        if not (dims <= {"timber"} or dims == {"bridge_part"}) or name in ds.dimensions:
            continue
        vals = var_values(var)
        units = getattr(var, "units", "")
        if hasattr(var, "flag_values"):
            shown = ", ".join(_flag_text(var, vals))
        elif dims == {"bridge_part"} and len(parts) == np.size(vals):
            shown = ", ".join(f"{p} {v:.4g}" for p, v in zip(parts, np.atleast_1d(vals), strict=True))
        else:
            shown = ", ".join(f"{v:.4g}" if np.issubdtype(np.asarray(v).dtype, np.floating) else f"{v}"
                              for v in np.atleast_1d(vals))
        unit = f" {units}" if units not in ("", "1") else ""
        lines.append(f"  {name:20s} {shown}{unit}")
    return lines


def _software(ds) -> list[str]:
    """The versions, thread count and platform the run was made with (what a rerun is judged against)."""
    from .netcdf import SOFTWARE

    attrs = set(ds.ncattrs())
    names = [f"{n} {getattr(ds, n + '_version')}" for n in SOFTWARE if f"{n}_version" in attrs]
    if not names:
        return []
    if "python_version" in attrs:
        names.append(f"Python {ds.python_version}")
    out = [f"  software    {', '.join(names)}"]
    if "numba_threads" in attrs:
        out.append(f"  threads     {int(ds.numba_threads)} (numba)")
    if "platform" in attrs:
        out.append(f"  platform    {ds.platform}")
    return out


def summary(run: Run) -> str:
    ds = run.ds
    cfg = run.config
    lines = [f"{run.path}: {_size(os.path.getsize(run.path))}, {ds.source}"]
    lines.append(f"  title       {run.title}")
    status = run.status
    if status == "failed":
        status += f" ({getattr(ds, 'failure_check', '?')}): {getattr(ds, 'failure', '')}"
    elif status == "interrupted":
        status += f" at t = {float(getattr(ds, 'interrupted_at', np.nan)):.4g} s"
    if "run_wall_s" in ds.ncattrs():  # the run's wall time (its resumed parts summed), with its steps
        status += (f"; {int(getattr(ds, 'run_steps', 0))} steps in {float(ds.run_wall_s):.1f} s of wall time "
                   "(compile included)")
    lines.append(f"  status      {status}")
    scene = cfg.get("scene", {}).get("type", "tank")
    lines.append(f"  config      {getattr(ds, 'config_source', '?')}; scene {scene}, l0 = {run.l0:g} m")
    lines += _software(ds)
    if run.n_records:
        steps = int(var_values(ds["steps"][run.n_records - 1])) if "steps" in ds.variables else -1
        dt_rec = np.diff(run.times)
        every = f", every {float(np.median(dt_rec)):.4g} s" if len(dt_rec) else ""
        lines.append(f"  records     {run.n_records}, t = {run.times[0]:.4g} to {run.times[-1]:.4g} s{every}; "
                     f"{steps} steps")
    else:
        lines.append("  records     none")
    lines.append(f"  particles   {run.n_particles}" + ("" if run.has_particles else " (fields not written)"))
    if run.has_particles and run.n_records:
        for label, k in (("first", 0), ("last", run.n_records - 1)):
            counts = run.kind_counts(k)
            shown = ", ".join(f"{n} {c}" for n, c in counts.items() if c)
            lines.append(f"    {label:5s} record: {shown}")
    if run.n_timbers:
        lines.append(f"  timbers     {run.n_timbers}")
    if "x_station" in ds.variables:
        xs = var_values(ds["x_station"])
        lines.append(f"  stations    {len(xs)}, x = {xs[0]:.4g} to {xs[-1]:.4g} m")
    if "probe_time" in ds.dimensions:  # the probes (output.probes)
        names = [n[6:] for n in ds.variables if n.startswith("probe_") and n != "probe_time"]
        lines.append(f"  probes      {len(names)} ({', '.join(names)}), {len(ds.dimensions['probe_time'])} samples")
    ev = _events(run)
    if ev:
        lines.append("  outcomes")
        lines += ev
    return "\n".join(lines)
