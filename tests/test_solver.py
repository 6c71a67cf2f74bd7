"""The pressure solve: the compiled AMG-CG over PyAMG's hierarchy against a direct solve, and its preconditioner."""

import numpy as np
import pyamg
import pytest
import scipy.sparse.linalg as spla

from mpsflood.kernels import linalg as la
from mpsflood.kernels import mps as km
from mpsflood.kernels import neighbours as kn
from mpsflood.physics.amg import ruge_stuben
from mpsflood.physics.pressure import Hierarchy, PPEAssembler, PressureSolver

from .helpers import lattice


def _ppe(nside=41, seed=0):
    """A PPE matrix of a lattice whose outer row is free surface (Dirichlet p = 0 there), lightly perturbed so
    it is not a pure lattice operator, and a source."""
    pos, kind, _, l0 = lattice(nside)
    rng = np.random.default_rng(seed)
    pos = pos + rng.uniform(-0.1, 0.1, pos.shape) * l0
    re = 3.1 * l0
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re)
    _, n0l, lam, _, _ = km.lattice_constants(3.1, 3.1, 3.1)
    n = len(pos)
    centre = (nside - 1) / 2 * l0
    unk = np.max(np.abs(pos - centre), axis=1) < (nside / 2 - 2) * l0  # two outer rows: surface, p = 0
    rows = np.arange(n, dtype=np.int64)
    a = 4 / (lam * l0 * l0 * n0l * 1000.0)
    A, _, _ = PPEAssembler().assemble(pos, kind, rows, rows, unk, start, nbr, re, a, 0.0, 0.0, a * n0l,
                                      np.zeros(n), np.zeros(n))
    b = rng.normal(size=A.shape[0])
    return A, b


@pytest.mark.parametrize("method,smoother,interpolation,theta", [
    ("rs_cg", "jacobi", "direct", 0.15), ("rs_cg", "gauss_seidel", "direct", 0.15),
    ("rs_cg", "jacobi", "classical", 0.5), ("rs_cg", "gauss_seidel", "classical", 0.5),
    ("sa_cg", "jacobi", "direct", 0.15), ("rs_cg_pyamg", "jacobi", "direct", 0.15)])
def test_amg_cg_matches_direct_solve(method, smoother, interpolation, theta):
    """Relative residual at the tolerance asked, solution within 10x the tolerance of SuperLU's, for either
    smoother of the finest level and either Ruge-Stuben setting (today's default first, the earlier one third)."""
    A, b = _ppe()
    s = PressureSolver(method, tol=1e-8, maxiter=200, theta=theta, interpolation=interpolation, smoother=smoother)
    x, its, res, ok = s.solve(A, b, np.zeros_like(b))
    xd = spla.spsolve(A.tocsc(), b)
    assert ok and res <= 1e-8 * 10
    assert np.linalg.norm(x - xd) / np.linalg.norm(xd) < 1e-6
    assert its < 30  # AMG: a handful of iterations, not hundreds


@pytest.mark.parametrize("theta", [0.15, 0.5])
def test_ruge_stuben_levels_are_pyamgs(theta):
    """physics.amg builds PyAMG's own hierarchy: the same C/F splitting on every level (exactly), P, R = P^T and
    the Galerkin operators R A P equal to PyAMG's within 1e-12 of their largest entry (the sums run in another
    order); from the unsorted matrix the assembler gives as from its sorted copy."""
    A, _ = _ppe(nside=61)
    assert not A.has_sorted_indices
    ref = pyamg.ruge_stuben_solver(A.sorted_indices(), max_coarse=200, strength=("classical", {"theta": theta}),
                                   interpolation="direct")
    for M in (A, A.sorted_indices()):
        ours = ruge_stuben(M, theta, max_coarse=200)
        assert [lv.A.shape for lv in ours.levels] == [lv.A.shape for lv in ref.levels]
        assert len(ref.levels) >= 3
        for k, (a, b) in enumerate(zip(ours.levels, ref.levels, strict=True)):
            scale = abs(b.A).max()
            assert abs(a.A - b.A).max() <= 1e-12 * scale, k
            if k < len(ref.levels) - 1:
                assert np.array_equal(a.splitting.astype(bool), b.splitting)
                assert abs(a.P - b.P).max() <= 1e-12 and abs(a.R - b.P.T).max() <= 1e-12


def test_reused_hierarchy_still_solves_a_changed_matrix():
    """The finest level is always the current matrix: a hierarchy built for one matrix preconditions the next."""
    A, b = _ppe(seed=1)
    A2, _ = _ppe(seed=2)
    s = PressureSolver("rs_cg", tol=1e-8, maxiter=200, reuse=8)
    s.solve(A, b, np.zeros_like(b))
    x, its, res, ok = s.solve(A2, b, np.zeros_like(b))
    assert s.setups == 1 and ok
    assert np.linalg.norm(A2 @ x - b) / np.linalg.norm(b) < 1e-7


@pytest.mark.parametrize("omega", [0.0, 0.9])
def test_vcycle_is_a_symmetric_preconditioner(omega):
    """CG needs a symmetric positive definite M: forward block Gauss-Seidel before, backward after (omega 0), or
    damped Jacobi before and after on the finest level (omega 0.9): <M u, v> = <u, M v>, <M u, u> > 0."""
    A, _ = _ppe()
    ml = pyamg.ruge_stuben_solver(A.sorted_indices(), max_coarse=200, strength=("classical", {"theta": 0.15}),
                                  interpolation="direct")
    h = Hierarchy(ml, omega)
    rng = np.random.default_rng(5)
    u, v = rng.normal(size=(2, A.shape[0]))
    op0 = h.finest(A)
    h.set_finest(op0)

    def m(r):
        return h.vcycle(op0, r).copy()

    mu, mv = m(u), m(v)
    assert abs(mu @ v - u @ mv) < 1e-10 * abs(mu @ v)
    assert mu @ u > 0  # and positive definite along u


def test_dot_is_exact_to_round_off():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(2, 100_003))
    assert abs(la.dot(a, b) - float(np.dot(a, b))) < 1e-10 * np.abs(a * b).sum()


def test_parallel_chunks_cover_every_row_once_and_spread_over_the_range():
    """The chunk order of the parallel loops (kernels.jit.spread) is a permutation of the chunks, and a
    contiguous half of the loop's iterations (one of two threads) takes every other chunk."""
    from mpsflood.kernels.jit import CHUNKS, chunk_lo, interleave, spread

    order = [spread(s) for s in range(CHUNKS)]
    assert sorted(order) == list(range(CHUNKS))
    assert sorted(order[: CHUNKS // 2]) == list(range(0, CHUNKS, 2))
    n = 1001
    rows = [i for c in order for i in range(chunk_lo(n, c), chunk_lo(n, c + 1))]
    assert sorted(rows) == list(range(n))
    for nb in (1, 2, 7, 23, 32):
        assert sorted(interleave(s, nb) for s in range(nb)) == list(range(nb))


def test_one_and_two_threads_give_the_same_run_bit_for_bit():
    """A dam break to 0.05 s (neighbour rebuilds, AMG setups, the solve, the gradient: every parallel loop) in a
    fresh process with one thread and with two: identical positions, velocities and pressures."""
    import os
    import subprocess
    import sys

    code = ("import hashlib; from pathlib import Path; from mpsflood.config import loads; "
            "from mpsflood.simulation import Simulation; "
            "c = loads(Path('configs/dambreak.toml').read_text(), ['time.end=0.05'], source='dambreak'); "
            "s = Simulation(c); s.run(None); m = s.model; "
            "print(m.steps, hashlib.sha256(m.pos.tobytes() + m.vel.tobytes() + m.p.tobytes()).hexdigest())")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = []
    for th in ("1", "2"):
        env = dict(os.environ, NUMBA_NUM_THREADS=th, OPENBLAS_NUM_THREADS="1")
        r = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True,
                           timeout=600)
        assert r.returncode == 0, r.stderr[-2000:]
        out.append(r.stdout.split()[-2:])
    assert int(out[0][0]) > 10
    assert out[0] == out[1]
