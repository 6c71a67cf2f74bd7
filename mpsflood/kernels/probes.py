"""Probes of a run's particles: the pressure at a point and the water height along a vertical gauge line
(``[[output.probes]]`` of a 2-D or 3-D scene; mps_methods.md section 7), each written once for any dimension
(:func:`mpsflood.kernels.jit.by_dim`). A gauge's line is vertical (along y) through x (2-D) or (x, z) (3-D): its
"horizontal" distance is |x - x_g| in 2-D. Conventions as in :mod:`.mps`."""

from __future__ import annotations

# the @by_dim kernels here compile under a name of their own per dimension (jit.distinct_symbol, December 25,
# 2026); the edit of this module at that change also dropped its numba cache, compiled under the old names
import numpy as np

from ..kinds import FLUID, WALL
from .jit import by_dim, ijit, jit
from .mps import weight

_TINY = 1e-24


@by_dim
def probe_pressure(D):
    """Pressure at each point (x, y[, z]) of ``points``: the w-weighted mean, w = radius / r - 1, of the pressure
    of the fluid and wall particles within ``radius`` of it (NaN when none is)."""
    @jit
    def kernel(pos, kind, p, points, radius, out):
        for q in range(points.shape[0]):
            sw = 0.0
            sp = 0.0
            for i in range(pos.shape[0]):
                ki = kind[i]
                if ki != FLUID and ki != WALL:
                    continue
                r2 = 0.0
                for a in range(D):
                    d = pos[i, a] - points[q, a]
                    r2 += d * d
                r = np.sqrt(max(r2, _TINY))
                if r < radius:
                    w = weight(radius, r)
                    sw += w
                    sp += w * p[i]
            out[q] = sp / sw if sw > 0.0 else np.nan
    return kernel


@by_dim
def _horizontal2(D):
    """The squared horizontal distance of particle i from gauge q's line: (x, z) in 3-D (gauges (n, 2)), x in 2-D
    (gauges (n, 1))."""
    @ijit
    def kernel(pos, i, gauges, q):
        rx = pos[i, 0] - gauges[q, 0]
        if D == 2:
            return rx * rx
        rz = pos[i, 2] - gauges[q, 1]
        return rx * rx + rz * rz
    return kernel


@by_dim
def gauge_height(D):
    """Water height above ``y_bed`` at each vertical gauge of ``gauges`` (x, z in 3-D; x in 2-D), from the fluid
    particles whose horizontal distance to the gauge's line is below ``radius``. ``method`` 0 ('column'): the top
    of the water column standing on the floor, the highest particle reached from the floor without a vertical gap
    wider than ``gap`` between successive particles (centre + l0 / 2; 0 when the lowest is more than ``gap``
    above the floor), so that drops flying over the gauge do not count, as they do not wet a wave gauge; 1
    ('top'): the highest particle's centre + l0 / 2; 2 ('volume'): their volume N l0^D over the footprint's
    measure (the disk pi radius^2 in 3-D, the segment 2 radius in 2-D)."""
    h2 = _horizontal2[D]

    @jit
    def kernel(pos, kind, gauges, radius, y_bed, l0, method, gap, out):
        buf = np.empty(pos.shape[0])
        r2 = radius * radius
        foot = np.pi * r2 if D == 3 else 2.0 * radius
        cell = l0 ** D
        for q in range(gauges.shape[0]):
            cnt = 0
            for i in range(pos.shape[0]):
                if kind[i] != FLUID:
                    continue
                if h2(pos, i, gauges, q) < r2:
                    buf[cnt] = pos[i, 1]
                    cnt += 1
            if method == 2:
                out[q] = cnt * cell / foot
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
    return kernel


@by_dim
def gauge_fraction(D):
    """Water height above ``y_bed`` at each vertical gauge of ``gauges`` (x, z in 3-D; x in 2-D) by the water
    fraction along its line: phi(y) = sum_j W(|r_j - (x, y[, z])|) / S0 over the fluid particles, W(r) = (1 - r^2 /
    h^2)^3 for r < h (smooth, so phi can be taken at any point) and S0 its sum over a full lattice, the integral
    of W over l0^D: (64 pi / 315) (h / l0)^3 in 3-D, (pi / 4) (h / l0)^2 in 2-D (phi = 1 inside still water, 1/2
    at a flat surface). The height is where phi first falls below ``level`` (0.5: the surface) going up from l0
    above the bed, in steps of l0 / 4, interpolated linearly; 0 if phi is below it there (dry, or a film thinner
    than about l0). Spray and thin sheets above the water, where phi stays below the level, do not count."""
    hor = _horizontal2[D]

    @jit
    def kernel(pos, kind, gauges, h, y_bed, l0, level, out):
        s0 = 64.0 * np.pi / 315.0 * (h / l0) ** 3 if D == 3 else 0.25 * np.pi * (h / l0) ** 2
        h2 = h * h
        bh = np.empty(pos.shape[0])  # the squared horizontal distance
        by = np.empty(pos.shape[0])
        step = 0.25 * l0
        for q in range(gauges.shape[0]):
            cnt = 0
            ytop = -np.inf
            for i in range(pos.shape[0]):
                if kind[i] != FLUID:
                    continue
                d2 = hor(pos, i, gauges, q)
                if d2 < h2:
                    bh[cnt] = d2
                    by[cnt] = pos[i, 1]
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
                    r2 = bh[k] + dy * dy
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
    return kernel
