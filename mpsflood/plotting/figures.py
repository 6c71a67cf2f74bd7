"""PNG figures from a run's NetCDF file: particle snapshots, depth profiles, timber tracks, probe series
(matplotlib)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

PAPER_TIMES = (1.7, 2.2, 2.7, 3.2, 4.2, 5.2, 6.2)
KIND_COLOURS = {0: "#3a7bd5", 1: "#444444", 2: "#bbbbbb", 3: "#8c6d46", 4: "#a7c4e5"}
TIMBER_COLOURS = ("#d62728", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#1f77b4",
                  "#7f7f7f")


def default_window(run) -> tuple[float, float]:
    """x range (m) shown by default: 10 m upstream to 6 m downstream of the deck's upstream edge in a channel,
    the whole scene (every particle of the first record) otherwise."""
    b = run.bridge()
    if b is not None:
        return (b.x0 - 10.0, b.x0 + 6.0)
    x = run.record(0)["x"]
    pad = 2 * run.l0
    return (float(np.nanmin(x)) - pad, float(np.nanmax(x)) + pad)


def nearest_record(times, t):
    return int(np.argmin(np.abs(times - t)))


def save_figure(fig, path) -> str:
    """Write (150 dpi; the figure is laid out by matplotlib's constrained layout) and close a figure; returns the
    file name."""
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=150)
    plt.close(fig)
    return str(path)


def plot_all(path, outdir, times=None, window=None) -> list[str]:
    """Write the figures of :func:`figures` as PNG files into ``outdir``; returns their names."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    return [save_figure(fig, out / f"{name}.png") for name, fig in figures(path, times, window)]


def figures(path, times=None, window=None):
    """The figures of a run, as (name, matplotlib figure) pairs: ``snapshots`` (particles at ``times``, s, in the
    x ``window``, m; a 3-D run seen through its width), ``depth_profiles``, ``timber_tracks`` (2-D or 3-D) and a
    3-D run's ``probes``, each where the run has the data."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..output.reader import Run

    with Run(path) as run:
        ds = run.ds
        tt = run.times
        ok = slice(0, run.n_records)  # the records written
        if len(tt) == 0:
            raise ValueError(f"{path} holds no records")
        if times is None:
            times = [t for t in PAPER_TIMES if t <= tt[-1] + 1e-9] or list(np.linspace(tt[0], tt[-1], 4))
        deck = run.bridge()  # the deck as the run had it (its --set overrides included)
        bridge = deck.x0 if deck is not None else None
        has_particles = "x" in ds.variables and "kind" in ds.variables
        if window is None:
            if bridge is not None:
                window = (bridge - 10.0, bridge + 6.0)
            elif has_particles:
                window = (float(np.nanmin(ds["x"][0])), float(np.nanmax(ds["x"][0])))
        body = ds["body"][:] if "body" in ds.variables else None
        if has_particles:
            ks = [nearest_record(tt, t) for t in times]
            ylo, yhi = np.inf, -np.inf
            for k in ks:  # one y range for every panel, so the panels line up
                x = np.asarray(ds["x"][k], float)
                y = np.asarray(ds["y"][k], float)
                kk = np.asarray(ds["kind"][k])
                sel = (x >= window[0]) & (x <= window[1]) & (kk != 5) & (kk != 6)  # not removed, not dormant
                if sel.any():
                    ylo = min(ylo, float(np.percentile(y[sel], 0.1)))
                    yhi = max(yhi, float(np.percentile(y[sel], 99.9)))
            ylo, yhi = (ylo - 0.1, yhi + 0.2) if np.isfinite(ylo) else (0.0, 1.0)
            # equal-aspect panels laid out by hand: 0.9 in on the left for the tick labels and the y label, the
            # panel height set by the data's aspect over the 8.95 in wide axes, 0.15 in between panels
            left, right, gap, bottom, top = 0.9, 0.15, 0.15, 0.55, 0.15
            ax_h = (10.0 - left - right) * (yhi - ylo) / (window[1] - window[0])
            height = bottom + top + len(ks) * ax_h + (len(ks) - 1) * gap
            l0_pt = 72.0 * (10.0 - left - right) * float(getattr(ds, "l0", 0.1)) / (window[1] - window[0])
            dot = float(np.clip(0.3 * l0_pt ** 2, 1.0, 40.0))  # marker area (pt^2): a dot about half l0 across
            fig, axes = plt.subplots(len(ks), 1, figsize=(10, height), sharex=True, squeeze=False,
                                     gridspec_kw={"hspace": gap / ax_h})
            fig.subplots_adjust(left=left / 10.0, right=1 - right / 10.0, bottom=bottom / height, top=1 - top / height)
            for ax, k in zip(axes[:, 0], ks, strict=True):
                x = np.asarray(ds["x"][k], float)
                y = np.asarray(ds["y"][k], float)
                kind = np.asarray(ds["kind"][k])
                sel = (x >= window[0]) & (x <= window[1])
                for code, col in KIND_COLOURS.items():
                    m = sel & (kind == code)
                    ax.scatter(x[m], y[m], s=dot, c=col, linewidths=0)
                if body is not None:
                    for b in range(int(body.max()) + 1):
                        m = sel & (body == b) & (kind == 3)
                        ax.scatter(x[m], y[m], s=1.6 * dot, c=TIMBER_COLOURS[b % len(TIMBER_COLOURS)],
                                   linewidths=0)
                ax.set_xlim(*window)
                ax.set_ylim(ylo, yhi)
                ax.set_aspect("equal", adjustable="box")
                ax.text(0.01, 0.85, f"t = {tt[k]:.2f} s", transform=ax.transAxes, fontsize=8)
                ax.set_ylabel("y (m)")
            axes[-1, 0].set_xlabel("x along the bed (m); y normal to the bed")
            yield "snapshots", fig
        if "depth" in ds.variables:
            xs = ds["x_station"][:]
            fig, ax = plt.subplots(figsize=(9, 3.5), layout="constrained")
            var = "depth_total" if "depth_total" in ds.variables else "depth"
            for t in times:
                k = nearest_record(tt, t)
                ax.plot(xs, ds[var][k], label=f"t = {tt[k]:.2f} s")
            if bridge is not None:
                ax.axvline(bridge, color="k", lw=0.8, ls="--", label="bridge edge")
            ax.set_xlabel("x along the bed (m)")
            label = "water + timber depth (m)" if var == "depth_total" else "depth normal to the bed (m)"
            if int(getattr(ds, "dimension", 2)) == 3:
                label = label.replace(" (m)", ", width mean (m)")
            ax.set_ylabel(label)
            if var == "depth_total":
                ax.set_title("depth_total: the water's and the timbers' thickness (the water alone is 'depth')",
                             fontsize=8)
            ax.legend(fontsize=7, ncol=2)
            yield "depth_profiles", fig
        if "timber_x" in ds.variables:
            yield "timber_tracks", _timber_tracks(ds, tt, ok, bridge)
        if "probe_time" in ds.variables:
            fig = _probes(ds)
            if fig is not None:
                yield "probes", fig


def _timber_tracks(ds, tt, ok, bridge):
    """The timbers' centroids against time (x, y; z across in 3-D) and their orientation: the angle of a 2-D
    timber; a 3-D timber's yaw, pitch and roll (its orientation is a quaternion, ``timber_q``)."""
    import matplotlib.pyplot as plt

    coords = [(f"timber_{a}", f"centroid {a} (m)") for a in "xyz" if f"timber_{a}" in ds.variables]
    angles = [(name, style) for name, style in (("timber_angle", "-"), ("timber_yaw", "-"), ("timber_pitch", "--"),
                                                ("timber_roll", ":")) if name in ds.variables]
    rows = len(coords) + bool(angles)
    fig, axes = plt.subplots(rows, 1, figsize=(9, 2.3 * rows + 0.4), sharex=True, squeeze=False,
                             layout="constrained")
    axes = axes[:, 0]
    nt = len(ds.dimensions["timber"]) if "timber" in ds.dimensions else ds["timber_x"].shape[1]
    for ax, (name, label) in zip(axes, coords, strict=False):
        vals = np.asarray(ds[name][:], float)[ok]
        for b in range(nt):
            ax.plot(tt, vals[:, b], c=TIMBER_COLOURS[b % len(TIMBER_COLOURS)], label=f"timber {b + 1}")
        ax.set_ylabel(label)
    if bridge is not None:
        axes[0].axhline(bridge, color="k", lw=0.8, ls="--", label="bridge edge")
    if angles:
        ax = axes[-1]
        for name, style in angles:
            vals = np.degrees(np.asarray(ds[name][:], float)[ok])
            for b in range(nt):
                ax.plot(tt, vals[:, b], c=TIMBER_COLOURS[b % len(TIMBER_COLOURS)], ls=style)
        if len(angles) > 1:  # 3-D: the line style tells the angle
            from matplotlib.lines import Line2D

            ax.legend([Line2D([], [], c="k", ls=style) for _, style in angles],
                      [name[len("timber_"):] for name, _ in angles], fontsize=7, ncol=len(angles))
            ax.set_ylabel("orientation (deg)")
        else:
            ax.set_ylabel("angle (deg)")
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(fontsize=7)
    return fig


def _probes(ds):
    """A run's probe series against time: the pressure points (kPa) and the height gauges (m), one panel each
    kind; None where the run has no sample."""
    import matplotlib.pyplot as plt

    from ..output.probes import read_probes

    series = read_probes(ds)
    t = series.pop("time", np.zeros(0))
    keep = np.isfinite(t)
    if not series or not keep.any():
        return None
    kinds = {"pressure": ("pressure (kPa)", 1e-3), "gauge": ("water height (m)", 1.0)}
    by_kind = {}
    for name in series:
        by_kind.setdefault(str(getattr(ds[f"probe_{name}"], "probe_type", "gauge")), []).append(name)
    shown = [k for k in kinds if k in by_kind]
    fig, axes = plt.subplots(len(shown), 1, figsize=(9, 2.6 * len(shown) + 0.4), sharex=True, squeeze=False,
                             layout="constrained")
    for ax, kind in zip(axes[:, 0], shown, strict=True):
        label, scale = kinds[kind]
        for name in by_kind[kind]:
            ax.plot(t[keep], series[name][keep] * scale, lw=0.9, label=name)
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    return fig
