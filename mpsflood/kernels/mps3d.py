"""MPS particle interaction kernels in three dimensions (Koshizuka & Oka 1996; mps_methods.md section 7).

The 3-D twins of the pair kernels of :mod:`.mps` (which stay two-dimensional, so the 2-D path is untouched):
the same weight w(r) = max(re/r - 1, 0), the same operators with d = 3, (N, 3) float64 positions and velocities
(x along, y up, z across), int8 kinds and the CSR neighbour list of :mod:`.neighbours3d`. The kernels that do
not read coordinates (surface flags, row numbering, the PPE's compaction, the pressure scatter, the warm start)
are the 2-D module's own. Outputs come last; nothing is allocated in a pair loop.
"""

from __future__ import annotations

import math

import numpy as np

from ..kinds import DUMMY, FLUID, INFLOW, REMOVED, TIMBER, WALL
from .jit import CHUNKS, chunk_rows, jit, pjit, prange
from .mps import weight

_TINY = 1e-24


@jit
def lattice_constants3d(re_n, re_lap, re_grad):
    """n0 for each radius and lambda for the Laplacian, on the initial cubic lattice with spacing 1 (itself
    excluded). Returns (n0_n, n0_lap, lambda_lap, n0_grad, count0_n), lambda in units of l0^2."""
    m = int(max(re_n, re_lap, re_grad)) + 2
    n0n = 0.0
    n0l = 0.0
    n0g = 0.0
    lam = 0.0
    cnt = 0
    for ix in range(-m, m + 1):
        for iy in range(-m, m + 1):
            for iz in range(-m, m + 1):
                if ix == 0 and iy == 0 and iz == 0:
                    continue
                r = np.sqrt(ix * ix + iy * iy + iz * iz)
                if r < re_n:
                    n0n += weight(re_n, r)
                    cnt += 1
                if r < re_lap:
                    w = weight(re_lap, r)
                    n0l += w
                    lam += w * r * r
                if r < re_grad:
                    n0g += weight(re_grad, r)
    return n0n, n0l, lam / n0l, n0g, cnt


@pjit
def number_density3d(pos, start, nbr, re, rows, n_out, count_out):
    """n_i = sum_j w(r_ij) (Gotoh et al. (2002) eq. 7) and the count of neighbours within re, for the particles i in
    ``rows`` (0 for the others: walls with no fluid near enough to be an unknown of the PPE)."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            s = 0.0
            c = 0
            if not rows[i]:
                n_out[i] = 0.0
                count_out[i] = 0
                continue
            xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                rx = pos[j, 0] - xi
                ry = pos[j, 1] - yi
                rz = pos[j, 2] - zi
                r = np.sqrt(max(rx * rx + ry * ry + rz * rz, _TINY))
                s += weight(re, r)
                c += r < re
            n_out[i] = s
            count_out[i] = c


@pjit
def viscosity_gravity3d(pos, vel, kind, start, nbr, re_lap, coef, gx, gy, gz, dt, vel_out):
    """u* = u + dt (nu lap u + g) for fluid and timber particles (Gotoh et al. (2002) eq. 2; the viscous term eq. 4),
    ``coef`` = 2 d nu / (lambda n0) with d = 3; walls and dummies keep their velocity, dummies do not enter the sum."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                vel_out[i, 0] = vel[i, 0]
                vel_out[i, 1] = vel[i, 1]
                vel_out[i, 2] = vel[i, 2]
                continue
            lx = 0.0
            ly = 0.0
            lz = 0.0
            xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
            ui, vi, wi = vel[i, 0], vel[i, 1], vel[i, 2]
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if kind[j] == DUMMY:
                    continue
                rx = pos[j, 0] - xi
                ry = pos[j, 1] - yi
                rz = pos[j, 2] - zi
                r = np.sqrt(max(rx * rx + ry * ry + rz * rz, _TINY))
                w = weight(re_lap, r)
                lx += (vel[j, 0] - ui) * w
                ly += (vel[j, 1] - vi) * w
                lz += (vel[j, 2] - wi) * w
            vel_out[i, 0] = ui + dt * (coef * lx + gx)
            vel_out[i, 1] = vi + dt * (coef * ly + gy)
            vel_out[i, 2] = wi + dt * (coef * lz + gz)


@pjit
def sps_eddy_viscosity3d(pos, vel, kind, start, nbr, re_grad, coef, c2, cap, nu_t_out):
    """The Smagorinsky eddy viscosity nu_t = min((C_s l0)^2 |S|, cap) of the fluid particles, 0 elsewhere, with
    d = 3: the 3-D twin of :func:`mpsflood.kernels.mps.sps_eddy_viscosity` (D_ab = (d / n0) sum_j
    (u_j,a - u_i,a) r_ij,b w / r^2 within ``re_grad``, S = (D + D^T) / 2, |S| = sqrt(2 S_ab S_ab))."""
    npart = pos.shape[0]
    re2 = re_grad * re_grad
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            if kind[i] != FLUID:
                nu_t_out[i] = 0.0
                continue
            d00 = d01 = d02 = d10 = d11 = d12 = d20 = d21 = d22 = 0.0
            xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
            ui, vi, wi = vel[i, 0], vel[i, 1], vel[i, 2]
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == DUMMY or kj == REMOVED:
                    continue
                rx = pos[j, 0] - xi
                ry = pos[j, 1] - yi
                rz = pos[j, 2] - zi
                r2 = max(rx * rx + ry * ry + rz * rz, _TINY)
                if r2 >= re2:
                    continue
                f = weight(re_grad, np.sqrt(r2)) / r2
                du = (vel[j, 0] - ui) * f
                dv = (vel[j, 1] - vi) * f
                dw = (vel[j, 2] - wi) * f
                d00 += du * rx
                d01 += du * ry
                d02 += du * rz
                d10 += dv * rx
                d11 += dv * ry
                d12 += dv * rz
                d20 += dw * rx
                d21 += dw * ry
                d22 += dw * rz
            s01 = 0.5 * (d01 + d10)
            s02 = 0.5 * (d02 + d20)
            s12 = 0.5 * (d12 + d21)
            ss = d00 * d00 + d11 * d11 + d22 * d22 + 2.0 * (s01 * s01 + s02 * s02 + s12 * s12)
            nu_t_out[i] = min(c2 * coef * np.sqrt(2.0 * ss), cap)


@pjit
def viscosity_gravity_sps3d(pos, vel, kind, nu_t, start, nbr, re_lap, coef, nu, gx, gy, gz, dt, vel_out):
    """The explicit predictor with the SPS eddy viscosity, d = 3: the 3-D twin of
    :func:`mpsflood.kernels.mps.viscosity_gravity_sps` (the pair viscosity nu + (nu_t,i + nu_t,j) / 2 between
    fluid particles, nu + nu_t of the fluid one between fluid and solid, nu between solids; ``coef`` =
    2 d / (lambda n0))."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                vel_out[i, 0] = vel[i, 0]
                vel_out[i, 1] = vel[i, 1]
                vel_out[i, 2] = vel[i, 2]
                continue
            ti = nu_t[i]
            fi = ki == FLUID
            lx = 0.0
            ly = 0.0
            lz = 0.0
            xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
            ui, vi, wi = vel[i, 0], vel[i, 1], vel[i, 2]
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == DUMMY:
                    continue
                rx = pos[j, 0] - xi
                ry = pos[j, 1] - yi
                rz = pos[j, 2] - zi
                r = np.sqrt(max(rx * rx + ry * ry + rz * rz, _TINY))
                w = weight(re_lap, r)
                h = 0.5 if (fi and kj == FLUID) else 1.0
                w *= nu + h * (ti + nu_t[j])
                lx += (vel[j, 0] - ui) * w
                ly += (vel[j, 1] - vi) * w
                lz += (vel[j, 2] - wi) * w
            vel_out[i, 0] = ui + dt * (coef * lx + gx)
            vel_out[i, 1] = vi + dt * (coef * ly + gy)
            vel_out[i, 2] = wi + dt * (coef * lz + gz)


@pjit
def collision3d(pos, vel, kind, body, rho_i, start, nbr, dist, restitution, dv_out, dx_out):
    """Pairwise collisions with overlap separation, as :func:`.mps.collision` in 3-D: for mobile i and j closer
    than ``dist`` that approach, the impulse (1 + e) m_j / (m_i + m_j) (u_ij . n) n; i moves back by
    m_j / (m_i + m_j) of the overlap. Particles of the same body are skipped."""
    npart = pos.shape[0]
    d2 = dist * dist
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            for a in range(3):
                dv_out[i, a] = 0.0
                dx_out[i, a] = 0.0
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                continue
            bx = 0.0
            by = 0.0
            bz = 0.0
            sx = 0.0
            sy = 0.0
            sz = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                rz = pos[j, 2] - pos[i, 2]
                r2 = rx * rx + ry * ry + rz * rz
                if r2 >= d2:
                    continue
                if body[i] >= 0 and body[i] == body[j]:
                    continue
                kj = kind[j]
                if kj == REMOVED:
                    continue
                r = np.sqrt(max(r2, _TINY))
                nx = rx / r
                ny = ry / r
                nz = rz / r
                if kj == FLUID or kj == TIMBER:
                    f = rho_i[j] / (rho_i[i] + rho_i[j])
                else:
                    f = 1.0
                sx -= f * (dist - r) * nx
                sy -= f * (dist - r) * ny
                sz -= f * (dist - r) * nz
                vn = (vel[j, 0] - vel[i, 0]) * nx + (vel[j, 1] - vel[i, 1]) * ny + (vel[j, 2] - vel[i, 2]) * nz
                if vn < 0.0:
                    c = (1.0 + restitution) * f * vn
                    bx += c * nx
                    by += c * ny
                    bz += c * nz
            dv_out[i, 0] = bx
            dv_out[i, 1] = by
            dv_out[i, 2] = bz
            dx_out[i, 0] = sx
            dx_out[i, 1] = sy
            dx_out[i, 2] = sz


@pjit
def ppe_unknown_flags3d(pos, kind, surface, start, nbr, re_lap, unk_out):
    """The pressure unknowns (as :func:`.mps.ppe_unknown_flags`): non-surface fluid and timber particles, and
    non-surface wall particles with a fluid or timber neighbour within ``re_lap``; returns their count."""
    npart = pos.shape[0]
    re2 = re_lap * re_lap
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            ki = kind[i]
            u = False
            if not surface[i]:
                if ki == FLUID or ki == TIMBER:
                    u = True
                elif ki == WALL or ki == INFLOW:
                    for k in range(start[i], start[i + 1]):
                        j = nbr[k]
                        kj = kind[j]
                        if kj == FLUID or kj == TIMBER:
                            rx = pos[j, 0] - pos[i, 0]
                            ry = pos[j, 1] - pos[i, 1]
                            rz = pos[j, 2] - pos[i, 2]
                            if rx * rx + ry * ry + rz * rz < re2:
                                u = True
                                break
            unk_out[i] = u
    m = 0
    for i in range(npart):
        m += unk_out[i]
    return m


@pjit
def ppe_rows3d(pos, kind, row_of, unk, start, nbr, re_lap, a, diag_add, diag_ident, buf_idx, buf_dat, counts):
    """Rows of the pressure Poisson matrix (Gotoh et al. (2002) eq. 8) with the standard Laplacian in 3-D: row of
    unknown i is sum_j c_ij (p_i - p_j) + diag_add p_i, c_ij = a w(r), a = 2 d / (lambda n0 rho), d = 3. Layout, surface
    neighbours, dummies and identity rows as :func:`.mps.ppe_rows` (compacted by :func:`.mps.ppe_compact`)."""
    npart = pos.shape[0]
    re2 = re_lap * re_lap
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            row = row_of[i]
            if row < 0:
                continue
            p0 = start[i] + i
            if not unk[i]:
                buf_idx[p0] = row
                buf_dat[p0] = diag_ident
                counts[row] = 1
                continue
            q = p0 + 1
            diag = diag_add
            xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                rx = pos[j, 0] - xi
                ry = pos[j, 1] - yi
                rz = pos[j, 2] - zi
                r2 = max(rx * rx + ry * ry + rz * rz, _TINY)
                if r2 >= re2:
                    continue
                kj = kind[j]
                if kj == DUMMY or kj == REMOVED:
                    continue
                c = a * weight(re_lap, np.sqrt(r2))
                diag += c
                buf_idx[q] = row_of[j]
                buf_dat[q] = -c
                q += unk[j]
            buf_idx[p0] = row
            buf_dat[p0] = diag
            counts[row] = q - p0


@pjit
def pressure_gradient_standard3d(pos, kind, p, start, nbr, re_grad, coef, dt, inv_rho, du_out):
    """Seed eq. 3 in 3-D, one pass: du_i = -(dt / rho_i) (d / n0) sum_j (p_j - p^_i) r_ij w(r) / r^2, p^_i the
    minimum of p over i and its non-dummy neighbours inside re (``coef`` = d / n0, d = 3)."""
    npart = pos.shape[0]
    re2 = re_grad * re_grad
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            du_out[i, 0] = 0.0
            du_out[i, 1] = 0.0
            du_out[i, 2] = 0.0
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                continue
            m = p[i]
            ax = 0.0
            ay = 0.0
            az = 0.0
            ex = 0.0
            ey = 0.0
            ez = 0.0
            xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == DUMMY or kj == REMOVED:
                    continue
                rx = pos[j, 0] - xi
                ry = pos[j, 1] - yi
                rz = pos[j, 2] - zi
                r2 = max(rx * rx + ry * ry + rz * rz, _TINY)
                pj = p[j]
                m = min(m, pj if r2 < re2 else m)
                f = weight(re_grad, np.sqrt(r2)) / r2
                ax += pj * f * rx
                ay += pj * f * ry
                az += pj * f * rz
                ex += f * rx
                ey += f * ry
                ez += f * rz
            c = -dt * inv_rho[i] * coef
            du_out[i, 0] = c * (ax - m * ex)
            du_out[i, 1] = c * (ay - m * ey)
            du_out[i, 2] = c * (az - m * ez)


@pjit
def divergence3d(pos, vel, kind, start, nbr, re, coef, out):
    """(div u)_i = (d / n0) sum_j (u_ij . r_ij / r^2) w(r), dummies left out (``coef`` = d / n0)."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            s = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == DUMMY or kj == REMOVED:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                rz = pos[j, 2] - pos[i, 2]
                r2 = max(rx * rx + ry * ry + rz * rz, _TINY)
                w = weight(re, np.sqrt(r2))
                s += ((vel[j, 0] - vel[i, 0]) * rx + (vel[j, 1] - vel[i, 1]) * ry
                      + (vel[j, 2] - vel[i, 2]) * rz) * w / r2
            out[i] = coef * s


@jit
def advance_mobile3d(pos, vel, kind, dt):
    """r += dt u for the fluid and timber particles."""
    for i in range(pos.shape[0]):
        ki = kind[i]
        if ki == FLUID or ki == TIMBER:
            pos[i, 0] += dt * vel[i, 0]
            pos[i, 1] += dt * vel[i, 1]
            pos[i, 2] += dt * vel[i, 2]


@jit
def apply_correction3d(pos, vel, vstar, du, dt):
    """u = u* + du, r += dt du."""
    for i in range(pos.shape[0]):
        for a in range(3):
            vel[i, a] = vstar[i, a] + du[i, a]
            pos[i, a] += dt * du[i, a]


@jit
def apply_collision3d(pos, vstar, dv, dx, dt, separate):
    """u* += dv, r += dt dv (+ dx when overlaps are separated)."""
    for i in range(pos.shape[0]):
        for a in range(3):
            vstar[i, a] += dv[i, a]
            pos[i, a] += dt * dv[i, a]
            if separate:
                pos[i, a] += dx[i, a]


@jit
def max_speed3d(vel, kind):
    """Largest speed of the fluid and timber particles."""
    m = 0.0
    for i in range(vel.shape[0]):
        ki = kind[i]
        s = 0.0
        if ki == FLUID or ki == TIMBER:
            s = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1] + vel[i, 2] * vel[i, 2]
        m = max(m, s)
    return np.sqrt(m)


@jit
def mobile_health3d(pos, vel, kind, n_star, x0, x1, y0, z0, z1):
    """One pass over the fluid and timber particles: (a position or velocity not finite, a particle outside
    x0 < x < x1, y > y0, z0 < z < z1, the largest n*)."""
    bad = False
    out = False
    nmax = 0.0
    for i in range(pos.shape[0]):
        ki = kind[i]
        if ki != FLUID and ki != TIMBER:
            continue
        x = pos[i, 0]
        y = pos[i, 1]
        z = pos[i, 2]
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z) and np.isfinite(vel[i, 0])
                and np.isfinite(vel[i, 1]) and np.isfinite(vel[i, 2])):
            bad = True
        if x < x0 or x > x1 or y < y0 or z < z0 or z > z1:
            out = True
        if n_star[i] > nmax:
            nmax = n_star[i]
    return bad, out, nmax


@jit
def probe_pressure3d(pos, kind, p, points, radius, out):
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
def gauge_height3d(pos, kind, gauges, radius, y_bed, l0, method, gap, out):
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
def _other_solid3d(kind, body, i, j):
    """j is a solid that is not part of i's own timber: another timber, a wall or an inflow wall (as 2-D)."""
    kj = kind[j]
    if kj == TIMBER:
        return body[j] != body[i]
    return kj == WALL or kj == INFLOW


@jit
def solid_contacts3d(pos, kind, body, solids, start, nbr, dist, re, seed, out):
    """The particles around a solid-solid contact in 3-D, as :func:`mpsflood.kernels.mps.solid_contacts`: a
    timber particle (indices ``solids``) and a particle of another solid closer than ``dist`` are both seeds;
    every particle (fluid, timber, wall) within ``re`` of a timber seed, and every timber particle within ``re``
    of any seed, goes into ``out``. ``seed`` and ``out`` are cleared first."""
    seed[:] = False
    out[:] = False
    d2 = dist * dist
    for t in range(solids.shape[0]):
        i = solids[t]
        if kind[i] != TIMBER:
            continue
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if _other_solid3d(kind, body, i, j):
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                rz = pos[j, 2] - pos[i, 2]
                if rx * rx + ry * ry + rz * rz < d2:
                    seed[i] = True
                    seed[j] = True
    r2 = re * re
    for t in range(solids.shape[0]):
        i = solids[t]
        if kind[i] != TIMBER:
            continue
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            kj = kind[j]
            if not (seed[i] or seed[j]) or kj == DUMMY or kj == REMOVED:
                continue
            rx = pos[j, 0] - pos[i, 0]
            ry = pos[j, 1] - pos[i, 1]
            rz = pos[j, 2] - pos[i, 2]
            if rx * rx + ry * ry + rz * rz < r2:
                if seed[j]:
                    out[i] = True
                if seed[i]:
                    out[j] = True


@pjit
def contact_surface3d(pos, kind, contact, n_star, n0, beta, start, nbr, re, offset, surface):
    """Free surface of the particles marked in ``contact`` (3-D :func:`mpsflood.kernels.mps.contact_surface`):
    n*_i < beta n0 and also the neighbourhood centroid |sum_j w r_ij| / sum_j w farther than ``offset`` (m)."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            if not contact[i]:
                continue
            if n_star[i] >= beta * n0:
                surface[i] = False
                continue
            sx = 0.0
            sy = 0.0
            sz = 0.0
            sw = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if kind[j] == REMOVED:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                rz = pos[j, 2] - pos[i, 2]
                w = weight(re, np.sqrt(max(rx * rx + ry * ry + rz * rz, _TINY)))
                sx += w * rx
                sy += w * ry
                sz += w * rz
                sw += w
            surface[i] = np.sqrt(sx * sx + sy * sy + sz * sz) / max(sw, _TINY) > offset


@jit
def gauge_fraction3d(pos, kind, gauges, h, y_bed, l0, level, out):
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


@pjit
def near_fluid(kind, start, nbr, out):
    """out[i]: wall (or soluble-wall) particle i has a fluid or timber particle in its neighbour list."""
    npart = kind.shape[0]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            u = False
            if kind[i] == WALL or kind[i] == INFLOW:
                for k in range(start[i], start[i + 1]):
                    kj = kind[nbr[k]]
                    if kj == FLUID or kj == TIMBER:
                        u = True
                        break
            out[i] = u


@jit
def over_walls(pos, kind, x0, x1, top, z0, z1, out):
    """Fluid particles above ``top`` and outside x0 < x < x1, z0 < z < z1 (gone over a wall) into ``out``;
    returns their count."""
    m = 0
    for i in range(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        x = pos[i, 0]
        z = pos[i, 2]
        if pos[i, 1] > top and (x < x0 or x > x1 or z < z0 or z > z1):
            out[m] = i
            m += 1
    return m


@jit
def _guard_boxes(pos, vel, i, e, boxes):
    """Particle i more than ``e`` inside a box (x0, x1, y0, y1, z0, z1) of ``boxes`` is put back at ``e`` past its
    nearest face (not the bottom of a box standing at y = 0 or below) and loses its velocity into the box. Returns
    whether it was moved."""
    hit = False
    for b in range(boxes.shape[0]):
        bx0 = boxes[b, 0] + e
        bx1 = boxes[b, 1] - e
        by0 = boxes[b, 2] + e
        by1 = boxes[b, 3] - e
        bz0 = boxes[b, 4] + e
        bz1 = boxes[b, 5] - e
        x = pos[i, 0]
        y = pos[i, 1]
        z = pos[i, 2]
        if x > bx0 and x < bx1 and y > by0 and y < by1 and z > bz0 and z < bz1:
            # distances to the six faces (the bottom face only when the box does not stand on the floor)
            best = x - bx0
            face = 0
            if bx1 - x < best:
                best = bx1 - x
                face = 1
            if boxes[b, 2] > 0.0 and y - by0 < best:
                best = y - by0
                face = 2
            if by1 - y < best:
                best = by1 - y
                face = 3
            if z - bz0 < best:
                best = z - bz0
                face = 4
            if bz1 - z < best:
                face = 5
            if face == 0:
                pos[i, 0] = bx0
                vel[i, 0] = min(vel[i, 0], 0.0)
            elif face == 1:
                pos[i, 0] = bx1
                vel[i, 0] = max(vel[i, 0], 0.0)
            elif face == 2:
                pos[i, 1] = by0
                vel[i, 1] = min(vel[i, 1], 0.0)
            elif face == 3:
                pos[i, 1] = by1
                vel[i, 1] = max(vel[i, 1], 0.0)
            elif face == 4:
                pos[i, 2] = bz0
                vel[i, 2] = min(vel[i, 2], 0.0)
            else:
                pos[i, 2] = bz1
                vel[i, 2] = max(vel[i, 2], 0.0)
            hit = True
    return hit


@jit
def guard_tank3d(pos, vel, kind, x1, y1, z1, lid, e, boxes):
    """Keeps fluid out of the tank's walls and boxes (the 3-D WallGuard of :mod:`mpsflood.physics.boundaries`): a
    fluid particle more than ``e`` past an inner face (the floor y = 0, the walls x = 0, x1, z = 0, z1, a lid at
    y1 when ``lid``; the faces of each box (x0, x1, y0, y1, z0, z1) of ``boxes``) is put back at ``e`` past it and
    loses its velocity into the solid. A box is left through its nearest face that is not on the floor. Returns
    the count of particles put back."""
    n = 0
    for i in range(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        hit = False
        if pos[i, 0] < -e:
            pos[i, 0] = -e
            vel[i, 0] = max(vel[i, 0], 0.0)
            hit = True
        elif pos[i, 0] > x1 + e:
            pos[i, 0] = x1 + e
            vel[i, 0] = min(vel[i, 0], 0.0)
            hit = True
        if pos[i, 2] < -e:
            pos[i, 2] = -e
            vel[i, 2] = max(vel[i, 2], 0.0)
            hit = True
        elif pos[i, 2] > z1 + e:
            pos[i, 2] = z1 + e
            vel[i, 2] = min(vel[i, 2], 0.0)
            hit = True
        if pos[i, 1] < -e:
            pos[i, 1] = -e
            vel[i, 1] = max(vel[i, 1], 0.0)
            hit = True
        elif lid and pos[i, 1] > y1 + e:
            pos[i, 1] = y1 + e
            vel[i, 1] = min(vel[i, 1], 0.0)
            hit = True
        hit |= _guard_boxes(pos, vel, i, e, boxes)
        n += hit
    return n


@jit
def guard_boxes3d(pos, vel, kind, e, boxes):
    """The channel's wall guard: as :func:`guard_tank3d` with only the boxes (the bed, the side walls, the weir, the
    deck and the piers of a 3-D channel are boxes). Returns the count of fluid particles put back."""
    n = 0
    for i in range(pos.shape[0]):
        if kind[i] == FLUID:
            n += _guard_boxes(pos, vel, i, e, boxes)
    return n


@jit
def guard_cylinders3d(pos, vel, kind, e, cyls):
    """The round piers' wall guard: a fluid particle more than ``e`` inside a vertical cylinder (x_c, z_c, r, y0, y1)
    of ``cyls`` (between y0 and y1, within r - e of its axis) is put back radially at r - e and loses its velocity
    into the cylinder (the inward radial part). On the axis itself it leaves upstream (-x). Returns the count of
    fluid particles put back."""
    n = 0
    for i in range(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        for c in range(cyls.shape[0]):
            y = pos[i, 1]
            if y <= cyls[c, 3] or y >= cyls[c, 4]:
                continue
            re_ = cyls[c, 2] - e
            dx = pos[i, 0] - cyls[c, 0]
            dz = pos[i, 2] - cyls[c, 1]
            d2 = dx * dx + dz * dz
            if d2 >= re_ * re_:
                continue
            d = math.sqrt(d2)
            if d > 0.0:
                nx = dx / d
                nz = dz / d
            else:
                nx = -1.0
                nz = 0.0
            pos[i, 0] = cyls[c, 0] + re_ * nx
            pos[i, 2] = cyls[c, 1] + re_ * nz
            vn = vel[i, 0] * nx + vel[i, 2] * nz
            if vn < 0.0:
                vel[i, 0] -= vn * nx
                vel[i, 2] -= vn * nz
            n += 1
    return n


@pjit
def eddy_viscosity_fluid3d(pos, vel, kind, start, nbr, re_lap, coef, dt, vel_out):
    """u* += dt nu_t lap u among the fluid only (``coef`` = 2 d nu_t / (lambda n0)): a lateral eddy viscosity
    that mixes the water's momentum without making the walls no-slip (their shear comes from the side walls'
    Manning law, :class:`mpsflood.physics.boundaries.BedResistance`). ``vel`` the velocities at the start of the
    step, ``vel_out`` the predicted ones it adds to."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            if kind[i] != FLUID:
                continue
            lx = 0.0
            ly = 0.0
            lz = 0.0
            xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
            ui, vi, wi = vel[i, 0], vel[i, 1], vel[i, 2]
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if kind[j] != FLUID:
                    continue
                rx = pos[j, 0] - xi
                ry = pos[j, 1] - yi
                rz = pos[j, 2] - zi
                r = np.sqrt(max(rx * rx + ry * ry + rz * rz, _TINY))
                w = weight(re_lap, r)
                lx += (vel[j, 0] - ui) * w
                ly += (vel[j, 1] - vi) * w
                lz += (vel[j, 2] - wi) * w
            vel_out[i, 0] += dt * coef * lx
            vel_out[i, 1] += dt * coef * ly
            vel_out[i, 2] += dt * coef * lz
