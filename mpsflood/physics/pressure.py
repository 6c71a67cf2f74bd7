"""Pressure Poisson solve (Gotoh et al. (2002) eq. 8): PyAMG builds the hierarchy, compiled kernels run the cycle and
the CG.

The matrix is symmetric positive definite (the quasi-compressibility term makes it definite even for a fluid
group with no free-surface particle), so an AMG-preconditioned conjugate gradient is used. The Ruge-Stuben
hierarchy (``rs_cg``) comes from PyAMG's kernels (with direct interpolation, the default, through
:mod:`mpsflood.physics.amg`, which forms the Galerkin products itself; else from PyAMG's own setup), the
smoothed-aggregation one (``sa_cg``) from PyAMG; it is copied once per setup into uint32/float64 arrays per
level, and the V-cycle (damped Jacobi on the finest level by default, block
Gauss-Seidel on the coarser ones, dense coarsest solve) and the CG run over them with the kernels of
:mod:`mpsflood.kernels.linalg`, about ten calls per iteration. The Ruge-Stuben defaults (direct interpolation,
strength threshold 0.15) coarsen aggressively: at 7,500 particles three levels of operator complexity 1.1.
(One compiled call for the whole CG was measured twice: 2-6 % faster a step, but 5 s more of first-time
compilation, over the 15 s budget: numba optimizes every kernel it calls once more inside it.)
``rs_cg_pyamg`` keeps PyAMG's own cycle and CG, for comparison.

The hierarchy is kept and reused as a preconditioner while the unknown count is unchanged and the iteration
count stays within ``2 x`` the count right after a rebuild, at most ``reuse`` steps; the finest level is always
the current matrix, and the pressure extrapolated from the last two solutions is the warm start. The CG reports
its recursively updated residual.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..kernels import linalg as la
from ..kernels import mps as km
from ..kernels.neighbours import grown
from .amg import csr_unsorted, ruge_stuben

METHODS = ("rs_cg", "sa_cg", "rs_cg_pyamg", "direct")


class PPEAssembler:
    """Builds the CSR matrix of the pressure Poisson equation (:func:`mpsflood.kernels.mps.ppe_rows`) in one
    pass over the pairs into padded buffers kept between steps, then compacts it into storage kept between steps
    too (a 3-D matrix is a hundred megabytes and more: faulting in a fresh one each step costs more than its
    compaction); also gathers the right-hand side and the warm start, and keeps the matrix's diagonal
    (``diagonal``, for the smoother). Rows are not sorted by column (nothing downstream needs it)."""

    def __init__(self):
        self._idx = np.zeros(0, np.int32)
        self._dat = np.zeros(0)
        self._work = {}

    def assemble(self, pos, kind, row_of, rows, unk, start, nbr, re_lap, a, a_hl, diag_add, diag_ident, src, p):
        """Returns (A, b, x0) over the particles ``rows`` (row r is particle rows[r]; ``row_of`` its inverse)."""
        need = nbr.shape[0] + pos.shape[0]
        if self._idx.shape[0] < need:
            self._idx = np.empty(int(need * 1.25) + 16, np.int32)
            self._dat = np.empty(self._idx.shape[0])
        nrow = rows.shape[0]
        counts = np.empty(nrow, np.int32)
        km.ppe_rows(pos, kind, row_of, unk, start, nbr, re_lap, a, a_hl, diag_add, diag_ident, self._idx,
                    self._dat, counts)
        indptr = np.zeros(nrow + 1, np.int32)
        np.cumsum(counts, out=indptr[1:])
        nnz = int(indptr[-1])
        # by the next assembly the solver has done with the last matrix (a reused AMG hierarchy takes the new one
        # as its finest level before it solves)
        indices = grown(self._work, "indices", nnz, np.int32)
        data = grown(self._work, "data", nnz, np.float64)
        b = np.empty(nrow)
        x0 = np.empty(nrow)
        self.diagonal = np.empty(nrow)
        km.ppe_compact(rows, start, self._idx, self._dat, indptr, indices, data, unk, src, p, b, x0, self.diagonal)
        return csr_unsorted(data, indices, indptr, (nrow, nrow)), b, x0


class Hierarchy:
    """A PyAMG hierarchy as uint32/float64 arrays per level, and the V-cycle and CG over them
    (:mod:`mpsflood.kernels.linalg`)."""

    def __init__(self, ml, omega: float = 0.0):
        levels = ml.levels
        self.omega = omega  # > 0: the finest level smoothed by Jacobi with this damping (else block Gauss-Seidel)
        u = np.uint32

        def csr(M):  # int32 indices viewed as uint32 (no copy); others converted
            M = M.tocsr()
            idx = [a.view(u) if a.dtype == np.int32 else a.astype(u) for a in (M.indptr, M.indices)]
            return idx[0], idx[1], np.asarray(M.data, np.float64)

        self._lv = []
        for k, level in enumerate(levels):
            n = level.A.shape[0]
            last = k == len(levels) - 1
            self._lv.append(dict(
                op=None if k == 0 else csr(level.A),  # level 0 is the current matrix, given to each solve
                R=None if last else csr(level.R), P=None if last else csr(level.P),
                dg=np.zeros(n) if k == 0 else level.A.diagonal().astype(np.float64),
                x=np.zeros(n), b=np.zeros(n), r=np.zeros(n), xo=np.zeros(n),
                nb=max(1, min(la.NBLK, n // 256))))
        for k in range(len(levels) - 1):  # the coarse level's vectors, seen from the fine one
            self._lv[k]["xc"], self._lv[k]["bc"] = self._lv[k + 1]["x"], self._lv[k + 1]["b"]
        self._plan = []  # per level above the coarsest: its two kernels (serial when small) and the level
        for L in self._lv[:-1]:
            small = L["x"].shape[0] < la.SERIAL_ROWS
            self._plan.append((la.pre_smooth_restrict_serial if small else la.pre_smooth_restrict,
                               la.prolong_post_smooth_serial if small else la.prolong_post_smooth, L))
        self.Cinv = np.linalg.inv(levels[-1].A.toarray())
        self.levels = len(levels)
        self.complexity = sum(lv.A.nnz for lv in levels) / levels[0].A.nnz

    @staticmethod
    def finest(A: sp.csr_matrix):
        """The current matrix as the (indptr, indices, data) of level 0, indices viewed as uint32."""
        return A.indptr.view(np.uint32), A.indices.view(np.uint32), A.data

    def set_finest(self, op0, diag=None) -> None:
        """Take level 0's diagonal from the current matrix (once per solve), or copy it when known."""
        if diag is None:
            la.diagonal(*op0, self._lv[0]["dg"])
        else:
            self._lv[0]["dg"][:] = diag

    def vcycle(self, op0, rhs):
        """M^-1 rhs: one V-cycle from a zero guess; level 0 is the current matrix ``op0`` (:meth:`finest`, its
        diagonal taken by :meth:`set_finest`), the coarser levels, R and P are the hierarchy's. Block
        Gauss-Seidel forward before the coarse correction and backward after it, so M is symmetric; the finest
        level with damped Jacobi before and after instead when ``omega`` > 0 (symmetric too, and positive
        definite for omega < 1: the PPE matrix is diagonally dominant, so the eigenvalues of D^-1 A lie in (0, 2]);
        the coarsest level is solved with its inverse. Two compiled calls a level (:func:`~mpsflood.kernels.linalg.
        pre_smooth_restrict`, :func:`~mpsflood.kernels.linalg.prolong_post_smooth`), in one thread on small
        levels. Returns level 0's work vector (overwritten by the next cycle)."""
        lvs = self._lv
        top = lvs[0]
        top["b"][:] = rhs
        jac = self.omega > 0.0
        for k, (down, _, L) in enumerate(self._plan):
            if k == 0 and jac:
                la.jacobi_down(*op0, L["dg"], self.omega, L["x"], L["b"], L["r"], *L["R"], L["bc"], L["xc"])
                continue
            ap, ai, ad = op0 if k == 0 else L["op"]
            down(ap, ai, ad, L["dg"], L["x"], L["b"], L["xo"], L["r"], L["nb"], *L["R"], L["bc"], L["xc"])
        last = lvs[-1]
        np.dot(self.Cinv, last["b"], out=last["x"])
        for k in range(len(self._plan) - 1, -1, -1):
            _, up, L = self._plan[k]
            if k == 0 and jac:
                la.jacobi_up(*op0, L["dg"], self.omega, L["x"], L["b"], L["xo"], *L["P"], L["xc"])
                return top["xo"]
            ap, ai, ad = op0 if k == 0 else L["op"]
            up(ap, ai, ad, L["dg"], L["x"], L["b"], L["xo"], L["nb"], *L["P"], L["xc"])
        return top["x"]

    def solve(self, A: sp.csr_matrix, b: np.ndarray, x: np.ndarray, tol: float, maxiter: int, diag=None,
              bnorm: float | None = None):
        """CG on the current matrix A (its diagonal ``diag`` and ||b|| = ``bnorm`` if known) from the guess x
        (updated in place) until ||r|| <= tol ||b||; returns (iterations, ||r|| / ||b||), r the recursively
        updated residual."""
        op0 = self.finest(A)
        ip, ii, ad = op0
        self.set_finest(op0, diag)
        n = b.shape[0]
        q = np.empty(n)
        la.spmv(ip, ii, ad, x, q)
        r = b - q
        if bnorm is None:
            bnorm = float(np.sqrt(la.dot(b, b)))
        bnorm = bnorm or 1.0
        rn = float(np.sqrt(la.dot(r, r)))
        if rn <= tol * bnorm:
            return 0, rn / bnorm
        z = self.vcycle(op0, r)
        p = z.copy()
        rz = la.dot(r, z)
        its = 0
        while its < maxiter:
            its += 1
            la.spmv(ip, ii, ad, p, q)
            pq = la.dot(p, q)
            if not pq > 0.0:
                break
            rn = float(np.sqrt(la.cg_update(x, r, p, q, rz / pq)))
            if rn <= tol * bnorm:
                break
            rz = la.cg_direction(p, self.vcycle(op0, r), r, rz)
        return its, rn / bnorm


class PressureSolver:
    def __init__(self, method: str = "rs_cg", tol: float = 1e-8, maxiter: int = 200, reuse: int = 1,
                 theta: float = 0.15, interpolation: str = "direct", smoother: str = "jacobi", omega: float = 0.9):
        if method not in METHODS:
            raise ValueError(f"pressure solver {method!r}; allowed: {', '.join(METHODS)}")
        self.theta = theta
        self.interpolation = interpolation
        self.omega = omega if smoother == "jacobi" else 0.0
        self.method = method
        self.tol = tol
        self.maxiter = maxiter
        self.reuse = reuse
        self._ml = None
        self._h = None
        self._age = 0
        self._size = -1
        self._fresh_iters = None
        self.setup_time = 0.0
        self.solve_time = 0.0
        self.setups = 0
        self.stale_setups = 0  # rebuilds because the reused hierarchy needed too many iterations
        self.iterations = 0  # CG iterations, all solves together
        self.solves = 0

    @property
    def hierarchy(self):
        """The flattened hierarchy in use (None before the first setup, or with PyAMG's own cycle)."""
        return self._h

    def due(self) -> bool:
        """The next solve rebuilds the hierarchy whatever the matrix (none yet, or reused ``reuse`` times)."""
        return self._ml is None or self._age >= self.reuse

    def reset(self):
        self._ml = None
        self._h = None
        self._fresh_iters = None

    def _setup(self, A):
        if self.method == "rs_cg" and self.interpolation == "direct":
            self._ml = ruge_stuben(A, self.theta, max_coarse=200)  # PyAMG's levels, faster glue (physics.amg)
        else:
            import pyamg

            if not A.has_sorted_indices:
                A = A.sorted_indices()
            if self.method == "sa_cg":
                self._ml = pyamg.smoothed_aggregation_solver(A, max_coarse=200)
            else:
                self._ml = pyamg.ruge_stuben_solver(A, max_coarse=200, strength=("classical", {"theta": self.theta}),
                                                    interpolation=self.interpolation)
        self._h = None if self.method == "rs_cg_pyamg" else Hierarchy(self._ml, self.omega)
        self._age = 0
        self._size = A.shape[0]
        self.setups += 1

    def _cg(self, A, b, x0, bnorm, diag=None):
        """One preconditioned CG solve with the current hierarchy: (x, iterations, relative residual). The compiled
        CG's residual is its recursively updated one (it matches b - A x to round-off, about 1e-14 of ||b|| after
        the few iterations here, and saves a product); PyAMG's own is recomputed."""
        if self._h is not None:
            x = x0.copy()
            its, res = self._h.solve(A, b, x, self.tol, self.maxiter, diag, bnorm)
            return x, int(its), float(res)
        residuals: list = []
        x = self._ml.solve(b, x0=x0, tol=self.tol, maxiter=self.maxiter, accel="cg", residuals=residuals)
        return x, max(len(residuals) - 1, 0), self._residual(A, b, x, bnorm)

    def _residual(self, A, b, x, bnorm):
        r = np.empty_like(b)
        la.spmv(*Hierarchy.finest(A), x, r)
        np.subtract(b, r, out=r)
        return float(np.sqrt(la.dot(r, r))) / bnorm

    def solve(self, A: sp.csr_matrix, b: np.ndarray, x0: np.ndarray | None, diag: np.ndarray | None = None):
        """Returns (x, iterations, relative residual, converged); ``diag``: A's diagonal, if the caller has it."""
        m = A.shape[0]
        if m == 0:
            return np.zeros(0), 0, 0.0, True
        bnorm = float(np.sqrt(la.dot(b, b)))
        if bnorm == 0.0:
            return np.zeros(m), 0, 0.0, True
        if x0 is None:
            x0 = np.zeros(m)
        if self.method == "direct":
            t0 = time.perf_counter()
            x = spla.spsolve(A.tocsc(), b)
            self.solve_time += time.perf_counter() - t0
            res = self._residual(A, b, x, bnorm)
            return x, 1, res, bool(np.isfinite(res) and res < max(self.tol, 1e-6))
        t0 = time.perf_counter()
        rebuild = (self._ml is None or self._size != m or self._age >= self.reuse)
        if rebuild:
            self._setup(A)
        else:
            # keep the coarsening, refresh the finest operator so the residual is the true one
            self._ml.levels[0].A = A
        t1 = time.perf_counter()
        self.setup_time += t1 - t0
        x, its, res = self._cg(A, b, x0, bnorm, diag)
        if not rebuild and (res > self.tol * 10 or (self._fresh_iters is not None and its > 2 * self._fresh_iters + 2)):
            # the reused hierarchy went stale: rebuild and solve again
            self.stale_setups += 1
            t2 = time.perf_counter()
            self._setup(A)
            t3 = time.perf_counter()
            self.setup_time += t3 - t2
            x, its2, res = self._cg(A, b, x, bnorm, diag)
            its += its2
            rebuild = True
        if rebuild:
            self._fresh_iters = its
        self._age += 1
        self.iterations += its
        self.solves += 1
        self.solve_time += time.perf_counter() - t1
        converged = bool(np.isfinite(res) and res <= self.tol * 10)
        return x, its, res, converged
