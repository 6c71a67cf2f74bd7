"""The paper's channel: uniform approach flow, conservation of particles and water, sg07 depth regression."""

import functools
from pathlib import Path

import numpy as np
import pytest

from mpsflood import diagnostics as dg
from mpsflood import kinds as K

from .helpers import run

DATA = Path(__file__).parent / "data"


@pytest.mark.long
def test_uniform_approach_flow_without_timbers():
    """Bed resistance (Manning n = 0.051) holds the flow uniform: from 10 m below the inflow to the bridge,
    depth 1.0 +- 0.05 m and depth-mean velocity 3.6 +- 0.2 m/s at every 0.5 m station, for the whole run.

    Stations are averaged over 2 m (four 0.5 m stations) to filter the lattice quantum of the area depth
    (one particle per 0.5 m station is 0.02 m of depth)."""
    worst = {"h": 0.0, "u": 0.0}

    def rec(sim):
        m = sim.model
        st = sim.scene.stations
        sel = (st >= 10.0) & (st <= sim.cfg.scene.bridge.x)
        h = dg.depth_profile(m.pos, m.kind, st, sim.station_dx, m.l0)[sel]
        u = dg.depth_mean_velocity(m.pos, m.vel, m.kind, st, sim.station_dx)[sel]
        k = len(h) // 4 * 4
        h = h[:k].reshape(-1, 4).mean(axis=1)
        u = u[:k].reshape(-1, 4).mean(axis=1)
        worst["h"] = max(worst["h"], float(np.abs(h - 1.0).max()))
        worst["u"] = max(worst["u"], float(np.abs(u - 3.6).max()))

    run("channel.toml", "time.output_interval=0.2", on_record=rec)
    assert worst["h"] < 0.05, worst
    assert worst["u"] < 0.2, worst


def test_particles_and_water_are_conserved_with_inflow_and_outflow():
    """No particle is dropped: fluid + inflow wall + removed stays constant; the fluid gained equals the
    particles the soluble wall dissolved; the measured inflow discharge is U h = 3.6 m^2/s within 3 %."""
    q = []

    def rec(sim):
        m = sim.model
        if m.t > 0:
            q.append(dg.discharge(m.pos, m.vel, m.kind, 0.5, 1.5, m.l0))

    sim, _ = run("channel.toml", "time.end=1.0", "time.output_interval=0.1", on_record=rec)
    m = sim.model
    k0 = sim.scene.kind
    mov0 = np.count_nonzero(np.isin(k0, [K.FLUID, K.INFLOW]))
    mov1 = np.count_nonzero(np.isin(m.kind, [K.FLUID, K.INFLOW, K.REMOVED]))
    assert mov0 == mov1
    gained = np.count_nonzero(m.kind == K.FLUID) + np.count_nonzero(m.kind == K.REMOVED) - np.count_nonzero(
        k0 == K.FLUID)
    assert gained == m.inflow.converted
    assert abs(np.mean(q) / 3.6 - 1) < 0.03


def _load_reference(name="sg07_depth_1p5s.csv"):
    rows = [line for line in (DATA / name).read_text().splitlines() if not line.startswith("#")]
    head = rows[0].split(",")
    st = np.array([float(v) for v in head[1:]])
    a = np.array([[float(v) for v in r.split(",")] for r in rows[1:]])
    return st, a


def test_sg07_depth_profiles_match_stored_reference():
    """A short sg07 run (to t = 1.5 s) against stored profiles (tests/data, `make regen-reference`).

    Tolerance: 0.12 m at any station and record, 0.01 m RMS: three and four times the scatter measured against
    a run with a tighter pressure tolerance (max 0.040 m, RMS 0.0026 m; in the data file's header). The area
    depth moves in steps of 0.02 m (one particle in a 0.5 m station), so single stations scatter by a few
    particles, while a real change of the flow (a 5 % depth change is 0.05 m over many stations) fails the
    RMS bound.

    sg07 removes particles 1 m past the weir (scene.outflow.removal = 'past_weir'). The removal itself changes
    nothing upstream (the flow over the weir is supercritical): at an equal time step the profiles of 'past_weir'
    and 'tank_end' differ by 0.34 cm RMS, the solver scatter. The time step does change them: without the jet
    in the tank dt is set by the flow upstream (about twice as large), and the profiles move by 1.2 cm RMS
    from the full-tank reference (tests/data/sg07_tank_end_depth_1p5s.csv), so the default has its own file.
    """
    sim = _check_against_reference()
    m = sim.model
    assert sim.cfg.scene.outflow.removal == "past_weir" and m.outflow.removed > 100
    x_line = m.outflow.x_remove
    assert x_line < sim.scene.bounds[1] - 20.0  # the line is in the tank, not at its far end
    # nothing mobile is left beyond the line but what crossed it since the last neighbour-list rebuild
    assert np.count_nonzero((m.kind == K.FLUID) & (m.pos[:, 0] > x_line + 0.5)) == 0


def _check_against_reference(*overrides, reference="sg07_depth_1p5s.csv"):
    st_ref, ref = _load_reference(reference)
    got = []

    def rec(sim):
        m = sim.model
        got.append(dg.depth_profile(m.pos, m.kind, sim.scene.stations, sim.station_dx, m.l0))

    sim, _ = run("sg07.toml", "time.end=1.5", "time.output_interval=0.1", *overrides, on_record=rec)
    got = np.array(got)
    assert np.allclose(sim.scene.stations, st_ref)
    assert got.shape == ref[:, 1:].shape
    diff = got - ref[:, 1:]
    assert np.abs(diff).max() <= 0.12
    assert np.sqrt(np.mean(diff ** 2)) <= 0.01
    return sim


def test_still_water_in_the_tank_changes_nothing_upstream_of_the_weir():
    """The approach flow is supercritical (Fr 1.15) and falls freely over the weir, so nothing downstream can
    reach the channel: with 1.5 m of still water in the tank (scene.outflow.tank_fill, 19,515 particles in all,
    the paper's count of about 20,000) sg07's depth profiles to 1.5 s match the stored ones (of the empty tank)
    within the regression tolerance above; the tank water stays in the tank."""
    sim = _check_against_reference("scene.outflow.tank_fill=1.5", "scene.outflow.removal=tank_end",
                                   reference="sg07_tank_end_depth_1p5s.csv")
    m = sim.model
    assert m.n == 19515
    tank = (m.kind == K.FLUID) & (m.pos[:, 0] > sim.cfg.scene.channel.length)
    assert np.count_nonzero(tank) >= 30 / 0.1 * 1.5 / 0.1


# --- the paper's cases over placements (issue 27) --------------------------------------------------------------
# One run of a channel case is a draw: its outcome turns on centimetres (a timber's top clears the deck by about
# 2 cm) and on contact pressure spikes, so a change of round-off may flip it. These tests run each case's own
# [ensemble] (8 placements, each timber's x drawn within +-0.1 m; mpsflood.bench.paper_cases) and assert what held
# in every placement (or, where a count is asserted, with a margin on the 8-placement counts of
# benchmarks/results/paper_cases.md, default scheme).
@functools.cache
def _placements(case):
    from mpsflood.bench.paper_cases import SETTINGS, paper_case_ensembles

    (row,) = paper_case_ensembles((case,), settings=SETTINGS[:1], log=None)
    assert row["completed"] == row["members"] == 8, [o.get("status") for o in row["outcomes"]]
    return row


@pytest.mark.slow
def test_sg07_all_timbers_pass_under_the_bridge():
    """Paper, Fig. 2: with specific gravity 0.7 all four timbers go through under the deck in every placement (by
    the end, 6.2 s, every timber centre past the deck's upstream edge and below its underside, none ever on top
    of the deck), never jammed, and the deck overtopped (8 of 8 on the bench)."""
    row = _placements("sg07")
    assert row["through"] == 8 and row["jam"] == 0
    assert row["overtopped"] == 8


@pytest.mark.slow
def test_sg07_jam_raises_the_upstream_depth_and_carries_timbers_3_and_4_over_the_deck():
    """Paper, Fig. 3: fixing timbers 1 and 2 at 2.2 s dams the flow: in every placement a jam, water over the
    deck (overtopped) and a backwater peak above 1.1 m (10 % over the uniform 1.0 m; 1.17-1.52 m on the bench)
    over the 6 m upstream of the deck.
    Timber 3 or 4 carried onto the deck (centre over it, above its top, at a 0.1 s record), the paper's picture,
    is an outcome of some placements only (4 of 8 on the bench): asserted in at least one."""
    row = _placements("sg07_jam")
    assert row["jam"] == 8 and row["overtopped"] == 8
    assert all(o["peak_backwater"] > 1.1 for o in row["outcomes"])
    assert sum(o["onto_deck"][2] or o["onto_deck"][3] for o in row["outcomes"]) >= 1


@pytest.mark.slow
def test_sg05_timbers_block_the_section_and_pitch_more_than_sg07():
    """Paper, Fig. 4: lighter timbers (sg 0.5) block the section under the deck in every placement, at the
    paper's 2.70 s (within 0.05 s) in at least half of them (7 of 8 on the bench), and pitch more: the median
    over placements of the median over the timbers of the largest |angle| is above 20 deg and 1.5 times that
    of sg07 (30 and 14 deg on the bench)."""
    from mpsflood.bench.paper_cases import PAPER_BLOCK_TIME

    r05, r07 = _placements("sg05"), _placements("sg07")
    assert r05["blocked"] == 8
    assert sum(abs(o["blocked_time"] - PAPER_BLOCK_TIME) < 0.05 for o in r05["outcomes"]) >= 4
    p05 = np.median([o["pitch_deg"] for o in r05["outcomes"]])
    p07 = np.median([o["pitch_deg"] for o in r07["outcomes"]])
    assert p05 > 20 and p05 > 1.5 * p07
