"""The drift supply (``[scene.timber_supply]``, mpsflood/scene/supply.py, mpsflood/physics/supply.py): a supplied
timber appears at its release time with its drawn size and floats at its Archimedes draft; the draws are
reproducible with the seed; a channel supply drifts with the flow and resumes bit for bit; bad supplies are
refused before anything runs, naming the key."""

import math

import netCDF4
import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.config import ConfigError
from mpsflood.runner import run_to_file
from mpsflood.scene import build
from mpsflood.scene.supply import draws, release_times, segment_draft
from mpsflood.scene.timbers import round_offsets
from mpsflood.simulation import Simulation

from .helpers import CONFIGS, column_top, small_tank3d

TANK = """
title = "tank with a supply"
[particles]
l0 = 0.04
[time]
end = {end}
output_interval = 0.05
[scene]
type = "tank"
[scene.tank]
width = 2.0
height = 1.4
fluid_width = 2.0
fluid_height = 0.8
[scene.timber_supply]
"""

RELEASE = 0.3
TIMBER = f"""times = [{RELEASE}]
length = [0.8, 1.2]
thickness = [0.3, 0.4]
specific_gravity = [0.6, 0.8]
seed = 7
"""


def _tank(supply, end=3.0):
    return config.loads(TANK.format(end=end) + supply)


def test_supplied_timber_appears_at_its_release_time_with_its_drawn_size_and_floats():
    """One timber drawn (seed 7) from length 0.8-1.2 m, thickness 0.3-0.4 m, sg 0.6-0.8, released at t = 0.3 s into
    still water 0.8 m deep (l0 = 0.04 m) at its default place: floating at its Archimedes draft.

    - before 0.3 s its particles are DORMANT in every record and timber_x is NaN; from the 0.3 s record on they
      are TIMBER (the release waits for no one: the footprint holds only water, which is displaced);
    - its particles are round(L / l0) x round(T / l0) of the drawn L x T, and their extent (+ l0) is within one
      l0 of the drawn size;
    - over 1.5-3 s its mean draft (undisturbed surface, 0-0.3 m, minus its bottom) is the Archimedes draft
      sg x (particle thickness) within 5 % (measured: 0.257 m against 0.258 m), and it stays level within 2 deg."""
    cfg = _tank(TIMBER)
    (d,) = draws(cfg)
    assert 0.8 <= d.length <= 1.2 and 0.3 <= d.thickness <= 0.4 and 0.6 <= d.specific_gravity <= 0.8
    sim = Simulation(cfg)
    m = sim.model
    b = m.timbers.bodies[0]
    l0 = m.l0
    nx, ny = round(d.length / l0), round(d.thickness / l0)
    assert len(b.index) == nx * ny
    ext = b.q0.max(axis=0) - b.q0.min(axis=0) + l0
    assert abs(ext[0] - d.length) <= l0 and abs(ext[1] - d.thickness) <= l0
    fluid0 = int(np.count_nonzero(m.kind == K.FLUID))
    out = []

    def rec(s):
        mm = s.model
        kinds = set(np.unique(mm.kind[b.index]).tolist())
        x = s.record()["timber_x"][0]
        surf = column_top(mm.pos, mm.kind, l0, 0.0, 0.3) + 0.5 * l0
        out.append((mm.t, kinds, x, surf - (b.centre[1] - 0.5 * ny * l0), b.angle))

    sim.run(None, on_record=rec)
    for t, kinds, x, _, _ in out:
        if t < RELEASE - 1e-9:
            assert kinds == {K.DORMANT} and math.isnan(x), t
        else:
            assert kinds == {K.TIMBER} and math.isfinite(x), t
    assert m.supply.displaced > 0 and np.count_nonzero(m.kind == K.FLUID) == fluid0 - m.supply.displaced
    late = np.array([(dr, a) for t, _, _, dr, a in out if t >= 1.5 - 1e-9])
    target = d.specific_gravity * ny * l0
    assert abs(late[:, 0].mean() / target - 1) < 0.05, (late[:, 0].mean(), target)
    assert np.degrees(np.abs(late[:, 1])).max() < 2.0


def test_draws_are_reproducible_with_the_seed_and_follow_the_schedule():
    """Same seed, same timbers; another seed, others; timber k's draws do not depend on the count (the first 5 of
    20 are the 5 of a count of 5); every value lies in its range and both shapes occur (20 draws); the rate
    schedule is start + k / rate up to until; times are cut at until."""
    sup = ('rate = 4.0\nstart = 0.5\ncount = {n}\nshapes = ["rectangle", "round"]\nlength = [0.4, 0.8]\n'
           'thickness = [0.16, 0.24]\ndiameter = [0.16, 0.3]\nspecific_gravity = [0.4, 0.9]\n'
           'angle = [-0.2, 0.2]\nseed = {seed}\nx = 1.0\ny = 0.9\n')
    a = draws(_tank(sup.format(n=20, seed=11)))
    assert a == draws(_tank(sup.format(n=20, seed=11)))
    assert draws(_tank(sup.format(n=5, seed=11))) == a[:5]
    b = draws(_tank(sup.format(n=20, seed=12)))
    assert [x.specific_gravity for x in a] != [x.specific_gravity for x in b]
    assert {x.shape for x in a} == {"rectangle", "round"}
    for x in a:
        assert 0.4 <= x.specific_gravity <= 0.9 and -0.2 <= x.angle <= 0.2
        if x.shape == "round":
            assert 0.16 <= x.diameter <= 0.3
        else:
            assert 0.4 <= x.length <= 0.8 and 0.16 <= x.thickness <= 0.24
    np.testing.assert_allclose([x.time for x in a], 0.5 + np.arange(20) / 4.0)
    c = _tank("rate = 2.0\nstart = 0.25\nuntil = 1.3\nlength = [0.5, 0.5]\n").scene.timber_supply
    np.testing.assert_allclose(release_times(c), [0.25, 0.75, 1.25])
    c = _tank("times = [0.1, 0.5, 2.0]\nuntil = 1.0\nlength = [0.5, 0.5]\n").scene.timber_supply
    assert release_times(c) == [0.1, 0.5]


def test_supplied_round_timbers_have_the_particles_of_their_drawn_diameter():
    """Each supplied round timber is the l0 grid within its drawn diameter (round_offsets), every particle within
    D / 2 of its centre and the extent (+ l0) within one l0 of D; a supplied timber's particles come after every
    other particle, DORMANT, at the release point; the default place floats it at its disk draft."""
    cfg = _tank('count = 4\nrate = 1.0\nshapes = ["round"]\ndiameter = [0.2, 0.4]\nseed = 5\n')
    sc = build(cfg)
    ds = draws(cfg)
    assert sc.supply == [(d.time, k) for k, d in enumerate(ds)]
    first = sc.bodies[0].index[0]
    assert np.all(sc.kind[first:] == K.DORMANT) and np.all(sc.kind[:first] != K.DORMANT)
    for d, b in zip(ds, sc.bodies, strict=True):
        assert len(b.index) == len(round_offsets(d.diameter, 0.04))
        r = np.hypot(*b.q0.T)
        assert r.max() <= 0.5 * d.diameter + 1e-9
        assert abs(2 * r.max() + 0.04 - d.diameter) <= 0.04
        assert d.y == pytest.approx(0.8 - segment_draft(d.diameter, d.specific_gravity) + 0.5 * d.diameter)
        np.testing.assert_allclose(sc.pos[b.index].mean(axis=0), [d.x, d.y], atol=1e-9)


CHANNEL = ["time.output_interval=0.1", "scene.channel.length=20", "scene.bridge.x=12", "scene.inflow.block_length=5",
           "scene.outflow.tank_length=5"]
CHANNEL_SUPPLY = """
[scene.timber_supply]
times = [0.1, 0.2]
length = [1.0, 1.4]
thickness = [0.3, 0.4]
specific_gravity = [0.5, 0.8]
seed = 2
"""


def test_channel_supply_drifts_with_the_flow_waits_for_a_clear_place_and_resumes_bit_for_bit(tmp_path):
    """The shortened paper channel (20 m, l0 = 0.1 m, 3.6 m/s) with timbers due at 0.1 s and 0.2 s (lengths
    1.0-1.4 m): the first is released at 0.1 s, 1 m + half the longest drawn length downstream of the inflow line
    (within 0.1 m of that place carried at 3.6 m/s to the next record); the second waits while the first still
    lies within l0 of its footprint (DORMANT, NaN in timber_x at 0.2 and 0.3 s) and appears later, clear of it
    (a gap between their boxes). Both drift at the flow's speed (timber_u 3.6 m/s within 10 % at every record
    after release). A run stopped at 0.3 s (the second timber waiting) and resumed to 0.6 s ends bit for bit where
    the uninterrupted run does (particles, timber series, checkpoint, supply state); the particle dimension is the
    scene's; n_removed counts only the outflow, not the water displaced by releases."""
    text = (CONFIGS / "channel.toml").read_text() + CHANNEL_SUPPLY
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    ck = ["output.checkpoint_every=3"]  # a checkpoint at 0.3 s, the second timber still waiting
    cfg = config.loads(text, CHANNEL + ck + ["time.end=0.6"])
    assert run_to_file(cfg, full).exit_code == 0
    assert run_to_file(config.loads(text, CHANNEL + ck + ["time.end=0.3"]), part).exit_code == 0
    assert run_to_file(cfg, part, resume=True).exit_code == 0
    d1, d2 = draws(cfg)
    assert d1.x == d2.x == pytest.approx(1.0 + max(0.05 * round(e.length / 0.1) for e in (d1, d2)))
    with netCDF4.Dataset(full) as a, netCDF4.Dataset(part) as b:
        assert len(a["time"]) == len(b["time"]) == 7
        for name in ("x", "y", "u", "v", "p", "kind", "depth", "timber_x", "timber_y", "timber_u", "n_removed"):
            np.testing.assert_array_equal(a[name][:], b[name][:], err_msg=name)
        np.testing.assert_array_equal(a["ckpt_pos"][:], b["ckpt_pos"][:])
        np.testing.assert_array_equal(a["ckpt_supply"][:], b["ckpt_supply"][:])
        assert len(a.dimensions["particle"]) == len(build(cfg).pos)
        assert a["kind"].flag_meanings.split()[K.DORMANT] == "dormant"
        assert len(a.dimensions["timber"]) == 2 and len(a["timber_fate"][:]) == 2
        t = np.round(np.asarray(a["time"][:]), 9)
        body = np.asarray(a["body"][:])
        kind = np.asarray(a["kind"][:])
        tx = np.ma.filled(a["timber_x"][:], np.nan)
        tu = np.ma.filled(a["timber_u"][:], np.nan)
        out = [np.all(kind[:, body == k] == K.TIMBER, axis=1) for k in (0, 1)]
        for k in (0, 1):
            assert np.all(out[k] | np.all(kind[:, body == k] == K.DORMANT, axis=1))
            assert np.array_equal(out[k], np.isfinite(tx[:, k]))
            assert np.all(np.abs(tu[out[k], k] / 3.6 - 1) < 0.10), tu[:, k]
        np.testing.assert_array_equal(out[0], t >= 0.1)
        assert not out[1][t <= 0.3].any() and out[1][-1]
        first = int(np.flatnonzero(out[0])[0])
        assert abs(tx[first, 0] - (d1.x + 3.6 * (t[first] - 0.1))) < 0.1
        j = int(np.flatnonzero(out[1])[0])
        assert (tx[j, 0] - 0.05 * round(d1.length / 0.1)) - (tx[j, 1] + 0.05 * round(d2.length / 0.1)) > 0
        removed = np.asarray(a["n_removed"][:])
        assert removed[-1] == np.count_nonzero(kind[-1] == K.REMOVED) - int(a["ckpt_supply"][:].max(axis=0)[0])


SUP = "[scene.timber_supply]\n"
BAD = [
    ("rate-and-times", "rate = 1.0\ncount = 2\ntimes = [0.5]\n", "scene.timber_supply.times", "not both"),
    ("neither", "seed = 3\n", "scene.timber_supply.rate", "missing"),
    ("rate-without-end", "rate = 1.0\n", "scene.timber_supply.until", "needs an end"),
    ("lo-above-hi", "times = [0.5]\nlength = [1.0, 0.5]\n", "scene.timber_supply.length", "lo <= hi"),
    ("range-out-of-bounds", "times = [0.5]\nthickness = [0.0, 0.3]\n", "scene.timber_supply.thickness", "(0, 10]"),
    ("sinks", "times = [0.5]\nspecific_gravity = [0.8, 1.0]\n", "scene.timber_supply.specific_gravity", "sinks"),
    ("too-thin", "times = [0.5]\nthickness = [0.05, 0.3]\n", "scene.timber_supply.thickness", "2 l0"),
    ("round-too-small", 'times = [0.5]\nshapes = ["round"]\ndiameter = [0.1, 0.3]\n', "scene.timber_supply.diameter",
     "3 l0"),
    ("bad-shape", 'times = [0.5]\nshapes = ["square"]\n', "scene.timber_supply.shapes", "'rectangle'"),
    ("times-unsorted", "times = [0.5, 0.2]\n", "scene.timber_supply.times", "ascending"),
    ("too-many", "rate = 50.0\nuntil = 100.0\n", "scene.timber_supply.rate", "at most 1000"),
    ("nothing-released", "rate = 1.0\nstart = 2.0\nuntil = 1.0\n", "scene.timber_supply.until", "releases nothing"),
    ("outside", "times = [0.5]\nx = 0.3\nlength = [1.0, 1.0]\n", "scene.timber_supply.x", "inside the tank"),
    ("under-the-bed", "times = [0.5]\ny = 0.1\n", "scene.timber_supply.y", "above the bed"),
    ("into-a-solid", "times = [0.5]\nx = 1.0\ny = 0.5\nlength = [0.6, 0.6]\n", "scene.timber_supply.x",
     "into scene.solids[1]"),
]


@pytest.mark.parametrize("case_id, body, key, needle", BAD, ids=[b[0] for b in BAD])
def test_bad_supplies_are_refused_with_the_key(case_id, body, key, needle):
    extra = ('[[scene.solids]]\nname = "block"\npolygon = [[0.8, 0.3], [1.2, 0.3], [1.2, 0.6], [0.8, 0.6]]\n'
             if case_id == "into-a-solid" else "")
    text = TANK.format(end=1.0).replace(SUP, "") + extra + SUP + body
    with pytest.raises(ConfigError) as e:
        config.loads(text)
    msg = str(e.value)
    assert e.value.key == key and "\n" not in msg and "allowed" in msg, msg
    assert needle in msg, msg


def test_a_supply_into_the_deck_is_refused_by_the_cli_with_exit_2(tmp_path):
    """A channel supply released at the bridge deck: `mpsflood check` exits 2 with one line naming the key."""
    from .test_config import cli

    path = tmp_path / "deck.toml"
    path.write_text((CONFIGS / "channel.toml").read_text() + SUP + "times = [0.5]\nx = 41.0\ny = 1.2\n")
    r = cli("check", path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "scene.timber_supply.x" in lines[0] and "deck" in lines[0], lines


def test_a_scene_without_a_supply_has_no_dormant_particles_and_no_supply_state():
    """Without [scene.timber_supply] nothing of the supply is built: no DORMANT particle, no Supply object."""
    sim = Simulation(config.load(CONFIGS / "archimedes.toml"))
    assert sim.scene.supply is None and sim.model.supply is None
    assert not np.any(sim.model.kind == K.DORMANT)


def test_a_dormant_supply_changes_nothing_before_its_first_release():
    """Still water 0.8 m deep with a timber already floating (configs like archimedes.toml, l0 = 0.04 m): with a
    supply due at 5 s the first 0.3 s are bit for bit those of the run without it (positions, velocities and
    pressures of every particle both runs have, the timber's track): dormant particles are out of every kernel."""
    tb = "[[scene.timbers]]\nx = 1.0\ny = 0.7\nlength = 0.8\nthickness = 0.2\nspecific_gravity = 0.6\nu = 0.0\n"
    base = TANK.format(end=0.3).replace(SUP, "") + tb
    runs = []
    for text in (base, base + SUP + "times = [5.0]\nx = 0.4\nlength = [0.4, 0.6]\nthickness = [0.2, 0.3]\n"):
        sim = Simulation(config.loads(text))
        sim.run(None)
        runs.append(sim)
    a, b = (s.model for s in runs)
    n = a.n
    assert b.n > n and np.all(b.kind[n:] == K.DORMANT)
    for name in ("pos", "vel", "p"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name)[:n], err_msg=name)
    np.testing.assert_array_equal(a.timbers.bodies[0].centre, b.timbers.bodies[0].centre)
    assert math.isnan(b.timbers.state()["timber_x"][1])


# --- the drift supply in 3-D (issue 37): the same draws, with the width, yaw and place across drawn too -----------
TANK3D = small_tank3d("""[scene.timber_supply]
times = [{release}]
length = [0.4, 0.48]
thickness = [0.16, 0.2]
specific_gravity = [0.5, 0.5]
yaw = [0.3, 1.2]
z = [0.35, 0.45]
seed = 5
""", end="{end}", title="3-D tank with a supply")


def test_3d_draws_share_the_2d_numbers_and_add_width_yaw_and_z_within_their_ranges():
    """Timber k's 3-D draws are its 2-D draws (length, thickness, sg, angle: the same generator, the same order)
    with the width (default: its thickness), the yaw and z drawn after them, each within its range; the default
    place across is where the turned timber fits, clear of the walls by l0 / 2."""
    c3 = config.loads(TANK3D.format(end=1.0, release=0.2).replace("seed = 5", "seed = 5\ncount = 1"))
    c2 = _tank("times = [0.2]\nlength = [0.4, 0.48]\nthickness = [0.16, 0.2]\nspecific_gravity = [0.5, 0.5]\n"
               "seed = 5\n")
    (d3,), (d2,) = draws(c3), draws(c2)
    assert (d3.length, d3.thickness, d3.specific_gravity, d3.angle) == (d2.length, d2.thickness,
                                                                         d2.specific_gravity, d2.angle)
    assert d3.width == d3.thickness and 0.3 <= d3.yaw <= 1.2 and 0.35 <= d3.z <= 0.45
    wide = config.loads(TANK3D.format(end=1.0, release=0.2).replace("z = [0.35, 0.45]\n", ""))
    for d in draws(wide):
        from mpsflood.scene.timbers import half_sizes, orientation

        hz = float(np.abs(orientation(d))[2] @ half_sizes(d, 0.04))
        assert hz + 0.02 - 1e-9 <= d.z <= 0.8 - hz - 0.02 + 1e-9


def test_3d_supplied_log_is_released_afloat_with_its_drawn_heading_and_stays_afloat():
    """A box log drawn (seed 5) 0.40-0.48 m long, 0.16-0.20 m thick, sg 0.5, yaw 0.3-1.2 rad, z 0.35-0.45 m,
    released at t = 0.2 s into still water 0.4 m deep in a 3-D tank (l0 = 0.04 m):

    - DORMANT with NaN timber_x before 0.2 s, TIMBER from the 0.2 s record on; the fluid it displaced is gone
      from the count (fluid after = fluid before - displaced, exactly), and about its submerged volume: within
      25 % of sg x (particle volume) / l0^3;
    - at release its heading is the drawn yaw (1e-9) and its centre the drawn z;
    - released at its Archimedes draft, it stays afloat: its mean centroid height over 0.8-1.5 s within 0.5 l0 of
      the release height, and its heading within 3 degrees of the drawn yaw (still water turns nothing).
    Measured: 169 displaced against 150; the centroid 0.40 l0 below its release height (the coarse 3-D draft's
    excess, as in tests/test_3d_timbers.py); the heading within 2.2 degrees."""
    from mpsflood.scene.timbers import half_sizes

    cfg = config.loads(TANK3D.format(end=1.5, release=0.2))
    (d,) = draws(cfg)
    sim = Simulation(cfg)
    m = sim.model
    b = m.timbers.bodies[0]
    fluid0 = int(np.count_nonzero(m.kind == K.FLUID))
    y_release = b.centre[1]
    out = []

    def rec(s):
        r = s.record()
        out.append((s.model.t, set(np.unique(s.model.kind[b.index]).tolist()), r["timber_x"][0], r["timber_y"][0],
                    r["timber_z"][0], r["timber_yaw"][0]))

    sim.run(None, on_record=rec)
    for t, kinds, x, *_ in out:
        if t < 0.2 - 1e-9:
            assert kinds == {K.DORMANT} and math.isnan(x), t
        else:
            assert kinds == {K.TIMBER} and math.isfinite(x), t
    first = next(o for o in out if o[0] >= 0.2 - 1e-9)
    assert abs(first[5] - d.yaw) < 1e-9 and abs(first[4] - d.z) < 1e-9
    assert np.count_nonzero(m.kind == K.FLUID) == fluid0 - m.supply.displaced
    vol = float(np.prod(2 * half_sizes(d, m.l0)))
    assert abs(m.supply.displaced / (d.specific_gravity * vol / m.l0 ** 3) - 1) < 0.25, m.supply.displaced
    late = np.array([(y, yaw) for t, _, _, y, _, yaw in out if t >= 0.8 - 1e-9])
    assert abs(late[:, 0].mean() - y_release) < 0.5 * m.l0, (late[:, 0].mean(), y_release)
    assert np.degrees(np.abs(late[:, 1] - d.yaw)).max() < 3.0


def test_a_range_key_takes_one_number_as_a_fixed_value():
    """A range [lo, hi] (the supply's length, say) given one number v is [v, v]: every drawn timber then has that
    length; a string is refused naming the key and the allowed forms."""
    from mpsflood.config import ConfigError

    cfg = config.load(CONFIGS / "drift_supply.toml", ["scene.timber_supply.length=1.5"])
    assert cfg.scene.timber_supply.length == [1.5, 1.5]
    with pytest.raises(ConfigError) as e:
        config.load(CONFIGS / "drift_supply.toml", ["scene.timber_supply.length='long'"])
    assert e.value.key == "scene.timber_supply.length" and "one number v for [v, v]" in str(e.value)
