"""Sparse linear-algebra kernels of the pressure solve: CSR product, dot, and the pieces of an AMG V-cycle.

PyAMG builds the Ruge-Stuben hierarchy (levels of CSR operators A, interpolation P and restriction R);
:class:`mpsflood.physics.pressure.Hierarchy` copies it and drives the V-cycle and the CG with these kernels.

Determinism: every sum over rows is formed in order (the parallel loops write one row each), so results do
not depend on how threads are scheduled, nor on the thread count. The smoother is a block ("hybrid")
Gauss-Seidel over row blocks fixed by the level's size (at most ``NBLK``, none under 256 rows): inside a block
it is Gauss-Seidel, across blocks it reads the values of the previous sweep (Jacobi), so blocks run in
parallel and the result again does not depend on the thread count.

Index arrays are uint32: numba then skips the negative-index wrap-around on every gather (measured: a CSR
product twice as fast as with int32 or int64 indices).
"""

from __future__ import annotations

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
def residual(ap, ai, ad, x, b, r):
    """r = b - A x on one level."""
    for i in prange(b.shape[0]):
        s = b[i]
        for k in range(ap[i], ap[i + 1]):
            s -= ad[k] * x[ai[k]]
        r[i] = s


@pjit
def smooth_sweep(ap, ai, ad, dg, x, b, xo, nb, backward):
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
def apply_operator(ptr, idx, dat, src, dst, add):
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
def diagonal(indptr, indices, data, out):
    """out[i] = A_ii."""
    for i in range(out.shape[0]):
        d = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            if indices[k] == i:
                d += data[k]
        out[i] = d
