"""Sparse linear-algebra kernels of the pressure solve: CSR product, dot, and the pieces of an AMG V-cycle.

PyAMG builds the Ruge-Stuben hierarchy (levels of CSR operators A, interpolation P and restriction R);
:class:`mpsflood.physics.pressure.Hierarchy` copies it and drives the V-cycle and the CG with these kernels.

Determinism: every sum over rows is formed in order (the parallel loops write one row each), so results do
not depend on how threads are scheduled, nor on the thread count. The finest level is smoothed by damped
Jacobi (default) or like the coarser levels; their smoother is a block ("hybrid")
Gauss-Seidel over row blocks fixed by the level's size (at most ``NBLK``, none under 256 rows): inside a block
it is Gauss-Seidel, across blocks it reads the values of the previous sweep (Jacobi), so blocks run in
parallel and the result again does not depend on the thread count.

Index arrays are uint32: numba then skips the negative-index wrap-around on every gather (measured: a CSR
product twice as fast as with int32 or int64 indices).
"""

from __future__ import annotations

from .jit import CHUNKS, chunk_rows, interleave, jit, pjit, prange

NBLK = 32  # most row blocks of the block smoother


@jit
def _block(n, nb, c):
    """Row range [lo, hi) of block c of nb over n rows."""
    return (n * c) // nb, (n * (c + 1)) // nb


@pjit
def spmv(indptr, indices, data, x, y):
    """y = A x."""
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(indptr.shape[0] - 1, s_)
        for i in range(i0_, i1_):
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


@jit
def _sweep_block(ap, ai, ad, dg, x, b, xo, lo, hi, backward):
    """Gauss-Seidel over rows [lo, hi), forward or backward; couplings outside the block read ``xo``."""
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
def _row_residual(ap, ai, ad, x, b, i):
    """b_i - (A x)_i."""
    s = b[i]
    for k in range(ap[i], ap[i + 1]):
        s -= ad[k] * x[ai[k]]
    return s


@jit
def _zero_guess(x, xo):
    for i in range(x.shape[0]):
        x[i] = 0.0
        xo[i] = 0.0


@jit
def _restrict_rows(rp, ri, rd, r, bc, xc, lo, hi):
    """Rows [lo, hi) of bc = R r (the coarse right-hand side), and xc = 0 there (the coarse guess)."""
    for i in range(lo, hi):
        s = 0.0
        for k in range(rp[i], rp[i + 1]):
            s += rd[k] * r[ri[k]]
        bc[i] = s
        xc[i] = 0.0


@jit
def _prolong_row(pp, pi, pd, xc, i):
    """(P xc)_i."""
    s = 0.0
    for k in range(pp[i], pp[i + 1]):
        s += pd[k] * xc[pi[k]]
    return s


@jit
def _prolong(pp, pi, pd, xc, x, xo):
    """x += P xc, and xo = x (serial)."""
    for i in range(x.shape[0]):
        x[i] += _prolong_row(pp, pi, pd, xc, i)
        xo[i] = x[i]


@pjit
def pre_smooth_restrict(ap, ai, ad, dg, x, b, xo, r, nb, rp, ri, rd, bc, xc):
    """The way down one level of the V-cycle, from a zero guess: one forward sweep from x = 0, r = b - A x,
    bc = R r and xc = 0."""
    n = b.shape[0]
    _zero_guess(x, xo)
    for s_ in prange(nb):  # odd and even blocks to the two halves of the range (jit.interleave)
        c = interleave(s_, nb)
        lo, hi = _block(n, nb, c)
        _sweep_block(ap, ai, ad, dg, x, b, xo, lo, hi, False)
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(n, s_)
        for i in range(i0_, i1_):
            r[i] = _row_residual(ap, ai, ad, x, b, i)
    nc = bc.shape[0]
    for s_ in prange(CHUNKS):  # the restriction in parallel too
        i0_, i1_ = chunk_rows(nc, s_)
        _restrict_rows(rp, ri, rd, r, bc, xc, i0_, i1_)


@jit
def pre_smooth_restrict_serial(ap, ai, ad, dg, x, b, xo, r, nb, rp, ri, rd, bc, xc):
    """:func:`pre_smooth_restrict` in one thread, for small levels."""
    n = b.shape[0]
    _zero_guess(x, xo)
    for c in range(nb):
        lo, hi = _block(n, nb, c)
        _sweep_block(ap, ai, ad, dg, x, b, xo, lo, hi, False)
    for i in range(n):
        r[i] = _row_residual(ap, ai, ad, x, b, i)
    _restrict_rows(rp, ri, rd, r, bc, xc, 0, bc.shape[0])


@pjit
def prolong_post_smooth(ap, ai, ad, dg, x, b, xo, nb, pp, pi, pd, xc):
    """The way up one level: x += P xc (the coarse correction, serial), then one backward sweep."""
    n = x.shape[0]
    _prolong(pp, pi, pd, xc, x, xo)
    for s_ in prange(nb):  # odd and even blocks to the two halves of the range (jit.interleave)
        c = interleave(s_, nb)
        lo, hi = _block(n, nb, c)
        _sweep_block(ap, ai, ad, dg, x, b, xo, lo, hi, True)


@jit
def prolong_post_smooth_serial(ap, ai, ad, dg, x, b, xo, nb, pp, pi, pd, xc):
    """:func:`prolong_post_smooth` in one thread, for small levels."""
    n = x.shape[0]
    _prolong(pp, pi, pd, xc, x, xo)
    for c in range(nb):
        lo, hi = _block(n, nb, c)
        _sweep_block(ap, ai, ad, dg, x, b, xo, lo, hi, True)


@pjit
def jacobi_down(ap, ai, ad, dg, omega, x, b, r, rp, ri, rd, bc, xc):
    """The way down the finest level with a damped Jacobi smoother, from a zero guess: x = omega D^-1 b,
    r = b - A x, bc = R r and xc = 0. Every row is independent (no sweep order), so both passes are plain parallel
    row loops, at the cost of one product in all."""
    n = b.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(n, s_)
        for i in range(i0_, i1_):
            x[i] = omega * b[i] / dg[i]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(n, s_)
        for i in range(i0_, i1_):
            r[i] = _row_residual(ap, ai, ad, x, b, i)
    nc = bc.shape[0]
    for s_ in prange(CHUNKS):  # the restriction in parallel too
        i0_, i1_ = chunk_rows(nc, s_)
        _restrict_rows(rp, ri, rd, r, bc, xc, i0_, i1_)


@pjit
def jacobi_up(ap, ai, ad, dg, omega, x, b, xo, pp, pi, pd, xc):
    """The way up the finest level with damped Jacobi: x += P xc, then xo = x + omega D^-1 (b - A x) (the result
    is in ``xo``)."""
    n = x.shape[0]
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(n, s_)
        for i in range(i0_, i1_):
            x[i] += _prolong_row(pp, pi, pd, xc, i)
    for s_ in prange(CHUNKS):
        i0_, i1_ = chunk_rows(n, s_)
        for i in range(i0_, i1_):
            xo[i] = x[i] + omega * _row_residual(ap, ai, ad, x, b, i) / dg[i]


# Below SERIAL_ROWS rows a level runs in one thread: a parallel region costs more than it saves there, and with
# two threads each waits on the other at every call.
SERIAL_ROWS = 1000


@jit
def cg_update(x, r, p, q, alpha):
    """x += alpha p, r -= alpha q; returns r . r (summed in order)."""
    t = 0.0
    for i in range(x.shape[0]):
        x[i] += alpha * p[i]
        ri = r[i] - alpha * q[i]
        r[i] = ri
        t += ri * ri
    return t


@jit
def cg_direction(p, z, r, rz):
    """The next search direction p = z + (r.z / rz) p; returns r . z (summed in order)."""
    t = 0.0
    for i in range(r.shape[0]):
        t += r[i] * z[i]
    beta = t / rz
    for i in range(p.shape[0]):
        p[i] = z[i] + beta * p[i]
    return t


@jit
def diagonal(indptr, indices, data, out):
    """out[i] = A_ii."""
    for i in range(out.shape[0]):
        d = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            if indices[k] == i:
                d += data[k]
        out[i] = d
