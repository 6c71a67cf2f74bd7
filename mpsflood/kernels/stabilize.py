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

# the @by_dim kernels here compile under a name of their own per dimension (jit.distinct_symbol, December 25,
# 2026); the edit of this module at that change also dropped its numba cache, compiled under the old names
import numpy as np

from ..kinds import DUMMY, FLUID, REMOVED, TIMBER
from .jit import CHUNKS, by_dim, chunk_rows, pjit, prange
from .mps import dist2, min_near, weight

_TINY = 1e-24


@by_dim
def shift_vectors(D):
    """The shift of every fluid particle into ``dr_out`` (zero for the rest); returns nothing.

    ``coef`` = d / n0, ``w0`` = w(l0), ``r_anti`` = R, ``amp`` = A, ``max_shift`` in m, ``ops`` selects the
    free-surface treatment (False: Lind, normal part removed on surface particles; True: OPS, also on every
    particle with a fluid surface neighbour). Particles with fewer than ``min_count`` neighbours (a splash) are
    not shifted. Walls, dummies and timbers are neighbours (they push fluid away) but never move.
    """
    d2 = dist2[D]

    @pjit
    def kernel(pos, vel, kind, surface, start, nbr, re, coef, w0, r_anti, amp, l0, dt, max_shift, ops, min_count,
               dr_out):
        npart = pos.shape[0]
        re2 = re * re
        for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
            i0_, i1_ = chunk_rows(npart, s_)
            g = np.empty(D)
            c = np.empty(D)
            sh = np.empty(D)
            for i in range(i0_, i1_):
                for a in range(D):
                    dr_out[i, a] = 0.0
                if kind[i] != FLUID:
                    continue
                for a in range(D):
                    g[a] = 0.0
                    c[a] = 0.0
                near = surface[i]
                cnt = 0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == REMOVED:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    if r2 >= re2:
                        continue
                    cnt += 1
                    w = weight(re, np.sqrt(r2))
                    q = w / w0
                    q2 = q * q
                    f = (1.0 + r_anti * q2 * q2) * w / r2
                    for a in range(D):
                        ra = pos[j, a] - pos[i, a]
                        g[a] += f * ra
                        c[a] += w * ra
                    if ops and kj == FLUID and surface[j]:
                        near = True
                if cnt < min_count:
                    continue
                spd = 0.0
                for a in range(D):
                    g[a] *= coef
                    spd += vel[i, a] * vel[i, a]
                d = amp * l0 * np.sqrt(spd) * dt
                for a in range(D):
                    sh[a] = -d * g[a]
                if near:
                    cn = 0.0
                    for a in range(D):
                        cn += c[a] * c[a]
                    cn = np.sqrt(cn)
                    if cn > 0.0:
                        dot = 0.0
                        for a in range(D):
                            dot += sh[a] * (c[a] / cn)
                        for a in range(D):
                            sh[a] -= dot * (c[a] / cn)
                s = 0.0
                for a in range(D):
                    s += sh[a] * sh[a]
                s = np.sqrt(s)
                if s > max_shift:
                    for a in range(D):
                        sh[a] *= max_shift / s
                for a in range(D):
                    dr_out[i, a] = sh[a]
    return kernel


@by_dim
def shift_apply(D):
    """r_i += dr_i; with ``taylor``, u_i += dr_i . grad u_i, grad u_i = (d / n0) sum_j (u_j - u_i) (x) r_ij w / r^2
    over the non-dummy neighbours (``coef`` = d / n0), from the velocities before the shift (``vel``), written
    into ``vel_out`` (then copied back by the caller)."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, vel, kind, start, nbr, re, coef, taylor, dr, vel_out):
        npart = pos.shape[0]
        re2 = re * re
        for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
            i0_, i1_ = chunk_rows(npart, s_)
            A = np.empty((D, D))  # A[b, a] = sum f (u_j - u_i)_b r_a
            for i in range(i0_, i1_):
                moved = False
                for a in range(D):
                    vel_out[i, a] = vel[i, a]
                    moved = moved or dr[i, a] != 0.0
                if not taylor or not moved:
                    continue
                for b in range(D):
                    for a in range(D):
                        A[b, a] = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == DUMMY or kj == REMOVED:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    if r2 >= re2:
                        continue
                    f = weight(re, np.sqrt(r2)) / r2
                    for b in range(D):
                        du = vel[j, b] - vel[i, b]
                        for a in range(D):
                            A[b, a] += f * du * (pos[j, a] - pos[i, a])
                for b in range(D):
                    acc = 0.0
                    for a in range(D):
                        acc += A[b, a] * dr[i, a]
                    vel_out[i, b] = vel[i, b] + coef * acc
    return kernel


@by_dim
def dynamic_stabilization(D):
    """Writes into ``ds_out`` (to be added to ``du``, the velocity correction of the step) the dynamic
    stabilization of every fluid and timber particle: for each neighbour j closer than ``dist`` (l_DS, m), the part
    of the relative normal velocity still missing to stop the approach and bring the pair back by ``restore`` of
    its distance deficit within the step, max(0, restore (l_DS - r) / dt - u_ij . e), shared in the ratio
    rho_j / (rho_i + rho_j) (a fixed wall or dummy takes none; restore = 1 restores l_DS in one step). The
    velocities are those after the pressure correction (``vel`` + ``du``)."""
    d2f = dist2[D]

    @pjit
    def kernel(pos, vel, kind, rho_i, start, nbr, dist, dt, restore, du, ds_out):
        npart = pos.shape[0]
        d2 = dist * dist
        for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
            i0_, i1_ = chunk_rows(npart, s_)
            b = np.empty(D)
            ui = np.empty(D)
            for i in range(i0_, i1_):
                for a in range(D):
                    ds_out[i, a] = 0.0
                ki = kind[i]
                if ki != FLUID and ki != TIMBER:
                    continue
                for a in range(D):
                    b[a] = 0.0
                    ui[a] = vel[i, a] + du[i, a]
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == REMOVED:
                        continue
                    r2 = d2f(pos, i, j)
                    if r2 >= d2:
                        continue
                    r = np.sqrt(max(r2, _TINY))
                    mobile = kj == FLUID or kj == TIMBER
                    f = rho_i[j] / (rho_i[i] + rho_i[j]) if mobile else 1.0
                    vn = 0.0
                    for a in range(D):
                        uj = vel[j, a] + du[j, a] if mobile else vel[j, a]
                        vn += (uj - ui[a]) * ((pos[j, a] - pos[i, a]) / r)
                    need = restore * (dist - r) / dt - vn
                    if need > 0.0:
                        for a in range(D):
                            b[a] -= f * need * ((pos[j, a] - pos[i, a]) / r)
                for a in range(D):
                    ds_out[i, a] = b[a]
    return kernel


@by_dim
def pressure_gradient_corrected(D):
    """du_i = -(dt / rho_i) (1 / n0) C_i sum_j (p_j - q_i) r_ij w / r^2 for fluid and timber particles, q_i = p^_i
    (the neighbourhood minimum of Gotoh et al. (2002) eq. 3, taken over the neighbours closer than ``re_min``, m)
    when ``use_min`` and not ``own[i]``, else p_i; with the correction matrix C_i = M_i^-1, M_i = (1 / n0) sum_j w
    r_ij (x) r_ij / r^2 over the non-dummy neighbours (Khayyer & Gotoh 2011). On the initial lattice M = I / d, so
    C = d I and the operator is the standard one with p^_i = p_i. Where det M_i < ``det_min`` / d^D (a truncated
    neighbourhood; d^2 in 2-D as before) the standard d I is used. The inverse: Cramer's rule (2-D) or the
    adjugate of the symmetric 3 x 3 matrix (3-D). Only the rows where ``rows`` is set are written; the others keep
    what ``du_out`` holds (:class:`mpsflood.physics.schemes.SurfaceCorrectedGradient`)."""
    d2 = dist2[D]
    near_min = min_near[D]

    @pjit
    def kernel(pos, kind, p, start, nbr, re_grad, n0, dim, dt, inv_rho, det_min, use_min, own, re_min, rows, du_out):
        npart = pos.shape[0]
        re2 = re_grad * re_grad
        rm2 = min(re_min, re_grad) ** 2
        scale = 1.0
        for _ in range(D):
            scale *= dim
        for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
            i0_, i1_ = chunk_rows(npart, s_)
            g = np.empty(D)
            M = np.empty((D, D))
            cg = np.empty(D)
            for i in range(i0_, i1_):
                if not rows[i]:  # a row left to another operator: du_out[i] as it is
                    continue
                for a in range(D):
                    du_out[i, a] = 0.0
                ki = kind[i]
                if ki != FLUID and ki != TIMBER:
                    continue
                for a in range(D):
                    g[a] = 0.0
                    for b in range(D):
                        M[a, b] = 0.0
                pi = p[i]
                if use_min and not own[i]:
                    pi = near_min(pos, kind, p, start, nbr, rm2, i)
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == DUMMY or kj == REMOVED:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    if r2 >= re2:
                        continue
                    w = weight(re_grad, np.sqrt(r2)) / r2
                    f = (p[j] - pi) * w
                    for a in range(D):
                        ra = pos[j, a] - pos[i, a]
                        g[a] += f * ra
                        for b in range(a, D):
                            M[a, b] += w * ra * (pos[j, b] - pos[i, b])
                for a in range(D):
                    g[a] /= n0
                    for b in range(a, D):
                        M[a, b] /= n0
                if D == 2:
                    det = M[0, 0] * M[1, 1] - M[0, 1] * M[0, 1]
                    ok = det > det_min / scale
                    if ok:
                        cg[0] = (M[1, 1] * g[0] - M[0, 1] * g[1]) / det
                        cg[1] = (-M[0, 1] * g[0] + M[0, 0] * g[1]) / det
                else:
                    xx, xy, xz = M[0, 0], M[0, 1], M[0, 2]
                    yy, yz, zz = M[1, 1], M[1, 2], M[2, 2]
                    c00 = yy * zz - yz * yz
                    c01 = xz * yz - xy * zz
                    c02 = xy * yz - xz * yy
                    c11 = xx * zz - xz * xz
                    c12 = xy * xz - xx * yz
                    c22 = xx * yy - xy * xy
                    det = xx * c00 + xy * c01 + xz * c02
                    ok = det > det_min / scale
                    if ok:
                        cg[0] = (c00 * g[0] + c01 * g[1] + c02 * g[2]) / det
                        cg[1] = (c01 * g[0] + c11 * g[1] + c12 * g[2]) / det
                        cg[2] = (c02 * g[0] + c12 * g[1] + c22 * g[2]) / det
                if not ok:
                    for a in range(D):
                        cg[a] = dim * g[a]
                for a in range(D):
                    du_out[i, a] = -dt * inv_rho[i] * cg[a]
    return kernel
