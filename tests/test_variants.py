"""Pressure-scheme variants (issue: improved schemes): each pins its sign and constant."""

import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.kernels import mps as km
from mpsflood.kernels import neighbours as kn
from mpsflood.physics.step import Model
from mpsflood.scene import build

from .helpers import CONFIGS, lattice, ppe_matrix


@pytest.mark.parametrize("re", [2.1, 3.1])
def test_hl_laplacian_of_quadratic_is_four(re):
    """Khayyer & Gotoh (2010) Laplacian with c fixed by the lattice patch test: lap(x^2 + y^2) = 4.

    (re = 4.0 l0 puts lattice points exactly on the cut-off, where the HL weight re / r^3 does not vanish, so
    round-off decides whether they count: avoid radii on lattice distances with this Laplacian.)"""
    pos, kind, interior, l0 = lattice()
    n = len(pos)
    start, nbr = kn.build(pos, np.ones(n, bool), re * l0 + 1e-9)
    rho = 1000.0
    a = 4.0 / (km.hl_lattice_sum(re) * rho)
    A = ppe_matrix(pos, kind, start, nbr, re * l0, 0.0, a)
    lap = -rho * (A @ (pos ** 2).sum(axis=1))
    assert np.allclose(lap[interior], 4.0, rtol=1e-10)
    assert abs(A - A.T).max() < 1e-9


def test_number_density_rate_matches_finite_difference():
    """Dn/Dt (Khayyer & Gotoh 2009) equals the change of n along the motion, to first order in dt."""
    pos, kind, interior, l0 = lattice()
    rng = np.random.default_rng(3)
    vel = rng.normal(size=pos.shape)
    start, nbr = kn.build(pos, np.ones(len(pos), bool), 3.2 * l0)
    re = 2.1 * l0
    rate = np.zeros(len(pos))
    km.number_density_rate(pos, vel, kind, start, nbr, re, rate)
    n0, n1, c = np.zeros(len(pos)), np.zeros(len(pos)), np.zeros(len(pos), np.int64)
    h = 1e-7
    km.number_density(pos, start, nbr, re, np.ones(len(pos), bool), n0, c)
    km.number_density(pos + h * vel, start, nbr, re, np.ones(len(pos), bool), n1, c)
    assert np.allclose(rate[interior], ((n1 - n0) / h)[interior], rtol=1e-4, atol=1e-3)


@pytest.mark.parametrize("source", ["standard", "mixed", "hs", "hs_ecs"])
@pytest.mark.parametrize("laplacian", ["standard", "hl"])
def test_compressed_patch_gives_a_positive_pressure_peak(source, laplacian):
    """A still tank without gravity, its fluid compressed towards the centre and converging: every source
    must give a positive pressure peak in the middle (compression pushes particles apart)."""
    cfg = config.load(CONFIGS / "hydrostatic.toml", ["physics.g=0", f"pressure.source={source}",
                                                     f"pressure.laplacian={laplacian}",
                                                     "pressure.clamp_negative=false"])
    scene = build(cfg)
    m = Model(cfg, scene)
    fl = m.kind == K.FLUID
    c = m.pos[fl].mean(axis=0)
    m.pos[fl] = c + 0.98 * (m.pos[fl] - c)
    m.vel[fl] = -0.05 * (m.pos[fl] - c)
    m.step(1e-3)
    centre = fl & (np.linalg.norm(m.pos - c, axis=1) < 0.1)
    assert m.p[centre].mean() > 0
    assert m.p[centre].mean() > m.p[fl].mean()


def _cmps_du(pos, kind, p, re, l0):
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re * l0 + 1e-9)
    pmin = np.zeros(len(pos))
    km.neighbourhood_min(pos, kind, p, start, nbr, re * l0, True, pmin)
    du = np.zeros_like(pos)
    inv_rho = np.full(len(pos), 1e-3)
    km.pressure_gradient(pos, kind, p - pmin, p, pmin, start, nbr, re * l0, 2 / 20.0, 1e-3, inv_rho, du)
    return du, start, nbr, inv_rho, pmin


def test_cmps_pair_forces_conserve_momentum():
    """Khayyer & Gotoh (2008): the CMPS pair coefficient is symmetric, so the pressure changes the total momentum
    of an isolated, disordered cloud by nothing but round-off (< 1e-12 of the summed magnitudes); the standard
    gradient with the one-sided minimum does not (checked, so the test can tell the two apart)."""
    pos, kind, _, l0 = lattice()
    rng = np.random.default_rng(7)
    pos = pos + rng.uniform(-0.2, 0.2, pos.shape) * l0
    p = rng.uniform(0.0, 5e3, len(pos))
    du, start, nbr, inv_rho, pmin = _cmps_du(pos, kind, p, 3.1, l0)
    mom = (du / inv_rho[:, None]).sum(axis=0)
    scale = np.abs(du / inv_rho[:, None]).sum()
    assert np.abs(mom).max() < 1e-12 * scale
    du_std = np.zeros_like(pos)
    km.pressure_gradient(pos, kind, -pmin, p, np.zeros_like(p), start, nbr, 3.1 * l0, 2 / 20.0, 1e-3, inv_rho,
                         du_std)
    assert np.abs((du_std / inv_rho[:, None]).sum(axis=0)).max() > 1e-3 * np.abs(du_std / inv_rho[:, None]).sum()


def test_cmps_ignores_a_constant_pressure_offset():
    """Adding a constant to p changes neither p - p^ term, so the CMPS correction is unchanged (to 1e-9)."""
    pos, kind, _, l0 = lattice()
    rng = np.random.default_rng(8)
    pos = pos + rng.uniform(-0.2, 0.2, pos.shape) * l0
    p = rng.uniform(0.0, 5e3, len(pos))
    du1 = _cmps_du(pos, kind, p, 3.1, l0)[0]
    du2 = _cmps_du(pos, kind, p + 1e5, 3.1, l0)[0]
    assert np.abs(du1 - du2).max() < 1e-9 * np.abs(du1).max()


def test_cmps_pushes_out_of_a_compressed_spot():
    """A pressure peak in the middle of a disordered cloud accelerates the particles around it outwards
    (radial component of du positive for 95 % of them), as a pressure gradient must."""
    pos, kind, _, l0 = lattice()
    rng = np.random.default_rng(9)
    pos = pos + rng.uniform(-0.1, 0.1, pos.shape) * l0
    c = pos.mean(axis=0)
    r = np.linalg.norm(pos - c, axis=1)
    p = 1e4 * np.exp(-(r / (3 * l0)) ** 2)
    du = _cmps_du(pos, kind, p, 3.1, l0)[0]
    ring = (r > 1.5 * l0) & (r < 4.5 * l0)
    radial = np.einsum("ij,ij->i", du[ring], (pos[ring] - c) / r[ring, None])
    assert np.mean(radial > 0) > 0.95


def test_centroid_test_flags_the_boundary_rows_only():
    """On a square lattice block, the centroid offset is zero inside and above 0.2 l0 on the outer row, so the
    centroid criterion keeps every interior particle out of the free surface and flags the whole outer row."""
    pos, kind, interior, l0 = lattice()
    n = len(pos)
    re = 3.1 * l0
    start, nbr = kn.build(pos, np.ones(n, bool), re + 1e-9)
    off = np.zeros(n)
    km.centroid_offset(pos, kind, start, nbr, re, off)
    nd = np.zeros(n)
    cnt = np.zeros(n, np.int64)
    km.number_density(pos, start, nbr, re, np.ones(len(pos), bool), nd, cnt)
    n0 = km.lattice_constants(3.1, 3.1, 3.1)[0]
    surf = np.zeros(n, bool)
    km.surface_flags(kind, nd, cnt, n0, 0.97, 0, 0.85, 2, off, 0.2 * l0, surf)
    edge = (np.min(pos, axis=1) < 0.5 * l0) | (np.max(pos, axis=1) > pos.max() - 0.5 * l0)
    assert np.abs(off[interior]).max() < 1e-12
    assert surf[edge].all()
    assert not surf[interior].any()
