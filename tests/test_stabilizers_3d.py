"""The stabilizers and the extrapolated surface pressure in 3-D (issue 37: one kernel for any dimension): the
corrected gradient, particle shifting with its Taylor velocity step, dynamic stabilization and the surface's
Dirichlet value, each against an analytic value on a 3-D particle set (to round-off), and on the 3-D still tank
(long: the hydrostatic pressure and the surface held with each)."""

from __future__ import annotations

import numpy as np
import pytest

from mpsflood import kinds as K
from mpsflood.kernels import neighbours as kn
from mpsflood.kernels import stabilize as ks
from mpsflood.kernels import surface as kf


def _cube(n, l0=0.02, jitter=0.0, seed=0):
    g = (np.arange(n) + 0.5) * l0
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    if jitter:
        pos += np.random.default_rng(seed).uniform(-jitter, jitter, pos.shape) * l0
    return np.ascontiguousarray(pos)


def _interior(pos, n, l0, re):
    """The particles at least re from every face of the cube of n l0."""
    lo, hi = re, n * l0 - re
    return np.all((pos > lo) & (pos < hi), axis=1)


def test_corrected_gradient_is_exact_for_a_linear_pressure_on_a_jittered_3d_cloud():
    """Khayyer & Gotoh (2011)'s C_i = M_i^-1 in 3-D (the adjugate of the symmetric 3 x 3 M): with q_i = p_i the
    operator (1/n0) C_i sum_j (p_j - p_i) r_ij w / r^2 is exact for p = a . x + b on any arrangement, so
    du = -(dt / rho) a at every interior particle of a cloud jittered by 0.3 l0, to 1e-9 relative."""
    n, l0, re = 9, 0.02, 2.1 * 0.02
    pos = _cube(n, l0, jitter=0.3, seed=3)
    N = len(pos)
    grad = np.array([1200.0, -9810.0, 450.0])
    p = pos @ grad + 500.0
    kind = np.zeros(N, np.int8)
    start, nbr = kn.build(pos, np.ones(N, bool), re)
    du = np.zeros((N, 3))
    dt, rho = 1e-3, 1000.0
    ks.pressure_gradient_corrected(pos, kind, p, start, nbr, re, 14.4186, 3, dt, np.full(N, 1 / rho), 0.1, False,
                                   np.zeros(N, bool), re, np.ones(N, bool), du)
    inner = _interior(pos, n, l0, re)
    np.testing.assert_allclose(du[inner], np.broadcast_to(-dt / rho * grad, du[inner].shape), rtol=1e-9)


def test_surface_corrected_gradient_holds_up_the_whole_weight_of_the_top_layer():
    """Still water on the cubic lattice, p = rho g (y_top - y) with p = 0 on the top layer (the Dirichlet surface
    particles): the standard gradient (Gotoh et al. (2002) eq. 3) sees only the lower half of a top particle's
    neighbourhood and gives it exactly half of the acceleration g that holds it up (the missing upper half's sum
    equals the lower half's), which is why the 3-D still water sinks at its surface and a floating log rides high
    (docs/three_d.md). pressure.gradient = 'surface_corrected' applies the correction matrix to the surface rows
    only: there the full g, to 1e-9; every other row keeps the standard operator's value exactly."""
    from mpsflood.kernels import mps as km

    n, l0, re, rho, g, dt = 9, 0.02, 2.1 * 0.02, 1000.0, 9.81, 1e-3
    pos = _cube(n, l0)
    N = len(pos)
    y_top = (n - 0.5) * l0
    p = rho * g * (y_top - pos[:, 1])
    kind = np.zeros(N, np.int8)
    start, nbr = kn.build(pos, np.ones(N, bool), re)
    n0 = km.lattice_constants(2.1, 2.1, 2.1, dim=3)[3]
    inv_rho = np.full(N, 1 / rho)
    top = np.isclose(pos[:, 1], y_top)
    side = np.all((pos[:, [0, 2]] > re) & (pos[:, [0, 2]] < n * l0 - re), axis=1)
    std = np.zeros((N, 3))
    km.pressure_gradient_standard(pos, kind, p, start, nbr, re, 3 / n0, dt, inv_rho, std)
    np.testing.assert_allclose(std[top & side, 1], 0.5 * g * dt, rtol=1e-9)
    du = std.copy()
    ks.pressure_gradient_corrected(pos, kind, p, start, nbr, re, n0, 3, dt, inv_rho, 0.05, True,
                                   np.zeros(N, bool), re, top, du)
    np.testing.assert_allclose(du[top & side], np.broadcast_to([0.0, g * dt, 0.0], du[top & side].shape),
                               atol=1e-9 * g * dt)
    np.testing.assert_array_equal(du[~top], std[~top])


def test_shift_taylor_step_moves_a_linear_velocity_with_the_particle_on_the_3d_lattice():
    """u_i + dr_i . grad u_i with the standard (d / n0) gradient, exact for a linear u on the cubic lattice: the
    velocity after the step is u(x_i + dr_i) at every interior particle, to 1e-12."""
    n, l0, re = 9, 0.02, 2.1 * 0.02
    pos = _cube(n, l0)
    N = len(pos)
    G = np.array([[0.5, -1.0, 2.0], [0.3, 0.1, -0.7], [1.5, 0.0, 0.4]])
    vel = pos @ G.T + np.array([1.0, 0.0, -0.5])
    dr = np.random.default_rng(2).uniform(-0.05, 0.05, (N, 3)) * l0
    start, nbr = kn.build(pos, np.ones(N, bool), re)
    out = np.zeros((N, 3))
    from mpsflood.kernels import mps as km

    n0 = km.lattice_constants(2.1, 2.1, 2.1, 3)[0]
    ks.shift_apply(pos, vel, np.zeros(N, np.int8), start, nbr, re, 3 / n0, True, dr, out)
    inner = _interior(pos, n, l0, re)
    np.testing.assert_allclose(out[inner], ((pos + dr) @ G.T + np.array([1.0, 0.0, -0.5]))[inner], atol=1e-12)


def test_shifting_leaves_the_3d_lattice_alone_and_pushes_a_displaced_particle_back():
    """On the cubic lattice the concentration gradient of an interior particle is zero (its shift below 1e-12 l0);
    a particle moved 0.2 l0 off its site along (1, 1, 1) / sqrt 3 is shifted back towards it (the shift against
    the displacement, within 15 degrees of it)."""
    n, l0, re = 9, 0.02, 2.1 * 0.02
    pos = _cube(n, l0)
    N = len(pos)
    c = (n // 2) * (n * n + n + 1)  # the middle particle
    off = 0.2 * l0 * np.ones(3) / np.sqrt(3.0)
    moved = pos.copy()
    moved[c] += off
    vel = np.zeros((N, 3))
    vel[:, 0] = 1.0
    from mpsflood.kernels import mps as km

    n0 = km.lattice_constants(2.1, 2.1, 2.1, 3)[0]
    w0 = 2.1 - 1.0
    for p_, check in ((pos, "still"), (moved, "moved")):
        start, nbr = kn.build(p_, np.ones(N, bool), re)
        dr = np.zeros((N, 3))
        ks.shift_vectors(p_, vel, np.zeros(N, np.int8), np.zeros(N, bool), start, nbr, re, 3 / n0, w0, 0.2, 2.0, l0,
                         1e-3, 0.2 * l0, False, 1, dr)
        if check == "still":
            assert np.abs(dr[c]).max() < 1e-12 * l0
        else:
            cos = -(dr[c] @ off) / (np.linalg.norm(dr[c]) * np.linalg.norm(off))
            assert cos > np.cos(np.radians(15.0)), (dr[c], cos)


def test_dynamic_stabilization_stops_a_3d_approach_and_conserves_momentum():
    """Two fluid particles 0.5 l0 apart closing at 1 m/s along (1, 2, 2) / 3, l_DS = 0.8 l0, restore 0.5: after
    the stabilization their relative normal velocity opens the pair by restore (l_DS - r) / dt, the tangential
    velocities are untouched and the momentum is kept (equal densities share it equally), to 1e-12."""
    l0, dt, restore = 0.02, 1e-3, 0.5
    e = np.array([1.0, 2.0, 2.0]) / 3.0
    r = 0.5 * l0
    pos = np.array([[0.1, 0.1, 0.1], [0.1, 0.1, 0.1] + r * e])
    vel = np.array([0.5 * e + [0.0, 0.3, -0.6], -0.5 * e])
    du = np.zeros((2, 3))
    start, nbr = np.array([0, 1, 2]), np.array([1, 0], np.uint32)
    out = np.zeros((2, 3))
    ks.dynamic_stabilization(pos, vel, np.zeros(2, np.int8), np.full(2, 1000.0), start, nbr, 0.8 * l0, dt, restore,
                             du, out)
    after = vel + out
    opening = (after[1] - after[0]) @ e
    assert opening == pytest.approx(restore * (0.8 * l0 - r) / dt, rel=1e-12)
    np.testing.assert_allclose(after.sum(axis=0), vel.sum(axis=0), atol=1e-12)
    tang = (after[0] - vel[0]) - ((after[0] - vel[0]) @ e) * e
    assert np.abs(tang).max() < 1e-12


def test_surface_value_extrapolates_a_linear_pressure_in_3d():
    """The top layer of a 3-D lattice block as surface particles under p = k (y_s + delta - y) (zero delta above
    them): the Dirichlet value at each interior top particle is k delta, to 1e-10 relative."""
    n, l0, re = 9, 0.02, 2.1 * 0.02
    pos = _cube(n, l0)
    N = len(pos)
    y_s = pos[:, 1].max()
    surface = pos[:, 1] > y_s - 1e-9
    delta, k = 0.5 * l0, 9810.0
    p = k * (y_s + delta - pos[:, 1])
    start, nbr = kn.build(pos, np.ones(N, bool), re)
    ps = np.zeros(N)
    kf.surface_values(pos, np.full(N, K.FLUID, np.int8), surface, p, start, nbr, re, delta, 0.25 * l0, ps)
    lateral = np.all((pos[:, [0, 2]] > re) & (pos[:, [0, 2]] < n * l0 - re), axis=1)
    top = surface & lateral
    assert top.sum() == 25
    np.testing.assert_allclose(ps[top], k * delta, rtol=1e-10)
    assert np.all(ps[~surface] == 0.0)


# CI's long tier runs the corrected gradient and the extrapolated surface pressure (the two that change the
# surface's pressure); shifting and DS, each measured far inside its 1 % (-0.50 and -0.57 %), are in the slow tier
# (`make test-all`), to keep CI under 30 minutes
@pytest.mark.parametrize(("override", "tol"), [
    pytest.param("pressure.gradient=corrected pressure.min_radius=1.2", 0.03, marks=pytest.mark.long),
    pytest.param("shifting.scheme=ops", 0.01, marks=pytest.mark.slow),
    pytest.param("stabilization.ds=true", 0.01, marks=pytest.mark.slow),
    pytest.param("free_surface.pressure=extrapolated", 0.01, marks=pytest.mark.long)])
def test_still_tank_3d_stays_hydrostatic_with_each_stabilizer(override, tol):
    """configs/hydrostatic_3d.toml at l0 = 0.025 m (16 x 16 x 8 particles, half the shipped 20 x 20 x 10 for CI's
    time) over 2 s with one stabilizer on: over 1-2 s the bottom wall row's mean pressure within ``tol`` of
    rho g (H + delta) (delta = 0, or free_surface.surface_offset l0 with the extrapolated surface pressure, whose
    p = 0 lies delta above the surface particles' centres) and its RMS deviation within tol + 1 %; the top layer
    within 0.5 l0 of H - l0/2 (the volume kept), every particle kept.

    tol is 1 % (the still tank's target as shipped, tests/test_3d.py) but for the corrected gradient, 3 %: with it
    the water settles 0.2-0.3 l0 lower than with the standard gradient (measured -2.65 % over 1-2 s at 0.02 m,
    -2.76 % at 0.025 m; -2.36 % over 1-10 s and -3.96 % with p^ over the whole 2.1 l0 in docs/three_d.md's scheme
    table). At 0.025 m the others measured -0.50 % (RMS 0.64 %) with shifting, -0.57 % (0.89 %) with DS and
    -0.61 % (0.89 %) with the extrapolated surface. About a minute each on one core."""
    from mpsflood import kinds as K

    from .helpers import still_tank3d_run

    sim, p, layer, _ = still_tank3d_run("time.end=2.0", "particles.l0=0.025", *override.split())
    cfg = sim.cfg
    H, l0 = cfg.scene.tank.fluid_height, cfg.particles.l0
    delta = cfg.free_surface.surface_offset * l0 if cfg.free_surface.pressure == "extrapolated" else 0.0
    err = p / (cfg.physics.rho * cfg.physics.g * (H + delta)) - 1
    assert abs(err.mean()) < tol, err.mean()
    assert np.sqrt(np.mean(err ** 2)) < tol + 0.01, np.sqrt(np.mean(err ** 2))
    assert np.abs(layer - (H - 0.5 * l0)).max() < 0.5 * l0
    assert np.count_nonzero(sim.model.kind == K.FLUID) == 16 * 16 * 8
