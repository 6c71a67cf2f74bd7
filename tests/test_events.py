"""Outcomes of one run (mpsflood.events): the detectors on small synthetic records, the [events] keys, the
outcomes in the NetCDF file of a run (completed, failed, resumed), and the paper's three cases (slow).

The synthetic records use the paper's geometry: deck from x = 40 to 42 m, underside 1.1 m, top 1.5 m; timbers
2.0 x 0.4 m; approach velocity U = 3.6 m/s; a record every 0.1 s. Where a timber moves at constant speed its
front crosses the deck face at a time known in closed form, and the linear interpolation between records is
exact, so deck times are asserted to 1e-9 s; event times to one record (0.1 s) or the averaging window.
"""

import math
import os
import subprocess
import sys

import netCDF4
import numpy as np
import pytest

from mpsflood import config
from mpsflood import events as E

from .helpers import CONFIGS, ROOT

DECK = E.Deck(40.0, 42.0, 1.1, 1.5)
U = 3.6
DT = 0.1
TH = E.Thresholds()
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", HDF5_USE_FILE_LOCKING="FALSE")


def times(t_end):
    return np.round(np.arange(0.0, t_end + 1e-9, DT), 10)


def settings(n_timber, **th):
    return E.Settings(deck=DECK, timber_length=np.full(n_timber, 2.0), timber_thickness=np.full(n_timber, 0.4),
                      approach_velocity=U, inflow_discharge=U * 1.0, thresholds=E.Thresholds(**th))


def records(t, tracks, q_under=None, q_over=None, q_in=None):
    """Records of timbers given as (x, y, u) arrays over ``t`` (angle 0) and of the discharges."""
    n = len(t)
    x = np.column_stack([tr[0] for tr in tracks])
    rec = {"time": t, "timber_x": x, "timber_y": np.column_stack([tr[1] for tr in tracks]),
           "timber_u": np.column_stack([tr[2] for tr in tracks]), "timber_angle": np.zeros_like(x),
           "discharge_in": np.full(n, U) if q_in is None else q_in,
           "discharge_under": np.full(n, U) if q_under is None else q_under,
           "discharge_over": np.zeros(n) if q_over is None else q_over}
    return rec


def moving(t, x_start, speed, y):
    return x_start + speed * t, np.full(len(t), y), np.full(len(t), speed)


def stops_at_face(t, x_start, y=0.9, t_release=None, x_face=DECK.x0 - 1.0):
    """A timber that drifts at U until its front (x + 1 m) reaches the deck face, rests there, and leaves under
    the deck at U from ``t_release`` on."""
    x = np.minimum(x_start + U * t, x_face)
    u = np.where(x_start + U * t < x_face, U, 0.0)
    if t_release is not None:
        late = t >= t_release
        x = np.where(late, x_face + U * (t - t_release), x)
        u = np.where(late, U, u)
    return x, np.full(len(t), y), u


# --- timbers ------------------------------------------------------------------------------------------------------
def test_timber_held_at_the_deck_face_is_a_jam():
    """A timber that stops with its front at the deck face and stays 2 s: held (longer than jam_duration = 1 s),
    jam from the record it stopped at; its deck time is when its front reached the face."""
    t = times(4.0)
    x0 = 30.0
    o = E.detect(records(t, [stops_at_face(t, x0)]), settings(1))
    t_face = (DECK.x0 - 1.0 - x0) / U  # front (x + 1 m) reaches x = 40 m: 2.5 s
    assert o.fate.tolist() == [E.HELD_AT_BRIDGE]
    assert o.deck_time[0] == pytest.approx(t_face, abs=1e-9)
    assert o.jam and t_face <= o.jam_time <= t_face + DT + 1e-9
    assert o.hold_time[0] == pytest.approx(4.0 - t_face, abs=DT)


def test_timber_passing_under_the_deck_is_no_jam():
    """A timber carried at U below the underside: passed under, never held, its deck time in closed form."""
    t = times(4.0)
    o = E.detect(records(t, [moving(t, 30.0, U, 0.7)]), settings(1))
    assert o.fate.tolist() == [E.PASSED_UNDER]
    assert o.deck_time[0] == pytest.approx((39.0 - 30.0) / U, abs=1e-9)
    assert not o.jam and math.isnan(o.jam_time) and o.hold_time[0] == 0.0


def test_a_pause_shorter_than_jam_duration_is_no_jam():
    """Held 0.6 s at the face, then pushed under: passed under, no jam; the hold time is the 0.6 s (to a record);
    with jam_duration = 0.5 s the same record is a jam."""
    t = times(5.0)
    x0 = 30.0
    t_face = (39.0 - x0) / U
    t_rel = round(t_face + 0.6, 1) + 0.05
    rec = records(t, [stops_at_face(t, x0, t_release=t_rel)])
    o = E.detect(rec, settings(1))
    assert o.fate.tolist() == [E.PASSED_UNDER] and not o.jam
    assert o.hold_time[0] == pytest.approx(0.6, abs=DT + 1e-9)
    assert E.detect(rec, settings(1, jam_duration=0.5)).jam


def test_timber_carried_over_the_deck():
    """A timber lifted above the deck's top (centroid at 1.8 m) while crossing it: over the deck, even though it
    ends downstream of the bridge."""
    t = times(4.0)
    x, y, u = moving(t, 30.0, U, 0.9)
    y = np.where((x > 38.0) & (x < 44.0), 1.8, y)
    o = E.detect(records(t, [(x, y, u)]), settings(1))
    assert o.fate.tolist() == [E.OVER_DECK]
    assert not o.jam


def test_timber_short_of_the_bridge_is_upstream_with_no_deck_time():
    t = times(2.0)
    o = E.detect(records(t, [moving(t, 20.0, U, 0.9)]), settings(1))  # front at 28.2 m at the end
    assert o.fate.tolist() == [E.UPSTREAM] and math.isnan(o.deck_time[0]) and not o.jam


def test_a_jam_grows_upstream_from_the_deck():
    """Timber 1 rests at the face; timber 2 rests 0.3 m behind it (1.3 m from the deck, more than jam_distance):
    both held, as one jam. Timber 3 rests 3 m behind timber 2, out of reach: slow, but upstream, not held."""
    t = times(4.0)
    t1 = stops_at_face(t, 30.0)
    t2 = stops_at_face(t, 27.0, x_face=DECK.x0 - 1.0 - 2.3)
    t3 = stops_at_face(t, 22.0, x_face=DECK.x0 - 1.0 - 2.3 - 5.0)
    o = E.detect(records(t, [t1, t2, t3]), settings(3))
    assert o.fate.tolist() == [E.HELD_AT_BRIDGE, E.HELD_AT_BRIDGE, E.UPSTREAM]
    assert math.isnan(o.deck_time[1]) and math.isnan(o.deck_time[2])
    assert o.hold_time[2] == 0.0
    # with a reach of 3.5 m the third timber joins the jam
    assert E.detect(records(t, [t1, t2, t3]), settings(3, jam_distance=3.5)).fate[2] == E.HELD_AT_BRIDGE


def test_a_timber_stuck_under_the_deck_is_held_not_passed():
    """Centroid past the face but pinned under the deck for 2 s: held at the bridge, not passed under."""
    t = times(5.0)
    x, y, u = stops_at_face(t, 30.0, y=0.85, x_face=40.8)  # centroid under the deck, top at the underside
    o = E.detect(records(t, [(x, y, u)]), settings(1))
    assert o.fate.tolist() == [E.HELD_AT_BRIDGE] and o.jam


def test_pitched_timber_bounding_box():
    """A timber standing on end (90 deg) is 0.4 m wide and 2 m tall: its bounding box gives the deck gap."""
    hx, hy = E.half_extents(2.0, 0.4, math.pi / 2)
    assert hx == pytest.approx(0.2, abs=1e-12) and hy == pytest.approx(1.0, abs=1e-12)
    assert E.deck_gap(39.5, 1.0, hx, hy, DECK) == pytest.approx(0.3, abs=1e-12)


# --- run-level events ---------------------------------------------------------------------------------------------
def test_blocked_section_under_the_deck():
    """The discharge under the deck falls from 3.6 to 1.0 m^2/s (28 % of the inflow) from 2.0 to 3.0 s: blocked;
    with the 0.3 s trailing average the event starts within the window after the drop, at once without it."""
    t = times(5.0)
    q = np.where((t >= 2.0 - 1e-9) & (t <= 3.0 + 1e-9), 1.0, U)
    rec = records(t, [moving(t, 10.0, U, 0.9)], q_under=q)
    o = E.detect(rec, settings(1))
    assert o.blocked and 2.0 <= o.blocked_time <= 2.0 + TH.average_window + 1e-9
    o0 = E.detect(rec, settings(1, average_window=0.0))
    assert o0.blocked and o0.blocked_time == pytest.approx(2.0, abs=1e-9)


def test_a_one_record_dip_is_not_blocked():
    """A single record at 1.0 m^2/s (a timber in the measuring column, noise) lasts less than blocked_duration."""
    t = times(5.0)
    q = np.where(np.isclose(t, 2.0), 1.0, U)
    o = E.detect(records(t, [moving(t, 10.0, U, 0.9)], q_under=q), settings(1, average_window=0.0))
    assert not o.blocked and math.isnan(o.blocked_time)


def test_blocked_is_relative_to_the_measured_inflow():
    """Under 2.0 m^2/s throughout: blocked against an inflow of 5 m^2/s (40 %), not against 3.6 (56 %)."""
    t = times(2.0)
    tr = [moving(t, 10.0, U, 0.9)]
    q = np.full(len(t), 2.0)
    assert E.detect(records(t, tr, q_under=q, q_in=np.full(len(t), 5.0)), settings(1)).blocked
    assert not E.detect(records(t, tr, q_under=q), settings(1)).blocked


def test_overtopped_deck_and_a_splash():
    """0.3 m^2/s over the deck from 3 s (a sheet of water, three times overtop_discharge): overtopped, from the
    record at which the trailing average first exceeds 0.1 (within the window); one record of 0.2 m^2/s (a splash
    of a few particles) averages to 0.067 over three records: not overtopped."""
    t = times(5.0)
    tr = [moving(t, 10.0, U, 0.9)]
    q = np.where(t >= 3.0 - 1e-9, 0.3, 0.0)
    o = E.detect(records(t, tr, q_over=q), settings(1))
    assert o.overtopped and 3.0 <= o.overtopped_time <= 3.0 + TH.average_window
    splash = np.where(np.isclose(t, 2.0), 0.2, 0.0)
    o = E.detect(records(t, tr, q_over=splash), settings(1))
    assert not o.overtopped and math.isnan(o.overtopped_time)


def test_peak_backwater_is_the_mean_depth_over_the_reach():
    """Depth rising linearly in time over the 6 m upstream of the deck, 1.0 m to 1.5 m at 6 m, and 3 m
    everywhere downstream of the face (must be ignored): the peak is the reach mean at the last record."""
    t = times(2.0)
    st = np.arange(0.25, 60.0, 0.5)
    dist = DECK.x0 - st
    h = np.ones((len(t), len(st)))
    reach = (dist > 0) & (dist <= 6.0)
    h[:, reach] = 1.0 + (0.5 * dist[reach] / 6.0)[None, :] * t[:, None] / t[-1]
    h[:, st > DECK.x0] = 3.0
    rec = records(t, [moving(t, 10.0, U, 0.9)])
    rec.update(depth=h, x_station=st)
    o = E.detect(rec, settings(1))
    expect = np.mean(1.0 + 0.5 * dist[reach] / 6.0)
    assert reach.sum() == 12  # stations 34.25 ... 39.75
    assert o.peak_backwater == pytest.approx(expect, abs=1e-12)
    assert o.peak_backwater_time == pytest.approx(t[-1], abs=1e-12)


def test_peak_bridge_force_after_the_moving_average():
    """A steady force (3, 4) kN/m has magnitude 5 kN/m; a one-record spike of +30 kN/m in x is spread over the
    three records of the 0.3 s window (+10 kN/m); with no window the spike stands."""
    t = times(3.0)
    fx = np.full(len(t), 3000.0)
    fy = np.full(len(t), 4000.0)
    rec = records(t, [moving(t, 10.0, U, 0.9)])
    rec.update(bridge_force_x=fx, bridge_force_y=fy)
    assert E.detect(rec, settings(1)).peak_bridge_force == pytest.approx(5000.0, rel=1e-12)
    k = 15
    rec["bridge_force_x"] = np.where(np.arange(len(t)) == k, 33000.0, 3000.0)
    o = E.detect(rec, settings(1))
    assert o.peak_bridge_force == pytest.approx(math.hypot(13000.0, 4000.0), rel=1e-12)
    assert t[k] <= o.peak_bridge_force_time <= t[k] + 0.2 + 1e-9
    assert E.detect(rec, settings(1, average_window=0.0)).peak_bridge_force == pytest.approx(
        math.hypot(33000.0, 4000.0), rel=1e-12)


def test_moving_average_and_sustained():
    """The trailing average of a linear series over three records lags it by one record; records that are
    missing (NaN) are skipped; a run of true records spanning exactly the duration counts."""
    t = times(1.0)
    a = E.moving_average(t, 2.0 * t, 0.3)
    np.testing.assert_allclose(a[2:], 2.0 * (t[2:] - DT), atol=1e-12)
    v = np.ones(len(t))
    v[4] = np.nan
    assert np.isfinite(E.moving_average(t, v, 0.3)).all()
    cond = (t >= 0.3 - 1e-9) & (t <= 0.6 + 1e-9)
    mask, start = E.sustained(t, cond, 0.3)
    assert mask.sum() == 4 and start == pytest.approx(0.3)
    assert not E.sustained(t, cond, 0.31)[0].any()


def test_records_without_timbers():
    """A channel without timbers: no fates, no jam; the other events still come out."""
    t = times(1.0)
    rec = {"time": t, "discharge_in": np.full(len(t), U), "discharge_under": np.full(len(t), 0.5),
           "discharge_over": np.zeros(len(t))}
    o = E.detect(rec, settings(0))
    assert len(o.fate) == 0 and not o.jam and o.blocked and not o.overtopped


# --- config ------------------------------------------------------------------------------------------------------
def test_events_keys_defaults_match_the_detectors():
    cfg = config.load(CONFIGS / "sg07.toml")
    s = E.settings_from_config(cfg)
    assert s.thresholds == E.Thresholds()
    for key in ("x0", "x1", "y_under", "y_top"):
        assert getattr(s.deck, key) == pytest.approx(getattr(DECK, key), abs=1e-12)
    assert s.approach_velocity == U and s.inflow_discharge == pytest.approx(U * 1.0)
    assert E.settings_from_config(config.load(CONFIGS / "sg07.toml", ["events.enabled=false"])) is None
    assert E.settings_from_config(config.load(CONFIGS / "hydrostatic.toml")) is None


@pytest.mark.parametrize("override, allowed", [
    ("events.jam_velocity_fraction=0", "(0, 1]"),
    ("events.jam_duration=-1", "[0, 1e+06] s"),
    ("events.blocked_fraction=1.5", "(0, 1]"),
    ("events.overtop_discharge=0", "m^2/s"),
    ("events.backwater_reach=41", "scene.bridge.x = 40 m"),
    ("events.backwater_reach=0.2", "output.station_dx"),
    ("events.average_window='x'", "a number"),
    ("events.jam_distanse=1", "did you mean 'jam_distance'"),
])
def test_bad_events_keys_name_the_key(override, allowed):
    with pytest.raises(config.ConfigError) as e:
        config.load(CONFIGS / "sg07.toml", [override])
    key = override.split("=")[0]
    assert str(e.value).startswith(key + ":") and allowed in str(e.value)


# --- the output file ----------------------------------------------------------------------------------------------
def mpsflood(*args):
    return subprocess.run([sys.executable, "-m", "mpsflood.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          env=ENV, timeout=900)


def read(path):
    with netCDF4.Dataset(path) as ds:
        ds.set_auto_mask(False)  # NaN (the fill value) as NaN
        out = {name: ds[name][...] for name in E_VARS if name in ds.variables}
        out["attrs"] = {k: ds.getncattr(k) for k in ds.ncattrs()}
        out["var_attrs"] = {name: {k: ds[name].getncattr(k) for k in ds[name].ncattrs()} for name in E_VARS
                            if name in ds.variables}
        out["n_time"] = len(ds.dimensions["time"])
        out["t_last"] = float(ds["time"][-1])
    return out


E_VARS = ("timber_fate", "timber_deck_time", "timber_hold_time", "jam", "jam_time", "blocked", "blocked_time",
          "overtopped", "overtopped_time", "peak_backwater", "peak_backwater_time", "peak_bridge_force",
          "peak_bridge_force_time")


def test_run_writes_the_outcomes_and_a_resumed_run_recomputes_them(tmp_path):
    """sg07 to 0.3 s: the timbers (fronts at 23.5-33.4 m) are all upstream and nowhere near the deck, no event,
    the backwater is the uniform 1.0 m within 0.05 m; every outcome variable carries units and long_name, the
    fate its flags. Resumed to 0.5 s, the outcomes cover all 6 records."""
    out = tmp_path / "sg07.nc"
    r = mpsflood("run", str(CONFIGS / "sg07.toml"), "-o", str(out), "--set", "time.end=0.3", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "outcomes: jam no" in r.stderr
    d = read(out)
    assert set(E_VARS) <= set(d["var_attrs"])
    for name, attrs in d["var_attrs"].items():
        assert "units" in attrs and "long_name" in attrs, name
    assert list(d["var_attrs"]["timber_fate"]["flag_values"]) == [0, 1, 2, 3]
    assert d["var_attrs"]["timber_fate"]["flag_meanings"].split() == list(E.FATES)
    assert (d["timber_fate"] == E.UPSTREAM).all() and np.isnan(d["timber_deck_time"]).all()
    assert int(d["jam"]) == 0 and int(d["blocked"]) == 0 and int(d["overtopped"]) == 0
    assert abs(float(d["peak_backwater"]) - 1.0) < 0.05
    assert d["attrs"]["events_records"] == 4 and d["attrs"]["events_jam_duration"] == 1.0
    r = mpsflood("run", str(CONFIGS / "sg07.toml"), "--resume", str(out), "--set", "time.end=0.5", "--no-progress")
    assert r.returncode == 0, r.stderr
    d = read(out)
    assert d["attrs"]["events_records"] == d["n_time"] == 6
    assert d["attrs"]["events_t_end"] == pytest.approx(0.5) == d["t_last"]


def test_failed_run_gets_outcomes_from_the_records_kept(tmp_path):
    """A run that fails at its first step (dt below dt_min) keeps one record; the outcomes come from it."""
    out = tmp_path / "f.nc"
    r = mpsflood("run", str(CONFIGS / "sg07.toml"), "-o", str(out), "--set", "time.dt_min=0.0099", "--no-progress")
    assert r.returncode == 3, r.stderr
    d = read(out)
    assert d["attrs"]["status"] == "failed" and d["attrs"]["events_records"] == 1
    assert (d["timber_fate"] == E.UPSTREAM).all() and int(d["jam"]) == 0
    assert abs(float(d["peak_backwater"]) - 1.0) < 0.05  # the initial uniform flow


# --- the paper's cases (slow: 40-50 s each) ------------------------------------------------------------------------
def paper_case(tmp_path, name):
    out = tmp_path / f"{name}.nc"
    r = mpsflood("run", str(CONFIGS / f"{name}.toml"), "-o", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    return read(out)


@pytest.mark.slow
def test_sg07_timbers_pass_no_jam(tmp_path):
    """Paper Fig. 2: all four timbers pass under the deck; no jam, the section under the deck never blocked."""
    d = paper_case(tmp_path, "sg07")
    assert (d["timber_fate"] == E.PASSED_UNDER).all()
    assert np.isfinite(d["timber_deck_time"]).all()
    assert int(d["jam"]) == 0 and int(d["blocked"]) == 0


@pytest.mark.slow
def test_sg07_jam_jams_and_overtops(tmp_path):
    """Paper Fig. 3: with timbers 1 and 2 fixed at the deck (the config's trap rule) the run is classified as a
    jam; the deck is overtopped after the jam forms, and the backwater rises more than 20 % above the uniform
    1.0 m. (When the fixed timbers count as held is the config's, not a result, so it is not asserted.)"""
    d = paper_case(tmp_path, "sg07_jam")
    assert int(d["jam"]) == 1
    assert int(d["overtopped"]) == 1 and float(d["overtopped_time"]) > float(d["jam_time"])
    assert float(d["peak_backwater"]) > 1.2


@pytest.mark.slow
def test_sg05_blocks_the_section(tmp_path):
    """Paper Fig. 4: the light timbers block the section under the deck."""
    d = paper_case(tmp_path, "sg05")
    assert int(d["blocked"]) == 1


# --- the bridge's parts: piers (3-D), a held timber's fate at the end, the jam's parts and its clearing ----------
# A 3-D bridge as pier_jam_3d's: deck x 7.6-8.8 m over a channel 3 m wide, soffit 1.4 m, 0.4 m thick; round piers
# 0.3 m across (their square boxes) centred at z = 0.75 and 2.25 m under the deck's middle (x 8.05-8.35 m). The
# log lies across the flow (body half sizes 0.2, 0.2, 1.0 m: a round log 0.4 m across, 2 m long along z).
DECK3 = E.Deck(7.6, 8.8, 1.4, 1.8)
PIER_X = (8.05, 8.35)
PARTS3 = (E.Part.from_bounds("deck", 7.6, 8.8, 1.4, 1.8, 0.0, 3.0),
          E.Part.from_bounds("pier_0", *PIER_X, 0.0, 1.4, 0.6, 0.9),
          E.Part.from_bounds("pier_1", *PIER_X, 0.0, 1.4, 2.1, 2.4))


def settings3(**th):
    return E.Settings(deck=DECK3, timber_length=np.array([0.4]), timber_thickness=np.array([0.4]),
                      timber_width=np.array([2.0]), approach_velocity=U, inflow_discharge=U,
                      thresholds=E.Thresholds(**th), parts=PARTS3)


def records3(t, x, y, z, u):
    n = len(t)
    return {"time": t, "timber_x": x[:, None], "timber_y": np.full((n, 1), y), "timber_z": np.full((n, 1), z),
            "timber_u": u[:, None], "timber_q": np.tile([1.0, 0.0, 0.0, 0.0], (n, 1, 1)),
            "discharge_in": np.full(n, U), "discharge_under": np.full(n, U), "discharge_over": np.zeros(n)}


def test_a_log_held_at_the_piers_under_the_deck_is_held_to_the_end():
    """The reported case: a log carried at U until it rests against the piers' upstream faces (centre
    x = 8.05 - 0.2 = 7.85 m, past the deck's upstream face 7.6 m) and drawn down (centre y 0.55 m: its top 0.65 m
    below the soffit, farther than jam_distance = 0.5 m from the deck) stays there to the end (4 s). The piers are
    parts of the bridge, so it is held at the bridge, its fate at the end is held_at_bridge (where the deck alone
    would call it passed_under), the jam is held by both piers and has not cleared."""
    t = times(4.0)
    x_rest = PIER_X[0] - 0.2
    x = np.minimum(2.0 + U * t, x_rest)
    u = np.where(2.0 + U * t < x_rest, U, 0.0)
    o = E.detect(records3(t, x, 0.55, 1.5, u), settings3())
    assert E.FATES[o.fate[0]] == "held_at_bridge"
    t_rest = (x_rest - 2.0) / U
    assert o.jam and t_rest <= o.jam_time <= t_rest + DT + 1e-9
    assert o.jam_parts == ("pier_0", "pier_1") and not o.jam_cleared and math.isnan(o.jam_clear_time)
    deck_only = settings3()
    deck_only.parts = PARTS3[:1]
    assert E.FATES[E.detect(records3(t, x, 0.55, 1.5, u), deck_only).fate[0]] == "passed_under"


def test_a_log_held_at_one_pier_then_carried_past_clears_the_jam():
    """One middle pier (z 1.35-1.65 m): the log rests against it from when it arrives, for 1.5 s (longer than
    jam_duration = 1 s), then is carried on at U under the deck and past it. A jam from the record it stopped,
    held by the pier, cleared at the first record after its last held one; its fate at the end passed_under."""
    t = times(5.0)
    s = settings3()
    s.parts = (PARTS3[0], E.Part.from_bounds("pier_0", *PIER_X, 0.0, 1.4, 1.35, 1.65))
    x_rest = PIER_X[0] - 0.2
    t_rest = (x_rest - 2.0) / U
    t_go = round(t_rest + 1.5, 1)
    x = np.where(t < t_go, np.minimum(2.0 + U * t, x_rest), x_rest + U * (t - t_go))
    u = np.where((2.0 + U * t < x_rest) | (t >= t_go), U, 0.0)
    o = E.detect(records3(t, x, 0.55, 1.5, u), s)
    assert o.jam and o.jam_parts == ("pier_0",)
    assert o.jam_cleared and o.jam_clear_time == pytest.approx(t_go, abs=1e-9)
    assert E.FATES[o.fate[0]] == "passed_under"
    assert "cleared at" in o.summary() and "held by pier_0" in o.summary()


def test_the_gap_to_a_pier_counts_across_the_channel():
    """Along z the part boxes count: a short log (0.4 m along z) centred between the piers (z 1.3-1.7 m, 0.4 m
    from each pier's box) stops level with them, drawn down under the soffit by more than jam_distance. With
    jam_distance = 0.5 m it is at the bridge, held by both piers; with 0.3 m it is at no part, no jam, and its fate
    at the end is passed_under (its centre past the deck's upstream face)."""
    t = times(4.0)
    s = settings3()
    s.timber_width = np.array([0.4])
    x_rest = PIER_X[0] - 0.2
    x = np.minimum(2.0 + U * t, x_rest)
    u = np.where(2.0 + U * t < x_rest, U, 0.0)
    o = E.detect(records3(t, x, 0.55, 1.5, u), s)
    assert o.jam and o.jam_parts == ("pier_0", "pier_1")
    s.thresholds = E.Thresholds(jam_distance=0.3)
    o = E.detect(records3(t, x, 0.55, 1.5, u), s)
    assert not o.jam and E.FATES[o.fate[0]] == "passed_under"


def test_a_3d_configs_bridge_parts_are_the_deck_and_each_pier():
    """pier_jam_3d: the deck over the channel's 3 m and its two round piers as the squares round their circles,
    from the bed to the soffit; the timbers' body sizes from their particle extents."""
    cfg = config.load(CONFIGS / "pier_jam_3d.toml")
    s = E.settings_from_config(cfg)
    names = [p.name for p in s.parts]
    assert names == ["deck", "pier_1", "pier_2"]  # numbered as scene.bridge.piers
    b = cfg.scene.bridge
    for p, pr in zip(s.parts[1:], b.piers, strict=True):
        assert p.centre[2] == pytest.approx(pr.z) and p.half[2] == pytest.approx(0.5 * pr.width)
        assert p.centre[1] - p.half[1] == pytest.approx(0.0) and p.centre[1] + p.half[1] == pytest.approx(b.clearance)
    assert s.parts[0].half[2] == pytest.approx(0.5 * cfg.scene.channel.width)
    assert s.timber_width is not None and len(s.timber_width) == len(cfg.scene.timbers)
