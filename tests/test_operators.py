"""Tier 1 and 2: lattice identities (n0, lambda) and operator patch tests on the square lattice."""

import numpy as np
import pytest

from mpsflood import kinds as K
from mpsflood.kernels import mps as km
from mpsflood.kernels import neighbours as kn

from .helpers import lattice, ppe_matrix

# mps_methods.md section 1, l0 = 1
TABLE = [(2.1, 12, 6.5397, 1.3884), (3.1, 28, 18.9764, 2.4485), (4.0, 44, 35.6092, 3.7071)]


@pytest.mark.parametrize("re,count,n0,lam", TABLE)
def test_lattice_constants_match_table(re, count, n0, lam):
    n0n, n0l, lam_l, n0g, cnt = km.lattice_constants(re, re, re)
    assert cnt == count
    assert abs(n0n - n0) < 1e-4 and abs(n0l - n0) < 1e-4 and abs(n0g - n0) < 1e-4
    assert abs(lam_l - lam) < 1e-4


@pytest.mark.parametrize("re", [2.1, 3.1, 4.0])
def test_number_density_is_n0_inside_lattice(re):
    pos, kind, interior, l0 = lattice()
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re * l0 + 1e-9)
    n = np.zeros(len(pos))
    c = np.zeros(len(pos), np.int64)
    km.number_density(pos, start, nbr, re * l0, np.ones(len(pos), bool), n, c)
    n0 = km.lattice_constants(re, re, re)[0]
    assert np.allclose(n[interior], n0, atol=1e-12)


@pytest.mark.parametrize("re", [2.1, 3.1])
def test_gradient_of_linear_field_is_exact(re):
    pos, kind, interior, l0 = lattice()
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
    pos, kind, interior, l0 = lattice()
    npart = len(pos)
    start, nbr = kn.build(pos, np.ones(npart, bool), re * l0 + 1e-9)
    _, n0l, lam, _, _ = km.lattice_constants(re, re, re)
    lam *= l0 * l0
    rho = 1000.0
    A = ppe_matrix(pos, kind, start, nbr, re * l0, 4 / (lam * n0l * rho), 0.0)
    phi = (pos ** 2).sum(axis=1)
    lap = -rho * (A @ phi)
    assert np.allclose(lap[interior], 4.0, rtol=1e-10)
    # the matrix is symmetric (pair coefficients a w_ij = a w_ji)
    assert abs(A - A.T).max() < 1e-12


def test_divergence_of_linear_expansion():
    pos, kind, interior, l0 = lattice()
    start, nbr = kn.build(pos, np.ones(len(pos), bool), 2.1 * l0 + 1e-9)
    vel = 0.5 * pos + np.array([1.0, 2.0])
    n0 = km.lattice_constants(2.1, 2.1, 2.1)[0]
    out = np.zeros(len(pos))
    km.divergence(pos, vel, kind, start, nbr, 2.1 * l0, 2 / n0, out)
    assert np.allclose(out[interior], 1.0, rtol=1e-10)


@pytest.mark.parametrize("cap", [3, 64])
def test_neighbour_list_matches_brute_force(cap):
    """Every active pair within the radius and nothing else, rows only for the owners (the others are still found
    as neighbours); a first guess of 3 neighbours a particle (most have about 20 here) overflows its slots and is
    retried wider, with the same list."""
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 1, size=(400, 2))
    active = rng.uniform(size=400) > 0.1
    owner = active & (rng.uniform(size=400) > 0.2)
    start, nbr, most = kn.build_sized(pos, active, 0.13, owner, cap)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    want_all = [set(np.flatnonzero((d[i] < 0.13) & active & (np.arange(400) != i)).tolist()) for i in range(400)]
    assert most == max(len(w) for w, o in zip(want_all, owner, strict=True) if o)
    assert most > cap or cap == 64
    for i in range(400):
        got = set(nbr[start[i]:start[i + 1]].tolist())
        assert got == (want_all[i] if owner[i] else set())
        assert len(got) == start[i + 1] - start[i]


@pytest.mark.parametrize("dim", [2, 3])
def test_pair_closing_bound_bounds_every_pair_and_keeps_a_translated_stream_listed(dim):
    """The Verlet list's validity bound (kn.pair_closing_bound) is at least the largest |d_i - d_j| over the
    active pairs, whatever the displacements, with still particles (walls) among them; and a stream translated as
    one by 0.9 skin past still walls (twice the old skin / 2 rule) keeps a list that holds every pair within the
    radius, while a displacement of the skin onto a wall is not let through."""
    rng = np.random.default_rng(7)
    n = 300
    ref = rng.uniform(0, 1, size=(n, dim))
    active = rng.uniform(size=n) > 0.1
    still = rng.uniform(size=n) < 0.3
    for shift, spread in ((0.0, 0.01), (0.05, 0.001), (0.02, 0.02)):
        d = shift + spread * rng.standard_normal((n, dim))
        d[still] = 0.0
        pos = ref + d
        dd = d[active]
        true = max(np.linalg.norm(dd[:, None] - dd[None], axis=2).max(), 0.0)
        bound = kn.pair_closing_bound(pos, ref, active)
        assert bound >= true - 1e-15 and bound <= 2 * np.linalg.norm(dd, axis=1).max() + 1e-15
    # a stream moving as one past still walls: listed at radius + skin, valid after 0.9 skin of travel
    radius, skin = 0.1, 0.03
    nl = kn.VerletList(radius, skin)
    nl.build(ref, active)
    pos = ref.copy()
    pos[~still] += 0.9 * skin / np.sqrt(dim)
    assert nl.valid(pos)
    dist = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    for i in np.flatnonzero(active):
        want = set(np.flatnonzero((dist[i] < radius) & active & (np.arange(n) != i)).tolist())
        assert want <= set(nl.nbr[nl.start[i]:nl.start[i + 1]].tolist())
    pos[~still] += 0.2 * skin / np.sqrt(dim)  # 1.1 skin onto the walls: rebuilt
    assert not nl.valid(pos)


def _two_blocks(gap, l0=0.1):
    """Two 20 x 4 timber blocks (bodies 0 and 1), the upper one ``gap`` (m) above the lower one, in a fluid
    box 6 particles deep around them (fluid only at the sides and below; the top of the upper block is dry)."""
    ix, iy = np.meshgrid(np.arange(-8, 28), np.arange(-10, 4), indexing="ij")
    fl = np.column_stack([ix.ravel(), iy.ravel()]).astype(float) * l0
    inside = (fl[:, 0] > -0.5 * l0) & (fl[:, 0] < 19.5 * l0) & (fl[:, 1] > -0.5 * l0)
    fl = fl[~inside]
    bx, by = np.meshgrid(np.arange(20), np.arange(4), indexing="ij")
    blk = np.column_stack([bx.ravel(), by.ravel()]).astype(float) * l0
    upper = blk + [0.0, 4 * l0 + gap]
    pos = np.vstack([fl, blk, upper])
    kind = np.concatenate([np.full(len(fl), K.FLUID), np.full(2 * len(blk), K.TIMBER)]).astype(np.int8)
    body = np.concatenate([np.full(len(fl), -1), np.zeros(len(blk)), np.ones(len(blk))]).astype(np.int32)
    return pos, kind, body, l0


@pytest.mark.parametrize("gap", [0.0, 0.05, 0.1])
def test_solid_contacts_mark_the_gap_and_nothing_far_from_it(gap):
    """Timber particles closer than the contact distance (2.5 l0) to another body are seeds (brute force), the
    facing rows among them; the marked particles are those within re of a seed (every timber one among them);
    a gap of 1.6 l0 between the facing rows (2.6 l0 apart: room for a water row) is no contact, marks nothing."""
    pos, kind, body, l0 = _two_blocks(gap)
    re = 3.1 * l0
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re + 1e-9)
    solids = np.flatnonzero(kind == K.TIMBER)
    seed = np.zeros(len(pos), bool)
    out = np.zeros(len(pos), bool)
    km.solid_contacts(pos, kind, body, solids, start, nbr, 2.5 * l0, re, seed, out)
    lo_top, up_bot = 3 * l0, 4 * l0 + gap
    facing = (kind == K.TIMBER) & (np.isclose(pos[:, 1], lo_top) | np.isclose(pos[:, 1], up_bot))
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    other = (kind[:, None] == K.TIMBER) & (kind[None, :] == K.TIMBER) & (body[:, None] != body[None, :])
    assert np.array_equal(seed, (other & (d < 2.5 * l0)).any(axis=1))
    near_seed = (d[:, seed] < re).any(axis=1)
    assert not out[~near_seed].any()
    assert out[near_seed & (kind == K.TIMBER)].all()
    assert out[facing].all()
    seed[:] = True
    km.solid_contacts(pos, kind, body, solids, start, nbr, 2.5 * l0, re, seed, out)  # cleared first
    pos2, kind2, body2, _ = _two_blocks(0.16)
    start2, nbr2 = kn.build(pos2, np.ones(len(pos2), bool), re + 1e-9)
    km.solid_contacts(pos2, kind2, body2, np.flatnonzero(kind2 == K.TIMBER), start2, nbr2, 2.5 * l0, re, seed,
                      out)
    assert not seed.any() and not out.any()


def test_contact_surface_keeps_a_dry_face_and_drops_a_gap():
    """Near a contact, a row facing a 0.05 m gap between two bodies (n* < beta n0, but two-sided) is not free
    surface; the dry top row of the upper block (one-sided) still is."""
    pos, kind, body, l0 = _two_blocks(0.05)
    re = 3.1 * l0
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re + 1e-9)
    n = np.zeros(len(pos))
    c = np.zeros(len(pos), np.int64)
    km.number_density(pos, start, nbr, re, np.ones(len(pos), bool), n, c)
    n0 = km.lattice_constants(3.1, 3.1, 3.1)[0]
    seed = np.zeros(len(pos), bool)
    out = np.zeros(len(pos), bool)
    km.solid_contacts(pos, kind, body, np.flatnonzero(kind == K.TIMBER), start, nbr, 2.5 * l0, re, seed, out)
    surface = n < 0.97 * n0
    centre_cols = (pos[:, 0] > 5 * l0) & (pos[:, 0] < 14 * l0)
    gap_rows = (kind == K.TIMBER) & centre_cols & (np.isclose(pos[:, 1], 3 * l0) | np.isclose(pos[:, 1], 4.5 * l0))
    top_row = (kind == K.TIMBER) & centre_cols & np.isclose(pos[:, 1], 7.5 * l0)
    assert surface[gap_rows].all() and surface[top_row].all()  # the plain test flags both
    km.contact_surface(pos, kind, out, n, n0, 0.97, start, nbr, re, 0.5 * l0, surface)
    assert not surface[gap_rows].any()
    assert surface[top_row].all()


def test_fused_standard_gradient_matches_minimum_then_gradient():
    """km.pressure_gradient_standard (minimum and sum in one pass) equals neighbourhood_min + pressure_gradient."""
    pos, kind, interior, l0 = lattice()
    rng = np.random.default_rng(7)
    pos = pos + rng.uniform(-0.2, 0.2, pos.shape) * l0
    p = rng.uniform(0.0, 1e3, len(pos))
    start, nbr = kn.build(pos, np.ones(len(pos), bool), 3.5 * l0)
    inv = np.full(len(pos), 1e-3)
    pmin = np.zeros(len(pos))
    km.neighbourhood_min(pos, kind, p, start, nbr, 3.1 * l0, False, pmin)
    du1 = np.zeros_like(pos)
    km.pressure_gradient(pos, kind, -pmin, p, np.zeros_like(p), start, nbr, 3.1 * l0, 0.1, 1e-3, inv, du1)
    du2 = np.zeros_like(pos)
    km.pressure_gradient_standard(pos, kind, p, start, nbr, 3.1 * l0, 0.1, 1e-3, inv, du2)
    assert np.allclose(du1, du2, rtol=1e-12, atol=1e-15)
