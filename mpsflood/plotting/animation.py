"""Animations of a run's particle records: GIF (Pillow) or MP4 (ffmpeg through imageio-ffmpeg).

Each frame is drawn once with matplotlib's Agg canvas (no screen needed) and handed to the writer as pixels, so
the file has exactly one frame per chosen record and exactly the asked size.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import kinds as K
from ..output.reader import Run, RunFileError
from .figures import KIND_COLOURS, TIMBER_COLOURS, default_window

COLOURS = ("kind", "pressure", "speed")
VIEWS = ("side", "plan")  # x-y, and (3-D runs) x-z from above
FORMATS = (".gif", ".mp4")
DPI = 100
MARGIN = (70, 140, 45, 25)  # pixels left of, right of, below and above the axes
# the side view of a 3-D run, drawn back to front by kind: dummies, walls, the soluble wall, water, timbers
_DEPTH_ORDER = np.zeros(16, np.int8)
_DEPTH_ORDER[[K.DUMMY, K.WALL, K.INFLOW, K.FLUID, K.TIMBER]] = np.arange(5)
_FIELD = {"pressure": ("p", "pressure (kPa)", 1e-3, "viridis"), "speed": ("speed", "speed (m/s)", 1.0, "magma")}


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise RunFileError(f"--size {text!r}: allowed is WIDTHxHEIGHT in pixels, e.g. 960x400") from None
    if not (64 <= w <= 4096 and 64 <= h <= 4096):
        raise RunFileError(f"--size {text}: allowed is 64 to 4096 pixels each way")
    return w, h


def _sample(run: Run, ks) -> list[dict]:
    """Up to about 8 records spread over ``ks``, read once for the view's y range and the colour limits."""
    return [run.record(k) for k in ks[:: max(1, len(ks) // 8)]]


def _y_range(sample, window, up: str = "y") -> tuple[float, float]:
    """The vertical axis' range of the view: the ``up`` coordinate of the particles in the window."""
    lo, hi = np.inf, -np.inf
    for r in sample:
        sel = (r["x"] >= window[0]) & (r["x"] <= window[1]) & ~np.isin(r["kind"], (K.REMOVED, K.DORMANT))
        if sel.any():
            lo = min(lo, float(np.percentile(r[up][sel], 0.1)))
            hi = max(hi, float(np.percentile(r[up][sel], 99.9)))
    return (lo - 0.1, hi + 0.2) if np.isfinite(lo) else (0.0, 1.0)


def _limits(sample, field: str) -> tuple[float, float]:
    name, _, scale, _ = _FIELD[field]
    vals = []
    for r in sample:
        m = r["kind"] == K.FLUID
        if m.any():
            vals.append(np.percentile(r[name][m], 99.0))
    hi = max(vals, default=1.0) * scale
    return 0.0, hi if hi > 0 else 1.0


def animate(run: Run, out, colour: str = "kind", window=None, fps: float = 10.0, indices=None,
            size: tuple[int, int] | None = None, progress: Callable[[int], None] | None = None,
            view: str = "side") -> dict:
    """Write an animation of the records ``indices`` (default: all) to ``out`` (.gif or .mp4).

    ``view``: ``"side"`` (x along, y up; a 3-D run seen through its width) or, for a 3-D run, ``"plan"`` (x along,
    z across, seen from above: the particles drawn from the lowest to the highest, so the surface and the timbers
    on it show). A 3-D run's timbers are drawn by their particles, the deck (side) or the deck and its piers (plan)
    as grey boxes.

    Returns ``{"path", "frames", "size"}``. Raises :class:`RunFileError` for a request the run cannot meet."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize, to_rgba
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon, Rectangle

    out = Path(out)
    if out.suffix.lower() not in FORMATS:
        raise RunFileError(f"{out}: allowed output types are {', '.join(FORMATS)}")
    if colour not in COLOURS:
        raise RunFileError(f"--color {colour!r}: allowed is one of {', '.join(COLOURS)}")
    if not (0.1 <= fps <= 60):
        raise RunFileError(f"--fps {fps:g}: allowed is 0.1 to 60 frames per second")
    if view not in VIEWS:
        raise RunFileError(f"--view {view!r}: allowed is one of {', '.join(VIEWS)}")
    if view == "plan" and run.dimension != 3:
        raise RunFileError("--view plan: allowed only for a 3-D run (scene.dimension = 3); a 2-D run has the side "
                           "view")
    run.require_particles("animate")
    up = "z" if view == "plan" else "y"
    three_d = run.dimension == 3
    ks = list(indices) if indices is not None else list(range(run.n_records))
    if not ks:
        raise RunFileError("no record to animate: --span and --every leave none; allowed: a span that holds a record")
    bridge = run.bridge()
    window = tuple(window) if window is not None else default_window(run)
    sample = _sample(run, ks)
    ylo, yhi = _y_range(sample, window, up)
    if size is None:
        w = 960
        h = int(np.clip(MARGIN[2] + MARGIN[3] + (w - MARGIN[0] - MARGIN[1]) * (yhi - ylo) / (window[1] - window[0]),
                        200, 1080))
        size = (w, h + h % 2)
    if out.suffix.lower() == ".mp4" and (size[0] % 2 or size[1] % 2):
        raise RunFileError(f"--size {size[0]}x{size[1]}: an mp4 needs an even width and height")

    # the axes laid out by hand in pixels (left, right, bottom, top margins); the equal-aspect box shrinks inside
    # them and the colour bar, an inset of the axes, follows the box
    fig = Figure(figsize=(size[0] / DPI, size[1] / DPI), dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    left, right, bottom, top = MARGIN
    ax = fig.add_axes((left / size[0], bottom / size[1], 1 - (left + right) / size[0], 1 - (bottom + top) / size[1]))
    ax.set_xlim(*window)
    ax.set_ylim(ylo, yhi)
    ax.set_aspect("equal", adjustable="box", anchor="C")
    cax = ax.inset_axes((1.015, 0.0, 0.02, 1.0))
    ax.set_xlabel("x along the bed (m)")
    ax.set_ylabel("z across (m), seen from above" if view == "plan" else "y normal to the bed (m)")
    first = run.record(ks[0])
    area = (size[0] * 0.85 / (window[1] - window[0]) * run.l0 * 72 / DPI) ** 2  # a dot about one l0 across
    sc = ax.scatter(first["x"], first[up], s=max(area, 0.5), linewidths=0)
    solid_rgba = np.array([to_rgba(KIND_COLOURS.get(c, "#999999")) for c in range(len(K.NAMES))])
    if colour == "kind":
        codes = [K.FLUID, K.WALL, K.DUMMY, K.TIMBER, K.INFLOW]
        cmap = ListedColormap([solid_rgba[c] for c in codes])
        norm = BoundaryNorm(np.arange(len(codes) + 1) - 0.5, len(codes))
        cb = fig.colorbar(ScalarMappable(norm, cmap), cax=cax, ticks=np.arange(len(codes)))
        cb.ax.set_yticklabels([K.NAMES[c].replace("_", " ") for c in codes])
    else:
        _, label, _, cmname = _FIELD[colour]
        cmap = matplotlib.colormaps[cmname]
        norm = Normalize(*_limits(sample, colour))
        cb = fig.colorbar(ScalarMappable(norm, cmap), cax=cax, extend="max")
        cb.set_label(label)
    for x0, x1, y0, y1 in solid_boxes(run, bridge, view):
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, facecolor="#777777", edgecolor="k", lw=0.8, zorder=3,
                               alpha=0.6 if view == "side" else 0.35))
    outlines = [Polygon(np.zeros((3, 2)), closed=True, fill=False, lw=1.0, zorder=4,
                        edgecolor=TIMBER_COLOURS[b % len(TIMBER_COLOURS)]) for b in range(run.n_timbers)]
    for p in outlines:
        ax.add_patch(p)
    stamp = ax.text(0.01, 0.97, "", transform=ax.transAxes, va="top", fontsize=9,
                    bbox={"facecolor": "white", "alpha": 0.7, "lw": 0})
    ax.set_title(run.title, fontsize=9)

    def draw(k: int) -> np.ndarray:
        r = run.record(k)
        keep = np.flatnonzero(~np.isin(r["kind"], (K.REMOVED, K.DORMANT)))
        if view == "plan":  # from above: the highest drawn last
            keep = keep[np.argsort(r["y"][keep], kind="stable")]
        elif three_d:  # through the width: the walls behind, then the water, the timbers in front
            keep = keep[np.argsort(_DEPTH_ORDER[r["kind"][keep]], kind="stable")]
        sc.set_offsets(np.column_stack([r["x"][keep], r[up][keep]]))
        rgba = solid_rgba[r["kind"]]
        if colour != "kind":
            name, _, scale, _ = _FIELD[colour]
            fluid = r["kind"] == K.FLUID
            rgba[fluid] = cmap(norm(r[name][fluid] * scale))
        sc.set_facecolors(rgba[keep])
        for p, poly in zip(outlines, run.timber_outlines(k), strict=False):
            p.set_xy(poly)
        stamp.set_text(f"t = {r['time']:.2f} s")
        canvas.draw()
        img = np.asarray(canvas.buffer_rgba())[:, :, :3]
        if img.shape[:2] != (size[1], size[0]):  # rounding of inches x dpi: pad or crop to the exact size
            full = np.full((size[1], size[0], 3), 255, np.uint8)
            hh, ww = min(size[1], img.shape[0]), min(size[0], img.shape[1])
            full[:hh, :ww] = img[:hh, :ww]
            img = full
        return np.ascontiguousarray(img)

    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".gif":
        from PIL import Image

        frames = []
        for k in ks:
            frames.append(Image.fromarray(draw(k)).quantize(colors=64, method=Image.Quantize.MEDIANCUT))
            if progress is not None:
                progress(1)
        frames[0].save(out, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0,
                       optimize=True)
    else:
        import imageio_ffmpeg

        writer = imageio_ffmpeg.write_frames(str(out), size, fps=fps, codec="libx264", pix_fmt_in="rgb24",
                                             pix_fmt_out="yuv420p", macro_block_size=2, quality=7,
                                             ffmpeg_log_level="error")
        writer.send(None)
        try:
            for k in ks:
                writer.send(draw(k))
                if progress is not None:
                    progress(1)
        finally:
            writer.close()
    return {"path": str(out), "frames": len(ks), "size": size}


def solid_boxes(run: Run, bridge, view: str) -> list[tuple[float, float, float, float]]:
    """The bridge's rectangles in the view's plane (x0, x1, lower, upper), m: the deck seen from the side; from
    above, the deck across the channel's width and each pier."""
    if bridge is None:
        return []
    if view == "side":
        return [(bridge.x0, bridge.x1, bridge.y0, bridge.y1)]
    cfg = run.cfg()
    from ..scene.common3d import pier_boxes, width

    return [(bridge.x0, bridge.x1, 0.0, width(cfg))] + [(b[0][0], b[0][1], b[2][0], b[2][1]) for b in pier_boxes(cfg)]
