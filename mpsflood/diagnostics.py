"""What users read from a run: depth profiles, bridge force, discharge, bottom pressure, surge front."""

from __future__ import annotations

import numpy as np

from . import kinds as K


def depth_profile(pos, kind, stations, dx, l0, with_timbers=False, width=None):
    """Water depth normal to the bed at each station (m): fluid area in [x - dx/2, x + dx/2) over dx; in 3-D
    (``width``, m, the channel's) the fluid volume over the bin's bed area dx width: the depth averaged over the
    width.

    The area form is robust to spray (a few airborne particles barely change it) and counts every layer of
    water in the column, over a bridge deck included. Where a timber floats, the water depth dips by the
    timber's submerged area; ``with_timbers`` counts timber particles too (the thickness of water plus wood).
    """
    fl = (kind == K.FLUID) | (kind == K.TIMBER) if with_timbers else kind == K.FLUID
    x = pos[fl, 0]
    edges = np.concatenate([stations - 0.5 * dx, [stations[-1] + 0.5 * dx]])
    cnt, _ = np.histogram(x, bins=edges)
    if width is not None:
        return cnt * l0 ** 3 / (dx * width)
    return cnt * l0 * l0 / dx


def depth_mean_velocity(pos, vel, kind, stations, dx):
    """Depth-mean streamwise velocity at each station (m/s); NaN where dry."""
    fl = kind == K.FLUID
    x = pos[fl, 0]
    edges = np.concatenate([stations - 0.5 * dx, [stations[-1] + 0.5 * dx]])
    cnt, _ = np.histogram(x, bins=edges)
    su, _ = np.histogram(x, bins=edges, weights=vel[fl, 0])
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cnt > 0, su / np.maximum(cnt, 1), np.nan)


def face_force(p, index, normal, area):
    """Pressure force on a solid's face particles ``index`` with outward normals ``normal`` (n, d), each carrying
    ``area`` of face (l0 in 2-D, per metre of width; l0^2 in 3-D): F = -sum p_i n_i area (the fluid pushes the
    solid against its normals; viscous shear neglected)."""
    return -(p[index, None] * normal).sum(axis=0) * area


def bridge_force(p, index, normal, l0):
    """Pressure force on the deck per metre of width (N/m): F = -sum p_i n_i l0 over the face particles.

    ``normal`` is each face particle's outward normal; the fluid pushes the deck against it. Viscous shear is
    neglected (it is tiny at nu = 1e-6 m^2/s).
    """
    if index is None or len(index) == 0:
        return 0.0, 0.0
    f = face_force(p, index, normal, l0)
    return float(f[0]), float(f[1])


def surge_front(pos, kind, l0, y_max=None):
    """x of the leading fluid particle (m): the largest x among fluid particles with a neighbour behind them.

    An isolated droplet ahead of the surge is ignored by asking for at least two particles within 2 l0.
    """
    fl = pos[kind == K.FLUID]
    if y_max is not None:
        fl = fl[fl[:, 1] < y_max]
    if len(fl) == 0:
        return float("nan")
    order = np.argsort(fl[:, 0])[::-1]
    xs = fl[order]
    for k in range(min(len(xs) - 1, 50)):
        d = np.hypot(*(xs[k + 1:k + 20] - xs[k]).T) if k + 1 < len(xs) else np.array([])
        if np.sum(d < 2.0 * l0) >= 2:
            return float(xs[k, 0] + 0.5 * l0)
    return float(xs[0, 0] + 0.5 * l0)


def channel_discharges(pos, vel, kind, l0, inflow_x=None, bridge=None, width=None) -> dict:
    """A channel's section discharges (m^2/s; 3-D: over the channel's ``width``): ``discharge_in`` 0.5-1.5 m below
    the inflow line ``inflow_x`` (when given), ``discharge_under`` and ``discharge_over`` the deck ``bridge`` =
    (x0, x1, underside, top) in a 1 m column at its middle (when given)."""
    out = {}
    if inflow_x is not None:
        out["discharge_in"] = discharge(pos, vel, kind, inflow_x + 0.5, inflow_x + 1.5, l0, width=width)
    if bridge is not None:
        x0, x1, y0, y1 = bridge
        xm = 0.5 * (x0 + x1)
        out["discharge_under"] = discharge(pos, vel, kind, xm - 0.5, xm + 0.5, l0, y1=y0, width=width)
        out["discharge_over"] = discharge(pos, vel, kind, xm - 0.5, xm + 0.5, l0, y0=y1, width=width)
    return out


def discharge(pos, vel, kind, x0, x1, l0, y0=-np.inf, y1=np.inf, width=None):
    """Discharge per metre width (m^2/s) through the column x0 <= x < x1, y0 <= y < y1.

    The fluid momentum in the column over its width: q = sum_i u_i l0^2 / (x1 - x0); in 3-D (``width``, m, the
    channel's) q = sum_i u_i l0^3 / ((x1 - x0) width), the discharge through the section over the width.
    """
    sel = (kind == K.FLUID) & (pos[:, 0] >= x0) & (pos[:, 0] < x1) & (pos[:, 1] >= y0) & (pos[:, 1] < y1)
    if width is not None:
        return float(vel[sel, 0].sum() * l0 ** 3 / ((x1 - x0) * width))
    return float(vel[sel, 0].sum() * l0 * l0 / (x1 - x0))


def solid_force(p, faces, rho, g):
    """Pressure force on a drawn solid per metre of width (N/m): F = -sum p_face n ds over its wet face elements
    (scene.geometry.face_weights), as for the bridge deck, but with each outermost wall particle's pressure
    carried hydrostatically from the particle (l0 / 2 inside the face on the lattice) to the face,
    p_face = max(p_i + rho g . (x_face - x_i), 0): without it a body h high feels rho g (h - l0) w, not its
    buoyancy rho g h w. Viscous shear is neglected, as for the deck."""
    i1 = faces.get("index")
    if i1 is None or len(i1) == 0:
        return 0.0, 0.0
    off = faces["offset"]
    pf = np.maximum(p[i1] + rho * (off[:, 0] * g[0] + off[:, 1] * g[1]), 0.0)
    f = -(pf[:, None] * faces["nds"]).sum(axis=0)
    return float(f[0]), float(f[1])


def column_top(pos, kind, l0, x0=-np.inf, x1=np.inf):
    """Median over lattice columns (l0 wide) in x0 < x < x1 of the highest fluid particle centre (m): the still
    surface's particle row, l0 / 2 below the water's top."""
    sel = (kind == K.FLUID) & (pos[:, 0] > x0) & (pos[:, 0] < x1)
    col = np.floor(pos[sel, 0] / l0).astype(int)
    top = np.full(col.max() - col.min() + 1, -np.inf)
    np.maximum.at(top, col - col.min(), pos[sel, 1])
    return float(np.median(top[np.isfinite(top)]))


def bottom_pressure(pos, kind, p, l0, width, span=None) -> float:
    """Mean pressure (Pa) of a tank's bottom wall row (y = -l0/2) over its middle: the quarter to three quarters of
    ``width`` along x and, in 3-D (``span`` given), of ``span`` across."""
    x, y = pos[:, 0], pos[:, 1]
    sel = (kind == K.WALL) & (np.abs(y + 0.5 * l0) < 1e-9) & (x > 0.25 * width) & (x < 0.75 * width)
    if span is not None:
        sel &= (pos[:, 2] > 0.25 * span) & (pos[:, 2] < 0.75 * span)
    return float(p[sel].mean())


def column_tops3d(pos, kind, l0, select=None) -> np.ndarray:
    """The highest fluid particle's height in each (x, z) lattice column of width l0 (3-D), over the fluid particles
    (and ``select``, a mask over all particles, where given)."""
    f = kind == K.FLUID if select is None else (kind == K.FLUID) & select
    x, y, z = pos[f].T
    col = np.floor(x / l0).astype(np.int64) * 1_000_003 + np.floor(z / l0).astype(np.int64)
    _, inv = np.unique(col, return_inverse=True)
    top = np.full(inv.max() + 1, -np.inf)
    np.maximum.at(top, inv, y)
    return top


def pressure_zero_height(pos, kind, p, l0, select, y_below) -> float:
    """Where the water's own pressure vanishes: the height of p = 0 on the straight line fitted to the pressure of
    the fluid particles in ``select`` (a mask over all particles) from 2 l0 above the bed (y = 0) to ``y_below``."""
    y = pos[:, 1]
    sel = (kind == K.FLUID) & select & (y > 2 * l0) & (y < y_below)
    k, c = np.polyfit(y[sel], p[sel], 1)
    return float(-c / k)


def still_tank3d(pos, vel, p, kind, l0, width, span, n_columns):
    """The still 3-D tank's figures at one instant (tests/test_3d.py, benchmarks/tank3d_scan.py): the mean pressure
    of the bottom wall row (y = -l0/2) over the tank's middle (the quarter to three quarters of ``width`` along x
    and of ``span`` across), Pa; the mean height of the highest ``n_columns`` fluid particles (one layer's worth,
    the top layer) and the median over the l0 lattice columns of each column's highest particle, m; the RMS fluid
    speed, m/s. The column median is the 2-D measure (:func:`column_top`); in 3-D the particles drift across the
    column bins and leave some without their top particle, which lowers it."""
    f = kind == K.FLUID
    top = column_tops3d(pos, kind, l0)
    layer = np.sort(pos[f, 1])[-n_columns:].mean()
    speed = np.sqrt((vel[f] ** 2).sum(axis=1).mean())
    return bottom_pressure(pos, kind, p, l0, width, span), float(layer), float(np.median(top)), float(speed)
