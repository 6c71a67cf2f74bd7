"""Kernels of the Ruge-Stuben setup around PyAMG's core (:mod:`mpsflood.physics.amg`): the two patterns taken from
the strength matrix, a transpose, and the Galerkin product R A P (R = P^T) of the next level.

Index arrays are int32 (PyAMG's core takes them so), given to the products as uint32 views (numba then skips
the wrap-around test of every gather). The kernels are serial: run in parallel, the products took 1.4 instead of
2.6 ms a setup at 6,000 rows on 2 threads (0.08 ms a step at one setup in 16 steps), for 1 s more of first-time
compilation.
"""

from __future__ import annotations

import numpy as np

from .jit import jit


@jit
def strong_patterns(n, sp, sj, sx, cp, cj, cx, tp, tj):
    """From PyAMG's classical strength output (sp, sj, sx: the strong entries of A with their values and the
    diagonal, in A's order): C = its non-zero entries (for the interpolation), and N = C without the diagonal
    (for the C/F splitting), each row of N sorted by column (PyAMG's splitting is given a sorted one, and its
    choice between equal candidates depends on the order). Returns the entry counts of C and N; cp, tp are n + 1
    offsets."""
    kc = 0
    kn = 0
    cp[0] = 0
    tp[0] = 0
    for i in range(n):
        for k in range(sp[i], sp[i + 1]):
            if sx[k] != 0.0:
                cj[kc] = sj[k]
                cx[kc] = sx[k]
                kc += 1
                if sj[k] != i:
                    j = sj[k]
                    t = kn  # insertion into the sorted row
                    while t > tp[i] and tj[t - 1] > j:
                        tj[t] = tj[t - 1]
                        t -= 1
                    tj[t] = j
                    kn += 1
        cp[i + 1] = kc
        tp[i + 1] = kn
    return kc, kn


@jit
def transpose(nrow, ncol, ap, aj, ax, tp, tj, tx):
    """A^T of an nrow x ncol CSR matrix, rows in order within each column."""
    for i in range(ncol + 1):
        tp[i] = 0
    for k in range(ap[nrow]):
        tp[aj[k] + 1] += 1
    for i in range(ncol):
        tp[i + 1] += tp[i]
    nxt = tp[:ncol].copy()
    for i in range(nrow):
        for k in range(ap[i], ap[i + 1]):
            j = aj[k]
            tj[nxt[j]] = i
            tx[nxt[j]] = ax[k]
            nxt[j] += 1


@jit
def product_counts(nrow, ncol, ap, aj, bp, bj, counts):
    """Entries per row of A B (A nrow x m, B m x ncol), by marking each row's columns."""
    mark = np.full(ncol, -1, np.int64)
    for i in range(nrow):
        c = 0
        for k in range(ap[i], ap[i + 1]):
            j = aj[k]
            for q in range(bp[j], bp[j + 1]):
                col = bj[q]
                if mark[col] != i:
                    mark[col] = i
                    c += 1
        counts[i] = c


@jit
def product_fill(nrow, ncol, ap, aj, ax, bp, bj, bx, cp, cj, cx):
    """The entries of C = A B into the offsets cp (from :func:`product_counts`); columns in order of first
    appearance in a row."""
    slot = np.full(ncol, -1, np.int64)
    for i in range(nrow):
        e0 = cp[i]
        e = e0
        for k in range(ap[i], ap[i + 1]):
            j = aj[k]
            a = ax[k]
            for q in range(bp[j], bp[j + 1]):
                col = bj[q]
                t = slot[col]
                if t < e0:  # not yet in this row (slots of earlier rows are below its first)
                    slot[col] = e
                    cj[e] = col
                    cx[e] = a * bx[q]
                    e += 1
                else:
                    cx[t] += a * bx[q]
