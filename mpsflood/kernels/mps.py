"""MPS particle interaction kernels (Koshizuka & Oka 1996; Gotoh, Sakai & Hayashi 2002, eqs. 3-9).

Conventions: r_ij = r_j - r_i, r = |r_ij|; kernel w(r) = re/r - 1 for r < re, else 0 (Gotoh et al. (2002) eq. 6),
written branch-free as max(re/r - 1, 0). Arrays are (N, d) float64 positions and velocities, int8 kinds, and the CSR
neighbour list (start, nbr) of :mod:`mpsflood.kernels.neighbours`. Outputs come last; nothing is allocated in a
pair loop.
"""

from __future__ import annotations

import numpy as np

from ..kinds import DUMMY, FLUID, INFLOW, REMOVED, TIMBER, WALL
from .jit import CHUNKS, chunk_rows, ijit, jit, pjit, prange

_TINY = 1e-24


@ijit
def weight(re, r):
    """The MPS kernel w(r) = re / r - 1 for r < re, else 0 (Gotoh et al. (2002) eq. 6), branch-free."""
    return max(re / r - 1.0, 0.0)


@pjit
def number_density(pos, start, nbr, re, n_out, count_out):
    """n_i = sum_j w(r_ij) over every neighbour (Gotoh et al. (2002) eq. 7), and the count of neighbours within re."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            s = 0.0
            c = 0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r = np.sqrt(max(rx * rx + ry * ry, _TINY))
                s += weight(re, r)
                c += r < re
            n_out[i] = s
            count_out[i] = c


@pjit
def viscosity_gravity(pos, vel, kind, start, nbr, re_lap, coef, gx, gy, dt, vel_out):
    """Explicit predictor u* = u + dt (nu lap u + g) for fluid and timber particles (Gotoh et al. (2002) eq. 2; the
    viscous term eq. 4).

    ``coef`` = 2 d nu / (lambda n0). Walls and dummies keep their velocity; dummies do not enter the sum.
    """
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                vel_out[i, 0] = vel[i, 0]
                vel_out[i, 1] = vel[i, 1]
                continue
            lx = 0.0
            ly = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if kind[j] == DUMMY:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r = np.sqrt(max(rx * rx + ry * ry, _TINY))
                w = weight(re_lap, r)
                lx += (vel[j, 0] - vel[i, 0]) * w
                ly += (vel[j, 1] - vel[i, 1]) * w
            vel_out[i, 0] = vel[i, 0] + dt * (coef * lx + gx)
            vel_out[i, 1] = vel[i, 1] + dt * (coef * ly + gy)


@pjit
def sps_eddy_viscosity(pos, vel, kind, start, nbr, re_grad, coef, c2, cap, nu_t_out):
    """Smagorinsky eddy viscosity of the sub-particle-scale stress (Gotoh, Shibahara & Sakai 2001):

    nu_t,i = min((C_s l0)^2 |S|_i, cap),   |S| = sqrt(2 S_ab S_ab),   S = (D + D^T) / 2,
    D_ab,i = (d / n0) sum_j (u_j,a - u_i,a) r_ij,b w(r) / r^2   (the MPS gradient, Gotoh et al. (2002) eq. 3),

    for the fluid particles, over their non-dummy neighbours within ``re_grad`` (walls with their velocity);
    0 for every other particle. ``coef`` = d / n0 (gradient radius), ``c2`` = (C_s l0)^2, ``cap`` the largest
    nu_t the explicit stage takes at this dt. On a lattice the operator is exact for a linear field, so a
    rigid translation gives nu_t = 0 and a simple shear u = gamma y gives |S| = gamma.
    """
    npart = pos.shape[0]
    re2 = re_grad * re_grad
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            if kind[i] != FLUID:
                nu_t_out[i] = 0.0
                continue
            dxx = 0.0
            dxy = 0.0
            dyx = 0.0
            dyy = 0.0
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
                f = weight(re_grad, np.sqrt(r2)) / r2
                ux = (vel[j, 0] - vel[i, 0]) * f
                uy = (vel[j, 1] - vel[i, 1]) * f
                dxx += ux * rx
                dxy += ux * ry
                dyx += uy * rx
                dyy += uy * ry
            sxy = 0.5 * (dxy + dyx)
            s = coef * np.sqrt(2.0 * (dxx * dxx + dyy * dyy + 2.0 * sxy * sxy))
            nu_t_out[i] = min(c2 * s, cap)


@pjit
def viscosity_gravity_sps(pos, vel, kind, nu_t, start, nbr, re_lap, coef, nu, gx, gy, dt, vel_out):
    """Explicit predictor with the SPS eddy viscosity, the Laplacian form with a pair viscosity:

    u*_i = u_i + dt ((2 d / (lambda n0)) sum_j nu_ij (u_j - u_i) w(r) + g),
    nu_ij = nu + (nu_t,i + nu_t,j) / 2 between two fluid particles, nu + nu_t of the fluid one between a fluid
    and a solid particle (timber, wall, soluble wall: the solid takes the fluid's eddy viscosity), nu between
    two solid particles.

    nu_ij is symmetric, so the viscous pair forces between mobile particles are equal and opposite. It
    discretises div(nu_e grad u) = nu_e lap u + grad nu_e . grad u, nu_e = nu + nu_t; the term
    grad nu_t . (grad u)^T of div(2 nu_e S) is left out (it vanishes where nu_t is uniform). ``coef`` =
    2 d / (lambda n0); ``nu_t`` from :func:`sps_eddy_viscosity` (0 off the fluid). With nu_t = 0 this is
    :func:`viscosity_gravity` with ``coef`` nu. Walls and dummies keep their velocity; dummies do not enter.
    """
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                vel_out[i, 0] = vel[i, 0]
                vel_out[i, 1] = vel[i, 1]
                continue
            ti = nu_t[i]
            fi = ki == FLUID
            lx = 0.0
            ly = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == DUMMY:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r = np.sqrt(max(rx * rx + ry * ry, _TINY))
                w = weight(re_lap, r)
                h = 0.5 if (fi and kj == FLUID) else 1.0  # one of the two is 0 unless both are fluid
                w *= nu + h * (ti + nu_t[j])
                lx += (vel[j, 0] - vel[i, 0]) * w
                ly += (vel[j, 1] - vel[i, 1]) * w
            vel_out[i, 0] = vel[i, 0] + dt * (coef * lx + gx)
            vel_out[i, 1] = vel[i, 1] + dt * (coef * ly + gy)


@pjit
def collision(pos, vel, kind, body, rho_i, start, nbr, dist, restitution, dv_out, dx_out):
    """Pairwise collisions (Koshizuka-lab textbook model, mass weighted), with overlap separation.

    For mobile i and a neighbour j closer than ``dist``: if they approach, i receives the impulse
    (1 + e) m_j / (m_i + m_j) (u_ij . n) n (m_j infinite for fixed particles); in any case i moves back by
    m_j / (m_i + m_j) of the overlap (dist - r) along -n, so overlapping particles (a hard start, a violent
    impact) are pulled apart before the pressure solve sees a number density far from the lattice one.
    Particles of the same body are skipped. Writes the velocity change to ``dv_out`` and the displacement to
    ``dx_out``.
    """
    npart = pos.shape[0]
    d2 = dist * dist
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            dv_out[i, 0] = 0.0
            dv_out[i, 1] = 0.0
            dx_out[i, 0] = 0.0
            dx_out[i, 1] = 0.0
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                continue
            bx = 0.0
            by = 0.0
            sx = 0.0
            sy = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r2 = rx * rx + ry * ry
                if r2 >= d2:
                    continue
                if body[i] >= 0 and body[i] == body[j]:
                    continue
                r = np.sqrt(max(r2, _TINY))
                nx = rx / r
                ny = ry / r
                kj = kind[j]
                if kj == FLUID or kj == TIMBER:
                    f = rho_i[j] / (rho_i[i] + rho_i[j])
                else:
                    f = 1.0
                sx -= f * (dist - r) * nx
                sy -= f * (dist - r) * ny
                vn = (vel[j, 0] - vel[i, 0]) * nx + (vel[j, 1] - vel[i, 1]) * ny
                if vn < 0.0:
                    bx += (1.0 + restitution) * f * vn * nx
                    by += (1.0 + restitution) * f * vn * ny
            dv_out[i, 0] = bx
            dv_out[i, 1] = by
            dx_out[i, 0] = sx
            dx_out[i, 1] = sy


@jit
def surface_flags(kind, n_star, count, n0, beta, count0, ratio, mode, centroid, offset, surface_out):
    """Free surface: n*_i < beta n0 (Gotoh et al. (2002) eq. 9). ``mode`` 1 also requires N_i < ratio N0 (neighbour
    count); mode 2 also requires the neighbourhood centroid offset ``centroid[i]`` > ``offset`` (m)."""
    npart = kind.shape[0]
    for i in range(npart):
        s = n_star[i] < beta * n0
        if mode == 1:
            s = s and (count[i] < ratio * count0)
        elif mode == 2:
            s = s and (centroid[i] > offset)
        surface_out[i] = s


@jit
def ppe_unknown_flags(pos, kind, surface, start, nbr, re_lap, unk_out):
    """Which particles are pressure unknowns; returns their count.

    Unknowns are the non-surface fluid and timber particles, and the non-surface wall and inflow-wall particles
    that have a fluid or timber neighbour within ``re_lap`` (walls no fluid can reach stay out of the solve).
    """
    npart = pos.shape[0]
    re2 = re_lap * re_lap
    m = 0
    for i in range(npart):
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
                        if rx * rx + ry * ry < re2:
                            u = True
                            break
        unk_out[i] = u
        m += u
    return m


@jit
def number_rows(mask, row_out):
    """row_out[i] = running number of i among the particles in ``mask``, -1 elsewhere; returns the count."""
    m = 0
    for i in range(mask.shape[0]):
        if mask[i]:
            row_out[i] = m
            m += 1
        else:
            row_out[i] = -1
    return m


@jit
def lap_coef(a, a_hl, hl, re_lap, r, r2):
    """The PPE pair coefficient c_ij = a w(r) + a_hl re / r^3 of a pair inside re_lap (:func:`ppe_rows`); ``hl``:
    a_hl != 0 (the standard Laplacian skips the second division)."""
    # w(r) written out, not weight(): here the compiled arithmetic differs in the last bit through the helper (the
    # hashes of benchmarks/state_hash.py change), and the pair is inside re_lap, where the two are equal
    c = a * (re_lap / r - 1.0)
    if hl:
        c += a_hl * re_lap / (r2 * r)
    return c


@pjit
def ppe_rows(pos, kind, row_of, unk, start, nbr, re_lap, a, a_hl, diag_add, diag_ident, buf_idx, buf_dat,
             counts):
    """The rows of the pressure Poisson matrix (Gotoh et al. (2002) eq. 8), each written into its slot of padded
    buffers.

    Row of unknown i: sum_j c_ij (p_i - p_j) + diag_add p_i over the neighbours inside re_lap, with the pair
    coefficient c_ij = a w(r) + a_hl re / r^3:
    - standard Laplacian (Gotoh et al. (2002) eqs. 4-5): a = 2 d / (lambda n0 rho), a_hl = 0;
    - higher-order Laplacian of Khayyer & Gotoh (2010): a = 0, a_hl = c / (n0 rho), with c fixed by the lattice
      patch test lap(x^2 + y^2) = 4 (:func:`hl_lattice_sum`).
    Surface neighbours enter the diagonal only (p = 0 there); dummy particles are left out. A particle with a row
    but not unknown this step (fixed numbering) gets an identity row ``diag_ident``, so its pressure solves to 0.
    The slot of particle i starts at ``start[i] + i`` (room for its whole neighbour list and the diagonal);
    ``counts[row]`` gets the row's length. Entries are in neighbour-list order, the diagonal first.
    """
    npart = pos.shape[0]
    re2 = re_lap * re_lap
    hl = a_hl != 0.0
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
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
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r2 = max(rx * rx + ry * ry, _TINY)
                if r2 >= re2:
                    continue
                kj = kind[j]
                if kj == DUMMY or kj == REMOVED:
                    continue
                r = np.sqrt(r2)
                c = lap_coef(a, a_hl, hl, re_lap, r, r2)
                diag += c
                buf_idx[q] = row_of[j]  # written always, kept when j is an unknown (branch-free)
                buf_dat[q] = -c
                q += unk[j]
            buf_idx[p0] = row
            buf_dat[p0] = diag
            counts[row] = q - p0


@pjit
def ppe_compact(rows, start, buf_idx, buf_dat, indptr, indices, data, unk, src, p, b_out, x0_out, diag_out):
    """Copy the padded rows into the CSR arrays (``indptr`` already summed from the row lengths), and gather
    the right-hand side (the source where unknown, else 0), the warm start (the guess ``p``) and the diagonal
    (the first entry of every row)."""
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(rows.shape[0], s_)
        for r in range(i0_, i1_):
            i = rows[r]
            p0 = start[i] + i
            q0 = indptr[r]
            for t in range(indptr[r + 1] - q0):
                indices[q0 + t] = buf_idx[p0 + t]
                data[q0 + t] = buf_dat[p0 + t]
            diag_out[r] = buf_dat[p0]
            b_out[r] = src[i] if unk[i] else 0.0
            x0_out[r] = p[i]


@jit
def scatter_pressure(rows, unk, x, clamp, p_out, raw_out):
    """p = x on the unknowns, 0 elsewhere (surface, walls out of the solve), clamped at 0 if asked; ``raw_out``
    gets the same before the clamp (the solution itself, for the next warm start)."""
    for i in range(p_out.shape[0]):
        p_out[i] = 0.0
        raw_out[i] = 0.0
    for r in range(rows.shape[0]):
        i = rows[r]
        v = x[r] if unk[i] else 0.0
        raw_out[i] = v
        if clamp and v < 0.0:
            v = 0.0
        p_out[i] = v


@jit
def extrapolate(a, b, f, out):
    """out = a + f (a - b): the next pressure from the last two solutions (linear in time)."""
    for i in range(out.shape[0]):
        out[i] = a[i] + f * (a[i] - b[i])


@jit
def _gradient_sum(pos, kind, p, b, ai, start, nbr, re_grad, i):
    """sum_j (a_i + p_j - b_j) r_ij w(r) / r^2 over the non-dummy neighbours of i (the sum of Gotoh et al. (2002)
    eq. 3)."""
    gx = 0.0
    gy = 0.0
    for k in range(start[i], start[i + 1]):
        j = nbr[k]
        kj = kind[j]
        if kj == DUMMY or kj == REMOVED:
            continue
        rx = pos[j, 0] - pos[i, 0]
        ry = pos[j, 1] - pos[i, 1]
        r2 = max(rx * rx + ry * ry, _TINY)
        w = weight(re_grad, np.sqrt(r2))
        f = (ai + p[j] - b[j]) * w / r2
        gx += f * rx
        gy += f * ry
    return gx, gy


@jit
def min_near(pos, kind, p, start, nbr, re2, i):
    """min of p over i and its non-dummy neighbours closer than sqrt(re2)."""
    m = p[i]
    for k in range(start[i], start[i + 1]):
        j = nbr[k]
        kj = kind[j]
        if kj == DUMMY or kj == REMOVED:
            continue
        rx = pos[j, 0] - pos[i, 0]
        ry = pos[j, 1] - pos[i, 1]
        if rx * rx + ry * ry < re2:
            m = min(m, p[j])
    return m


@pjit
def pressure_gradient(pos, kind, a, p, b, start, nbr, re_grad, coef, dt, inv_rho, du_out):
    """Velocity correction du_i = -(dt / rho_i) <grad p>_i for fluid and timber particles, with

    <grad p>_i = (d / n0) sum_j (a_i + p_j - b_j) r_ij w(r) / r^2,   ``coef`` = d / n0.

    The pair coefficient picks the scheme (p^ from :func:`neighbourhood_min`):
    - standard, Gotoh et al. (2002) eq. 3 (Koshizuka & Oka 1996): a = -p^, b = 0, i.e. (p_j - p^_i);
    - CMPS (Khayyer & Gotoh 2008): a = p - p^, b = p^, i.e. (p_i + p_j) - (p^_i + p^_j), symmetric in i and j,
      so the pair terms are antisymmetric and pressure changes no total momentum (equal particle masses).
    """
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            du_out[i, 0] = 0.0
            du_out[i, 1] = 0.0
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                continue
            gx, gy = _gradient_sum(pos, kind, p, b, a[i], start, nbr, re_grad, i)
            du_out[i, 0] = -dt * inv_rho[i] * coef * gx
            du_out[i, 1] = -dt * inv_rho[i] * coef * gy


@jit
def max_speed(vel, kind):
    """Largest speed of the fluid and timber particles."""
    m = 0.0
    for i in range(vel.shape[0]):
        ki = kind[i]
        s = 0.0
        if ki == FLUID or ki == TIMBER:
            s = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]
        m = max(m, s)
    return np.sqrt(m)


@jit
def lattice_constants(re_n, re_lap, re_grad):
    """n0 for each radius and lambda for the Laplacian, on the initial square lattice with spacing 1.

    Returns (n0_n, n0_lap, lambda_lap, n0_grad, count0_n), lambda in units of l0^2 (Gotoh et al. (2002) eq. 5, 7).
    """
    m = int(max(re_n, re_lap, re_grad)) + 2
    n0n = 0.0
    n0l = 0.0
    n0g = 0.0
    lam = 0.0
    cnt = 0
    for ix in range(-m, m + 1):
        for iy in range(-m, m + 1):
            if ix == 0 and iy == 0:
                continue
            r = np.sqrt(ix * ix + iy * iy)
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
def divergence(pos, vel, kind, start, nbr, re, coef, out):
    """Velocity divergence (div u)_i = (d / n0) sum_j (u_ij . r_ij / r^2) w(r), dummies left out."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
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
                r2 = max(rx * rx + ry * ry, _TINY)
                w = weight(re, np.sqrt(r2))
                s += ((vel[j, 0] - vel[i, 0]) * rx + (vel[j, 1] - vel[i, 1]) * ry) * w / r2
            out[i] = coef * s


@pjit
def number_density_rate(pos, vel, kind, start, nbr, re, out):
    """Dn_i/Dt = -sum_j (re / r^3) (r_ij . u_ij) for w = re/r - 1 (Khayyer & Gotoh 2009), dummies included
    (they are fixed, so they count through r_ij . u_ij with u_j = 0)."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            s = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if kind[j] == REMOVED:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r2 = max(rx * rx + ry * ry, _TINY)
                r = np.sqrt(r2)
                if r < re:
                    s -= re / (r2 * r) * ((vel[j, 0] - vel[i, 0]) * rx + (vel[j, 1] - vel[i, 1]) * ry)
            out[i] = s


@jit
def hl_lattice_sum(re):
    """sum_j re / r over the unit lattice inside re (for the HL Laplacian constant)."""
    m = int(re) + 2
    s = 0.0
    for ix in range(-m, m + 1):
        for iy in range(-m, m + 1):
            if ix == 0 and iy == 0:
                continue
            r = np.sqrt(ix * ix + iy * iy)
            if r < re:
                s += re / r
    return s


@pjit
def neighbourhood_min(pos, kind, p, start, nbr, re, every, out):
    """p^_i = min of p over i and its non-dummy neighbours within ``re`` (the minimum of Gotoh et al. (2002) eq. 3),
    for every particle when ``every`` (CMPS needs p^_j of walls too), else for fluid and timber particles only (p^ = p
    for the rest)."""
    npart = pos.shape[0]
    re2 = re * re
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            if not every and kind[i] != FLUID and kind[i] != TIMBER:
                out[i] = p[i]
            else:
                out[i] = min_near(pos, kind, p, start, nbr, re2, i)


@jit
def _centroid(pos, kind, start, nbr, re, i):
    """|sum_j w r_ij| / sum_j w for particle i (m)."""
    sx = 0.0
    sy = 0.0
    sw = 0.0
    for k in range(start[i], start[i + 1]):
        j = nbr[k]
        if kind[j] == REMOVED:
            continue
        rx = pos[j, 0] - pos[i, 0]
        ry = pos[j, 1] - pos[i, 1]
        w = weight(re, np.sqrt(max(rx * rx + ry * ry, _TINY)))
        sx += w * rx
        sy += w * ry
        sw += w
    return np.sqrt(sx * sx + sy * sy) / max(sw, _TINY)


@pjit
def centroid_offset(pos, kind, start, nbr, re, out):
    """|sum_j w r_ij| / sum_j w: how far the weighted centre of i's neighbourhood lies from i (m); near zero
    inside the fluid, about a particle spacing or more at a free surface."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            out[i] = _centroid(pos, kind, start, nbr, re, i)


@jit
def _other_solid(kind, body, i, j):
    """j is a solid that is not part of i's own timber: another timber, a wall or an inflow wall."""
    kj = kind[j]
    if kj == TIMBER:
        return body[j] != body[i]
    return kj == WALL or kj == INFLOW


@jit
def solid_contacts(pos, kind, body, solids, start, nbr, dist, re, seed, out):
    """Mark the particles around a solid-solid contact.

    A contact is a timber particle (indices ``solids``) and a particle of another solid (timber, wall, inflow
    wall) closer than ``dist``: too close for a water particle to sit between them. Both go into ``seed``. Then
    every particle (fluid, timber, wall) within ``re`` of a timber seed, and every timber particle within ``re``
    of any seed, goes into ``out``: the particles whose number density an opening gap at that contact lowers.
    ``seed`` and ``out`` are cleared first.
    """
    seed[:] = False
    out[:] = False
    d2 = dist * dist
    for t in range(solids.shape[0]):
        i = solids[t]
        if kind[i] != TIMBER:  # a timber particle that left through the outflow
            continue
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if _other_solid(kind, body, i, j):
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                if rx * rx + ry * ry < d2:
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
            if rx * rx + ry * ry < r2:
                if seed[j]:
                    out[i] = True
                if seed[i]:
                    out[j] = True


@pjit
def contact_surface(pos, kind, contact, n_star, n0, beta, start, nbr, re, offset, surface):
    """Free surface of the particles marked in ``contact``: n*_i < beta n0 and also the neighbourhood centroid
    farther than ``offset`` (m). A gap between two solids lowers n* on both of its sides but leaves the
    neighbourhood two-sided, so the gap alone no longer flags; a dry face is one-sided and still does."""
    npart = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            if not contact[i]:
                continue
            if n_star[i] >= beta * n0:
                surface[i] = False
                continue
            surface[i] = _centroid(pos, kind, start, nbr, re, i) > offset


@pjit
def pressure_gradient_standard(pos, kind, p, start, nbr, re_grad, coef, dt, inv_rho, du_out):
    """Seed eq. 3 in one pass over the neighbours of each particle:

    du_i = -(dt / rho_i) (d / n0) sum_j (p_j - p^_i) r_ij w(r) / r^2
         = -(dt / rho_i) (d / n0) (sum_j p_j e_ij - p^_i sum_j e_ij),   e_ij = r_ij w(r) / r^2,

    with p^_i the minimum of p over i and its non-dummy neighbours inside re (as :func:`neighbourhood_min`), so
    the minimum and both sums come from the same reading of the neighbours."""
    npart = pos.shape[0]
    re2 = re_grad * re_grad
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            du_out[i, 0] = 0.0
            du_out[i, 1] = 0.0
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                continue
            m = p[i]
            ax = 0.0
            ay = 0.0
            ex = 0.0
            ey = 0.0
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                kj = kind[j]
                if kj == DUMMY or kj == REMOVED:
                    continue
                rx = pos[j, 0] - pos[i, 0]
                ry = pos[j, 1] - pos[i, 1]
                r2 = max(rx * rx + ry * ry, _TINY)
                pj = p[j]
                m = min(m, pj if r2 < re2 else m)
                f = weight(re_grad, np.sqrt(r2)) / r2
                ax += pj * f * rx
                ay += pj * f * ry
                ex += f * rx
                ey += f * ry
            c = -dt * inv_rho[i] * coef
            du_out[i, 0] = c * (ax - m * ex)
            du_out[i, 1] = c * (ay - m * ey)


@jit
def advance_mobile(pos, vel, kind, dt):
    """r += dt u for the fluid and timber particles."""
    for i in range(pos.shape[0]):
        ki = kind[i]
        if ki == FLUID or ki == TIMBER:
            pos[i, 0] += dt * vel[i, 0]
            pos[i, 1] += dt * vel[i, 1]


@jit
def apply_correction(pos, vel, vstar, du, dt):
    """u = u* + du, r += dt du (du is zero for particles that are not corrected)."""
    for i in range(pos.shape[0]):
        vel[i, 0] = vstar[i, 0] + du[i, 0]
        vel[i, 1] = vstar[i, 1] + du[i, 1]
        pos[i, 0] += dt * du[i, 0]
        pos[i, 1] += dt * du[i, 1]


@jit
def apply_collision(pos, vstar, dv, dx, dt, separate):
    """u* += dv, r += dt dv (+ dx when overlaps are separated)."""
    for i in range(pos.shape[0]):
        vstar[i, 0] += dv[i, 0]
        vstar[i, 1] += dv[i, 1]
        pos[i, 0] += dt * dv[i, 0]
        pos[i, 1] += dt * dv[i, 1]
        if separate:
            pos[i, 0] += dx[i, 0]
            pos[i, 1] += dx[i, 1]


@jit
def any_inside(pos, kind, rects):
    """Is some fluid particle inside one of the rectangles (x0, x1, y0, y1)?"""
    for i in range(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        x = pos[i, 0]
        y = pos[i, 1]
        for r in range(rects.shape[0]):
            if x > rects[r, 0] and x < rects[r, 1] and y > rects[r, 2] and y < rects[r, 3]:
                return True
    return False


@jit
def mobile_health(pos, vel, kind, n_star, x0, x1, y0):
    """One pass over the fluid and timber particles for the blow-up detectors: (some position or velocity is
    not finite, some particle is outside x0 < x < x1, y > y0, the largest n*)."""
    bad = False
    out = False
    nmax = 0.0
    for i in range(pos.shape[0]):
        ki = kind[i]
        if ki != FLUID and ki != TIMBER:
            continue
        x = pos[i, 0]
        y = pos[i, 1]
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(vel[i, 0]) and np.isfinite(vel[i, 1])):
            bad = True
        if x < x0 or x > x1 or y < y0:
            out = True
        if n_star[i] > nmax:
            nmax = n_star[i]
    return bad, out, nmax
