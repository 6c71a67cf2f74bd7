"""Tier 3-5: invariants and validation. Each test asserts a physical result with a stated tolerance."""

import math

import numpy as np
import pytest

from mpsflood import diagnostics as dg
from mpsflood import kinds as K
from mpsflood import validation as V

from .helpers import column_top, run


def test_hydrostatic_tank():
    """20 x 40 particles: after 1 s of settling, the 1 s mean bottom pressure is within 5 % of rho g h;
    no particle leaves the tank (the run's own wall detector would raise); the surface drifts < 0.5 l0.

    Reference: p = rho g (y_top - y) with y_top the centre of the top particle layer (mps_methods.md 6); at the
    wall row (y = -l0/2) under a fluid of height H that is rho g H.
    """
    recs = []

    def rec(sim):
        m = sim.model
        if m.t >= 1.0 - 1e-9:
            l0 = m.l0
            W = sim.cfg.scene.tank.width
            bot = (m.kind == K.WALL) & (np.abs(m.pos[:, 1] + 0.5 * l0) < 1e-9) & (m.pos[:, 0] > 0.25 * W) & (
                m.pos[:, 0] < 0.75 * W)
            recs.append((m.p[bot].mean(), column_top(m.pos, m.kind, l0)))

    sim, _ = run("hydrostatic.toml", "time.end=2.0", "time.output_interval=0.01", on_record=rec)
    cfg = sim.cfg
    H = cfg.scene.tank.fluid_height
    l0 = cfg.particles.l0
    p, top = np.array(recs).T
    p_ref = cfg.physics.rho * cfg.physics.g * H
    assert abs(p.mean() / p_ref - 1) < 0.05
    assert np.abs(top - (H - 0.5 * l0)).max() < 0.5 * l0
    assert np.count_nonzero(sim.model.kind == K.FLUID) == round(H / l0) * round(cfg.scene.tank.width / l0)


def _front(name, *overrides):
    ts, xs = [], []

    def rec(sim):
        m = sim.model
        ts.append(m.t)
        xs.append(dg.surge_front(m.pos, m.kind, m.l0))

    sim, _ = run(name, *overrides, on_record=rec)
    return sim, np.array(ts), np.array(xs)


@pytest.fixture(scope="module")
def dambreak():
    return _front("dambreak.toml", "time.end=0.27")


def test_dambreak_matches_koshizuka_oka_mps(dambreak):
    """Same method, same answer: mean relative front error up to T = 3 below 3 % (K & O 1996's own MPS)."""
    sim, t, x = dambreak
    L = sim.cfg.scene.tank.fluid_width
    err = V.front_error(t, x, L, 9.81, V.load_front("koshizuka_oka_1996_mps_front"))
    assert err < 0.03


def test_dambreak_against_experiment_leads_as_expected(dambreak):
    """Instant release leads the experiment (mps_methods.md 6): 5-20 % mean error, front ahead, not behind."""
    sim, t, x = dambreak
    L = sim.cfg.scene.tank.fluid_width
    Tr, Zr = V.load_front("koshizuka_1995_dambreak_front")
    err = V.front_error(t, x, L, 9.81, (Tr, Zr))
    assert 0.03 < err < 0.20
    T = t * math.sqrt(2 * 9.81 / L)
    sel = (Tr > 1.0) & (Tr <= 3.0)
    assert np.all(np.interp(Tr[sel], T, x / L) > Zr[sel])


def test_dambreak_error_holds_as_l0_is_halved(dambreak):
    """Against K & O's MPS curve, 40 x 80 particles do no worse than 20 x 40 (+ 1 % scatter allowance)."""
    sim, t, x = dambreak
    L = sim.cfg.scene.tank.fluid_width
    ref = V.load_front("koshizuka_oka_1996_mps_front")
    fine = V.front_error(t, x, L, 9.81, ref)
    sim2, t2, x2 = _front("dambreak.toml", "time.end=0.27", "particles.l0=0.0073", "time.dt_max=0.002")
    coarse = V.front_error(t2, x2, L, 9.81, ref)
    assert fine <= coarse + 0.01


def _draft(sim, k, x0, x1):
    """Draft of timber k (m): the physical free surface (centre of the top particle layer + l0/2) over
    x0..x1, away from the timbers, minus the timber's bottom."""
    m = sim.model
    surf = column_top(m.pos, m.kind, m.l0, x0, x1) + 0.5 * m.l0
    return surf - (m.timbers.bodies[k].centre[1] - 0.5 * sim.cfg.scene.timbers[k].thickness)


def test_timber_floats_at_archimedes_draft():
    """One timber (sg 0.7, 0.4 m thick) in still water: time-mean draft 0.28 m within 5 %, and level."""
    out = []

    def rec(sim):
        if sim.model.t >= 1.0:
            out.append((_draft(sim, 0, 0.0, 1.5), sim.model.timbers.bodies[0].angle))

    run("archimedes.toml", "time.end=3.0", on_record=rec)
    draft, angle = np.array(out).T
    assert abs(draft.mean() / (0.7 * 0.4) - 1) < 0.05
    assert np.degrees(np.abs(angle)).max() < 2.0


def _release_run(*overrides):
    out = []

    def rec(sim):
        b = sim.model.timbers.bodies[1]
        out.append((sim.model.t, _draft(sim, 1, 0.0, 1.0), b.centre[1], b.angle))

    run("timber_release.toml", *overrides, on_record=rec)
    return np.array(out).T


def test_timber_lifts_off_a_fixed_timber_and_floats_at_archimedes_draft():
    """A timber (sg 0.7) lying on a fixed timber, 0.1 m under still water (configs/timber_release.toml):
    buoyancy lifts it off. Its bottom must rise 0.15 m (of the 0.22 m to equilibrium) by t = 4 s, and over
    4-10 s it floats at the Archimedes draft 0.28 m within 10 % (the time mean; after the rise it heaves with
    the tank's seiche by +-0.03 m, and placed at rest above the fixed timber it floats 2.5 % deep), level within
    3 deg. With the wetted-contact treatment switched off the same timber stays glued (rises < 0.02 m in 3 s),
    so the check discriminates."""
    t, draft, y, angle = _release_run()
    late = t >= 4.0 - 1e-9
    assert y[late][0] - y[0] > 0.15
    assert abs(draft[late].mean() / (0.7 * 0.4) - 1) < 0.10
    assert np.degrees(np.abs(angle[late])).max() < 3.0
    t, _, y, _ = _release_run("collision.wetted_contacts=false", "time.end=3.0")
    assert y.max() - y[0] < 0.02


def test_martin_moyce_column_leads_the_experiment():
    """Martin & Moyce (1952), n^2 = 2, 30 x 60 particles: the front leads the experiment (instant release) by a
    mean 5-25 % up to T = n t sqrt(g/a) = 3.5, and never trails it by more than 5 % after T = 1."""
    sim, t, x = _front("martin_moyce.toml")
    a = sim.cfg.scene.tank.fluid_width
    Tr, Zr = V.load_front("martin_moyce_1952_front", n2=2)
    err = V.front_error(t, x, a, 9.81, (Tr, Zr), T_max=3.5)
    assert 0.05 < err < 0.25
    T = t * math.sqrt(2 * 9.81 / a)
    sel = (Tr > 1.0) & (Tr <= 3.5)
    assert np.all(np.interp(Tr[sel], T, x / a) > 0.95 * Zr[sel])
