"""MPS particle interaction kernels in two and three dimensions (Koshizuka & Oka 1996; Gotoh, Sakai & Hayashi
2002, eqs. 3-9; mps_methods.md section 7).

Each kernel that reads coordinates is written once for any dimension d (``@by_dim``: the factory's ``D`` is a
compile-time constant, the loops over the axes unrolled; :class:`mpsflood.kernels.jit.DimKernel`) and called with
(N, d) arrays: ``number_density(pos, ...)`` runs the kernel of ``pos.shape[1]``; compiled code calls
``number_density[D]``. Kernels that read no coordinates are plain.

Conventions: r_ij = r_j - r_i, r = |r_ij|; kernel w(r) = re/r - 1 for r < re, else 0 (Gotoh et al. (2002) eq. 6),
written branch-free as max(re/r - 1, 0). Arrays are (N, d) float64 positions and velocities (x along, y up, z
across), int8 kinds, and the CSR neighbour list (start, nbr) of :mod:`mpsflood.kernels.neighbours`. Outputs come
last; nothing is allocated in a pair loop (the per-axis sums of a row live in a scratch array of each chunk).
"""

from __future__ import annotations

# the @by_dim kernels here compile under a name of their own per dimension (jit.distinct_symbol, December 25,
# 2026); the edit of this module at that change also dropped its numba cache, compiled under the old names
import numpy as np

from ..kinds import DUMMY, FLUID, INFLOW, REMOVED, TIMBER, WALL
from .jit import CHUNKS, by_dim, chunk_rows, ijit, jit, pjit, prange

_TINY = 1e-24


@ijit
def weight(re, r):
    """The MPS kernel w(r) = re / r - 1 for r < re, else 0 (Gotoh et al. (2002) eq. 6), branch-free."""
    return max(re / r - 1.0, 0.0)


@by_dim
def dist2(D):
    """|r_j - r_i|^2 of two rows of ``pos``."""
    @ijit
    def kernel(pos, i, j):
        s = 0.0
        for a in range(D):
            d = pos[j, a] - pos[i, a]
            s += d * d
        return s
    return kernel


@by_dim
def number_density(D):
    """n_i = sum_j w(r_ij) over every neighbour (Gotoh et al. (2002) eq. 7) and the count of neighbours within re,
    for the particles i in ``rows`` (0 for the others: in 3-D, walls with no fluid near enough to be an unknown
    of the PPE)."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, start, nbr, re, rows, n_out, count_out):
        npart = pos.shape[0]
        for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
            i0_, i1_ = chunk_rows(npart, s_)
            for i in range(i0_, i1_):
                s = 0.0
                c = 0
                if rows[i]:
                    for k in range(start[i], start[i + 1]):
                        r = np.sqrt(max(d2(pos, i, nbr[k]), _TINY))
                        s += weight(re, r)
                        c += r < re
                n_out[i] = s
                count_out[i] = c
    return kernel


@by_dim
def viscosity_gravity(D):
    """Explicit predictor u* = u + dt (nu lap u + g) for fluid and timber particles (Gotoh et al. (2002) eq. 2; the
    viscous term eq. 4); ``coef`` = 2 d nu / (lambda n0), ``g`` the gravity vector (d,). Walls and dummies keep
    their velocity; dummies do not enter the sum."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, vel, kind, start, nbr, re_lap, coef, g, dt, vel_out):
        npart = pos.shape[0]
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            lap = np.empty(D)
            for i in range(i0_, i1_):
                ki = kind[i]
                if ki != FLUID and ki != TIMBER:
                    for a in range(D):
                        vel_out[i, a] = vel[i, a]
                    continue
                for a in range(D):
                    lap[a] = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    if kind[j] == DUMMY:
                        continue
                    w = weight(re_lap, np.sqrt(max(d2(pos, i, j), _TINY)))
                    for a in range(D):
                        lap[a] += (vel[j, a] - vel[i, a]) * w
                for a in range(D):
                    vel_out[i, a] = vel[i, a] + dt * (coef * lap[a] + g[a])
    return kernel


@by_dim
def eddy_viscosity_fluid(D):
    """u* += dt nu_t lap u among the fluid only (``coef`` = 2 d nu_t / (lambda n0)): a lateral eddy viscosity that
    mixes the water's momentum without making the walls no-slip (their shear comes from the side walls' Manning
    law, :class:`mpsflood.physics.boundaries.BedResistance`). ``vel`` the velocities at the start of the step,
    ``vel_out`` the predicted ones it adds to."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, vel, kind, start, nbr, re_lap, coef, dt, vel_out):
        npart = pos.shape[0]
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            lap = np.empty(D)
            for i in range(i0_, i1_):
                if kind[i] != FLUID:
                    continue
                for a in range(D):
                    lap[a] = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    if kind[j] != FLUID:
                        continue
                    w = weight(re_lap, np.sqrt(max(d2(pos, i, j), _TINY)))
                    for a in range(D):
                        lap[a] += (vel[j, a] - vel[i, a]) * w
                for a in range(D):
                    vel_out[i, a] += dt * coef * lap[a]
    return kernel


@by_dim
def sps_eddy_viscosity(D):
    """Smagorinsky eddy viscosity of the sub-particle-scale stress (Gotoh, Shibahara & Sakai 2001):

    nu_t,i = min((C_s l0)^2 |S|_i, cap),   |S| = sqrt(2 S_ab S_ab),   S = (D + D^T) / 2,
    D_ab,i = (d / n0) sum_j (u_j,a - u_i,a) r_ij,b w(r) / r^2   (the MPS gradient, Gotoh et al. (2002) eq. 3),

    for the fluid particles, over their non-dummy neighbours within ``re_grad`` (walls with their velocity);
    0 for every other particle. ``coef`` = d / n0 (gradient radius), ``c2`` = (C_s l0)^2, ``cap`` the largest
    nu_t the explicit stage takes at this dt. On a lattice the operator is exact for a linear field, so a
    rigid translation gives nu_t = 0 and a simple shear u = gamma y gives |S| = gamma."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, vel, kind, start, nbr, re_grad, coef, c2, cap, nu_t_out):
        npart = pos.shape[0]
        re2 = re_grad * re_grad
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            g = np.empty((D, D))
            du = np.empty(D)
            for i in range(i0_, i1_):
                if kind[i] != FLUID:
                    nu_t_out[i] = 0.0
                    continue
                for a in range(D):
                    for b in range(D):
                        g[a, b] = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == DUMMY or kj == REMOVED:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    if r2 >= re2:
                        continue
                    f = weight(re_grad, np.sqrt(r2)) / r2
                    for a in range(D):
                        du[a] = (vel[j, a] - vel[i, a]) * f
                    for a in range(D):
                        for b in range(D):
                            g[a, b] += du[a] * (pos[j, b] - pos[i, b])
                ss = 0.0
                for a in range(D):
                    ss += g[a, a] * g[a, a]
                    for b in range(a + 1, D):
                        sab = 0.5 * (g[a, b] + g[b, a])
                        ss += 2.0 * sab * sab
                nu_t_out[i] = min(c2 * (coef * np.sqrt(2.0 * ss)), cap)
    return kernel


@by_dim
def viscosity_gravity_sps(D):
    """Explicit predictor with the SPS eddy viscosity, the Laplacian form with a pair viscosity:

    u*_i = u_i + dt ((2 d / (lambda n0)) sum_j nu_ij (u_j - u_i) w(r) + g),
    nu_ij = nu + (nu_t,i + nu_t,j) / 2 between two fluid particles, nu + nu_t of the fluid one between a fluid
    and a solid particle (timber, wall, soluble wall: the solid takes the fluid's eddy viscosity), nu between
    two solid particles.

    nu_ij is symmetric, so the viscous pair forces between mobile particles are equal and opposite. It
    discretises div(nu_e grad u) = nu_e lap u + grad nu_e . grad u, nu_e = nu + nu_t; the term
    grad nu_t . (grad u)^T of div(2 nu_e S) is left out (it vanishes where nu_t is uniform). ``coef`` =
    2 d / (lambda n0); ``nu_t`` from :func:`sps_eddy_viscosity` (0 off the fluid); ``g`` the gravity vector. With
    nu_t = 0 this is :func:`viscosity_gravity` with ``coef`` nu. Walls and dummies keep their velocity."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, vel, kind, nu_t, start, nbr, re_lap, coef, nu, g, dt, vel_out):
        npart = pos.shape[0]
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            lap = np.empty(D)
            for i in range(i0_, i1_):
                ki = kind[i]
                if ki != FLUID and ki != TIMBER:
                    for a in range(D):
                        vel_out[i, a] = vel[i, a]
                    continue
                ti = nu_t[i]
                fi = ki == FLUID
                for a in range(D):
                    lap[a] = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == DUMMY:
                        continue
                    w = weight(re_lap, np.sqrt(max(d2(pos, i, j), _TINY)))
                    h = 0.5 if (fi and kj == FLUID) else 1.0  # one of the two is 0 unless both are fluid
                    w *= nu + h * (ti + nu_t[j])
                    for a in range(D):
                        lap[a] += (vel[j, a] - vel[i, a]) * w
                for a in range(D):
                    vel_out[i, a] = vel[i, a] + dt * (coef * lap[a] + g[a])
    return kernel


@by_dim
def collision(D):
    """Pairwise collisions (Koshizuka-lab textbook model, mass weighted), with overlap separation.

    For mobile i and a neighbour j closer than ``dist``: if they approach, i receives the impulse
    (1 + e) m_j / (m_i + m_j) (u_ij . n) n (m_j infinite for fixed particles); in any case i moves back by
    m_j / (m_i + m_j) of the overlap (dist - r) along -n, so overlapping particles (a hard start, a violent
    impact) are pulled apart before the pressure solve sees a number density far from the lattice one.
    Particles of the same body are skipped, and removed ones. Writes the velocity change to ``dv_out`` and the
    displacement to ``dx_out``."""
    d2_ = dist2[D]

    @pjit
    def kernel(pos, vel, kind, body, rho_i, start, nbr, dist, restitution, dv_out, dx_out):
        npart = pos.shape[0]
        d2 = dist * dist
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            n = np.empty(D)
            for i in range(i0_, i1_):
                for a in range(D):
                    dv_out[i, a] = 0.0
                    dx_out[i, a] = 0.0
                ki = kind[i]
                if ki != FLUID and ki != TIMBER:
                    continue
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    r2 = d2_(pos, i, j)
                    if r2 >= d2:
                        continue
                    if body[i] >= 0 and body[i] == body[j]:
                        continue
                    kj = kind[j]
                    if kj == REMOVED:
                        continue
                    r = np.sqrt(max(r2, _TINY))
                    vn = 0.0
                    for a in range(D):
                        n[a] = (pos[j, a] - pos[i, a]) / r
                        vn += (vel[j, a] - vel[i, a]) * n[a]
                    if kj == FLUID or kj == TIMBER:
                        f = rho_i[j] / (rho_i[i] + rho_i[j])
                    else:
                        f = 1.0
                    for a in range(D):
                        dx_out[i, a] -= f * (dist - r) * n[a]
                    if vn < 0.0:
                        c = (1.0 + restitution) * f * vn
                        for a in range(D):
                            dv_out[i, a] += c * n[a]
    return kernel


@by_dim
def part_impulses(D):
    """The momentum (divided by the particle volume: sigma_i times the velocity change, kg m^-2 s^-1) that the
    particles ``rows`` (a timber's) lose by :func:`collision` to the fixed particles of each part: ``part[j]`` >= 0
    the row of ``out`` (n_part, D) that a wall or dummy particle j adds to; the sum of -sigma_i dv_ij over the
    pairs i, j that collide, dv_ij = (1 + e) (u_ij . n) n as :func:`collision` gives it (m_j infinite). Called
    after :func:`apply_collision` with its arguments: row i's position and velocity before the collision are
    taken back as r - dt dv - dx (dx when ``separate``) and u* - dv (the fixed particles do not move in it), so the
    pairs and their approach speeds are those :func:`collision` saw. Adds to ``out``."""
    @jit
    def kernel(pos, vstar, dv, dx, dt, separate, kind, part, rho_i, rows, start, nbr, dist, restitution, out):
        d2 = dist * dist
        q = np.empty(D)
        u = np.empty(D)
        n = np.empty(D)
        for m in range(rows.shape[0]):
            i = rows[m]
            for a in range(D):
                u[a] = vstar[i, a] - dv[i, a]
                q[a] = pos[i, a] - dt * dv[i, a] - (dx[i, a] if separate else 0.0)
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                pj = part[j]
                kj = kind[j]
                if pj < 0 or kj == FLUID or kj == TIMBER or kj == REMOVED:
                    continue
                r2 = 0.0
                for a in range(D):
                    d = pos[j, a] - q[a]
                    r2 += d * d
                if r2 >= d2:
                    continue
                r = np.sqrt(max(r2, _TINY))
                vn = 0.0
                for a in range(D):
                    n[a] = (pos[j, a] - q[a]) / r
                    vn += (vstar[j, a] - u[a]) * n[a]
                if vn < 0.0:
                    c = (1.0 + restitution) * vn * rho_i[i]
                    for a in range(D):
                        out[pj, a] -= c * n[a]
    return kernel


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


@by_dim
def ppe_unknown_flags(D):
    """Which particles are pressure unknowns; returns their count.

    Unknowns are the non-surface fluid and timber particles, and the non-surface wall and inflow-wall particles
    that have a fluid or timber neighbour within ``re_lap`` (walls no fluid can reach stay out of the solve)."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, kind, surface, start, nbr, re_lap, unk_out):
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
                            if (kj == FLUID or kj == TIMBER) and d2(pos, i, j) < re2:
                                u = True
                                break
                unk_out[i] = u
        m = 0
        for i in range(npart):
            m += unk_out[i]
        return m
    return kernel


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
    # w(r) written out, not weight(): the pair is inside re_lap, where the two are equal
    c = a * (re_lap / r - 1.0)
    if hl:
        c += a_hl * re_lap / (r2 * r)
    return c


@by_dim
def ppe_rows(D):
    """The rows of the pressure Poisson matrix (Gotoh et al. (2002) eq. 8), each written into its slot of padded
    buffers.

    Row of unknown i: sum_j c_ij (p_i - p_j) + diag_add p_i over the neighbours inside re_lap, with the pair
    coefficient c_ij = a w(r) + a_hl re / r^3:
    - standard Laplacian (Gotoh et al. (2002) eqs. 4-5): a = 2 d / (lambda n0 rho), a_hl = 0;
    - higher-order Laplacian of Khayyer & Gotoh (2010): a = 0, a_hl = c / (n0 rho), with c fixed by the lattice
      patch test lap(|r|^2) = 2 d (:func:`hl_lattice_sum`).
    Surface neighbours enter the diagonal only (p = 0 there); dummy particles are left out. A particle with a row
    but not unknown this step (fixed numbering) gets an identity row ``diag_ident``, so its pressure solves to 0.
    The slot of particle i starts at ``start[i] + i`` (room for its whole neighbour list and the diagonal);
    ``counts[row]`` gets the row's length. Entries are in neighbour-list order, the diagonal first."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, kind, row_of, unk, start, nbr, re_lap, a, a_hl, diag_add, diag_ident, buf_idx, buf_dat,
               counts):
        npart = pos.shape[0]
        re2 = re_lap * re_lap
        hl = a_hl != 0.0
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
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    r2 = max(d2(pos, i, j), _TINY)
                    if r2 >= re2:
                        continue
                    kj = kind[j]
                    if kj == DUMMY or kj == REMOVED:
                        continue
                    c = lap_coef(a, a_hl, hl, re_lap, np.sqrt(r2), r2)
                    diag += c
                    buf_idx[q] = row_of[j]  # written always, kept when j is an unknown (branch-free)
                    buf_dat[q] = -c
                    q += unk[j]
                buf_idx[p0] = row
                buf_dat[p0] = diag
                counts[row] = q - p0
    return kernel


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


@by_dim
def min_near(D):
    """min of p over i and its non-dummy neighbours closer than sqrt(re2)."""
    d2 = dist2[D]

    @jit
    def kernel(pos, kind, p, start, nbr, re2, i):
        m = p[i]
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            kj = kind[j]
            if kj == DUMMY or kj == REMOVED:
                continue
            if d2(pos, i, j) < re2:
                m = min(m, p[j])
        return m
    return kernel


@by_dim
def pressure_gradient(D):
    """Velocity correction du_i = -(dt / rho_i) <grad p>_i for fluid and timber particles, with

    <grad p>_i = (d / n0) sum_j (a_i + p_j - b_j) r_ij w(r) / r^2,   ``coef`` = d / n0.

    The pair coefficient picks the scheme (p^ from :func:`neighbourhood_min`):
    - standard, Gotoh et al. (2002) eq. 3 (Koshizuka & Oka 1996): a = -p^, b = 0, i.e. (p_j - p^_i);
    - CMPS (Khayyer & Gotoh 2008): a = p - p^, b = p^, i.e. (p_i + p_j) - (p^_i + p^_j), symmetric in i and j,
      so the pair terms are antisymmetric and pressure changes no total momentum (equal particle masses)."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, kind, a, p, b, start, nbr, re_grad, coef, dt, inv_rho, du_out):
        npart = pos.shape[0]
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            gr = np.empty(D)
            for i in range(i0_, i1_):
                for ax in range(D):
                    du_out[i, ax] = 0.0
                ki = kind[i]
                if ki != FLUID and ki != TIMBER:
                    continue
                for ax in range(D):
                    gr[ax] = 0.0
                ai = a[i]
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == DUMMY or kj == REMOVED:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    f = (ai + p[j] - b[j]) * weight(re_grad, np.sqrt(r2)) / r2
                    for ax in range(D):
                        gr[ax] += f * (pos[j, ax] - pos[i, ax])
                for ax in range(D):
                    du_out[i, ax] = -dt * inv_rho[i] * coef * gr[ax]
    return kernel


@by_dim
def max_speed(D):
    """Largest speed of the fluid and timber particles."""
    @jit
    def kernel(vel, kind):
        m = 0.0
        for i in range(vel.shape[0]):
            ki = kind[i]
            if ki == FLUID or ki == TIMBER:
                s = 0.0
                for a in range(D):
                    s += vel[i, a] * vel[i, a]
                m = max(m, s)
        return np.sqrt(m)
    return kernel


@by_dim
def _lattice_offsets(D):
    """The offsets of the unit lattice of dimension D within m cells of the origin along each axis, the origin
    left out: an (n, D) array, the last axis varying fastest (for the lattice sums)."""
    @jit
    def kernel(m):
        side = 2 * m + 1
        total = side ** D
        out = np.empty((total - 1, D))
        q = 0
        for c in range(total):
            if 2 * c == total - 1:  # the origin, the middle of the enumeration
                continue
            rest = c
            for a in range(D - 1, -1, -1):
                out[q, a] = rest % side - m
                rest //= side
            q += 1
        return out
    return kernel


@jit
def _lattice_sums(off, re_n, re_lap, re_grad):
    n0n = 0.0
    n0l = 0.0
    n0g = 0.0
    lam = 0.0
    cnt = 0
    for q in range(off.shape[0]):
        s = 0.0
        for a in range(off.shape[1]):
            s += off[q, a] * off[q, a]
        r = np.sqrt(s)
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


def lattice_constants(re_n, re_lap, re_grad, dim=2):
    """n0 for each radius and lambda for the Laplacian, on the initial square (d = 2) or cubic (d = 3) lattice with
    spacing 1, itself excluded. Returns (n0_n, n0_lap, lambda_lap, n0_grad, count0_n), lambda in units of l0^2
    (Gotoh et al. (2002) eq. 5, 7)."""
    m = int(max(re_n, re_lap, re_grad)) + 2
    return _lattice_sums(_lattice_offsets[dim](m), re_n, re_lap, re_grad)


@jit
def _hl_sum(off, re):
    s = 0.0
    for q in range(off.shape[0]):
        r2 = 0.0
        for a in range(off.shape[1]):
            r2 += off[q, a] * off[q, a]
        r = np.sqrt(r2)
        if r < re:
            s += re / r
    return s


def hl_lattice_sum(re, dim=2):
    """sum_j re / r over the unit lattice of dimension ``dim`` inside re (for the HL Laplacian constant)."""
    return _hl_sum(_lattice_offsets[dim](int(re) + 2), re)


@by_dim
def divergence(D):
    """Velocity divergence (div u)_i = (d / n0) sum_j (u_ij . r_ij / r^2) w(r), dummies left out."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, vel, kind, start, nbr, re, coef, out):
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
                    r2 = max(d2(pos, i, j), _TINY)
                    w = weight(re, np.sqrt(r2))
                    ur = 0.0
                    for a in range(D):
                        ur += (vel[j, a] - vel[i, a]) * (pos[j, a] - pos[i, a])
                    s += ur * w / r2
                out[i] = coef * s
    return kernel


@by_dim
def number_density_rate(D):
    """Dn_i/Dt = -sum_j (re / r^3) (r_ij . u_ij) for w = re/r - 1 (Khayyer & Gotoh 2009), dummies included
    (they are fixed, so they count through r_ij . u_ij with u_j = 0)."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, vel, kind, start, nbr, re, out):
        npart = pos.shape[0]
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            for i in range(i0_, i1_):
                s = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    if kind[j] == REMOVED:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    r = np.sqrt(r2)
                    if r < re:
                        ur = 0.0
                        for a in range(D):
                            ur += (vel[j, a] - vel[i, a]) * (pos[j, a] - pos[i, a])
                        s -= re / (r2 * r) * ur
                out[i] = s
    return kernel


@by_dim
def neighbourhood_min(D):
    """p^_i = min of p over i and its non-dummy neighbours within ``re`` (the minimum of Gotoh et al. (2002) eq. 3),
    for every particle when ``every`` (CMPS needs p^_j of walls too), else for fluid and timber particles only (p^ = p
    for the rest)."""
    mn = min_near[D]

    @pjit
    def kernel(pos, kind, p, start, nbr, re, every, out):
        npart = pos.shape[0]
        re2 = re * re
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            for i in range(i0_, i1_):
                if not every and kind[i] != FLUID and kind[i] != TIMBER:
                    out[i] = p[i]
                else:
                    out[i] = mn(pos, kind, p, start, nbr, re2, i)
    return kernel


@by_dim
def centroid(D):
    """|sum_j w r_ij| / sum_j w for particle i (m); ``c`` a scratch array (D,)."""
    d2 = dist2[D]

    @jit
    def kernel(pos, kind, start, nbr, re, i, c):
        for a in range(D):
            c[a] = 0.0
        sw = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if kind[j] == REMOVED:
                continue
            w = weight(re, np.sqrt(max(d2(pos, i, j), _TINY)))
            for a in range(D):
                c[a] += w * (pos[j, a] - pos[i, a])
            sw += w
        s = 0.0
        for a in range(D):
            s += c[a] * c[a]
        return np.sqrt(s) / max(sw, _TINY)
    return kernel


@by_dim
def centroid_offset(D):
    """|sum_j w r_ij| / sum_j w: how far the weighted centre of i's neighbourhood lies from i (m); near zero
    inside the fluid, about a particle spacing or more at a free surface."""
    cen = centroid[D]

    @pjit
    def kernel(pos, kind, start, nbr, re, out):
        npart = pos.shape[0]
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            c = np.empty(D)
            for i in range(i0_, i1_):
                out[i] = cen(pos, kind, start, nbr, re, i, c)
    return kernel


@jit
def _other_solid(kind, body, i, j):
    """j is a solid that is not part of i's own timber: another timber, a wall or an inflow wall."""
    kj = kind[j]
    if kj == TIMBER:
        return body[j] != body[i]
    return kj == WALL or kj == INFLOW


@by_dim
def solid_contacts(D):
    """Mark the particles around a solid-solid contact.

    A contact is a timber particle (indices ``solids``) and a particle of another solid (timber, wall, inflow
    wall) closer than ``dist``: too close for a water particle to sit between them. Both go into ``seed``. Then
    every particle (fluid, timber, wall) within ``re`` of a timber seed, and every timber particle within ``re``
    of any seed, goes into ``out``: the particles whose number density an opening gap at that contact lowers.
    ``seed`` and ``out`` are cleared first."""
    d2_ = dist2[D]

    @jit
    def kernel(pos, kind, body, solids, start, nbr, dist, re, seed, out):
        seed[:] = False
        out[:] = False
        d2 = dist * dist
        for t in range(solids.shape[0]):
            i = solids[t]
            if kind[i] != TIMBER:  # a timber particle that left through the outflow
                continue
            for k in range(start[i], start[i + 1]):
                j = nbr[k]
                if _other_solid(kind, body, i, j) and d2_(pos, i, j) < d2:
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
                if d2_(pos, i, j) < r2:
                    if seed[j]:
                        out[i] = True
                    if seed[i]:
                        out[j] = True
    return kernel


@by_dim
def contact_surface(D):
    """Free surface of the particles marked in ``contact``: n*_i < beta n0 and also the neighbourhood centroid
    farther than ``offset`` (m). A gap between two solids lowers n* on both of its sides but leaves the
    neighbourhood two-sided, so the gap alone no longer flags; a dry face is one-sided and still does."""
    cen = centroid[D]

    @pjit
    def kernel(pos, kind, contact, n_star, n0, beta, start, nbr, re, offset, surface):
        npart = pos.shape[0]
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            c = np.empty(D)
            for i in range(i0_, i1_):
                if not contact[i]:
                    continue
                if n_star[i] >= beta * n0:
                    surface[i] = False
                    continue
                surface[i] = cen(pos, kind, start, nbr, re, i, c) > offset
    return kernel


@by_dim
def pressure_gradient_standard(D):
    """Seed eq. 3 in one pass over the neighbours of each particle:

    du_i = -(dt / rho_i) (d / n0) sum_j (p_j - p^_i) r_ij w(r) / r^2
         = -(dt / rho_i) (d / n0) (sum_j p_j e_ij - p^_i sum_j e_ij),   e_ij = r_ij w(r) / r^2,

    with p^_i the minimum of p over i and its non-dummy neighbours inside re (as :func:`neighbourhood_min`), so
    the minimum and both sums come from the same reading of the neighbours."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, kind, p, start, nbr, re_grad, coef, dt, inv_rho, du_out):
        npart = pos.shape[0]
        re2 = re_grad * re_grad
        for s_ in prange(CHUNKS):
            i0_, i1_ = chunk_rows(npart, s_)
            acc = np.empty(D)
            e = np.empty(D)
            for i in range(i0_, i1_):
                for a in range(D):
                    du_out[i, a] = 0.0
                ki = kind[i]
                if ki != FLUID and ki != TIMBER:
                    continue
                m = p[i]
                for a in range(D):
                    acc[a] = 0.0
                    e[a] = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == DUMMY or kj == REMOVED:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    pj = p[j]
                    m = min(m, pj if r2 < re2 else m)
                    f = weight(re_grad, np.sqrt(r2)) / r2
                    for a in range(D):
                        ra = pos[j, a] - pos[i, a]
                        acc[a] += pj * f * ra
                        e[a] += f * ra
                c = -dt * inv_rho[i] * coef
                for a in range(D):
                    du_out[i, a] = c * (acc[a] - m * e[a])
    return kernel


@by_dim
def advance_mobile(D):
    """r += dt u for the fluid and timber particles."""
    @jit
    def kernel(pos, vel, kind, dt):
        for i in range(pos.shape[0]):
            ki = kind[i]
            if ki == FLUID or ki == TIMBER:
                for a in range(D):
                    pos[i, a] += dt * vel[i, a]
    return kernel


@by_dim
def apply_correction(D):
    """u = u* + du, r += dt du (du is zero for particles that are not corrected)."""
    @jit
    def kernel(pos, vel, vstar, du, dt):
        for i in range(pos.shape[0]):
            for a in range(D):
                vel[i, a] = vstar[i, a] + du[i, a]
                pos[i, a] += dt * du[i, a]
    return kernel


@by_dim
def apply_collision(D):
    """u* += dv, r += dt dv (+ dx when overlaps are separated)."""
    @jit
    def kernel(pos, vstar, dv, dx, dt, separate):
        for i in range(pos.shape[0]):
            for a in range(D):
                vstar[i, a] += dv[i, a]
                pos[i, a] += dt * dv[i, a]
                if separate:
                    pos[i, a] += dx[i, a]
    return kernel


@jit
def any_inside(pos, kind, rects):
    """Is some fluid particle inside one of the rectangles (x0, x1, y0, y1) (in the x-y plane)?"""
    for i in range(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        x = pos[i, 0]
        y = pos[i, 1]
        for r in range(rects.shape[0]):
            if x > rects[r, 0] and x < rects[r, 1] and y > rects[r, 2] and y < rects[r, 3]:
                return True
    return False


@by_dim
def mobile_health(D):
    """One pass over the fluid and timber particles for the blow-up detectors: (some position or velocity is
    not finite, some particle is outside x0 < x < x1, y > y0 and, in 3-D, z0 < z < z1, the largest n*)."""
    @jit
    def kernel(pos, vel, kind, n_star, x0, x1, y0, z0, z1):
        bad = False
        out = False
        nmax = 0.0
        for i in range(pos.shape[0]):
            ki = kind[i]
            if ki != FLUID and ki != TIMBER:
                continue
            for a in range(D):
                if not (np.isfinite(pos[i, a]) and np.isfinite(vel[i, a])):
                    bad = True
            x = pos[i, 0]
            if x < x0 or x > x1 or pos[i, 1] < y0:
                out = True
            if D == 3 and (pos[i, D - 1] < z0 or pos[i, D - 1] > z1):
                out = True
            if n_star[i] > nmax:
                nmax = n_star[i]
        return bad, out, nmax
    return kernel


@pjit
def near_fluid(kind, start, nbr, out):
    """out[i]: wall (or soluble-wall) particle i has a fluid, timber or soluble-wall particle in its neighbour
    list. A soluble-wall particle counts as fluid: it turns into fluid at the inflow line between two builds of
    the list, and a wall beside it must then be able to enter the solve at once (until December 25, 2026 it did
    not count, so a wall's joining the solve there waited for the next rebuild, and a run's results depended on
    its lists' rebuild steps, by 1-10 % of a held log's load over kernel.skin = 0.3-1.2 l0)."""
    npart = kind.shape[0]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(npart, s_)
        for i in range(i0_, i1_):
            u = False
            if kind[i] == WALL or kind[i] == INFLOW:
                for k in range(start[i], start[i + 1]):
                    kj = kind[nbr[k]]
                    if kj == FLUID or kj == TIMBER or kj == INFLOW:
                        u = True
                        break
            out[i] = u
