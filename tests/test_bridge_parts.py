"""The user's own bridge (issue 30): faces where the config puts them (off the lattice too), touching solids
as one wall, a drawn bridge's outcomes and summed force, timbers afloat by default, runs long enough to decide."""

import math

import numpy as np
import pytest

from mpsflood import config
from mpsflood import diagnostics as dg
from mpsflood import kinds as K
from mpsflood.events import bridge_deck
from mpsflood.scene import build, geometry
from mpsflood.scene.report import run_length, run_length_warning
from mpsflood.simulation import Simulation

from .helpers import CONFIGS

SG07 = (CONFIGS / "sg07.toml").read_text().split("[ensemble]")[0]

SMALL = """
title = "small channel"
[particles]
l0 = 0.2
[physics]
slope = 0.0333333333333333
[time]
end = {end}
output_interval = 0.1
dt_max = 0.06
[scene]
type = "channel"
[scene.channel]
length = 12.0
depth = 1.0
velocity = 3.6
[scene.inflow]
block_length = 8.0
[scene.bridge]
enabled = {deck}
x = 8.0
clearance = 1.2
length = 2.0
thickness = 0.8
[scene.outflow]
weir_height = 0.2
tank_length = 6.0
tank_depth = 2.0
removal = "past_weir"
[[scene.timbers]]
x = 5.0
length = 2.0
thickness = 0.4
specific_gravity = 0.7
"""


def _solid(sc):
    return (sc.kind == K.WALL) | (sc.kind == K.DUMMY)


def _deck_rows(sc, b):
    col = (sc.pos[:, 0] > b.x) & (sc.pos[:, 0] < b.x + b.length) & (sc.pos[:, 1] > 0.5) & _solid(sc)
    return np.unique(np.round(sc.pos[col, 1], 9))


@pytest.mark.parametrize("clearance, lowest_row", [(1.05, 1.10), (1.15, 1.20), (1.0, 1.05), (1.1, 1.15)])
def test_the_deck_soffit_is_built_at_the_clearance_given(clearance, lowest_row):
    """At l0 = 0.1 m the deck's wall rows are laid from its soffit, at clearance + (k + 1/2) l0: 1.05 m builds its
    lowest row at 1.10 m, 1.15 m at 1.20 m (before, both snapped to the lattice: 1.15 m and 1.15 m), and the
    lattice values build as before. With the water up to 1.2 m, the water under the deck keeps l0 / 2 to 3 l0 / 2
    from the soffit row (l0 on the lattice) and none is inside the deck; nothing is reported as built elsewhere."""
    cfg = config.loads(SG07.replace("clearance = 1.1", f"clearance = {clearance}"),
                       ["scene.channel.depth=1.2", "scene.channel.wall_height=3.0"])
    sc = build(cfg)
    b = cfg.scene.bridge
    rows = _deck_rows(sc, b)
    assert rows[0] == pytest.approx(lowest_row, abs=1e-9)
    assert np.allclose(np.diff(rows), 0.1)
    assert rows[-1] == pytest.approx(clearance + b.thickness - 0.05, abs=1e-9)
    x0, x1, y0, _ = sc.info["bridge"]
    assert (x0, y0) == (b.x, clearance)
    l0 = cfg.particles.l0
    under = (sc.kind == K.FLUID) & (sc.pos[:, 0] > b.x + l0) & (sc.pos[:, 0] < b.x + b.length - l0)
    top = sc.pos[under, 1].max()
    gap = lowest_row - top
    assert 0.5 * l0 < gap <= 1.5 * l0 + 1e-9
    if abs(clearance / l0 - round(clearance / l0)) < 1e-9:
        assert gap == pytest.approx(l0)
    assert not geometry.inside(geometry.rectangle(*sc.info["bridge_rect"]), sc.pos[sc.kind == K.FLUID]).any()
    assert sc.info["notes"] == []


def test_a_deck_thickness_off_the_lattice_is_reported_as_built():
    cfg = config.loads(SG07, ["scene.bridge.thickness=0.25"])
    notes = build(cfg).info["notes"]
    assert any("built at x 40 to 42, y 1.1 to 1.3 m" in n and "y 1.1 to 1.35 m" in n for n in notes), notes
    assert any("0.25 m thick, thinner than" in n for n in notes), notes


TWO_RECTS = """
[[scene.solids]]
name = "girder"
polygon = [[40.0, {gb}], [40.4, {gb}], [40.4, 1.35], [40.0, 1.35]]
bridge_part = true
[[scene.solids]]
name = "slab"
polygon = [[40.0, 1.35], [42.0, 1.35], [42.0, 1.75], [40.0, 1.75]]
bridge_part = true
"""

L_POLY = """
[[scene.solids]]
name = "bridge_l"
polygon = [[40.0, 1.05], [40.4, 1.05], [40.4, 1.35], [42.0, 1.35], [42.0, 1.75], [40.0, 1.75]]
bridge_part = true
"""


def _no_deck(text):
    return text.replace("[scene.bridge]\n", "[scene.bridge]\nenabled = false\n")


def _solid_set(sc):
    sel = _solid(sc) & (sc.pos[:, 0] > 39.0) & (sc.pos[:, 0] < 43.0) & (sc.pos[:, 1] > 0.5)
    p = np.round(sc.pos[sel], 9)
    o = np.lexsort((p[:, 1], p[:, 0]))
    return p[o], sc.kind[sel][o]


def test_touching_rectangles_are_one_wall_like_the_polygon_of_their_outline():
    """A girder rectangle under a deck rectangle, meeting at y = 1.35 m (off the lattice at l0 = 0.1 m): the same
    wall and dummy particles as the L-shaped polygon of their outline, rows every l0 through the seam (no slot),
    no fluid inside either; the bridge's outcomes are taken at the box around both parts."""
    a = build(config.loads(_no_deck(SG07) + TWO_RECTS.format(gb=1.05)))
    b = build(config.loads(_no_deck(SG07) + L_POLY))
    pa, ka = _solid_set(a)
    pb, kb = _solid_set(b)
    assert pa.shape == pb.shape and np.array_equal(pa, pb) and np.array_equal(ka, kb)
    col = np.sort(pa[np.abs(pa[:, 0] - 40.25) < 1e-6, 1])
    assert col[0] == pytest.approx(1.10) and col[-1] == pytest.approx(1.70)
    assert np.allclose(np.diff(col), 0.1)
    for sc in (a, b):
        fl = sc.pos[sc.kind == K.FLUID]
        assert not any(geometry.inside(s.vertices, fl).any() for s in sc.polygons)
    d = bridge_deck(config.loads(_no_deck(SG07) + TWO_RECTS.format(gb=1.05)))
    assert (d.x0, d.x1, d.y_under, d.y_top) == (40.0, 42.0, 1.05, 1.75)


def test_a_seam_on_a_lattice_row_gets_the_row():
    """A girder from 1.0 m (on the lattice) meeting a deck at 1.35 m: the 1.35 m row, on both faces, is built
    (before, neither solid took it and water entered the slot)."""
    sc = build(config.loads(_no_deck(SG07) + TWO_RECTS.format(gb=1.0)))
    p, _ = _solid_set(sc)
    col = np.sort(p[np.abs(p[:, 0] - 40.25) < 1e-6, 1])
    assert np.any(np.abs(col - 1.35) < 1e-9)
    assert np.all(np.diff(col) <= 0.15 + 1e-9)  # a seam between two lattices: at most 3 l0 / 2
    fl = sc.pos[sc.kind == K.FLUID]
    assert not geometry.in_union([s.vertices for s in sc.polygons], fl, 1e-7).any()


def test_overlapping_solids_in_still_water_keep_the_water_out_at_every_record():
    """Two overlapping squares (one off the lattice by l0 / 2 in x and y) under still water in a tank, l0 =
    0.04 m, 0.3 s: none at the start and, at every record, no fluid particle deeper inside either than the wall
    guard's tolerance (0.25 l0: pressure, not the guard, keeps the water off a face closer than that)."""
    text = """
title = "overlap"
[particles]
l0 = 0.04
[time]
end = 0.3
output_interval = 0.05
[scene]
type = "tank"
[scene.tank]
width = 2.0
height = 1.4
fluid_width = 2.0
fluid_height = 1.0
[[scene.solids]]
name = "a"
polygon = [[0.6, 0.3], [1.0, 0.3], [1.0, 0.7], [0.6, 0.7]]
[[scene.solids]]
name = "b"
polygon = [[0.9, 0.42], [1.3, 0.42], [1.3, 0.82], [0.9, 0.82]]
"""
    sim = Simulation(config.loads(text))
    polys = [s.vertices for s in sim.scene.polygons]
    worst = []

    fl = sim.scene.pos[sim.scene.kind == K.FLUID]
    assert not geometry.in_union(polys, fl, 1e-7).any()

    def rec(s):
        m = s.model
        fl = m.pos[m.kind == K.FLUID]
        deep = 0.0
        for v in polys:
            q = fl[geometry.inside(v, fl)]
            if len(q):
                deep = max(deep, float(geometry.boundary_distance(v, q).max()) / m.l0)
        worst.append(deep)

    sim.run(None, on_record=rec)
    assert len(worst) >= 6 and max(worst) < 0.25


def _small(deck, end, extra=""):
    return config.loads(SMALL.format(deck="true" if deck else "false", end=end) + extra)


DRAWN_DECK = """
[[scene.solids]]
name = "slab"
polygon = [[8.0, 1.2], [10.0, 1.2], [10.0, 2.0], [8.0, 2.0]]
bridge_part = true
"""

GIRDER = """
[[scene.solids]]
name = "girder"
polygon = [[8.0, 0.8], [8.8, 0.8], [8.8, 1.2], [8.0, 1.2]]
bridge_part = true
"""


def test_a_drawn_deck_builds_and_is_judged_like_the_built_in_one():
    """The deck drawn as a solid with bridge_part (scene.bridge off) builds the built-in deck's particles, and
    its outcomes are taken at the same box and discharge column."""
    a, b = _small(True, 0.2), _small(False, 0.2, DRAWN_DECK)
    sa, sb = build(a), build(b)
    assert np.array_equal(np.sort(sa.pos.view("f8,f8"), axis=0), np.sort(sb.pos.view("f8,f8"), axis=0))
    assert sa.info["bridge"] == pytest.approx(sb.info["bridge"])
    assert bridge_deck(a) == bridge_deck(b)


def test_the_bridge_force_sums_its_parts_and_every_series_is_written(tmp_path):
    """The built-in deck plus a girder (bridge_part): bridge_force_x/_y at each record is the deck's face force
    plus the girder's (girder_force_x/_y is kept); the outcomes are detected at the box around both (soffit at
    the girder's 0.8 m); the discharge series are there, with a NaN _FillValue; a channel without a bridge
    writes no bridge series."""
    netCDF4 = pytest.importorskip("netCDF4")
    from mpsflood.output.netcdf import Writer

    cfg = _small(True, 0.3, GIRDER)
    sim = Simulation(cfg)
    deck_only = []

    def rec(s):
        m = s.model
        deck_only.append(dg.bridge_force(m.p, s.scene.bridge_index, s.scene.bridge_normal, m.l0))

    w = Writer(tmp_path / "g.nc", cfg, sim.scene, len(sim.scene.bodies))
    sim.run(w, on_record=rec)
    out = w.write_events(cfg)
    w.close()
    assert out is not None and math.isfinite(out.peak_bridge_force) and out.peak_bridge_force > 0
    with netCDF4.Dataset(tmp_path / "g.nc") as ds:
        fx = ds["bridge_force_x"][1:]  # on_record sees the records after the first
        gx = ds["girder_force_x"][1:]
        d = np.array(deck_only)
        assert np.allclose(fx, d[:, 0] + gx, rtol=1e-12, atol=1e-9)
        assert np.abs(gx).max() > 0
        assert np.isnan(ds["discharge_under"]._FillValue) and np.isfinite(ds["discharge_under"][:]).all()
        assert np.isnan(ds["ckpt_p"]._FillValue)
    assert bridge_deck(cfg).y_under == 0.8
    cfg = config.loads(SMALL.format(deck="false", end=0.1))
    sim = Simulation(cfg)
    w = Writer(tmp_path / "n.nc", cfg, sim.scene, len(sim.scene.bodies))
    sim.run(w)
    assert w.write_events(cfg) is None
    w.close()
    with netCDF4.Dataset(tmp_path / "n.nc") as ds:
        assert not {"bridge_force_x", "discharge_under", "discharge_over"} & set(ds.variables)


def test_the_2d_bridge_force_is_also_written_as_its_mean_over_the_steps_since_the_last_record(tmp_path):
    """bridge_force_mean_x/_y (2-D, as a 3-D channel's bridge_part_force_mean): the bridge's pressure force (the
    deck's and the girder's) averaged over the steps since the previous record, the record's own at the first.
    The small channel with the girder to 0.3 s: each record's mean is the dt-weighted mean of the force after
    each of its steps, computed here from a second run of the same steps (to 1e-9); the outcomes hold
    peak_bridge_force_mean beside peak_bridge_force."""
    netCDF4 = pytest.importorskip("netCDF4")
    from mpsflood.output.netcdf import Writer
    from mpsflood.simulation import bridge_force_2d

    cfg = _small(True, 0.3, GIRDER)
    sim = Simulation(cfg)
    w = Writer(tmp_path / "g.nc", cfg, sim.scene, len(sim.scene.bodies))
    sim.run(w)
    out = w.write_events(cfg)
    w.close()
    sim = Simulation(_small(True, 0.3, GIRDER))
    m = sim.model
    sums, spans, t_next = [np.zeros(2)], [0.0], 0.1
    while m.t < 0.3 - 1e-9:  # the run loop's steps: the stable dt, cut to the records
        dt = m.stable_dt()
        n = max(int(np.ceil((t_next - m.t) / dt - 1e-9)), 1)
        dt = (t_next - m.t) / n
        m.step(dt)
        sums[-1] += dt * np.array(bridge_force_2d(m, sim.scene))
        spans[-1] += dt
        if m.t >= t_next - 1e-12:
            m.t = t_next
            t_next += 0.1
            sums.append(np.zeros(2))
            spans.append(0.0)
    with netCDF4.Dataset(tmp_path / "g.nc") as ds:
        mean = np.column_stack([np.asarray(ds[f"bridge_force_mean_{a}"][:], float) for a in "xy"])
        inst = np.column_stack([np.asarray(ds[f"bridge_force_{a}"][:], float) for a in "xy"])
        assert ds["bridge_force_mean_x"].units == "N m-1"
        assert float(ds["peak_bridge_force_mean"][...]) == pytest.approx(out.peak_bridge_force_mean)
    assert mean.shape == (4, 2)
    np.testing.assert_array_equal(mean[0], inst[0])
    for k in (1, 2, 3):
        np.testing.assert_allclose(mean[k], sums[k - 1] / spans[k - 1], rtol=1e-9, atol=1e-6)
    assert np.isfinite(out.peak_bridge_force_mean) and out.peak_bridge_force_mean > 0


@pytest.mark.parametrize("sg", [0.5, 0.7])
def test_a_placed_timber_without_y_starts_afloat(sg):
    """No y: the centroid at h - sg t + t / 2 (the Archimedes draft of a level rectangle, h = 1 m, t = 0.4 m)."""
    cfg = config.loads(SMALL.format(deck="true", end=0.1).replace("specific_gravity = 0.7",
                                                                    f"specific_gravity = {sg}"))
    assert cfg.scene.timbers[0].y == pytest.approx(1.0 - sg * 0.4 + 0.2, abs=1e-12)


def test_a_run_too_short_to_judge_the_last_timber_is_warned():
    """sg07's last timber (downstream end at 23.5 m) reaches the deck (x = 40 m) at 3.6 m/s after 4.58 s and must
    be held for events.jam_duration = 1 s: a run to 4 s is warned (run to 5.6 s), 6.2 s is not."""
    need, k, arrive = run_length(config.loads(SG07))
    assert k == 4 and arrive == pytest.approx(16.5 / 3.6) and need == pytest.approx(16.5 / 3.6 + 1.0)
    assert run_length_warning(config.loads(SG07)) == []
    w = run_length_warning(config.loads(SG07, ["time.end=4"]))
    assert len(w) == 1 and "timber 4" in w[0] and "time.end >= 5.6 s" in w[0]


def test_an_off_lattice_tank_wall_stands_where_the_config_puts_it():
    """martin_moyce's tank is 0.3 m wide at l0 = 0.001905 m (157.5 l0): its right wall's first row is at
    0.3 m + l0 / 2, not 0.04 um inside the tank."""
    cfg = config.load(CONFIGS / "martin_moyce.toml")
    sc = build(cfg)
    l0 = cfg.particles.l0
    right = sc.pos[_solid(sc) & (sc.pos[:, 0] > 0.15) & (sc.pos[:, 1] > 0), 0]
    assert right.min() == pytest.approx(0.3 + 0.5 * l0, abs=1e-12)
    assert sc.pos[sc.kind == K.FLUID, 0].max() < 0.3


def test_pvd_times_are_clean():
    from mpsflood.output.vtk import clean_digits

    assert clean_digits([0.0, 0.1, 0.30000000000000004]) == 1
    assert round(0.30000000000000004, clean_digits([0.30000000000000004, 0.05])) == 0.3


@pytest.mark.long
def test_one_point_ensemble_plots_its_probabilities_as_bars(tmp_path):
    """An ensemble without a sweep: fragility.png shows P(jam), P(blocked), P(overtopped) with their intervals as
    bars (before: against a meaningless 'grid point' axis from -0.01 to 0.01), peaks.png its members."""
    pytest.importorskip("distributed")
    from PIL import Image

    from .helpers import ROOT
    from .test_cli import mpsflood

    text = (ROOT / "tests" / "data" / "ensemble_tiny.toml").read_text()
    text = text[:text.index('[[ensemble.vary]]\nkey = "time.dt_min"')]
    cfg = tmp_path / "one.toml"
    cfg.write_text(text)
    r = mpsflood("ensemble", str(cfg), "-o", str(tmp_path / "e"), "--workers", "1", "--no-progress", "--set",
                 "time.end=0.2")
    assert r.returncode == 0, r.stderr
    r = mpsflood("plot", str(tmp_path / "e" / "ensemble.nc"), "-o", str(tmp_path / "p"))
    assert r.returncode == 0, r.stderr
    for name in ("fragility.png", "peaks.png"):
        with Image.open(tmp_path / "p" / name) as im:
            assert im.size[0] > 500 and im.size[1] > 300
