"""Probes of a run's particles: the pressure at a point and the water height along a vertical gauge line (the 3-D
tank's and channel's ``[[output.probes]]``; mps_methods.md section 7). Conventions as in :mod:`.mps`."""

from __future__ import annotations

import numpy as np

from ..kinds import FLUID, WALL
from .jit import jit
from .mps import weight

_TINY = 1e-24


@jit
def probe_pressure(pos, kind, p, points, radius, out):
    """Pressure at each point (x, y, z) of ``points``: the w-weighted mean, w = radius / r - 1, of the pressure
    of the fluid and wall particles within ``radius`` of it (NaN when none is)."""
    for q in range(points.shape[0]):
        sw = 0.0
        sp = 0.0
        for i in range(pos.shape[0]):
            ki = kind[i]
            if ki != FLUID and ki != WALL:
                continue
            rx = pos[i, 0] - points[q, 0]
            ry = pos[i, 1] - points[q, 1]
            rz = pos[i, 2] - points[q, 2]
            r = np.sqrt(max(rx * rx + ry * ry + rz * rz, _TINY))
            if r < radius:
                w = weight(radius, r)
                sw += w
                sp += w * p[i]
        out[q] = sp / sw if sw > 0.0 else np.nan


@jit
def gauge_height(pos, kind, gauges, radius, y_bed, l0, method, gap, out):
    """Water height above ``y_bed`` at each vertical gauge (x, z) of ``gauges``, from the fluid particles whose
    horizontal distance to the gauge's line is below ``radius``. ``method`` 0 ('column'): the top of the water
    column standing on the floor, the highest particle reached from the floor without a vertical gap wider than
    ``gap`` between successive particles (centre + l0 / 2; 0 when the lowest is more than ``gap`` above the
    floor), so that drops flying over the gauge do not count, as they do not wet a wave gauge; 1 ('top'): the
    highest particle's centre + l0 / 2; 2 ('volume'): their volume N l0^3 over the disk's area pi radius^2."""
    buf = np.empty(pos.shape[0])
    r2 = radius * radius
    for q in range(gauges.shape[0]):
        cnt = 0
        for i in range(pos.shape[0]):
            if kind[i] != FLUID:
                continue
            rx = pos[i, 0] - gauges[q, 0]
            rz = pos[i, 2] - gauges[q, 1]
            if rx * rx + rz * rz < r2:
                buf[cnt] = pos[i, 1]
                cnt += 1
        if method == 2:
            out[q] = cnt * l0 * l0 * l0 / (np.pi * r2)
            continue
        if cnt == 0:
            out[q] = 0.0
            continue
        ys = np.sort(buf[:cnt])
        if method == 1:
            out[q] = ys[cnt - 1] + 0.5 * l0 - y_bed
            continue
        if ys[0] - y_bed > gap:
            out[q] = 0.0
            continue
        top = ys[0]
        for k in range(1, cnt):
            if ys[k] - top > gap:
                break
            top = ys[k]
        out[q] = top + 0.5 * l0 - y_bed


@jit
def gauge_fraction(pos, kind, gauges, h, y_bed, l0, level, out):
    """Water height above ``y_bed`` at each vertical gauge (x, z) of ``gauges`` by the water fraction along its
    line: phi(y) = sum_j W(|r_j - (x, y, z)|) / S0 over the fluid particles, W(r) = (1 - r^2 / h^2)^3 for r < h
    (smooth, so phi can be taken at any point) and S0 = (64 pi / 315) (h / l0)^3 its sum over a full lattice
    (phi = 1 inside still water, 1/2 at a flat surface). The height is where phi first falls below ``level``
    (0.5: the surface) going up from l0 above the bed, in steps of l0 / 4, interpolated linearly; 0 if phi is
    below it there (dry, or a film thinner than about l0). Spray and thin sheets above the water, where phi stays
    below the level, do not count."""
    s0 = 64.0 * np.pi / 315.0 * (h / l0) ** 3
    h2 = h * h
    bx = np.empty(pos.shape[0])
    by = np.empty(pos.shape[0])
    bz = np.empty(pos.shape[0])
    step = 0.25 * l0
    for q in range(gauges.shape[0]):
        cnt = 0
        ytop = -np.inf
        for i in range(pos.shape[0]):
            if kind[i] != FLUID:
                continue
            rx = pos[i, 0] - gauges[q, 0]
            rz = pos[i, 2] - gauges[q, 1]
            if rx * rx + rz * rz < h2:
                bx[cnt] = rx
                by[cnt] = pos[i, 1]
                bz[cnt] = rz
                cnt += 1
                ytop = max(ytop, pos[i, 1])
        out[q] = 0.0
        y = y_bed + l0
        prev = 0.0
        first = True
        while cnt > 0 and y <= ytop + h:
            s = 0.0
            for k in range(cnt):
                dy = by[k] - y
                r2 = bx[k] * bx[k] + dy * dy + bz[k] * bz[k]
                if r2 < h2:
                    c = 1.0 - r2 / h2
                    s += c * c * c
            phi = s / s0
            if phi < level:
                if not first:
                    out[q] = y - step + (prev - level) / (prev - phi) * step - y_bed
                break
            prev = phi
            first = False
            y += step
