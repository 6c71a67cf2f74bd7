"""Stabilising kernels: particle shifting, dynamic stabilization and the corrected pressure gradient.

- Particle shifting (Lind, Xu, Stansby & Rogers 2012; the optimized shifting of Khayyer, Gotoh & Shimizu 2017):
  delta r_i = -D <grad C>_i, with the particle-concentration gradient written in MPS form,
  <grad C>_i = (d / n0) sum_j (1 + R (w_ij / w(l0))^4) r_ij w_ij / r^2 (Lind's anti-clumping term, R = 0.2), and
  D = A l0 |u_i| dt. At the free surface the normal part is removed (Lind: surface particles; OPS: surface
  particles and their neighbours), the normal taken from the kernel-weighted centroid of the neighbourhood.
  The velocity follows by a first-order Taylor step u_i += delta r_i . grad u_i.
- Dynamic stabilization (after Tsuruta, Khayyer & Gotoh 2013): for every pair closer than l_DS, the relative
  normal velocity that stops its approach and brings it back by a fraction of the deficit (1: to l_DS in one
  step), shared by density; added to the velocity correction, so it is momentum conserving and acts only where
  particles come too close.
- Gradient correction (Khayyer & Gotoh 2011): <grad p>_i = (1 / n0) C_i sum_j (p_j - p^_i) r_ij w / r^2 with
  C_i = [(1 / n0) sum_j w r_ij (x) r_ij / r^2]^-1 over the same (non-dummy) neighbours. The (p_j - p_i) part is
  then exact for a linear field at any particle arrangement; the (p_i - p^_i) part keeps Gotoh et al. (2002) eq. 3's
  repulsion (without it, fluid next to a dry wall's p = 0 particles is drawn into the wall). A particle with a
  degenerate matrix (a splash, a corner) takes d I, the standard operator.

Conventions as in :mod:`mpsflood.kernels.mps`.
"""

from __future__ import annotations

import numpy as np

from ..kinds import DUMMY, FLUID, REMOVED, TIMBER
from .jit import CHUNKS, chunk_rows, pjit, prange
from .mps import min_near, weight

_min_near = min_near[2]  # these stabilizers are two-dimensional

_TINY = 1e-24


@pjit
def shift_vectors(pos, vel, kind, surface, start, nbr, re, coef, w0, r_anti, amp, l0, dt, max_shift, ops,
                  min_count, dr_out):
    """The shift of every fluid particle into ``dr_out`` (zero for the rest); returns nothing.

    ``coef`` = d / n0, ``w0`` = w(l0), ``r_anti`` = R, ``amp`` = A, ``max_shift`` in m, ``ops`` selects the
    free-surface treatment (False: Lind, normal part removed on surface particles; True: OPS, also on every
    particle with a fluid surface neighbour). Particles with fewer than ``min_count`` neighbours (a splash) are
    not shifted. Walls, dummies and timbers are neighbours (they push fluid away) but never move.
    """
    npart = pos.shape[0]
    re2 = re * re
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            dr_out[i, 0] = 0.0
            dr_out[i, 1] = 0.0
            if kind[i] != FLUID:
                continue
            gx = 0.0
            gy = 0.0
            cx = 0.0
            cy = 0.0
            near = surface[i]
            cnt = 0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == REMOVED:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r2 = max(rx * rx + ry * ry, _TINY)
                if r2 >= re2:
                    continue
                cnt += 1
                w = weight(re, np.sqrt(r2))
                q = w / w0
                q2 = q * q
                f = (1.0 + r_anti * q2 * q2) * w / r2
                gx += f * rx
                gy += f * ry
                cx += w * rx
                cy += w * ry
                if ops and kj == FLUID and surface[j]:
                    near = True
            if cnt < min_count:
                continue
            gx *= coef
            gy *= coef
            spd = np.sqrt(vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1])
            d = amp * l0 * spd * dt
            sx = -d * gx
            sy = -d * gy
            if near:
                cn = np.sqrt(cx * cx + cy * cy)
                if cn > 0.0:
                    nx = cx / cn
                    ny = cy / cn
                    dot = sx * nx + sy * ny
                    sx -= dot * nx
                    sy -= dot * ny
            s = np.sqrt(sx * sx + sy * sy)
            if s > max_shift:
                sx *= max_shift / s
                sy *= max_shift / s
            dr_out[i, 0] = sx
            dr_out[i, 1] = sy


@pjit
def shift_apply(pos, vel, kind, start, nbr, re, coef, taylor, dr, vel_out):
    """r_i += dr_i; with ``taylor``, u_i += dr_i . grad u_i, grad u_i = (d / n0) sum_j (u_j - u_i) (x) r_ij w / r^2
    over the non-dummy neighbours (``coef`` = d / n0), from the velocities before the shift (``vel``), written
    into ``vel_out`` (then copied back by the caller)."""
    npart = pos.shape[0]
    re2 = re * re
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            vel_out[i, 0] = vel[i, 0]
            vel_out[i, 1] = vel[i, 1]
            if not taylor or (dr[i, 0] == 0.0 and dr[i, 1] == 0.0):
                continue
            axx = 0.0
            axy = 0.0
            ayx = 0.0
            ayy = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == DUMMY or kj == REMOVED:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r2 = max(rx * rx + ry * ry, _TINY)
                if r2 >= re2:
                    continue
                f = weight(re, np.sqrt(r2)) / r2
                du = vel[j, 0] - vel[i, 0]
                dv = vel[j, 1] - vel[i, 1]
                axx += f * du * rx
                axy += f * du * ry
                ayx += f * dv * rx
                ayy += f * dv * ry
            vel_out[i, 0] = vel[i, 0] + coef * (axx * dr[i, 0] + axy * dr[i, 1])
            vel_out[i, 1] = vel[i, 1] + coef * (ayx * dr[i, 0] + ayy * dr[i, 1])


@pjit
def dynamic_stabilization(pos, vel, kind, rho_i, start, nbr, dist, dt, restore, du, ds_out):
    """Writes into ``ds_out`` (to be added to ``du``, the velocity correction of the step) the dynamic
    stabilization of every fluid and timber particle: for each neighbour j closer than ``dist`` (l_DS, m), the part
    of the relative normal velocity still missing to stop the approach and bring the pair back by ``restore`` of
    its distance deficit within the step, max(0, restore (l_DS - r) / dt - u_ij . e), shared in the ratio
    rho_j / (rho_i + rho_j) (a fixed wall or dummy takes none; restore = 1 restores l_DS in one step). The
    velocities are those after the pressure correction (``vel`` + ``du``)."""
    npart = pos.shape[0]
    d2 = dist * dist
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            ds_out[i, 0] = 0.0
            ds_out[i, 1] = 0.0
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                continue
            bx = 0.0
            by = 0.0
            uix = vel[i, 0] + du[i, 0]
            uiy = vel[i, 1] + du[i, 1]
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == REMOVED:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r2 = rx * rx + ry * ry
                if r2 >= d2:
                    continue
                r = np.sqrt(max(r2, _TINY))
                ex = rx / r
                ey = ry / r
                mobile = kj == FLUID or kj == TIMBER
                if mobile:
                    ujx = vel[j, 0] + du[j, 0]
                    ujy = vel[j, 1] + du[j, 1]
                    f = rho_i[j] / (rho_i[i] + rho_i[j])
                else:
                    ujx = vel[j, 0]
                    ujy = vel[j, 1]
                    f = 1.0
                vn = (ujx - uix) * ex + (ujy - uiy) * ey
                need = restore * (dist - r) / dt - vn
                if need > 0.0:
                    bx -= f * need * ex
                    by -= f * need * ey
            ds_out[i, 0] = bx
            ds_out[i, 1] = by


@pjit
def pressure_gradient_corrected(pos, kind, p, start, nbr, re_grad, n0, dim, dt, inv_rho, det_min, use_min, own,
                                re_min, du_out):
    """du_i = -(dt / rho_i) (1 / n0) C_i sum_j (p_j - q_i) r_ij w / r^2 for fluid and timber particles, q_i = p^_i
    (the neighbourhood minimum of Gotoh et al. (2002) eq. 3, taken over the neighbours closer than ``re_min``, m) when
    ``use_min`` and not ``own[i]``, else p_i; with the
    correction matrix C_i = M_i^-1, M_i = (1 / n0) sum_j w r_ij (x) r_ij / r^2 over the non-dummy neighbours
    (Khayyer & Gotoh 2011). On the initial lattice M = I / d, so C = d I and the operator is the standard one with
    p^_i = p_i. Where det M_i < ``det_min`` / d^2 (a truncated neighbourhood) the standard d I is used."""
    npart = pos.shape[0]
    re2 = re_grad * re_grad
    rm2 = min(re_min, re_grad) ** 2
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            du_out[i, 0] = 0.0
            du_out[i, 1] = 0.0
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                continue
            gx = 0.0
            gy = 0.0
            mxx = 0.0
            mxy = 0.0
            myy = 0.0
            pi = p[i]
            if use_min and not own[i]:
                pi = _min_near(pos, kind, p, start, nbr, rm2, i)
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == DUMMY or kj == REMOVED:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r2 = max(rx * rx + ry * ry, _TINY)
                if r2 >= re2:
                    continue
                w = weight(re_grad, np.sqrt(r2)) / r2
                f = (p[j] - pi) * w
                gx += f * rx
                gy += f * ry
                mxx += w * rx * rx
                mxy += w * rx * ry
                myy += w * ry * ry
            mxx /= n0
            mxy /= n0
            myy /= n0
            gx /= n0
            gy /= n0
            det = mxx * myy - mxy * mxy
            if det > det_min / (dim * dim):
                cx = (myy * gx - mxy * gy) / det
                cy = (-mxy * gx + mxx * gy) / det
            else:
                cx = dim * gx
                cy = dim * gy
            du_out[i, 0] = -dt * inv_rho[i] * cx
            du_out[i, 1] = -dt * inv_rho[i] * cy
