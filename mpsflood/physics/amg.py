"""The Ruge-Stuben hierarchy of the pressure solve, built on PyAMG's core.

The same levels as ``pyamg.ruge_stuben_solver(A, strength=("classical", {"theta": theta}),
interpolation="direct", max_coarse=...)``: PyAMG's compiled kernels choose the strong connections, the C/F
splitting (Ruge-Stuben's first pass) and the direct interpolation P, so the splitting of a given matrix is PyAMG's
own. What is done here instead of in PyAMG's Python layer is the glue around them and the Galerkin product
A_c = R A P (R = P^T, :mod:`mpsflood.kernels.amg`): PyAMG takes the absolute values, scales the rows
and removes the diagonal of the strength matrix in separate passes and forms R A P with two serial scipy
products, which together were two thirds of its setup time (10-11 ms of a 14 ms setup at 6,000 rows). The
operators agree with PyAMG's to round-off (the sums run in another order; tested in tests/test_solver.py).

The matrix may have unsorted rows: PyAMG's kernels read a row as a set (they are applied to their own unsorted
Galerkin products on every coarser level), and the splitting of the unsorted and the sorted matrix is the same
(tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..kernels import amg as ka

I32 = np.int32


@dataclass
class Level:
    A: sp.csr_matrix
    P: sp.csr_matrix | None = None
    R: sp.csr_matrix | None = None
    splitting: np.ndarray | None = None  # 1 for a C point (kept on the coarse level), 0 for an F point


@dataclass
class RugeStuben:
    """The levels, finest first (the attribute PyAMG's multilevel solver has by the same name)."""
    levels: list


def csr_unsorted(data, indices, indptr, shape):
    """A CSR matrix over the given arrays (no copy), marked as having unsorted rows."""
    A = sp.csr_matrix((data, indices, indptr), shape=shape, copy=False)
    A.has_sorted_indices = False
    return A


def _next_level(A, theta):
    """C/F splitting, P and R of the level with matrix A (CSR, int32 indices); None when it cannot coarsen."""
    from pyamg import amg_core

    n = A.shape[0]
    ap, aj, ax = A.indptr, A.indices, A.data
    nnz = int(ap[n])
    sp_, sj, sx = np.empty(n + 1, I32), np.empty(nnz, I32), np.empty(nnz)
    amg_core.classical_strength_of_connection_abs(n, theta, ap, aj, ax, sp_, sj, sx)
    cp, cj, cx = np.empty(n + 1, I32), np.empty(nnz, I32), np.empty(nnz)
    np_, nj = np.empty(n + 1, I32), np.empty(nnz, I32)
    kc, kn = ka.strong_patterns(n, sp_, sj, sx, cp, cj, cx, np_, nj)
    nj = nj[:kn]
    tp, tj = np.empty(n + 1, I32), np.empty(kn, I32)
    ka.transpose(n, n, np_, nj, np.zeros(kn), tp, tj, np.empty(kn))  # the pattern of N^T
    splitting = np.empty(n, I32)
    amg_core.rs_cf_splitting(n, np_, nj, tp, tj, np.zeros(n, I32), splitting)
    nc = int(splitting.sum())
    if nc == 0 or nc == n:
        return None
    pp = np.empty(n + 1, I32)
    amg_core.rs_direct_interpolation_pass1(n, cp, cj[:kc], splitting, pp)
    pj, px = np.empty(int(pp[n]), I32), np.empty(int(pp[n]))
    amg_core.rs_direct_interpolation_pass2(n, ap, aj, ax, cp, cj[:kc], cx[:kc], splitting, pp, pj, px)
    rp, rj, rx = np.empty(nc + 1, I32), np.empty(pj.shape[0], I32), np.empty(pj.shape[0])
    ka.transpose(n, nc, pp, pj, px, rp, rj, rx)
    return splitting, csr_unsorted(px, pj, pp, (n, nc)), csr_unsorted(rx, rj, rp, (nc, n))


def _product(A, B):
    """A B of two CSR matrices (int32 indices) with the compiled kernels."""
    nrow, ncol = A.shape[0], B.shape[1]
    u = np.uint32
    ap, aj, bp, bj = A.indptr.view(u), A.indices.view(u), B.indptr.view(u), B.indices.view(u)
    counts = np.empty(nrow, np.int64)
    ka.product_counts(nrow, ncol, ap, aj, bp, bj, counts)
    cp = np.zeros(nrow + 1, I32)
    np.cumsum(counts, out=cp[1:])
    cj, cx = np.empty(int(cp[nrow]), I32), np.empty(int(cp[nrow]))
    ka.product_fill(nrow, ncol, ap, aj, A.data, bp, bj, B.data, cp.view(u), cj.view(u), cx)
    return csr_unsorted(cx, cj, cp, (nrow, ncol))


def ruge_stuben(A: sp.csr_matrix, theta: float, max_coarse: int = 200, max_levels: int = 10) -> RugeStuben:
    """Levels of A (CSR, int32 indices, rows in any order) until one has at most ``max_coarse`` rows, or
    ``max_levels`` levels, or a level does not coarsen."""
    if A.indptr.dtype != I32 or A.indices.dtype != I32:
        A = csr_unsorted(A.data, A.indices.astype(I32), A.indptr.astype(I32), A.shape)
    levels = [Level(A)]
    while len(levels) < max_levels and levels[-1].A.shape[0] > max_coarse:
        lv = levels[-1]
        nxt = _next_level(lv.A, theta)
        if nxt is None:
            break
        lv.splitting, lv.P, lv.R = nxt
        levels.append(Level(_product(_product(lv.R, lv.A), lv.P)))  # (R A) P: A P has a short inner loop per entry
    return RugeStuben(levels)
