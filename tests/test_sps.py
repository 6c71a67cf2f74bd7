"""Sub-particle-scale turbulence (turbulence.model = "smagorinsky", Gotoh, Shibahara & Sakai 2001): the strain
rate and eddy viscosity against analytic flows, the explicit stage's pair viscosity, the option's config, and the
still tank and the dam break with it on. Each asserts a physical or analytic result with a stated tolerance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpsflood import config
from mpsflood import diagnostics as dg
from mpsflood import kinds as K
from mpsflood import validation as V
from mpsflood.config import ConfigError
from mpsflood.kernels import mps as km
from mpsflood.kernels import neighbours as kn

from .helpers import CONFIGS, SMALL_TANK_3D, column_top, lattice, run

CS = 0.15
RE = 3.1


def _eddy_2d(pos, kind, vel, l0, re=RE, cap=1e30):
    start, nbr = kn.build(pos, np.ones(len(pos), bool), re * l0 + 1e-9)
    n0g = km.lattice_constants(re, re, re)[3]
    nu_t = np.full(len(pos), -1.0)
    km.sps_eddy_viscosity(pos, vel, kind, start, nbr, re * l0, 2 / n0g, (CS * l0) ** 2, cap, nu_t)
    return nu_t, start, nbr


def test_shear_flow_strain_rate_and_eddy_viscosity_2d():
    """u = gamma y on the square lattice (21 x 21, l0 = 0.1 m, re 3.1 l0), gamma = 2.5 1/s: on interior particles
    |S| = sqrt(2 S_ij S_ij) = gamma and nu_t = (C_s l0)^2 gamma within 5 % (the MPS gradient is exact for a linear
    field on the lattice: measured to 1e-12, asserted to 1e-9). On the lattice disordered by +-0.1 l0 (three
    draws) the interior mean within 2 % (measured 0.5-0.75 %) and every interior particle within 15 % (measured
    worst 7-10.5 %: the MPS gradient is first order off the lattice). Off the fluid (a wall particle) nu_t = 0."""
    gamma = 2.5
    pos, kind, interior, l0 = lattice(21, 0.1)
    vel = np.zeros_like(pos)
    vel[:, 0] = gamma * pos[:, 1]
    want = (CS * l0) ** 2 * gamma
    nu_t, _, _ = _eddy_2d(pos, kind, vel, l0)
    s = nu_t / (CS * l0) ** 2
    assert np.allclose(s[interior], gamma, rtol=1e-9, atol=0)
    assert np.allclose(nu_t[interior], want, rtol=1e-9, atol=0)
    for seed in (1, 2, 3):
        jit = pos + np.random.default_rng(seed).uniform(-0.1, 0.1, pos.shape) * l0
        vj = np.zeros_like(jit)
        vj[:, 0] = gamma * jit[:, 1]
        nu_j, _, _ = _eddy_2d(jit, kind, vj, l0)
        err = nu_j[interior] / want - 1
        assert abs(err.mean()) < 0.02 and np.abs(err).max() < 0.15
    kw = kind.copy()
    kw[0] = K.WALL
    nu_w, _, _ = _eddy_2d(pos, kw, vel, l0)
    assert nu_w[0] == 0.0


def test_rigid_motion_gives_no_eddy_viscosity_2d():
    """A rigid translation (and still water) gives nu_t = 0 exactly on every particle, lattice or disordered (the
    velocity differences are 0); a rigid rotation u = omega x r has no strain: nu_t < 1e-9 of the shear value
    of gamma = omega on the interior."""
    pos, kind, interior, l0 = lattice(21, 0.1)
    pos = pos + np.random.default_rng(2).uniform(-0.1, 0.1, pos.shape) * l0
    for v in ((0.0, 0.0), (1.3, -0.4)):
        vel = np.tile(np.array(v), (len(pos), 1))
        nu_t, _, _ = _eddy_2d(pos, kind, vel, l0)
        assert np.all(nu_t == 0.0)
    omega = 3.0
    pos, kind, interior, l0 = lattice(21, 0.1)
    c = pos.mean(axis=0)
    vel = np.column_stack([-omega * (pos[:, 1] - c[1]), omega * (pos[:, 0] - c[0])])
    nu_t, _, _ = _eddy_2d(pos, kind, vel, l0)
    assert nu_t[interior].max() < 1e-9 * (CS * l0) ** 2 * omega


def test_sps_explicit_stage_is_the_laplacian_with_the_pair_viscosity_2d():
    """The explicit stage u* = u + dt ((2d / (lambda n0)) sum nu_ij (u_j - u_i) w + g): with nu_t = 0 it is the
    laminar kernel (to 1e-15 relative); with a uniform nu_t = c on u = y^2 it gives dt (nu + c) lap u =
    2 dt (nu + c) (the Laplacian of a quadratic is exact on the lattice: 1e-10); a linear shear with its own
    (uniform) nu_t gets no viscous force (u* - u = dt g to 1e-12, on the particles whose neighbours all have full
    stencils)."""
    pos, kind, interior, l0 = lattice(21, 0.1)
    n = len(pos)
    start, nbr = kn.build(pos, np.ones(n, bool), RE * l0 + 1e-9)
    _, n0l, lam, _, _ = km.lattice_constants(RE, RE, RE)
    lam *= l0 * l0
    a = 4 / (lam * n0l)
    nu, dt, g = 1e-3, 1e-3, (0.3, -9.81)
    vel = np.zeros_like(pos)
    vel[:, 0] = pos[:, 1] ** 2
    vel[:, 1] = 0.5 * pos[:, 0]
    lam_out, sps_out = np.zeros_like(pos), np.zeros_like(pos)
    km.viscosity_gravity(pos, vel, kind, start, nbr, RE * l0, a * nu, np.asarray(g), dt, lam_out)
    km.viscosity_gravity_sps(pos, vel, kind, np.zeros(n), start, nbr, RE * l0, a, nu, np.asarray(g), dt, sps_out)
    assert np.allclose(sps_out, lam_out, rtol=1e-15, atol=0)
    c = 0.02
    km.viscosity_gravity_sps(pos, vel, kind, np.full(n, c), start, nbr, RE * l0, a, nu, np.zeros(2), dt, sps_out)
    got = (sps_out[interior, 0] - vel[interior, 0]) / dt
    assert np.allclose(got, 2 * (nu + c), rtol=1e-10)
    gamma = 2.5
    vel = np.zeros_like(pos)
    vel[:, 0] = gamma * pos[:, 1]
    nu_t, _, _ = _eddy_2d(pos, kind, vel, l0)
    km.viscosity_gravity_sps(pos, vel, kind, nu_t, start, nbr, RE * l0, a, nu, np.asarray(g), dt, sps_out)
    deep = np.max(np.abs(pos - pos.mean(axis=0)), axis=1) < 3.5 * l0  # its neighbours' nu_t from full stencils
    assert np.count_nonzero(deep) == 49
    assert np.allclose((sps_out - vel)[deep], np.array(g) * dt, rtol=0, atol=1e-12)


def test_eddy_viscosity_is_capped_at_the_explicit_limit():
    """nu_t never exceeds the cap passed (the explicit diffusion limit 0.2 l0^2 / dt - nu of Smagorinsky.cap)."""
    pos, kind, interior, l0 = lattice(21, 0.1)
    vel = np.zeros_like(pos)
    vel[:, 0] = 1e6 * pos[:, 1]
    cap = 1e-3
    nu_t, _, _ = _eddy_2d(pos, kind, vel, l0, cap=cap)
    assert nu_t.max() == cap


def _cube(n, l0):
    g = (np.arange(n) + 0.5) * l0
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    return np.ascontiguousarray(np.column_stack([X.ravel(), Y.ravel(), Z.ravel()]))


def test_shear_flow_strain_rate_and_eddy_viscosity_3d():
    """u = gamma y (and, rotated, w = gamma x) on the cubic lattice (11^3, l0 = 0.02 m, re 2.1 l0): particles more
    than re from the faces get |S| = gamma and nu_t = (C_s l0)^2 gamma within 5 % (exact on the lattice: asserted to
    1e-9); a rigid translation gives nu_t = 0 exactly; the 3-D explicit stage with a uniform nu_t = c on u = y^2
    gives 2 dt (nu + c) (1e-10)."""
    n, l0, re, gamma = 11, 0.02, 2.1, 4.0
    pos = _cube(n, l0)
    N = len(pos)
    kind = np.zeros(N, np.int8)
    start, nbr = kn.build(pos, np.ones(N, bool), re * l0 + 1e-9)
    n0n, n0l, lam, n0g, _ = km.lattice_constants(re, re, re, 3)
    inner = np.all((pos > 3 * l0) & (pos < (n - 3) * l0), axis=1)
    assert np.count_nonzero(inner) == 125
    want = (CS * l0) ** 2 * gamma
    nu_t = np.full(N, -1.0)
    for comp, axis in ((0, 1), (2, 0)):
        vel = np.zeros_like(pos)
        vel[:, comp] = gamma * pos[:, axis]
        km.sps_eddy_viscosity(pos, vel, kind, start, nbr, re * l0, 3 / n0g, (CS * l0) ** 2, 1e30, nu_t)
        assert np.allclose(nu_t[inner], want, rtol=1e-9, atol=0)
    vel = np.tile(np.array([0.7, -0.2, 1.1]), (N, 1))
    km.sps_eddy_viscosity(pos, vel, kind, start, nbr, re * l0, 3 / n0g, (CS * l0) ** 2, 1e30, nu_t)
    assert np.all(nu_t == 0.0)
    nu, dt, c = 1e-6, 1e-3, 0.01
    vel = np.zeros_like(pos)
    vel[:, 0] = pos[:, 1] ** 2
    out = np.zeros_like(pos)
    km.viscosity_gravity_sps(pos, vel, kind, np.full(N, c), start, nbr, re * l0, 6 / (lam * l0 * l0 * n0l), nu,
                             np.zeros(3), dt, out)
    assert np.allclose((out[inner, 0] - vel[inner, 0]) / dt, 2 * (nu + c), rtol=1e-10)


@pytest.mark.parametrize("override,key", [("turbulence.model=k_epsilon", "turbulence.model"),
                                          ("turbulence.cs=0.8", "turbulence.cs"),
                                          ("turbulence.cs=0", "turbulence.cs")])
def test_bad_turbulence_settings_are_refused_naming_the_key(override, key):
    with pytest.raises(ConfigError) as info:
        config.load(CONFIGS / "hydrostatic.toml", [override])
    assert info.value.key == key and "allowed" in str(info.value)


def test_default_is_off():
    cfg = config.load(CONFIGS / "hydrostatic.toml")
    assert cfg.turbulence.model == "none"


def test_hydrostatic_tank_unchanged_with_sps():
    """The still tank of tests/test_physics.py with SPS on (C_s 0.15): the 1-2 s mean bottom pressure within 5 % of
    rho g H and the surface within 0.5 l0 of its start, as without it; the eddy viscosity the tank's slow
    particle-scale motion raises stays below 1 % of the explicit limit 0.2 l0^2 / dt_max = 0.08 m^2/s (measured max
    2.2e-4 m^2/s, 0.3 %), so the cap never acts."""
    recs = []
    top_nu = [0.0]

    def rec(sim):
        m = sim.model
        top_nu[0] = max(top_nu[0], m.sps.max_nu_t)
        if m.t >= 1.0 - 1e-9:
            l0 = m.l0
            W = sim.cfg.scene.tank.width
            bot = (m.kind == K.WALL) & (np.abs(m.pos[:, 1] + 0.5 * l0) < 1e-9) & (m.pos[:, 0] > 0.25 * W) & (
                m.pos[:, 0] < 0.75 * W)
            recs.append((m.p[bot].mean(), column_top(m.pos, m.kind, l0)))

    sim, _ = run("hydrostatic.toml", "time.end=2.0", "time.output_interval=0.01", "turbulence.model=smagorinsky",
                 on_record=rec)
    cfg = sim.cfg
    H, l0 = cfg.scene.tank.fluid_height, cfg.particles.l0
    p, top = np.array(recs).T
    assert abs(p.mean() / (cfg.physics.rho * cfg.physics.g * H) - 1) < 0.05
    assert np.abs(top - (H - 0.5 * l0)).max() < 0.5 * l0
    assert sim.model.sps.capped == 0
    assert top_nu[0] < 0.01 * 0.2 * l0 ** 2 / cfg.time.dt_max


def test_dambreak_with_sps_still_matches_mps_and_the_experiment():
    """configs/dambreak.toml to 0.27 s with SPS on: the front within the tolerances of tests/test_physics.py,
    mean relative error below 3 % against Koshizuka & Oka's (1996) MPS curve and 3-20 % ahead of Koshizuka et
    al.'s (1995) experiment up to T = 3."""
    ts, xs = [], []

    def rec(sim):
        m = sim.model
        ts.append(m.t)
        xs.append(dg.surge_front(m.pos, m.kind, m.l0))

    sim, _ = run("dambreak.toml", "time.end=0.27", "turbulence.model=smagorinsky", on_record=rec)
    t, x = np.array(ts), np.array(xs)
    L = sim.cfg.scene.tank.fluid_width
    assert V.front_error(t, x, L, 9.81, V.load_front("koshizuka_oka_1996_mps_front")) < 0.03
    Tr, Zr = V.load_front("koshizuka_1995_dambreak_front")
    assert 0.03 < V.front_error(t, x, L, 9.81, (Tr, Zr)) < 0.20
    T = t * math.sqrt(2 * 9.81 / L)
    sel = (Tr > 1.0) & (Tr <= 3.0)
    assert np.all(np.interp(Tr[sel], T, x / L) > Zr[sel])


def test_resume_with_sps_matches_an_uninterrupted_run(tmp_path):
    """SPS on in the dam break, a checkpoint every 2 records: resumed from the 0.02 s checkpoint of a run stopped at
    0.03 s, the run to 0.05 s ends bit for bit where the uninterrupted one does (nu_t depends on the step's own
    velocities only, and its cap on dt, so nothing of the step before is needed)."""
    import netCDF4

    from mpsflood.runner import run_to_file

    over = ["turbulence.model=smagorinsky", "time.output_interval=0.01", "output.checkpoint_every=2"]
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    run_to_file(config.load(CONFIGS / "dambreak.toml", [*over, "time.end=0.05"]), full)
    run_to_file(config.load(CONFIGS / "dambreak.toml", [*over, "time.end=0.03"]), part)
    run_to_file(config.load(CONFIGS / "dambreak.toml", [*over, "time.end=0.05"]), part, resume=True)
    with netCDF4.Dataset(full) as a, netCDF4.Dataset(part) as b:
        assert len(a["time"]) == len(b["time"]) == 6
        for name in ("x", "y", "u", "v", "p"):
            np.testing.assert_array_equal(a[name][:], b[name][:])


def test_still_tank_3d_keeps_hydrostatic_pressure_with_sps():
    """configs/hydrostatic_3d.toml cut to 10 x 10 x 10 particles, incompressible (helpers.SMALL_TANK_3D), with SPS
    on (C_s 0.15) over 2 s: the 1-2 s mean pressure of the bottom wall row's middle within 1 % of rho g H (0.2 %
    without SPS), every particle kept, and the cap never acting."""
    recs = []

    def rec(sim):
        m = sim.model
        if m.t < 1.0 - 1e-9:
            return
        W, l0 = sim.cfg.scene.tank.width, m.l0
        x, y, z = m.pos.T
        mid = (x > 0.25 * W) & (x < 0.75 * W) & (z > 0.25 * W) & (z < 0.75 * W)
        recs.append(m.p[(m.kind == K.WALL) & (np.abs(y + 0.5 * l0) < 1e-9) & mid].mean())

    sim, _ = run("hydrostatic_3d.toml", *SMALL_TANK_3D, "time.end=2.0", "time.output_interval=0.02",
                 "turbulence.model=smagorinsky", on_record=rec)
    cfg = sim.cfg
    p_ref = cfg.physics.rho * cfg.physics.g * cfg.scene.tank.fluid_height
    assert abs(np.mean(recs) / p_ref - 1) < 0.01
    assert np.count_nonzero(sim.model.kind == K.FLUID) == 1000
    assert sim.model.sps.capped == 0
