"""Sparse linear algebra for the pressure solve: an AMG-preconditioned conjugate gradient in one compiled call.

PyAMG builds the Ruge-Stuben hierarchy (levels of CSR operators A, interpolation P and restriction R); these
kernels run the V-cycle and the CG over that hierarchy's arrays without returning to Python between levels or
iterations (:class:`mpsflood.physics.pressure.PressureSolver` flattens the hierarchy once per setup).

Determinism: every sum over rows is formed in order (the parallel loops write one row each), so results do
not depend on how threads are scheduled, nor on the thread count.
The smoother is a block ("hybrid") Gauss-Seidel over fixed row blocks (at most ``NBLK``, none under 256 rows):
inside a block it is Gauss-Seidel, across blocks it reads the values of the previous sweep (Jacobi), so blocks
run in parallel and the result again does not depend on the thread count.

Index arrays are uint32: numba then skips the negative-index wrap-around on every gather (measured: a CSR
product twice as fast as with int32 or int64 indices).

Flattened hierarchy layout (level l of L): ``lev[l] = (n, a_ptr, a_idx, r_ptr, r_idx, p_ptr, p_idx, voff)``,
offsets into the concatenated level arrays ``Ap, Ai, Ad`` (levels 1..L-1; level 0 is the current matrix, passed
apart), ``Rp, Ri, Rd`` and ``Pp, Pi, Pd`` (levels 0..L-2) and into the level-stacked vectors (``voff``); the
coarsest level is solved with its dense inverse ``Cinv``.
"""

from __future__ import annotations

import numpy as np

from .jit import jit, pjit, prange

NBLK = 32  # most row blocks of the block smoother


@jit
def _block(n, nb, c):
    """Row range [lo, hi) of block c of nb over n rows."""
    return (n * c) // nb, (n * (c + 1)) // nb


@pjit
def spmv(indptr, indices, data, x, y):
    """y = A x."""
    for i in prange(indptr.shape[0] - 1):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * x[indices[k]]
        y[i] = s


@jit
def dot(a, b):
    """Dot product, summed in order (serial: at PPE sizes it is a few microseconds, and deterministic)."""
    t = 0.0
    for i in range(a.shape[0]):
        t += a[i] * b[i]
    return t


@pjit
def _residual(ap, ai, ad, x, b, r):
    """r = b - A x on one level."""
    for i in prange(b.shape[0]):
        s = b[i]
        for k in range(ap[i], ap[i + 1]):
            s -= ad[k] * x[ai[k]]
        r[i] = s


@pjit
def _smooth(ap, ai, ad, dg, x, b, xo, nb, backward):
    """One block Gauss-Seidel sweep on one level, forward or backward within each of ``nb`` row blocks;
    couplings across blocks read the values before the sweep (``xo``)."""
    n = b.shape[0]
    for i in range(n):
        xo[i] = x[i]
    for c in prange(nb):
        lo, hi = _block(n, nb, c)
        for t in range(hi - lo):
            i = hi - 1 - t if backward else lo + t
            s = b[i]
            for k in range(ap[i], ap[i + 1]):
                j = ai[k]
                if j >= lo and j < hi:
                    s -= ad[k] * x[j]
                else:
                    s -= ad[k] * xo[j]
            x[i] += s / dg[i]


@jit
def _apply(ptr, idx, dat, src, dst, add):
    """dst (+)= M src for a restriction or interpolation operator M (one row per entry of dst; serial: a few
    entries per row)."""
    for i in range(dst.shape[0]):
        s = 0.0
        for k in range(ptr[i], ptr[i + 1]):
            s += dat[k] * src[idx[k]]
        if add:
            dst[i] += s
        else:
            dst[i] = s


@jit
def _nblocks(n, nb):
    """Blocks of the smoother on a level of n rows: at most nb, none smaller than 256 rows."""
    return max(1, min(nb, n // 256))


@jit
def _operator(lv, lev, A_ptr, A_idx, A_dat, Ap, Ai, Ad):
    """(indptr, indices, data) of level lv: the current matrix on level 0, the hierarchy's below."""
    if lv == 0:
        return A_ptr, A_idx, A_dat
    n, ao, ai0 = lev[lv, 0], lev[lv, 1], lev[lv, 2]
    return Ap[ao:ao + n + 1], Ai[ai0:], Ad[ai0:]


@jit
def vcycle(lev, A_ptr, A_idx, A_dat, Ap, Ai, Ad, dg, Rp, Ri, Rd, Pp, Pi, Pd, Cinv, b, x, r, xo, nb, rhs):
    """x = M^-1 rhs: one V-cycle from a zero guess, block Gauss-Seidel forward before and backward after the
    coarse correction (so M is symmetric and CG may use it), dense solve on the coarsest level. Level 0 is the
    current matrix ``A_*``; the coarser levels, R and P come from the (possibly older) hierarchy."""
    L = lev.shape[0]
    n0 = lev[0, 0]
    for i in range(n0):
        b[i] = rhs[i]
        x[i] = 0.0
    for lv in range(L - 1):
        n, ro, ri0, o = lev[lv, 0], lev[lv, 3], lev[lv, 4], lev[lv, 7]
        nc, oc = lev[lv + 1, 0], lev[lv + 1, 7]
        ap, ai, ad = _operator(lv, lev, A_ptr, A_idx, A_dat, Ap, Ai, Ad)
        xl, bl = x[o:o + n], b[o:o + n]
        _smooth(ap, ai, ad, dg[o:o + n], xl, bl, xo[o:o + n], _nblocks(n, nb), False)
        _residual(ap, ai, ad, xl, bl, r[o:o + n])
        _apply(Rp[ro:ro + nc + 1], Ri[ri0:], Rd[ri0:], r[o:o + n], b[oc:oc + nc], False)
        for i in range(nc):
            x[oc + i] = 0.0
    n, o = lev[L - 1, 0], lev[L - 1, 7]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Cinv[i, j] * b[o + j]
        x[o + i] = s
    for lv in range(L - 2, -1, -1):
        n, po, pi0, o = lev[lv, 0], lev[lv, 5], lev[lv, 6], lev[lv, 7]
        nc, oc = lev[lv + 1, 0], lev[lv + 1, 7]
        ap, ai, ad = _operator(lv, lev, A_ptr, A_idx, A_dat, Ap, Ai, Ad)
        _apply(Pp[po:po + n + 1], Pi[pi0:], Pd[pi0:], x[oc:oc + nc], x[o:o + n], True)
        _smooth(ap, ai, ad, dg[o:o + n], x[o:o + n], b[o:o + n], xo[o:o + n], _nblocks(n, nb), True)


@jit
def _axpy_pair(x, p, r, q, alpha):
    """x += alpha p; r -= alpha q (serial: cheap next to the cycle)."""
    for i in range(x.shape[0]):
        x[i] += alpha * p[i]
        r[i] -= alpha * q[i]


@jit
def pcg(A_ptr, A_idx, A_dat, rhs, x, tol, maxiter, lev, Ap, Ai, Ad, dg, Rp, Ri, Rd, Pp, Pi, Pd, Cinv, nb,
        wb, wx, wr, wo):
    """Preconditioned CG on A x = rhs from the guess in ``x`` (updated in place) until ||r|| <= tol ||rhs||.

    ``A_*`` is the finest operator (the current matrix: the hierarchy may be older; its diagonal is written into
    ``dg[:n]`` here); the w* arrays are level-stacked work vectors. Returns (iterations, ||r|| / ||rhs||), r the
    recursively updated residual.
    """
    n = rhs.shape[0]
    diagonal(A_ptr, A_idx, A_dat, dg[:n])
    r = np.empty(n)
    z = np.empty(n)
    p = np.empty(n)
    q = np.empty(n)
    spmv(A_ptr, A_idx, A_dat, x, q)
    for i in range(n):
        r[i] = rhs[i] - q[i]
    bnorm = np.sqrt(dot(rhs, rhs))
    if bnorm == 0.0:
        bnorm = 1.0
    rn = np.sqrt(dot(r, r))
    if rn <= tol * bnorm:
        return 0, rn / bnorm
    vcycle(lev, A_ptr, A_idx, A_dat, Ap, Ai, Ad, dg, Rp, Ri, Rd, Pp, Pi, Pd, Cinv, wb, wx, wr, wo, nb, r)
    for i in range(n):
        z[i] = wx[i]
        p[i] = wx[i]
    rz = dot(r, z)
    its = 0
    while its < maxiter:
        its += 1
        spmv(A_ptr, A_idx, A_dat, p, q)
        pq = dot(p, q)
        if pq <= 0.0 or not np.isfinite(pq):
            break
        alpha = rz / pq
        _axpy_pair(x, p, r, q, alpha)
        rn = np.sqrt(dot(r, r))
        if rn <= tol * bnorm:
            break
        vcycle(lev, A_ptr, A_idx, A_dat, Ap, Ai, Ad, dg, Rp, Ri, Rd, Pp, Pi, Pd, Cinv, wb, wx, wr, wo, nb, r)
        rz1 = dot(r, wx)
        beta = rz1 / rz
        rz = rz1
        for i in range(n):
            p[i] = wx[i] + beta * p[i]
    return its, rn / bnorm


@jit
def diagonal(indptr, indices, data, out):
    """out[i] = A_ii."""
    for i in range(out.shape[0]):
        d = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            if indices[k] == i:
                d += data[k]
        out[i] = d
