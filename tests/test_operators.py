"""Tier 1 and 2: lattice identities (n0, lambda) and operator patch tests on the square lattice."""

import numpy as np
import pytest
import scipy.sparse as sp

from mpsflood import kinds as K
from mpsflood.kernels import mps as km
from mpsflood.kernels import neighbours as kn

# mps_methods.md section 1, l0 = 1
TABLE = [(2.1, 12, 6.5397, 1.3884), (3.1, 28, 18.9764, 2.4485), (4.0, 44, 35.6092, 3.7071)]


@pytest.mark.parametrize("re,count,n0,lam", TABLE)
def test_lattice_constants_match_table(re, count, n0, lam):
    n0n, n0l, lam_l, n0g, cnt = km.lattice_constants(re, re, re)
    assert cnt == count
    assert abs(n0n - n0) < 1e-4 and abs(n0l - n0) < 1e-4 and abs(n0g - n0) < 1e-4
    assert abs(lam_l - lam) < 1e-4


def _lattice(nside=21, l0=0.1):
    ix, iy = np.meshgrid(np.arange(nside), np.arange(nside), indexing="ij")
    pos = np.column_stack([ix.ravel(), iy.ravel()]).astype(float) * l0
    kind = np.full(len(pos), K.FLUID, np.int8)
    centre = (nside - 1) / 2 * l0
    interior = np.max(np.abs(pos - centre), axis=1) < (nside / 2 - 5) * l0
    return pos, kind, interior, l0


@pytest.mark.parametrize("re", [2.1, 3.1, 4.0])
def test_number_density_is_n0_inside_lattice(re):
    pos, kind, interior, l0 = _lattice()
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re * l0 + 1e-9)
    n = np.zeros(len(pos))
    c = np.zeros(len(pos), np.int64)
    km.number_density(pos, start, nbr, re * l0, n, c)
    n0 = km.lattice_constants(re, re, re)[0]
    assert np.allclose(n[interior], n0, atol=1e-12)


@pytest.mark.parametrize("re", [2.1, 3.1])
def test_gradient_of_linear_field_is_exact(re):
    pos, kind, interior, l0 = _lattice()
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re * l0 + 1e-9)
    a = np.array([3.0, -2.0])
    p = 100.0 + pos @ a
    n0 = km.lattice_constants(re, re, re)[3]
    du = np.zeros_like(pos)
    dt, rho = 1e-3, 1000.0
    inv = np.full(len(pos), 1.0 / rho)
    pmin = np.zeros(len(pos))
    km.neighbourhood_min(pos, kind, p, start, nbr, re * l0, False, pmin)
    km.pressure_gradient(pos, kind, -pmin, p, np.zeros_like(p), start, nbr, re * l0, 2 / n0, dt, inv, du)
    grad = -du * rho / dt
    assert np.allclose(grad[interior], a, rtol=1e-10)


@pytest.mark.parametrize("re", [2.1, 3.1, 4.0])
def test_laplacian_of_quadratic_is_four(re):
    """The PPE matrix applied to x^2 + y^2 gives -(1/rho) lap = -4 / rho on interior rows."""
    pos, kind, interior, l0 = _lattice()
    npart = len(pos)
    start, nbr = kn.build(pos, np.ones(npart, bool), re * l0 + 1e-9)
    _, n0l, lam, _, _ = km.lattice_constants(re, re, re)
    lam *= l0 * l0
    rho = 1000.0
    idx = np.arange(npart, dtype=np.int64)
    counts = np.zeros(npart, np.int64)
    unk = np.ones(npart, bool)
    km.ppe_row_counts(pos, idx, unk, start, nbr, re * l0, counts)
    indptr = np.zeros(npart + 1, np.int64)
    np.cumsum(counts, out=indptr[1:])
    indices = np.empty(indptr[-1], np.int64)
    data = np.empty(indptr[-1])
    km.ppe_fill(pos, kind, idx, unk, start, nbr, re * l0, 4 / (lam * n0l * rho), 0.0, 0.0, 1.0, indptr, indices,
                data)
    A = sp.csr_matrix((data, indices, indptr), shape=(npart, npart))
    phi = (pos ** 2).sum(axis=1)
    lap = -rho * (A @ phi)
    assert np.allclose(lap[interior], 4.0, rtol=1e-10)
    # the matrix is symmetric (pair coefficients a w_ij = a w_ji)
    assert abs(A - A.T).max() < 1e-12


def test_divergence_of_linear_expansion():
    pos, kind, interior, l0 = _lattice()
    start, nbr = kn.build(pos, np.ones(len(pos), bool), 2.1 * l0 + 1e-9)
    vel = 0.5 * pos + np.array([1.0, 2.0])
    n0 = km.lattice_constants(2.1, 2.1, 2.1)[0]
    out = np.zeros(len(pos))
    km.divergence(pos, vel, kind, start, nbr, 2.1 * l0, 2 / n0, out)
    assert np.allclose(out[interior], 1.0, rtol=1e-10)


def test_neighbour_list_matches_brute_force():
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 1, size=(400, 2))
    active = rng.uniform(size=400) > 0.1
    start, nbr = kn.build(pos, active, 0.13)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    for i in range(400):
        got = set(nbr[start[i]:start[i + 1]].tolist())
        want = set(np.flatnonzero((d[i] < 0.13) & active & (np.arange(400) != i)).tolist()) if active[i] else set()
        assert got == want
