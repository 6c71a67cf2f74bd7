"""Three dimensions (scene.dimension = 3): lattice identities, operator patch tests, the neighbour search, the
refusal of options 3-D does not support, the scene and the output file. Each asserts a result against an
analytic value or an independent computation, with a stated tolerance."""

from __future__ import annotations

import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.config import ConfigError
from mpsflood.kernels import mps as km
from mpsflood.kernels import neighbours as kn
from mpsflood.kernels import probes as kp
from mpsflood.state import ParticleState

from .helpers import CONFIGS


def _brute_lattice(re):
    """n0, lambda (l0 = 1) and the neighbour count by a plain numpy sum over the cubic lattice."""
    m = int(re) + 1
    g = np.arange(-m, m + 1)
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    r = np.sqrt(X ** 2 + Y ** 2 + Z ** 2).ravel()
    r = r[(r > 0) & (r < re)]
    w = re / r - 1
    return w.sum(), (w * r ** 2).sum() / w.sum(), r.size


@pytest.mark.parametrize("re", [2.1, 3.1, 4.0])
def test_lattice_constants_3d_match_brute_force_sums(re):
    n0, n0l, lam, n0g, cnt = km.lattice_constants(re, re, re, 3)
    bn0, blam, bcnt = _brute_lattice(re)
    assert n0 == pytest.approx(bn0, rel=1e-12) and n0l == pytest.approx(bn0, rel=1e-12)
    assert n0g == pytest.approx(bn0, rel=1e-12)
    assert lam == pytest.approx(blam, rel=1e-12)
    assert cnt == bcnt
    # the counts of the cubic lattice shells inside re: 2.1 -> 6 + 12 + 8 + 6 (r = 1, sqrt 2, sqrt 3, 2)
    if re == 2.1:
        assert cnt == 32


def _cube(n, l0=1.0, jitter=0.0, seed=0):
    g = (np.arange(n) + 0.5) * l0
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    if jitter:
        pos += np.random.default_rng(seed).uniform(-jitter, jitter, pos.shape) * l0
    return np.ascontiguousarray(pos)


def test_neighbour_search_3d_matches_brute_force():
    pos = _cube(9, 0.1, jitter=0.3)
    active = np.ones(len(pos), bool)
    active[::17] = False
    start, nbr = kn.build(pos, active, 0.26)
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    for i in range(len(pos)):
        want = set(np.flatnonzero(active & (d[i] < 0.26) & (np.arange(len(pos)) != i))) if active[i] else set()
        assert set(nbr[start[i]:start[i + 1]].tolist()) == want


def _brute_lists(pos, active, r):
    """Each active particle's neighbours within r (r^2 against the same differences the search takes)."""
    d2 = ((pos[None, :, :] - pos[:, None, :]) ** 2).sum(axis=2)
    ids = np.arange(len(pos))
    return [set(np.flatnonzero(active & (d2[i] < r * r) & (ids != i))) if active[i] else set()
            for i in range(len(pos))]


def test_neighbour_search_3d_cut_runs_keep_every_pair_on_cell_boundaries():
    """The search reads only the runs of cells the sphere reaches, cut along x (neighbours.fill_strided). On a
    lattice whose points lie on the cells' faces (cell = radius / 2 = the spacing), with pairs at exactly the
    radius (along the axes, where the sum of squares is exact), and with one ``work`` dict reused by a larger, a
    smaller and a larger set, the lists are the brute force's, in the cell-sorted order of the full stencil
    (rows ascending in z, then y, then x)."""
    work = {}
    for n, s, r, jitter in ((8, 0.05, 0.1, 0.0), (5, 0.05, 0.1, 0.0), (9, 0.1, 0.26, 0.3), (8, 0.05, 0.16, 0.0)):
        pos = _cube(n, s, jitter=jitter)
        active = np.ones(len(pos), bool)
        active[::13] = False
        start, nbr, most = kn.build_sized(pos, active, r, None, 8, work)
        want = _brute_lists(pos, active, r)
        assert most == max(len(w) for w in want)
        for i in range(len(pos)):
            row = nbr[start[i]:start[i + 1]].tolist()
            assert set(row) == want[i] and len(row) == len(want[i])
            if s == r / 2:  # one point a cell: the cell-sorted order is (z, y, x) of its lattice indices
                a = np.array(row)
                ix, iy, iz = a // (n * n), (a // n) % n, a % n
                assert row == a[np.lexsort((ix, iy, iz))].tolist()


def test_neighbour_search_2d_cut_runs_keep_every_pair_on_cell_boundaries():
    """The same search in 2-D (one layer of cells across): the runs cut along x to the circle drop no pair, on a
    square lattice on the cells' faces with pairs at exactly the radius, and the lists are in the cell-sorted
    order of the full stencil (rows ascending in y, then x)."""
    work = {}
    for n, s, r, jitter in ((12, 0.05, 0.1, 0.0), (7, 0.05, 0.1, 0.0), (15, 0.1, 0.26, 0.3), (12, 0.05, 0.16, 0.0)):
        g = (np.arange(n) + 0.5) * s
        X, Y = np.meshgrid(g, g, indexing="ij")
        pos = np.column_stack([X.ravel(), Y.ravel()])
        if jitter:
            pos += np.random.default_rng(1).uniform(-jitter, jitter, pos.shape) * s
        pos = np.ascontiguousarray(pos)
        active = np.ones(len(pos), bool)
        active[::13] = False
        start, nbr, most = kn.build_sized(pos, active, r, None, 8, work)
        want = _brute_lists(pos, active, r)
        assert most == max(len(w) for w in want)
        for i in range(len(pos)):
            row = nbr[start[i]:start[i + 1]].tolist()
            assert set(row) == want[i] and len(row) == len(want[i])
            if s == r / 2:
                a = np.array(row)
                ix, iy = a // n, a % n
                assert row == a[np.lexsort((ix, iy))].tolist()


def _centre(n):
    """Index of the particle nearest the middle of an n^3 cube (its neighbourhood is a full lattice one)."""
    return (n // 2) * n * n + (n // 2) * n + n // 2


def test_gradient_of_a_linear_field_is_exact_on_the_3d_lattice():
    """Seed eq. 3 with d = 3 on the lattice: (3 / n0) sum (p_j - p^_i) r_ij w / r^2 = grad p for p linear."""
    n, re = 9, 2.1
    pos = _cube(n)
    kind = np.zeros(len(pos), np.int8)
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re)
    a = np.array([3.0, -2.0, 0.5])
    p = pos @ a + 10.0
    n0 = km.lattice_constants(re, re, re, 3)[0]
    du = np.zeros_like(pos)
    km.pressure_gradient_standard(pos, kind, p, start, nbr, re, 3 / n0, 1.0, np.ones(len(pos)), du)
    assert np.allclose(-du[_centre(n)], a, rtol=0, atol=1e-12)


def _lattice9(n, re):
    """The n^3 cube of spacing 1, all fluid, its neighbour lists within re and the lattice's n0 and lambda."""
    pos = _cube(n)
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re)
    _, n0, lam, _, _ = km.lattice_constants(re, re, re, 3)
    return pos, np.zeros(len(pos), np.int8), start, nbr, n0, lam


def test_laplacian_of_a_quadratic_is_exact_on_the_3d_lattice():
    """2 d / (lambda n0) sum (phi_j - phi_i) w = lap phi = 6 for phi = x^2 + y^2 + z^2, in the viscosity and in
    the PPE's rows."""
    n, re = 9, 2.1
    pos, kind, start, nbr, n0, lam = _lattice9(n, re)
    N = len(pos)
    phi = (pos ** 2).sum(axis=1)
    c = _centre(n)
    # viscosity: u* = u + dt coef sum (u_j - u_i) w, coef = 2 d nu / (lambda n0); nu = 1, dt = 1, no gravity
    vel = np.zeros_like(pos)
    vel[:, 0] = phi
    out = np.zeros_like(pos)
    km.viscosity_gravity(pos, vel, kind, start, nbr, re, 6 / (lam * n0), np.zeros(3), 1.0, out)
    assert out[c, 0] - phi[c] == pytest.approx(6.0, abs=1e-10)
    # PPE row (rho = 1): sum c_ij (phi_i - phi_j) = -lap phi
    unk = np.ones(N, np.bool_)
    row_of = np.arange(N, dtype=np.int64)
    buf_i = np.zeros(len(nbr) + N, np.int32)
    buf_d = np.zeros(len(nbr) + N)
    counts = np.zeros(N, np.int32)
    km.ppe_rows(pos, kind, row_of, unk, start, nbr, re, 6 / (lam * n0), 0.0, 0.0, 1.0, buf_i, buf_d, counts)
    p0 = start[c] + c
    cols = buf_i[p0:p0 + counts[c]]
    vals = buf_d[p0:p0 + counts[c]]
    assert cols[0] == c
    assert float(vals @ phi[cols]) == pytest.approx(-6.0, abs=1e-10)


def test_eddy_viscosity_among_the_water_is_a_laplacian_that_conserves_momentum():
    """The side walls' eddy viscosity (eddy_viscosity_fluid3d, scene.friction.side_walls): on the lattice it adds
    dt nu_t lap u exactly (lap of x^2 + y^2 + z^2 = 6); between fluid particles its pair terms cancel, so the
    water's total momentum is unchanged to round-off while its kinetic energy falls (it only dissipates); and
    the walls neither enter the sum nor change (they are no no-slip wall: the walls' shear is Manning's)."""
    n, re = 9, 2.1
    pos, kind, start, nbr, n0, lam = _lattice9(n, re)
    N = len(pos)
    c = _centre(n)
    vel = np.zeros_like(pos)
    vel[:, 0] = (pos ** 2).sum(axis=1)
    out = vel.copy()
    km.eddy_viscosity_fluid(pos, vel, kind, start, nbr, re, 6 / (lam * n0), 1.0, out)
    assert out[c, 0] - vel[c, 0] == pytest.approx(6.0, abs=1e-10)
    rng = np.random.default_rng(5)
    vel = rng.normal(size=(N, 3))
    kind[pos[:, 0] < 1.0] = K.WALL  # the lowest x layer: walls
    fl = kind == K.FLUID
    out = vel.copy()
    dt = 0.1 * lam / (6 * 1.0)  # well inside the diffusion limit
    km.eddy_viscosity_fluid(pos, vel, kind, start, nbr, re, 6 / (lam * n0), dt, out)
    np.testing.assert_allclose(out[fl].sum(axis=0), vel[fl].sum(axis=0), atol=1e-11)
    assert (out[fl] ** 2).sum() < (vel[fl] ** 2).sum()
    np.testing.assert_array_equal(out[~fl], vel[~fl])
    only = vel.copy()  # the walls do not enter: moving them changes nothing
    only[~fl] = 0.0
    out2 = only.copy()
    km.eddy_viscosity_fluid(pos, only, kind, start, nbr, re, 6 / (lam * n0), dt, out2)
    np.testing.assert_allclose(out2[fl], out[fl], atol=1e-13)


def test_number_density_of_the_lattice_is_n0():
    n, re = 7, 2.1
    pos = _cube(n, 0.02)
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re * 0.02)
    nd = np.zeros(len(pos))
    cnt = np.zeros(len(pos), np.int64)
    km.number_density(pos, start, nbr, re * 0.02, np.ones(len(pos), bool), nd, cnt)
    n0, _, _, _, c0 = km.lattice_constants(re, re, re, 3)
    assert nd[_centre(n)] == pytest.approx(n0, rel=1e-12)
    assert cnt[_centre(n)] == c0


def test_particle_state_dimension():
    s = ParticleState(np.zeros((4, 3)), np.zeros((4, 3)), np.zeros(4), np.full(4, -1))
    assert s.dim == 3 and s.n == 4 and s.vector().shape == (4, 3)
    assert ParticleState(np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2), np.zeros(2)).dim == 2
    with pytest.raises(ValueError):
        ParticleState(np.zeros((2, 4)), np.zeros((2, 4)), np.zeros(2), np.zeros(2))


BASE3D = """
[scene]
type = "tank"
dimension = 3
[scene.tank]
width = 0.2
height = 0.3
fluid_width = 0.2
fluid_height = 0.1
[scene.tank3d]
span = 0.2
[particles]
l0 = 0.02
[kernel]
re_n = 2.1
re_grad = 2.1
re_lap = 2.1
"""


@pytest.mark.parametrize("override, key", [
    ("physics.gravity=[0.0, -9.81]", "physics.gravity"),
])
def test_options_3d_does_not_support_are_refused_naming_the_key(override, key):
    with pytest.raises(ConfigError) as e:
        config.loads(BASE3D, [override])
    assert e.value.key == key
    assert "scene.dimension = 3" in str(e.value)


@pytest.mark.parametrize("override", ["shifting.scheme=lind", "shifting.scheme=ops", "pressure.gradient=corrected",
                                      "free_surface.pressure=extrapolated", "stabilization.ds=true",
                                      "pressure.source=hs_ecs", "pressure.laplacian=hl",
                                      "free_surface.criterion=centroid"])
def test_every_pressure_scheme_and_stabilizer_is_accepted_in_3d(override):
    """The one model's kernels serve both dimensions (issue 37): `check` accepts each in a 3-D tank."""
    extra = ["pressure.sound_speed_factor=0"] if "hs" in override else []
    cfg = config.loads(BASE3D, [override, *extra])
    sec, rest = override.split(".", 1)
    name, value = rest.split("=")
    assert str(getattr(getattr(cfg, sec), name)).lower() == value.strip("'\"")


@pytest.mark.parametrize("override, key", [
    ("scene.inflow.lateral_profile='side_walls'", "scene.inflow.lateral_profile"),
    ("scene.friction.side_walls=true", "scene.friction.side_walls"),
])
def test_channel_options_in_a_3d_tank_are_refused_naming_the_key(override, key):
    with pytest.raises(ConfigError) as e:
        config.loads(BASE3D, [override])
    assert e.value.key == key and "scene.type = 'tank'" in str(e.value)


def test_3d_keys_in_a_2d_scene_are_refused():
    text = BASE3D.replace("dimension = 3", "dimension = 2") + '[[scene.boxes]]\nx = [0.0, 0.1]\ny = [0.0, 0.1]\n' \
        'z = [0.0, 0.1]\n'
    with pytest.raises(ConfigError) as e:
        config.loads(text)
    assert e.value.key == "scene.boxes"


def test_probe_outside_the_tank_is_refused():
    text = BASE3D + '[[output.probes]]\nname = "p"\ntype = "pressure"\nx = 0.1\ny = 0.1\nz = 1e300\n'
    with pytest.raises(ConfigError) as e:
        config.loads(text)
    assert e.value.key == "output.probes[1].z" and "inside the tank" in str(e.value)


def test_box_outside_the_tank_is_refused():
    text = BASE3D + '[[scene.boxes]]\nx = [0.05, 0.1]\ny = [0.0, 0.1]\nz = [0.1, 0.3]\n'
    with pytest.raises(ConfigError) as e:
        config.loads(text)
    assert e.value.key == "scene.boxes[1].z"


def test_spheric_scene_geometry():
    """The SPHERIC test 2 scene at l0 = 0.04 m: the water column's lattice (31 x 14 x 25 points from x = 1.992 m
    to the far wall), no fluid inside the box, every fluid particle inside the tank, and walls to the full radius."""
    from mpsflood.scene import build

    cfg = config.load(CONFIGS / "spheric_test2.toml")
    sc = build(cfg)
    f = sc.pos[sc.kind == K.FLUID]
    assert len(f) == 31 * 14 * 25
    # lattice points of the cells the column overlaps, each inside the tank (3.22 m = 80.5 l0: the last cell's
    # centre lies on the far wall's face and is a wall particle)
    assert 1.992 - 0.02 <= f[:, 0].min() < 1.992 and f[:, 0].max() < 3.22 - 0.02 + 1e-9
    box = (f[:, 0] > 0.6635) & (f[:, 0] < 0.8245) & (f[:, 2] > 0.2985) & (f[:, 2] < 0.7015) & (f[:, 1] < 0.161)
    assert not box.any()
    # a fluid particle at the floor sees the lattice's n0 (floor walls and dummies fill its sphere)
    start, nbr = kn.build(sc.pos, np.ones(len(sc.pos), bool), 2.1 * 0.04)
    nd = np.zeros(len(sc.pos))
    cnt = np.zeros(len(sc.pos), np.int64)
    km.number_density(sc.pos, start, nbr, 2.1 * 0.04, np.ones(len(sc.pos), bool), nd, cnt)
    fl = np.flatnonzero(sc.kind == K.FLUID)
    low = fl[(sc.pos[fl, 1] < 0.03) & (np.abs(sc.pos[fl, 2] - 0.5) < 0.1) & (np.abs(sc.pos[fl, 0] - 2.6) < 0.1)]
    n0 = km.lattice_constants(2.1, 2.1, 2.1, 3)[0]
    assert low.size and np.allclose(nd[low], n0, rtol=1e-12)


def test_fraction_gauge_reads_still_water_at_its_height_and_ignores_spray():
    """The 'fraction' gauge (where the water fraction along the line falls below one half) on the lattice of the
    still 3-D tank, 10 layers of l0 = 0.02 m: 0.2 m within 0.05 l0 wherever the line stands relative to the
    lattice columns. A drop of 8 particles 3 l0 above the surface leaves it unchanged (within 0.05 l0), while the
    'top' gauge (the highest particle's centre + l0 / 2) jumps to the drop."""
    from mpsflood.scene import build

    cfg = config.load(CONFIGS / "hydrostatic_3d.toml")
    sc = build(cfg)
    l0, H = cfg.particles.l0, cfg.scene.tank.fluid_height
    out = np.zeros(1)
    lines = [(0.2, 0.2), (0.21, 0.19), (0.2 + 0.37 * l0, 0.2 + 0.11 * l0), (0.13, 0.27)]
    for x, z in lines:
        kp.gauge_fraction(sc.pos, sc.kind, np.array([[x, z]]), 2 * l0, 0.0, l0, 0.5, out)
        assert abs(out[0] - H) < 0.05 * l0, (x, z, out[0])
    ix, iz = np.meshgrid([0.19, 0.21], [0.19, 0.21], indexing="ij")
    drop = np.column_stack([np.tile(ix.ravel(), 2), np.repeat([H + 3 * l0, H + 4 * l0], 4), np.tile(iz.ravel(), 2)])
    pos = np.vstack([sc.pos, drop])
    kind = np.concatenate([sc.kind, np.full(len(drop), K.FLUID, np.int8)])
    kp.gauge_fraction(pos, kind, np.array([[0.2, 0.2]]), 2 * l0, 0.0, l0, 0.5, out)
    assert abs(out[0] - H) < 0.05 * l0, out[0]
    kp.gauge_height(pos, kind, np.array([[0.2, 0.2]]), 1.5 * l0, 0.0, l0, 1, 2 * l0, out)
    assert abs(out[0] - (H + 4.5 * l0)) < 1e-9, out[0]  # the drop's top particle + l0 / 2


def test_surface_flags_are_dimension_free():
    """The 2-D kernel for the surface flags reads no coordinates: the 3-D model uses it as is."""
    kind = np.zeros(3, np.int8)
    nd = np.array([10.0, 14.0, 14.4])
    out = np.zeros(3, np.bool_)
    km.surface_flags(kind, nd, np.zeros(3, np.int64), 14.4186, 0.97, 32, 0.85, 0, np.zeros(3), 0.0, out)
    assert out.tolist() == [True, False, False]


def test_3d_run_file_has_z_w_and_probe_series(tmp_path):
    """A short 3-D run through `mpsflood run`'s path: the file holds x, y, z, u, v, w per particle, one probe
    sample per step plus the initial one, and `mpsflood info` reads it. The gauge starts at the column's height
    (the top particle's centre + l0 / 2 = 0.1 m) and the bottom probe at 0 (no solve yet)."""
    from mpsflood.output.info import summary
    from mpsflood.output.probes import read_probes
    from mpsflood.output.reader import Run
    from mpsflood.runner import run_to_file

    text = BASE3D + """
[time]
end = 0.01
output_interval = 0.005
[[output.probes]]
name = "bottom"
type = "pressure"
x = 0.1
y = 0.01
z = 0.1
[[output.probes]]
name = "level"
type = "gauge"
x = 0.1
z = 0.1
"""
    cfg = config.loads(text)
    res = run_to_file(cfg, tmp_path / "r.nc")
    assert res.status == "completed"
    import netCDF4

    with netCDF4.Dataset(tmp_path / "r.nc") as ds:
        for name in ("x", "y", "z", "u", "v", "w", "p", "kind"):
            assert ds[name].shape == (3, len(ds.dimensions["particle"]))
        steps = int(ds["steps"][-1])
        assert ds.dimension == 3
    pr = read_probes(tmp_path / "r.nc")
    assert len(pr["time"]) == steps + 1
    assert pr["level"][0] == pytest.approx(0.1, abs=1e-12)
    assert pr["bottom"][0] == 0.0
    with Run(tmp_path / "r.nc") as run:
        text = summary(run)
    assert "fluid 500" in text and "probes      2 (bottom, level)" in text


@pytest.mark.long
def test_still_tank_3d_keeps_hydrostatic_pressure():
    """configs/hydrostatic_3d.toml (water 0.4 x 0.4 m, 0.2 m deep: 20 x 20 x 10 particles; the mixed source with
    the weakly compressible PPE) over 2 s, the issue's targets: the 1-2 s mean pressure of the bottom wall row's
    middle within 1 % of rho g H (measured -0.19 %), its RMS deviation within 2 % (0.58 %), and the surface within
    0.5 l0 of H - l0/2 after 1 s (0.29 l0), every particle kept in the tank (the run's own wall detector would
    raise).

    The surface is the mean height of the top layer's worth of particles (the highest 400, one per lattice
    column): the median over lattice columns of the top particle (diagnostics.column_top, the 2-D measure) drops
    as particles drift across the column bins, which in 3-D leaves bins without their top particle (measured
    0.47 l0 by it; asserted within 0.75 l0).

    Reference: p = rho g (y_top - y), y_top the centre of the top particle layer (mps_methods.md 6); at the wall
    row (y = -l0/2) under water of height H that is rho g H."""
    from .helpers import still_tank3d_run

    sim, p, layer, median = still_tank3d_run("time.end=2.0")
    cfg = sim.cfg
    H, l0 = cfg.scene.tank.fluid_height, cfg.particles.l0
    p_ref = cfg.physics.rho * cfg.physics.g * H
    assert abs(p.mean() / p_ref - 1) < 0.01
    assert np.sqrt(np.mean((p / p_ref - 1) ** 2)) < 0.02
    assert np.abs(layer - (H - 0.5 * l0)).max() < 0.5 * l0
    assert np.abs(median - (H - 0.5 * l0)).max() < 0.75 * l0
    assert np.count_nonzero(sim.model.kind == K.FLUID) == 4000


def test_3d_export_writes_the_across_coordinate(tmp_path):
    """`mpsflood export` of a 3-D run: the VTK points carry z (ParaView shows the 3-D run)."""
    pytest.importorskip("vtkmodules")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    from mpsflood.output.reader import Run
    from mpsflood.output.vtk import export
    from mpsflood.runner import run_to_file

    cfg = config.loads(BASE3D + "[time]\nend = 0.002\noutput_interval = 0.002\n")
    run_to_file(cfg, tmp_path / "r.nc")
    with Run(tmp_path / "r.nc") as run:
        files = export(run, tmp_path / "vtk", [0], "vtk")
        rec = run.record(0)
    rd = vtkXMLPolyDataReader()
    rd.SetFileName(str(files[0]))
    rd.Update()
    pts = vtk_to_numpy(rd.GetOutput().GetPoints().GetData())
    assert np.allclose(pts[:, 2], rec["z"], atol=1e-6)
    assert pts[:, 2].min() < 0 < 0.2 < pts[:, 2].max()  # walls on both sides across


def test_solids_and_a_supply_are_accepted_in_3d():
    """Keys once 2-D only (issue 37): a drawn solid (extruded across) and a drift supply (with its 3-D draws) load
    in a 3-D tank (a trap rule: tests/test_3d_timbers.py); the supply's z is refused in 2-D, naming the key."""
    solid = ("scene.solids=[{name = 'block', polygon = [[0.1, 0.05], [0.2, 0.05], [0.2, 0.1], [0.1, 0.1]], "
             "z = [0.05, 0.15]}]")
    cfg = config.loads(BASE3D, [solid])
    assert cfg.scene.solids[0].z == [0.05, 0.15]
    cfg = config.loads(BASE3D, ["scene.timber_supply.times=[0.1]", "scene.timber_supply.length=[0.1, 0.1]",
                                "scene.timber_supply.thickness=[0.06, 0.06]", "scene.timber_supply.yaw=[0.2, 0.3]"])
    assert cfg.scene.timber_supply.yaw == [0.2, 0.3]
    with pytest.raises(ConfigError) as e:
        config.load(CONFIGS / "hydrostatic.toml", ["scene.timber_supply.times=[0.5]",
                                                   "scene.timber_supply.z=[0.1, 0.2]"])
    assert e.value.key == "scene.timber_supply.z"


def test_3d_csv_export_has_z_and_w_columns_equal_to_the_record(tmp_path):
    """`mpsflood export --format csv` of a 3-D run (issue 38: the docs said its CSV had no z and w): columns x, y, z,
    u, v, w, speed, p, kind, body, the positions and velocities those of the record to the written precision (7
    significant figures), the speed |(u, v, w)|."""
    from mpsflood.output.reader import Run
    from mpsflood.output.vtk import CSV_COLUMNS_3D, export
    from mpsflood.runner import run_to_file

    cfg = config.loads(BASE3D + "[time]\nend = 0.002\noutput_interval = 0.002\n")
    run_to_file(cfg, tmp_path / "r.nc")
    with Run(tmp_path / "r.nc") as run:
        files = export(run, tmp_path / "csv", [1], "csv")
        rec = run.record(1)
    lines = files[0].read_text().splitlines()
    assert lines[1].split(",") == list(CSV_COLUMNS_3D)
    data = np.loadtxt(files[0], delimiter=",", skiprows=2)
    for k, key in enumerate(("x", "y", "z", "u", "v", "w")):
        np.testing.assert_allclose(data[:, k], rec[key], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(data[:, 6], np.sqrt(rec["u"] ** 2 + rec["v"] ** 2 + rec["w"] ** 2), rtol=1e-6,
                               atol=1e-9)
    assert np.abs(rec["w"]).max() > 0 or np.abs(rec["u"]).max() > 0  # a moving record, not the rest state
