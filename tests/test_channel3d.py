"""The paper's channel in 3-D (scene.type = "channel", scene.dimension = 3): the keys it refuses, naming them; the
lattice around the piers; the uniform approach flow against Manning's formula; and the piers holding a log that
lies across the flow, which passes under the deck without them. Coarse (l0 = 0.2 m) so that the runs fit the
fast tier; the paper's l0 = 0.1 m is configs/pier_jam_3d.toml (docs/three_d.md)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.config import ConfigError
from mpsflood.scene import build
from mpsflood.simulation import Simulation

from .helpers import CONFIGS

SLOPE = 1.0 / 30.0
N_MANNING = 0.051

FLOW = f"""
[particles]
l0 = 0.2
[physics]
slope = {SLOPE!r}
[time]
end = 1.5
output_interval = 0.5
dt_max = 0.01
[scene]
type = "channel"
dimension = 3
[scene.channel]
length = 12.0
depth = 1.0
velocity = 3.6
wall_height = 2.0
[scene.inflow]
block_length = 7.0
[scene.bridge]
enabled = false
[scene.outflow]
removal = "past_weir"
[scene.friction]
manning_n = {N_MANNING}
"""

PIERS = """
[[scene.bridge.piers]]
z = 0.8
width = 0.4
[[scene.bridge.piers]]
z = 2.4
width = 0.4
"""

LOG = """
[[scene.timbers]]
shape = "round"
diameter = 0.6
length = 2.4
axis = "z"
x = 3.0
z = 1.6
specific_gravity = 0.7
"""

NARROW = ["scene.channel.width=0.8"]
DECK = ["scene.channel.width=3.2", "scene.bridge.enabled=true", "scene.bridge.x=6.0", "scene.bridge.clearance=1.4",
        "scene.bridge.length=1.2", "scene.bridge.thickness=0.4"]


PROFILE = ["scene.channel.width=1.6", "scene.friction.side_walls=true", "scene.inflow.lateral_profile='side_walls'"]


def _cfg(extra="", overrides=()):
    return config.loads(FLOW + extra, list(overrides))


@pytest.mark.parametrize("text, overrides, key", [
    ("", ["scene.dimension=2", "scene.channel.width=2.0"], "scene.channel.width"),
    (PIERS, ["scene.dimension=2"] + DECK[1:], "scene.bridge.piers"),
    ("", NARROW + ["scene.outflow.removal='tank_end'"], "scene.outflow.removal"),
    ("", ["scene.dimension=2", "scene.friction.side_walls=true"], "scene.friction.side_walls"),
    ("", ["scene.dimension=2", "scene.inflow.lateral_profile='side_walls'"], "scene.inflow.lateral_profile"),
    ("", ["scene.inflow.lateral_profile='side_walls'"], "scene.inflow.lateral_profile"),  # without the walls' law
    ("", PROFILE[1:] + ["scene.channel.velocity=0"], "scene.inflow.lateral_profile"),  # a still channel
    (PIERS, DECK[:1] + ["scene.bridge.enabled=false"], "scene.bridge.piers"),
    (PIERS, NARROW + DECK[1:], "scene.bridge.piers[1].z"),  # 0.8 m wide: the first pier (z 0.6-1.0) is outside
    (PIERS.replace("z = 2.4", "z = 1.0"), DECK, "scene.bridge.piers[2].z"),  # overlaps the first
    (PIERS + "length = 2.0\n", DECK, "scene.bridge.piers[2].length"),  # longer than the deck
    (PIERS + LOG.replace("x = 3.0", "x = 6.3"), DECK, "scene.timbers[1].x"),  # in the piers
    (PIERS + 'shape = "round"\nlength = 0.4\n', DECK, "scene.bridge.piers[2].length"),  # a round pier has none
    (PIERS.replace("width = 0.4", 'width = 0.3\nshape = "round"'), DECK, "scene.bridge.piers[1].width"),  # < 2 l0
    (PIERS + 'shape = "round"\n' + LOG.replace("x = 3.0", "x = 6.0"), DECK, "scene.timbers[1].x"),  # round too
    ("[[scene.boxes]]\nx = [1, 2]\ny = [0, 1]\nz = [0, 0.4]\n", NARROW, "scene.boxes"),
    ('[[output.probes]]\nname = "g"\ntype = "gauge"\nx = 20.0\nz = 0.4\n', NARROW, "output.probes[1].x"),
])
def test_3d_channel_refuses_what_it_cannot_build_naming_the_key(text, overrides, key):
    with pytest.raises(ConfigError) as e:
        _cfg(text, overrides)
    assert e.value.key == key


def test_a_timber_wider_than_the_channel_is_refused_with_its_span():
    """The log across (2.4 m) in the default channel 2.0 m wide: no z can hold it, and the message says why."""
    with pytest.raises(ConfigError) as e:
        _cfg(LOG)
    assert e.value.key == "scene.timbers[1].z"
    assert "spans 2.4 m along z, more than the channel's 2 m" in str(e.value)


def test_3d_channel_lattice_fills_around_the_piers():
    """The water fills the channel to the depth around the piers, exactly: (L h W - the piers' volume below h) /
    l0^3 particles; no fluid inside a pier; each pier's side faces carry a wall layer l0 / 2 outside the water's
    lattice (at z = face -+ l0 / 2 inside the pier), and the bed's top layer lies at y = -l0 / 2."""
    cfg = _cfg(PIERS, DECK)
    sc = build(cfg)
    l0 = cfg.particles.l0
    L, h, W = 12.0, 1.0, 3.2
    piers = sc.info["piers"]
    vol = sum((x1 - x0) * min(h, y1 - y0) * (z1 - z0) for (x0, x1), (y0, y1), (z0, z1) in piers)
    fluid = sc.pos[sc.kind == K.FLUID]
    assert len(fluid) == round((L * h * W - vol) / l0 ** 3)
    for (x0, x1), (_, y1), (z0, z1) in piers:
        inside = (fluid[:, 0] > x0) & (fluid[:, 0] < x1) & (fluid[:, 2] > z0) & (fluid[:, 2] < z1)
        assert not inside.any()
        wall = sc.pos[(sc.kind == K.WALL) & (sc.pos[:, 0] > x0) & (sc.pos[:, 0] < x1) & (sc.pos[:, 1] > 0)
                      & (sc.pos[:, 1] < y1)]
        zs = np.unique(np.round(wall[(wall[:, 2] > z0 - 1e-9) & (wall[:, 2] < z1 + 1e-9), 2], 9))
        assert math.isclose(zs.min(), z0 + 0.5 * l0, abs_tol=1e-9) and math.isclose(zs.max(), z1 - 0.5 * l0,
                                                                                     abs_tol=1e-9)
    bed = sc.pos[(sc.kind == K.WALL) & (sc.pos[:, 0] > 1.0) & (sc.pos[:, 0] < 5.0) & (sc.pos[:, 2] > 0)
                 & (sc.pos[:, 2] < W)]
    assert math.isclose(bed[:, 1].max(), -0.5 * l0, abs_tol=1e-9)


def test_round_piers_are_cylinders_of_the_lattice_with_their_projected_faces():
    """A round pier (shape = "round", diameter 0.6 m, l0 = 0.1 m) is the lattice's points within 0.3 m of its axis,
    from inside the bed into the deck: no water lies inside the circle and the water is the channel's lattice less
    the circle's columns below the surface, exactly. Its face particles facing upstream (normal -x) sum to its
    projected area, diameter x height under the soffit (0.6 x 1.4 m), and their x normals sum to zero (the
    upstream and downstream faces balance), as a cylinder's do."""
    cfg = config.loads(STILL.replace("width = 0.4\n", 'width = 0.6\nshape = "round"\n'), ["particles.l0=0.1"])
    sc = build(cfg)
    l0 = 0.1
    (xc, zc, r, y0, y1), = sc.info["cylinders"]
    assert (xc, zc, r) == pytest.approx((2.0, 0.6, 0.3)) and y0 < 0 and y1 > 1.4
    fluid = sc.pos[sc.kind == K.FLUID]
    assert not np.any((fluid[:, 0] - xc) ** 2 + (fluid[:, 2] - zc) ** 2 < r * r)
    g = (np.arange(-10, 10) + 0.5) * l0
    col = int(np.count_nonzero(np.add.outer((g + (xc - round(xc / l0) * l0)) ** 2, g ** 2) < r * r))
    assert abs(col * l0 ** 2 - math.pi * r * r) < 0.15 * math.pi * r * r  # the staircase's cross-section
    assert len(fluid) == round((4.0 * 1.0 * 1.2) / l0 ** 3) - col * 10
    _, idx, nrm = sc.info["force_parts"][1]
    assert np.count_nonzero(nrm[:, 0] < 0) * l0 ** 2 == pytest.approx(0.6 * 1.4)
    assert nrm[:, 0].sum() == 0 and nrm[:, 2].sum() == 0


def test_3d_approach_flow_holds_manning_uniform_flow():
    """The soluble wall feeds 1.0 m at 3.6 m/s into the 3-D channel on the 1/30 slope with Manning n = 0.051:
    the flow stays uniform at Manning's U = h^(2/3) S^(1/2) / n = 3.58 m/s for h = 1 m. Over x = 4-8 m the
    depth (the fluid volume over the bed's area) stays within 3 % of 1.0 m and the mean velocity within 3 % of
    Manning's at every record to 1.5 s (the 2-D channel: tests/test_channel.py). The records' discharge 0.5-1.5 m
    below the inflow line, over the width, is on average the soluble wall's U h = 3.6 m^2/s within 3 % (as the 2-D
    channel's; one record's is the count of about 100 particles in the 1 m slab, so it varies by several %)."""
    from mpsflood.simulation import flow_series as channel_series

    cfg = _cfg("", NARROW)
    sim = Simulation(cfg)
    m = sim.model
    l0, W = cfg.particles.l0, 0.8
    u_manning = 1.0 ** (2 / 3) * math.sqrt(math.sin(math.atan(SLOPE))) / N_MANNING
    seen = []

    def rec(s):
        f = (m.kind == K.FLUID) & (m.pos[:, 0] > 4.0) & (m.pos[:, 0] < 8.0)
        seen.append((m.t, f.sum() * l0 ** 3 / (4.0 * W), m.vel[f, 0].mean(),
                     channel_series(m, s.scene, s.station_dx)["discharge_in"]))

    sim.run(None, on_record=rec)
    assert seen[-1][0] == pytest.approx(1.5)
    assert m.n_removed > 0  # water left over the weir
    for t, h, u, _ in seen:
        assert abs(h - 1.0) < 0.03, (t, h)
        assert abs(u - u_manning) < 0.03 * u_manning, (t, u, u_manning)
    q = [r[3] for r in seen[1:]]
    assert abs(np.mean(q) / 3.6 - 1.0) < 0.03, q


def _bands(m, x0=4.0, x1=8.0, nb=8, W=1.6):
    f = (m.kind == K.FLUID) & (m.pos[:, 0] > x0) & (m.pos[:, 0] < x1)
    z, u = m.pos[f, 2], m.vel[f, 0]
    e = np.linspace(0.0, W, nb + 1)
    return np.array([u[(z > a) & (z < b)].mean() for a, b in zip(e[:-1], e[1:], strict=True)]), u.mean()


def test_side_walls_slow_the_water_beside_them_and_the_eddy_viscosity_spreads_it_across():
    """scene.friction.side_walls: with Manning's law on the side walls of the approach flow (1.6 m wide, l0 =
    0.2 m) the stream velocity across the width is no longer uniform. By 1.5 s the band beside each wall is at
    least 15 % slower than the middle, the next band inward lies between them (the eddy viscosity nu_t = 0.067 u*
    h = 0.039 m^2/s has carried the deficit one band in), the profile is symmetric within 1 %, and the mean is
    below the stream's without the walls' shear (measured at 1.5 s: 2.63, 3.39, 3.54, 3.66 m/s from the wall in,
    mean 3.30 m/s). Without it the bands agree within 3 % (the walls only slip; measured 1.8 %), and the wall
    bands are not the slowest."""
    out = {}
    for sw in (False, True):
        sim = Simulation(_cfg("", ["scene.channel.width=1.6", f"scene.friction.side_walls={str(sw).lower()}"]))
        if sw:
            assert sim.model.friction.nu_t == pytest.approx(0.067 * math.sqrt(9.81 * math.cos(math.atan(SLOPE)))
                                                            * N_MANNING * 3.6, rel=1e-9)
        sim.run(None)
        out[sw] = _bands(sim.model)
    (free, u_free), (walls, u_walls) = out[False], out[True]
    assert np.ptp(free) < 0.03 * free.mean() and free[0] >= free.min() + 0.01, free
    mid = walls[3:5].mean()
    for a, b in ((0, 1), (7, 6)):
        assert walls[a] < 0.85 * mid and walls[a] < walls[b] < mid, walls
    np.testing.assert_allclose(walls, walls[::-1], rtol=0.01)
    assert u_walls < u_free - 0.05, (u_walls, u_free)


def _paper_coefficients():
    from mpsflood.physics import lateral

    g = 9.81
    th = math.atan(SLOPE)
    nu_t = 0.067 * math.sqrt(g * math.cos(th)) * N_MANNING * 3.6  # scene.friction's, h = 1 m
    return (nu_t, *lateral.coefficients(g, g * math.sin(th), N_MANNING, 1.0))


def test_lateral_profile_meets_the_wide_channels_analytic_limits_and_balances_the_drive():
    """physics.lateral.profile, the developed stream across a channel with the walls' law (the paper's stream:
    nu_t = 0.039 m^2/s, U_inf = 3.58 m/s). In a channel 20 m wide on 5 mm cells: the middle is at Manning's U_inf
    (1e-6), the wall's speed is the semi-infinite channel's first integral's (lateral.wall_speed: 2.115 m/s,
    within 0.5 %; the first cell's centre lies 2.5 mm in), and the deficit decays as exp(-z / delta), delta =
    sqrt(nu_t / (2 c_b U_inf)) = 0.46 m, between 2 and 4 m from the wall (the fitted length within 2 %). On any
    grid the bed's resistance and the walls' shear add up to the slope's drive (the finite volumes conserve
    momentum, 1e-9)."""
    from mpsflood.physics import lateral

    nu_t, c_b, c_w, G = _paper_coefficients()
    u_inf = math.sqrt(G / c_b)
    z, u = lateral.profile(20.0, 0.005, nu_t, c_b, c_w, G)
    assert u[len(u) // 2] == pytest.approx(u_inf, rel=1e-6)
    assert u[0] == pytest.approx(lateral.wall_speed(nu_t, c_b, c_w, G), rel=5e-3)
    delta = math.sqrt(nu_t / (2.0 * c_b * u_inf))
    far = (z > 2.0) & (z < 4.0)
    slope = np.polyfit(z[far], np.log(u_inf - u[far]), 1)[0]
    assert -1.0 / slope == pytest.approx(delta, rel=0.02)
    for width, dz in ((20.0, 0.005), (3.0, 0.1), (1.6, 0.2), (0.4, 0.2)):
        z, u = lateral.profile(width, dz, nu_t, c_b, c_w, G)
        drive = np.sum((G - c_b * u * u) * (width / len(u)))
        assert drive == pytest.approx(2.0 * c_w * u[0] ** 2, rel=1e-9)
        np.testing.assert_allclose(u, u[::-1], rtol=1e-12)


def _fed_profile():
    """(z, u): the columns' centres of the coarse approach flow 1.6 m wide (l0 = 0.2 m) and the developed profile
    that the channel feeds them for the paper's stream at 3.6 m/s: lateral.profile with the drive c_b U^2."""
    from mpsflood.physics import lateral

    nu_t, c_b, c_w, _ = _paper_coefficients()
    return lateral.profile(1.6, 0.2, nu_t, c_b, c_w, c_b * 3.6 ** 2)


def test_the_soluble_wall_and_the_water_start_from_the_developed_profile():
    """scene.inflow.lateral_profile = 'side_walls': each column of the water and of the soluble wall's block moves
    at the profile's u(z) of a stream at scene.channel.velocity far from the walls (at 1.6 m wide and l0 = 0.2 m:
    2.18, 2.59, 2.83, 2.95 m/s from the wall in); a timber without u starts at u of its centre across; the block's
    particles advance at their own column's speed."""
    zc, want = _fed_profile()
    sim = Simulation(_cfg(LOG.replace("length = 2.4", "length = 1.0").replace("z = 1.6", "z = 0.6"), PROFILE))
    m = sim.model
    for k in (K.FLUID, K.INFLOW):
        sel = m.kind == k
        col = np.rint(m.pos[sel, 2] / 0.2 - 0.5).astype(int)
        for c in range(8):
            np.testing.assert_allclose(m.vel[sel][col == c, 0], want[c], rtol=1e-12)
    assert m.timbers.bodies[0].vel[0] == pytest.approx(float(np.interp(0.6, zc, want)))
    blk = m.inflow.block
    x0 = m.pos[blk, 0].copy()
    m.inflow.advance(0.01)
    np.testing.assert_allclose((m.pos[blk, 0] - x0) / 0.01, np.interp(m.pos[blk, 2], zc, want),
                               rtol=1e-9)


def test_a_stream_fed_with_its_developed_profile_keeps_it():
    """The approach flow of the side-walls test (1.6 m wide, l0 = 0.2 m, to 1.5 s), now fed and started with the
    developed profile: the bands 4-8 m downstream keep the fed profile (from the wall in 2.18, 2.59, 2.83, 2.95
    m/s; measured 2.06, 2.66, 2.86, 2.95), the band beside each wall within 7 % and the others within 4 %, the mean
    within 3 % (measured 0.3 %), where the stream started uniform was still 2.63, 3.39, 3.54, 3.66 m/s; the depth
    there stays within 5 % of the inflow's 1.0 m. (Run to 3 s, the bands hold these values from 0.5 s on, in 8-12
    m as well: the model's own steady state, whose wall band lies 5 % below the finite volumes' because the MPS
    Laplacian couples the wall layer to three layers inward, the finite volumes to one.)"""
    zc, want = _fed_profile()
    sim = Simulation(_cfg("", PROFILE))
    sim.run(None)
    m = sim.model
    bands, mean = _bands(m)
    np.testing.assert_allclose(bands[[0, -1]], want[[0, -1]], rtol=0.07)
    np.testing.assert_allclose(bands[1:-1], want[1:-1], rtol=0.04)
    assert mean == pytest.approx(want.mean(), rel=0.03)
    f = (m.kind == K.FLUID) & (m.pos[:, 0] > 4.0) & (m.pos[:, 0] < 8.0)
    depth = np.count_nonzero(f) * 0.2 ** 3 / (4.0 * 1.6)
    assert depth == pytest.approx(1.0, rel=0.05)


def _log_run(with_piers: bool):
    """The log's (t, x, y, z, u) at each record, its fate by the outcome detector (mpsflood.events, the one of
    both dimensions), and the detector's outcomes."""
    from mpsflood import events as E
    from mpsflood.simulation import flow_series as channel_series

    sim = Simulation(_cfg((PIERS if with_piers else "") + LOG, DECK + ["events.jam_duration=0.4"]))
    xs, qs, flow = [], [], []

    def rec(s):
        b = s.model.timbers.bodies[0]
        xs.append((s.model.t, *b.centre, b.vel[0]))
        qs.append(b.quat.copy())
        flow.append(channel_series(s.model, s.scene, s.station_dx))

    sim.run(None, on_record=rec)
    a = np.array(xs)
    series = {k: np.array([f[k] for f in flow]) for k in flow[0]}
    series.update(time=a[:, 0], x_station=sim.scene.stations, timber_x=a[:, 1:2], timber_y=a[:, 2:3],
                  timber_z=a[:, 3:4], timber_u=a[:, 4:5], timber_q=np.array(qs)[:, None, :])
    out = E.detect(series, E.settings_from_config(sim.cfg))
    return a, E.FATES[out.fate[0]], out


def _turn_run(profile: bool):
    """Angle (deg) between the log's axis and the stream at each record (every 0.25 s from 0.25 s), for a round
    log (0.6 m x 2.0 m) released across the coarse approach flow 3.2 m wide with its centre at z = 1.1 m (its ends
    0.1 and 2.1 m from the wall z = 0): in the developed profile of the walls' law, or in the uniform stream."""
    from mpsflood.scene.timbers import matrix_euler, quat_matrix

    log = LOG.replace("length = 2.4", "length = 2.0").replace('axis = "z"', 'axis = "x"\nyaw = 1.5707963')
    log = log.replace("z = 1.6", "z = 1.1")
    over = ["scene.channel.width=3.2", "time.end=2.0", "time.output_interval=0.25"]
    sim = Simulation(_cfg(log, over + (PROFILE[1:] if profile else [])))
    out = []

    def rec(s):
        yaw = math.degrees(matrix_euler(quat_matrix(s.model.timbers.bodies[0].quat))[0])
        out.append(abs((yaw + 90.0) % 180.0 - 90.0))

    sim.run(None, on_record=rec)
    return np.array(out)


@pytest.mark.long
def test_a_log_released_across_a_sheared_stream_turns_towards_the_flow_direction():
    """Issue 29's "a log released across a steady channel flow turns towards the flow direction, unless held": a
    log across the developed stream of the walls' law (scene.inflow.lateral_profile = 'side_walls'), off the
    centre line so that one end lies in the slow water beside a wall (2.2 m/s) and the other in the fast middle
    (3.4 m/s). Its axis comes round towards the stream at every record, by at least 15 degrees from 90 by 2 s
    (measured 23.8), where the same log in the uniform stream turns less than a third as far (measured 4.3)."""
    sheared, uniform = _turn_run(True), _turn_run(False)
    turn, turn_u = 90.0 - sheared[-1], 90.0 - uniform[-1]
    assert turn > 15.0, sheared
    assert np.all(np.diff(sheared) < 0.0) and sheared[0] < 90.0, sheared
    assert abs(turn_u) < turn / 3.0, (turn, uniform)


@pytest.mark.long
def test_two_piers_hold_a_log_across_the_flow_that_passes_without_them():
    """A round log 2.4 m long (diameter 0.6 m, specific gravity 0.7) arrives across the flow at two piers 0.4 m
    wide whose inner faces are 1.2 m apart. The flow alone holds it against their upstream faces (x = 6 m): from
    1.0 s on its centre stays within l0 / 2 of x = 6 - r + l0 / 2 (its outer particles, l0 / 2 inside its
    surface, at the faces) and it moves downstream at less than 0.1 m/s. The same log without the piers passes
    under the deck (its soffit 1.4 m above the bed): by 1.5 s it is past the deck's downstream end (7.2 m). The
    outcome detector (mpsflood.events, events.jam_duration = 0.4 s) calls the first a jam, the log held at the bridge,
    the second passed under. The held log and the piers raise the water upstream: the peak width-mean depth over
    the 6 m upstream of the deck exceeds that of the free run by more than 0.05 m; yet the water still runs
    beneath the floating log, so the section is not blocked (the discharge under the deck stays above half the
    inflow's), and the deck, 0.8 m above the water, is not overtopped."""
    held, fate_held, out = _log_run(True)
    free, fate_free, out_free = _log_run(False)
    jam, jam_free = out.jam, out_free.jam
    assert (fate_held, jam, fate_free, jam_free) == ("held_at_bridge", True, "passed_under", False)
    assert out.peak_backwater > out_free.peak_backwater + 0.05, (out.peak_backwater, out_free.peak_backwater)
    assert not (out.blocked or out.overtopped or out_free.blocked or out_free.overtopped)
    r, l0 = 0.3, 0.2
    late = held[held[:, 0] >= 1.0 - 1e-9]
    assert len(late) >= 2
    assert np.all(np.abs(late[:, 1] - (6.0 - r + 0.5 * l0)) < 0.5 * l0), late[:, 1]
    assert np.all(late[:, 4] < 0.1), late[:, 4]
    assert np.all(np.abs(late[:, 3] - 1.6) < 0.05)  # centred across
    assert free[-1, 1] > 7.2 + r, free[-1]


@pytest.mark.slow  # the long tier's longest (254 s of a CI worker): run by `pytest -m slow`, not by CI (issue 39)
def test_a_round_pier_takes_less_drag_than_a_square_one():
    """A pier 0.8 m across in the middle of the approach flow (3.2 m wide, l0 = 0.2 m, the deck high above the
    water): over 1-2 s (sampled every 0.01 s) the pressure force along the stream gives a drag coefficient
    C_d = F / (rho U^2 D h / 2) of 1.44 for the square pier and 0.94 for the round one (measured,
    benchmarks/issue29/round_piers.py --l0 0.2 --diameter 0.8 --width 3.2 --length 12; 1.35 and 0.94 with the
    channel 16 m long): the round pier takes about two thirds of the square's drag, as a circular cylinder takes
    about half a square one's in deep cross flow (C_d 1.0-1.2 against 2.0-2.2; Hoerner 1965). Asserted: the
    square's C_d between 1.1 and 1.8, the round's between 0.6 and 1.25, and the round's force below 0.8 of the
    square's."""
    from mpsflood.scene.common3d import part_forces

    cd = {}
    for shape in ("rectangle", "round"):
        pier = f'[[scene.bridge.piers]]\nz = 1.6\nwidth = 0.8\nshape = "{shape}"\n'
        sim = Simulation(_cfg(pier, ["scene.channel.width=3.2", "scene.channel.wall_height=2.4",
                                     "scene.inflow.block_length=9.2", "time.end=2.0", "time.output_interval=0.01",
                                     "scene.bridge.enabled=true", "scene.bridge.x=5.6", "scene.bridge.length=0.8",
                                     "scene.bridge.clearance=2.0", "scene.bridge.thickness=0.4",
                                     "events.backwater_reach=4.0"]))
        fx = []
        sim.run(None, on_record=lambda s, fx=fx: fx.append((s.model.t, part_forces(s.model.p, s.scene.info[
            "force_parts"], s.model.l0)[1, 0])))
        a = np.array(fx)
        cd[shape] = a[a[:, 0] >= 1.0 - 1e-9, 1].mean() / (0.5 * 1000.0 * 3.6 ** 2 * 0.8 * 1.0)
    assert 1.1 < cd["rectangle"] < 1.8 and 0.6 < cd["round"] < 1.25, cd
    assert cd["round"] < 0.8 * cd["rectangle"], cd


STILL = """
[particles]
l0 = 0.2
[time]
end = 0.6
output_interval = 0.2
dt_max = 0.01
[scene]
type = "channel"
dimension = 3
[scene.channel]
length = 4.0
depth = 1.0
velocity = 0.0
width = 1.2
wall_height = 2.0
[scene.inflow]
enabled = false
[scene.bridge]
x = 1.6
clearance = 1.4
length = 0.8
thickness = 0.4
[[scene.bridge.piers]]
z = 0.6
width = 0.4
[scene.outflow]
enabled = false
[scene.friction]
enabled = false
[events]
backwater_reach = 1.0
"""


@pytest.mark.parametrize("shape, width, l0", [("rectangle", 0.4, 0.2), ("round", 0.6, 0.1)])
def test_pier_in_still_water_feels_the_hydrostatic_thrust_on_each_face(shape, width, l0):
    """Still water 1.0 m deep in a closed 3-D channel around a pier of width (diameter) w: the pressure force on the
    pier's upstream faces (the bridge_part_force face particles with normal -x) is the hydrostatic thrust
    rho g h^2 w / 2 (1962 N for the box 0.4 m wide, 2943 N for the round pier 0.6 m across) within 15 % after
    0.6 s (measured: the box -11 % at l0 = 0.2 m, -9 % at l0 = 0.1 m: the wall particles' pressure of MPS, the
    surface row at p = 0), and the net x force of the pier's faces is below 3 % of it."""
    from mpsflood.scene.common3d import part_forces

    text = STILL.replace("width = 0.4\n", f'width = {width}\nshape = "{shape}"\n')
    cfg = config.loads(text, [f"particles.l0={l0}"])
    sim = Simulation(cfg)
    m = sim.model
    parts = sim.scene.info["force_parts"]
    assert [p[0] for p in parts] == ["deck", "pier_1"]
    _, idx, nrm = parts[1]
    up = nrm[:, 0] < 0
    sim.run(None)
    thrust = 1000.0 * 9.81 * 1.0 ** 2 / 2 * width
    f_up = -(m.p[idx[up]] * nrm[up, 0]).sum() * m.l0 ** 2
    assert abs(f_up - thrust) < 0.15 * thrust, f_up
    fx = part_forces(m.p, parts, m.l0)[1, 0]
    assert abs(fx) < 0.03 * f_up, fx


def test_the_pressure_force_written_is_also_its_mean_over_the_steps_since_the_last_record(tmp_path):
    """bridge_part_force_mean: the pressure force on each bridge part averaged over the steps since the previous
    record (the record's own at the first), so a spike of the MPS pressure at one step does not set it. Still
    water around the box pier of the thrust test, to 0.4 s with a record every 0.2 s: each record's mean is the
    dt-weighted mean of the part forces after each of its steps (computed here from a second run of the same
    steps, to 1e-9), the first record's is the record's own, and the mean net x force on the pier is below 3 % of
    the hydrostatic thrust on its upstream face (1962 N), as the force at the last step is."""
    import netCDF4

    from mpsflood.runner import run_to_file
    from mpsflood.scene.common3d import part_forces

    over = ["particles.l0=0.2", "time.output_interval=0.2", "time.end=0.4"]
    cfg = config.loads(STILL, over)
    out = tmp_path / "still.nc"
    res = run_to_file(cfg, str(out), resume=False, log=lambda line: None)
    assert res.status == "completed", res.failure
    sim = Simulation(config.loads(STILL, over))
    m, parts = sim.model, sim.scene.info["force_parts"]
    sums, spans, t_next = [np.zeros((len(parts), 3))], [0.0], 0.2
    while m.t < 0.4 - 1e-9:  # the same steps as the run's loop: dt from the stable step, cut to the records
        dt = m.stable_dt()
        n = max(int(np.ceil((t_next - m.t) / dt - 1e-9)), 1)
        dt = (t_next - m.t) / n
        m.step(dt)
        sums[-1] += dt * part_forces(m.p, parts, m.l0)
        spans[-1] += dt
        if m.t >= t_next - 1e-12:
            m.t = t_next
            t_next += 0.2
            sums.append(np.zeros((len(parts), 3)))
            spans.append(0.0)
    with netCDF4.Dataset(out) as ds:
        mean = np.stack([np.asarray(ds[f"bridge_part_force_mean_{a}"][:], float) for a in "xyz"], -1)
        inst = np.stack([np.asarray(ds[f"bridge_part_force_{a}"][:], float) for a in "xyz"], -1)
    assert mean.shape == (3, len(parts), 3)
    np.testing.assert_allclose(mean[0], inst[0], rtol=0, atol=1e-12)
    for k in (1, 2):
        np.testing.assert_allclose(mean[k], sums[k - 1] / spans[k - 1], rtol=1e-9, atol=1e-6)
    thrust = 1000.0 * 9.81 * 1.0 ** 2 / 2 * 0.4
    assert abs(mean[-1, 1, 0]) < 0.03 * thrust, mean[:, 1, 0]


@pytest.mark.long
def test_a_3d_ensemble_draws_the_log_across_and_every_member_is_held(tmp_path):
    """`mpsflood ensemble` on a 3-D config, unchanged: the log of the pier test drawn across the channel (its z
    uniform within +-0.1 m, so each end still overlaps a pier by at least 0.1 m), two members. Both complete and
    are held at the bridge by the flow: P(jam) = 1 over 2 members (Wilson interval 0.34-1), each member's fate
    held_at_bridge, and the two draws differ."""
    pytest.importorskip("distributed")
    import netCDF4

    from mpsflood.events import FATES

    from .test_cli import mpsflood

    cfg = tmp_path / "held3d.toml"
    cfg.write_text(FLOW + PIERS + LOG + '\n[ensemble]\nmembers = 2\nseed = 3\n\n[[ensemble.vary]]\n'
                   'key = "scene.timbers.*.z"\nperturb = "uniform"\nlow = -0.1\nhigh = 0.1\n')
    sets = [a for o in DECK + ["events.jam_duration=0.4"] for a in ("--set", o)]
    r = mpsflood("ensemble", str(cfg), "-o", str(tmp_path / "e"), "--workers", "1", "--no-progress", *sets)
    assert r.returncode == 0, r.stderr[-3000:]
    with netCDF4.Dataset(tmp_path / "e" / "ensemble.nc") as ds:
        assert int(ds["n_completed"][0]) == 2
        assert float(ds["p_jam"][0]) == 1.0
        assert np.all(ds["timber_fate"][:] == FATES.index("held_at_bridge"))
    zs = []
    for path in sorted((tmp_path / "e").glob("member_*.nc")):
        with netCDF4.Dataset(path) as ds:
            zs.append(float(ds["timber_z"][0, 0]))
    assert len(zs) == 2
    assert abs(zs[0] - zs[1]) > 1e-6 and all(abs(z - 1.6) <= 0.1 + 1e-9 for z in zs), zs


def test_3d_run_animates_from_the_side_and_from_above_with_the_log_in_view(tmp_path):
    """`mpsflood animate` on a 3-D channel run: one frame per record at the asked size, from the side (x-y) and
    from above (--view plan, x-z). The floating log (timber colour) is in view in both: from the side it is drawn
    in front of the side walls, from above on top of the water it floats in (each frame holds at least the
    pixels of a disk or a bar of the log's size)."""
    from PIL import Image

    from mpsflood.plotting.figures import KIND_COLOURS
    from mpsflood.runner import run_to_file

    from .test_cli import mpsflood

    cfg = _cfg(LOG.replace("length = 2.4", "length = 0.4").replace("z = 1.6", "z = 0.4"),
               NARROW + ["time.end=0.4", "time.output_interval=0.2"])
    assert run_to_file(cfg, tmp_path / "log.nc").status == "completed"
    rgb = np.array([int(KIND_COLOURS[K.TIMBER][i:i + 2], 16) for i in (1, 3, 5)])
    for view in ("side", "plan"):
        gif = tmp_path / f"{view}.gif"
        r = mpsflood("animate", str(tmp_path / "log.nc"), "-o", str(gif), "--view", view, "--size", "640x240",
                     "--no-progress")
        assert r.returncode == 0, r.stderr
        im = Image.open(gif)
        assert im.n_frames == 3 and im.size == (640, 240)
        for k in range(im.n_frames):
            im.seek(k)
            px = np.asarray(im.convert("RGB"), int)
            assert np.count_nonzero(np.abs(px - rgb).max(axis=2) <= 24) > 30, (view, k)


@pytest.mark.long
def test_a_3d_channel_run_resumed_from_its_checkpoint_ends_bit_for_bit_as_the_uninterrupted_one(tmp_path):
    """A 3-D channel run (soluble wall, outflow, a floating log, a gauge sampled every step) stopped at 0.3 s
    holds its newest checkpoint at 0.2 s (every 2 records); resumed from there to 0.5 s it ends where the
    uninterrupted run does, bit for bit: every particle, the log's quaternion and the probe series."""
    import netCDF4

    from .test_cli import mpsflood

    cfg = tmp_path / "c.toml"
    cfg.write_text(FLOW + LOG.replace("length = 2.4", "length = 0.4").replace("z = 1.6", "z = 0.4")
                   + '[[output.probes]]\nname = "g"\ntype = "gauge"\nx = 4.0\nz = 0.4\n')
    base = [str(cfg), "--set", "scene.channel.width=0.8", "--set", "time.output_interval=0.1",
            "--set", "output.checkpoint_every=2", "--set", "output.probe_interval=0", "--no-progress"]
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    for out, end in ((full, 0.5), (part, 0.3)):
        r = mpsflood("run", *base, "--set", f"time.end={end}", "-o", str(out))
        assert r.returncode == 0, r.stderr
    r = mpsflood("run", *base, "--set", "time.end=0.5", "--resume", str(part))
    assert r.returncode == 0, r.stderr
    assert "(record 2)" in r.stderr
    with netCDF4.Dataset(full) as a, netCDF4.Dataset(part) as b:
        assert len(a["time"]) == len(b["time"]) == 6
        for name in ("x", "y", "z", "u", "v", "w", "p", "kind", "timber_q", "depth", "probe_time", "probe_g"):
            np.testing.assert_array_equal(a[name][:], b[name][:], err_msg=name)
        assert b.status == "completed"


def test_plan_solids_rebuild_the_box_piers_exactly_and_a_pier_nose_keeps_the_water_out():
    """[[scene.solids]] with plan = true (a polygon in x-z extruded upwards): pier_jam_3d's two piers drawn as plan
    rectangles give the same particles (positions and kinds, bit for bit) as the same piers built as boxes, and the
    same face particles and normals for the force on each; a pier with a pointed nose upstream (a plan pentagon)
    has no water inside its outline and its face particles' normals point out of it (their sum along x is the
    nose's and tail's exposure: zero for a symmetric outline)."""
    from mpsflood.scene.common3d import prisms

    base = ["particles.l0=0.125", "scene.timbers=[]"]
    boxes = build(config.load(CONFIGS / "pier_jam_3d.toml", base + ["scene.bridge.piers.1.shape='rectangle'",
                                                                    "scene.bridge.piers.2.shape='rectangle'"]))
    rect = ("scene.solids=[{name = 'p0', plan = true, polygon = [[7.0, 0.6], [9.0, 0.6], [9.0, 0.9], [7.0, 0.9]], "
            "bridge_part = true}, {name = 'p1', plan = true, polygon = [[7.0, 2.1], [9.0, 2.1], [9.0, 2.4], "
            "[7.0, 2.4]], bridge_part = true}]")
    drawn = build(config.load(CONFIGS / "pier_jam_3d.toml", base + ["scene.bridge.piers=[]", rect]))

    def ordered(s):
        o = np.lexsort((s.pos[:, 2], s.pos[:, 1], s.pos[:, 0], s.kind))
        return s.pos[o], s.kind[o]

    (pa, ka), (pb, kb) = ordered(boxes), ordered(drawn)
    assert np.array_equal(pa, pb) and np.array_equal(ka, kb)
    for (na, ia, ra), (nb, ib, rb) in zip(boxes.info["force_parts"], drawn.info["force_parts"], strict=True):
        oa, ob = np.lexsort(boxes.pos[ia].T), np.lexsort(drawn.pos[ib].T)
        assert np.array_equal(boxes.pos[ia][oa], drawn.pos[ib][ob]) and np.array_equal(ra[oa], rb[ob]), (na, nb)
    nose = ("scene.solids=[{name = 'nosed', plan = true, polygon = [[7.0, 1.5], [7.4, 1.35], [9.0, 1.35], "
            "[9.0, 1.65], [7.4, 1.65]], bridge_part = true}]")
    cfg = config.load(CONFIGS / "pier_jam_3d.toml", base + ["scene.bridge.piers=[]", nose])
    sc = build(cfg)
    pr = prisms(cfg)[0]
    assert not pr.contains(sc.pos[sc.kind == K.FLUID]).any()
    name, idx, nrm = sc.info["force_parts"][1]
    assert name == "nosed" and len(idx) > 0
    below = sc.pos[idx, 1] < 1.4  # under the deck: the pier's own faces
    assert abs(nrm[below, 2].sum()) < 1e-9 and abs(nrm[below, 0].sum()) < 1e-9
    assert (nrm[below & (sc.pos[idx, 0] < 7.4), 0] <= 0).all()  # the nose's faces look upstream


def test_a_bridge_from_a_drawing_builds_as_the_same_bridge_from_boxes(tmp_path):
    """configs/mesh_bridge_3d.toml: its piers from configs/meshes/two_piers.stl (mm, z up, placed by scale, up and
    offset) give the same particles bit for bit as pier_jam_3d's piers built as boxes, and the same faces for the
    force (the mesh's one part 'piers' has both box piers' face particles and normals); a mesh that is not closed
    and a missing file are refused naming scene.solids[1].mesh. The run file records the drawing read (path,
    SHA-256, size), a rerun that reads another drawing is told so, and a resume on another drawing is refused."""
    pytest.importorskip("trimesh")
    base = ["particles.l0=0.125", "scene.timbers=[]"]
    boxes = build(config.load(CONFIGS / "pier_jam_3d.toml", base + ["scene.bridge.piers.1.shape='rectangle'",
                                                                    "scene.bridge.piers.2.shape='rectangle'"]))
    mesh = build(config.load(CONFIGS / "mesh_bridge_3d.toml", ["particles.l0=0.125"]))

    def ordered(s):
        o = np.lexsort((s.pos[:, 2], s.pos[:, 1], s.pos[:, 0], s.kind))
        return s.pos[o], s.kind[o]

    (pa, ka), (pb, kb) = ordered(boxes), ordered(mesh)
    assert np.array_equal(pa, pb) and np.array_equal(ka, kb)
    fa, fb = boxes.info["force_parts"], mesh.info["force_parts"]
    assert [p[0] for p in fb] == ["deck", "piers"]
    ia = np.concatenate([fa[1][1], fa[2][1]])
    ra = np.vstack([fa[1][2], fa[2][2]])
    oa, ob = np.lexsort(boxes.pos[ia].T), np.lexsort(mesh.pos[fb[1][1]].T)
    assert np.array_equal(boxes.pos[ia][oa], mesh.pos[fb[1][1]][ob]) and np.array_equal(ra[oa], fb[1][2][ob])
    # the run file records the drawing read: its path and the file's hash and size
    import hashlib
    import json

    import netCDF4

    from mpsflood.output.netcdf import Writer

    mcfg = config.load(CONFIGS / "mesh_bridge_3d.toml", ["particles.l0=0.125"])
    Writer(tmp_path / "m.nc", mcfg, mesh, 0, write_particles=False).close()
    stl = CONFIGS / "meshes" / "two_piers.stl"
    with netCDF4.Dataset(tmp_path / "m.nc") as ds:
        (src,) = json.loads(ds.mesh_sources)
    assert src["solid"] == "piers" and Path(src["path"]) == stl.resolve() and src["bytes"] == stl.stat().st_size
    assert src["sha256"] == hashlib.sha256(stl.read_bytes()).hexdigest()
    import trimesh

    from mpsflood.scene.common3d import mesh_changes

    assert mesh_changes(json.dumps([src]), mcfg) == []  # the same drawing: nothing to say
    moved = trimesh.load(stl, force="mesh")
    moved.apply_translation((1.0, 0.0, 0.0))  # one millimetre downstream
    moved.export(tmp_path / "moved.stl")
    other = config.load(CONFIGS / "mesh_bridge_3d.toml", ["particles.l0=0.125",
                                                           f"scene.solids.1.mesh='{tmp_path / 'moved.stl'}'"])
    (line,) = mesh_changes(json.dumps([src]), other)
    assert "'piers'" in line and "not the drawing the run read" in line and src["sha256"][:12] in line
    # a resume on another drawing is refused before the scene is built (it would mix two geometries in one file)
    from mpsflood.runner import RunRequestError, run_to_file

    with pytest.raises(RunRequestError) as e:
        run_to_file(other, tmp_path / "m.nc", resume=True)
    assert "--resume" in str(e.value) and "other drawings" in str(e.value) and "'piers'" in str(e.value)

    box = trimesh.creation.box(extents=(0.3, 0.3, 1.0))
    box.apply_translation((8.0, 1.5, 0.5))
    open_ = trimesh.Trimesh(box.vertices, box.faces[:-1])  # one triangle short of closed
    open_.export(tmp_path / "open.stl")
    for name, needle in (("open.stl", "not watertight"), ("none.stl", "cannot read")):
        with pytest.raises(ConfigError) as e:
            config.load(CONFIGS / "mesh_bridge_3d.toml", [f"scene.solids.1.mesh='{tmp_path / name}'"])
        assert e.value.key == "scene.solids[1].mesh" and needle in str(e.value), str(e.value)


@pytest.mark.parametrize(("solid", "thin"), [
    ("{name = 'plate', polygon = [[5.0, 0.0], [5.1, 0.0], [5.1, 1.2], [5.0, 1.2]], z = [0.5, 2.5]}", True),
    ("{name = 'plate', polygon = [[5.0, 0.0], [5.3, 0.0], [5.3, 1.2], [5.0, 1.2]], z = [0.5, 2.5]}", False),
    ("{name = 'fin', plan = true, polygon = [[4.0, 1.4], [5.5, 1.4], [5.5, 1.55], [4.0, 1.55]], y = [0.0, 1.0]}",
     True),
    ("{name = 'fin', plan = true, polygon = [[4.0, 1.35], [5.5, 1.35], [5.5, 1.65], [4.0, 1.65]], y = [0.0, 1.0]}",
     False),
    # resting on a side wall, water on one side only: thin is allowed
    ("{name = 'ledge', plan = true, polygon = [[4.0, 0.0], [5.5, 0.0], [5.5, 0.1], [4.0, 0.1]], y = [0.0, 1.0]}",
     False),
])
def test_a_3d_solid_thinner_than_its_wall_layers_with_water_on_both_sides_is_refused(solid, thin):
    """A thickness rule in a 3-D solid's own plane (issue 38): a plate 0.1 m (1 l0) thick standing on the bed, or a
    fin 0.15 m across in plan, has water on both faces and is thinner than 2 l0 (two particles across, as a round
    pier must be): refused naming scene.solids[1].polygon and the thickness; 0.3 m thick (as pier_jam_3d's piers),
    or a thin ledge against a side wall (water on one side), is accepted."""
    sets = ["scene.timbers=[]", f"scene.solids=[{solid}]"]
    if thin:
        with pytest.raises(ConfigError) as e:
            config.load(CONFIGS / "pier_jam_3d.toml", sets)
        assert e.value.key == "scene.solids[1].polygon" and "thick near" in str(e.value)
    else:
        assert config.load(CONFIGS / "pier_jam_3d.toml", sets).scene.solids[0].name in ("plate", "fin", "ledge")


@pytest.mark.parametrize(("gap", "ok"), [(0.05, False), (0.0, True), (0.1, True), (0.2, True)])
def test_two_3d_plan_solids_a_slot_apart_are_refused_as_in_2d(gap, ok):
    """Two plan solids (0.3 m blocks over the same height) side by side across the flow: a slot narrower than one
    particle row (0.05 m at l0 = 0.1 m) would hold no water particle and split neither wall, so it is refused naming
    the second solid and the gap; touching (one wall), l0 or wider is accepted."""
    z1 = 1.0 + 0.3 + gap
    sets = ["scene.timbers=[]", "scene.solids=[{name = 'a', plan = true, polygon = [[4.0, 1.0], [4.3, 1.0], "
            "[4.3, 1.3], [4.0, 1.3]], y = [0.0, 1.0]}, {name = 'b', plan = true, polygon = [[4.0, "
            f"{z1}], [4.3, {z1}], [4.3, {z1 + 0.3}], [4.0, {z1 + 0.3}]], y = [0.0, 1.0]}}]", "particles.l0=0.1"]
    if ok:
        assert len(config.load(CONFIGS / "pier_jam_3d.toml", sets).scene.solids) == 2
    else:
        with pytest.raises(ConfigError) as e:
            config.load(CONFIGS / "pier_jam_3d.toml", sets)
        assert e.value.key == "scene.solids[2].polygon" and "gap of 0.05 m" in str(e.value), str(e.value)
