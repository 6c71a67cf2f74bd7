"""Pressure Poisson solve with PyAMG (seed eq. 8).

The matrix is symmetric positive definite (the quasi-compressibility term makes it definite even for a fluid
group with no free-surface particle), so an AMG-preconditioned conjugate gradient is used. The AMG hierarchy
is kept and reused as a preconditioner while the unknown count is unchanged and the iteration count stays
within ``2 x`` the count right after a rebuild, at most ``reuse`` steps; the previous pressure is the warm start.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


class PressureSolver:
    def __init__(self, method: str = "rs_cg", tol: float = 1e-8, maxiter: int = 200, reuse: int = 1,
                 theta: float = 0.5):
        self.theta = theta
        self.method = method
        self.tol = tol
        self.maxiter = maxiter
        self.reuse = reuse
        self._ml = None
        self._age = 0
        self._size = -1
        self._fresh_iters = None
        self.setup_time = 0.0
        self.solve_time = 0.0
        self.setups = 0

    def reset(self):
        self._ml = None
        self._fresh_iters = None

    def _setup(self, A):
        import pyamg

        if self.method == "rs_cg":
            self._ml = pyamg.ruge_stuben_solver(A, max_coarse=200, strength=("classical", {"theta": self.theta}))
        else:
            self._ml = pyamg.smoothed_aggregation_solver(A, max_coarse=200)
        self._age = 0
        self._size = A.shape[0]
        self.setups += 1

    def solve(self, A: sp.csr_matrix, b: np.ndarray, x0: np.ndarray | None):
        """Returns (x, iterations, relative residual, converged)."""
        m = A.shape[0]
        if m == 0:
            return np.zeros(0), 0, 0.0, True
        bnorm = float(np.linalg.norm(b))
        if bnorm == 0.0:
            return np.zeros(m), 0, 0.0, True
        if self.method == "direct":
            t0 = time.perf_counter()
            x = spla.spsolve(A.tocsc(), b)
            self.solve_time += time.perf_counter() - t0
            res = float(np.linalg.norm(b - A @ x)) / bnorm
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
        residuals: list = []
        x = self._ml.solve(b, x0=x0, tol=self.tol, maxiter=self.maxiter, accel="cg", residuals=residuals)
        its = max(len(residuals) - 1, 0)
        res = float(np.linalg.norm(b - A @ x)) / bnorm
        if not rebuild and (res > self.tol * 10 or (self._fresh_iters is not None and its > 2 * self._fresh_iters + 2)):
            # the reused hierarchy went stale: rebuild and solve again
            t2 = time.perf_counter()
            self._setup(A)
            t3 = time.perf_counter()
            self.setup_time += t3 - t2
            residuals = []
            x = self._ml.solve(b, x0=x, tol=self.tol, maxiter=self.maxiter, accel="cg", residuals=residuals)
            its += max(len(residuals) - 1, 0)
            res = float(np.linalg.norm(b - A @ x)) / bnorm
            rebuild = True
        if rebuild:
            self._fresh_iters = its
        self._age += 1
        self.solve_time += time.perf_counter() - t1
        converged = bool(np.isfinite(res) and res <= self.tol * 10)
        return x, its, res, converged
