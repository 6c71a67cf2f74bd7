"""``mpsflood report``: one HTML page to send, for a run file or an ensemble's summary (issue 38).

The page (``index.html``) and its figures (PNG) are written into one folder and open in a browser from there, with
nothing fetched from elsewhere. A run's page: the title and status, the outcomes (jam, blocked, overtopped, the
peak backwater, the peak forces, each timber's fate), the backwater and each solid's force against time, the side
view (and a 3-D run's plan view) at the peak backwater and at the end, the figures of ``mpsflood plot``, the text
of ``mpsflood info`` and the config as run. An ensemble's page: its members and probabilities (``mpsflood info``),
the figures of ``mpsflood plot`` (fragility, peaks) and the config."""

from __future__ import annotations

import html
import math
from pathlib import Path

import numpy as np

from ..output.reader import var_values
from .figures import TIMBER_COLOURS, figures, nearest_record, save_figure

CSS = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left}
th{background:#f2f2f2}img{max-width:100%;border:1px solid #eee;margin:.4em 0}
pre{background:#f7f7f7;padding:.8em;overflow-x:auto;font-size:.85em}.meta{color:#666;font-size:.9em}"""


def _page(title: str, body: list[str]) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")


def _table(rows: list[tuple[str, str]], head: tuple[str, str] | None = None) -> str:
    out = ["<table>"]
    if head:
        out.append("<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>")
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _img(name: str, caption: str) -> str:
    return f"<figure><img src=\"{html.escape(name)}\" alt=\"{html.escape(caption)}\"><figcaption>" \
           f"{html.escape(caption)}</figcaption></figure>"


def _scalar(ds, name):
    """A variable's values (float; a 0-d one as a float), None when the file lacks it."""
    if name not in ds.variables:
        return None
    v = var_values(ds[name]).astype(float)
    return float(v) if np.ndim(v) == 0 else v


def _when(flag, time) -> str:
    if flag is None or not np.isfinite(flag):
        return "-"
    return f"yes, from {time:.2f} s" if flag else "no"


def outcome_rows(ds) -> list[tuple[str, str]]:
    """The run's outcomes (mpsflood.events, as written in the file) as (label, value) rows; none without them."""
    rows = []
    for ev in ("jam", "blocked", "overtopped"):
        flag = _scalar(ds, ev)
        if flag is not None:
            t = _scalar(ds, f"{ev}_time")
            text = _when(flag, t if t is not None else math.nan)
            if ev == "jam" and flag:
                held = str(getattr(ds["jam"], "held_by", "")).strip()
                if held:
                    text += f" (held by {held})"
                if _scalar(ds, "jam_cleared"):
                    text += f"; cleared at {_scalar(ds, 'jam_clear_time'):.2f} s"
            rows.append((ev, text))
    for name, unit, scale in (("peak_backwater", "m", 1.0), ("peak_bridge_force", "kN/m", 1e-3),
                              ("peak_bridge_force_mean", "kN/m", 1e-3)):
        v = _scalar(ds, name)
        if v is not None and np.isfinite(v):
            t = _scalar(ds, f"{name}_time")
            rows.append((name.replace("_", " "), f"{v * scale:.3f} {unit}" + (f" at {t:.2f} s" if t is not None
                                                                              and np.isfinite(t) else "")))
    parts = str(getattr(ds, "bridge_parts", "")).split()
    for kind in ("pressure", "contact", "total", "pressure_mean", "total_mean"):
        v = _scalar(ds, f"peak_part_force_{kind}")
        if v is not None and len(parts) == np.size(v):
            rows.append((f"peak force on each part ({kind.replace('_mean', ', interval mean')})",
                         ", ".join(f"{p} {x / 1e3:.2f} kN" for p, x in zip(parts, np.atleast_1d(v), strict=True))))
    if "timber_fate" in ds.variables:
        fate = ds["timber_fate"]
        names = dict(zip(np.atleast_1d(fate.flag_values).tolist(), str(fate.flag_meanings).split(), strict=False))
        vals = np.atleast_1d(np.ma.filled(fate[:], -1)).tolist()
        rows.append(("timber fates", ", ".join(f"{k + 1} {names.get(v, '?')}" for k, v in enumerate(vals))))
    return rows


def _backwater_figure(ds, bridge, reach: float):
    """The mean depth over ``reach`` m upstream of the deck's face against time, with the deck's soffit."""
    import matplotlib.pyplot as plt

    if "depth" not in ds.variables or bridge is None:
        return None
    xs = np.asarray(ds["x_station"][:], float)
    sel = (xs >= bridge.x0 - reach) & (xs < bridge.x0)
    if not sel.any():
        return None
    t = np.asarray(ds["time"][:], float)
    d = var_values(ds["depth"]).astype(float)[:, sel]
    fig, ax = plt.subplots(figsize=(8, 3.2), layout="constrained")
    ax.plot(t, np.nanmean(d, axis=1), color="#1f77b4", label=f"mean depth over {reach:g} m upstream of the deck")
    ax.axhline(bridge.y0, color="k", ls="--", lw=0.8, label="deck soffit")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("depth normal to the bed (m)")
    ax.legend(fontsize=8)
    return fig


def _forces_figure(ds):
    """Each solid's force against time: a 2-D deck's per metre (x, y), a 3-D channel's per part (|F|: pressure,
    contact, total)."""
    import matplotlib.pyplot as plt

    t = np.asarray(ds["time"][:], float)
    if "bridge_part_force_x" in ds.variables:
        parts = str(getattr(ds, "bridge_parts", "")).split()
        n = len(ds.dimensions["bridge_part"])
        fig, axes = plt.subplots(n, 1, figsize=(8, 2.3 * n + 0.5), sharex=True, squeeze=False, layout="constrained")
        for k in range(n):
            ax = axes[k, 0]
            for kind, ls in (("force", "-"), ("force_mean", "-."), ("contact", ":"), ("total", "--")):
                if f"bridge_part_{kind}_x" not in ds.variables:
                    continue
                f = np.stack([var_values(ds[f"bridge_part_{kind}_{a}"]).astype(float)[:, k] for a in "xyz"],
                             axis=-1)
                label = {"force": "water pressure (at the record's step)", "force_mean": "water pressure (its "
                         "mean since the last record)", "contact": "timbers' contact", "total": "total"}[kind]
                ax.plot(t, np.linalg.norm(f, axis=-1) / 1e3, ls, label=label)
            ax.set_ylabel(f"|F| {parts[k] if k < len(parts) else k} (kN)")
            ax.legend(fontsize=7)
        axes[-1, 0].set_xlabel("t (s)")
        return fig
    if "bridge_force_x" in ds.variables:
        fig, ax = plt.subplots(figsize=(8, 3.2), layout="constrained")
        for a, col in (("x", "#d62728"), ("y", "#1f77b4")):
            ax.plot(t, var_values(ds[f"bridge_force_{a}"]).astype(float) / 1e3, color=col, lw=0.8,
                    label=f"F{a} on the deck (at the record's step)")
            if f"bridge_force_mean_{a}" in ds.variables:
                ax.plot(t, var_values(ds[f"bridge_force_mean_{a}"]).astype(float) / 1e3, color=col, ls="--",
                        label=f"F{a}, its mean since the last record")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("force per metre of width (kN/m)")
        ax.legend(fontsize=8)
        return fig
    return None


def _views_figure(run, k: int, window):
    """Side (and a 3-D run's plan) view of record k: the particles in the x ``window``, the bridge's boxes."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from .. import kinds as K
    from .animation import solid_boxes
    from .figures import KIND_COLOURS

    r = run.record(k)
    bridge = run.bridge()
    views = ("side", "plan") if run.dimension == 3 else ("side",)
    fig, axes = plt.subplots(len(views), 1, figsize=(10, 2.6 * len(views) + 0.6), squeeze=False, layout="constrained")
    x = r["x"]
    keep = (x >= window[0]) & (x <= window[1]) & ~np.isin(r["kind"], (K.REMOVED, K.DORMANT))
    for ax, view in zip(axes[:, 0], views, strict=True):
        up = "z" if view == "plan" else "y"
        idx = np.flatnonzero(keep)
        idx = idx[np.argsort(r["y"][idx], kind="stable")] if view == "plan" else idx
        cols = [KIND_COLOURS.get(int(c), "#999999") for c in r["kind"][idx]]
        if run.n_timbers and "body" in run.ds.variables:
            body = run.body
            tim = r["kind"][idx] == K.TIMBER
            for j in np.flatnonzero(tim):
                b = int(body[idx[j]])
                if b >= 0:
                    cols[j] = TIMBER_COLOURS[b % len(TIMBER_COLOURS)]
        pt = 72.0 * 8.9 * run.l0 / (window[1] - window[0])  # one l0 in points
        ax.scatter(x[idx], r[up][idx], s=float(np.clip(0.3 * pt * pt, 0.5, 30.0)), c=cols, linewidths=0)
        for x0, x1, y0, y1 in solid_boxes(run, bridge, view):
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="#777777", edgecolor="k", lw=0.8, alpha=0.4))
        ax.set_xlim(*window)
        ax.set_aspect("equal", adjustable="box")
        ax.set_ylabel("z across (m), from above" if view == "plan" else "y normal to the bed (m)")
        ax.set_title(f"{view} view, t = {r['time']:.2f} s", fontsize=9)
    axes[-1, 0].set_xlabel("x along the bed (m)")
    return fig


def _resolved(text: str, source) -> str:
    """The config as run (its --set overrides applied, as ``mpsflood info --config`` prints it); the stored text
    where this version cannot resolve it."""
    from ..config import resolved_toml
    from ..errors import ConfigError

    try:
        return resolved_toml(text, source=str(source)) if text.strip() else ""
    except ConfigError:
        return text


def run_report(path, outdir) -> Path:
    """Write the report of a run file into ``outdir``; returns the page's path."""
    import matplotlib

    matplotlib.use("Agg")

    from ..output.info import summary
    from ..output.reader import Run
    from .figures import default_window

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    with Run(path) as run:
        ds = run.ds
        title = run.title
        info_text = summary(run)
        config_text = _resolved(str(getattr(ds, "config_toml", "")), path)
        rows = outcome_rows(ds)
        bridge = run.bridge()
        reach = float(getattr(ds, "events_backwater_reach", 6.0))
        made = []  # (file, caption)
        notes = []  # what the page leaves out, and why
        for name, fig, caption in (("backwater", _backwater_figure(ds, bridge, reach),
                                    "The backwater: the mean depth upstream of the deck against time"),
                                   ("forces", _forces_figure(ds), "Each solid's force against time")):
            if fig is not None:
                made.append((Path(save_figure(fig, out / f"{name}.png")).name, caption))
        if run.has_particles and run.n_records:
            window = default_window(run)
            ks = [run.n_records - 1]
            tb = _scalar(ds, "peak_backwater_time")
            if tb is not None and np.isfinite(tb):
                ks.insert(0, nearest_record(run.times[:run.n_records], tb))
            for k in dict.fromkeys(ks):
                name = f"view_{k:04d}"
                made.append((Path(save_figure(_views_figure(run, k, window), out / f"{name}.png")).name,
                             f"The scene at t = {run.times[k]:.2f} s" + (" (peak backwater)" if k != ks[-1] else
                                                                         " (the last record)")))
        elif not run.has_particles:
            notes.append("No side or plan view of the scene: this run was written without its particle fields "
                         "(output.particles = false, as ensemble members are). Rerun it with output.particles = "
                         "true (mpsflood run RUN.nc -o NEW.nc --set output.particles=true) for the views.")
    for name, fig in figures(path):
        made.append((Path(save_figure(fig, out / f"plot_{name}.png")).name, name.replace("_", " ")))
    body = [f"<h1>{html.escape(title)}</h1>", f"<p class=\"meta\">{html.escape(str(path))}</p>", "<h2>Outcomes</h2>",
            _table(rows) if rows else "<p>This run has no outcomes (no bridge or timbers, or no record).</p>",
            "<h2>Figures</h2>", *(f"<p class=\"meta\">{html.escape(n)}</p>" for n in notes),
            *(_img(f, c) for f, c in made), "<h2>The run (mpsflood info)</h2>",
            f"<pre>{html.escape(info_text)}</pre>", "<h2>Config as run</h2>", f"<pre>{html.escape(config_text)}</pre>"]
    page = out / "index.html"
    page.write_text(_page(title, body), encoding="utf-8")
    return page


def ensemble_report(path, outdir) -> Path:
    """Write the report of an ensemble's summary (ensemble.nc) into ``outdir``; returns the page's path."""
    import netCDF4

    from ..ensemble.report import ensemble_info, plot_ensemble

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    files = [Path(f).name for f in plot_ensemble(path, out)]
    with netCDF4.Dataset(path) as ds:
        title = str(getattr(ds, "title", "ensemble"))
        config_text = _resolved(str(getattr(ds, "config_toml", "")), path)
    body = [f"<h1>{html.escape(title)}</h1>", f"<p class=\"meta\">{html.escape(str(path))}</p>",
            "<h2>Members and probabilities (mpsflood info)</h2>", f"<pre>{html.escape(ensemble_info(path))}</pre>",
            "<h2>Figures</h2>", *(_img(f, Path(f).stem) for f in files), "<h2>Config</h2>",
            f"<pre>{html.escape(config_text)}</pre>"]
    page = out / "index.html"
    page.write_text(_page(title, body), encoding="utf-8")
    return page
