"""The timbers' contact force on each bridge part of a 3-D channel (issue 38, item 2): the collisions of a timber's
particles with a part's wall particles and the rigid guards' removal of its velocity into the part, the momentum
the timbers lose to it over the time between two records (mpsflood.physics.bodies.PartContact), written beside
the water's pressure on the part (``bridge_part_contact_*``, ``bridge_part_total_*``), and the peaks of the three
per part in the outcomes (``peak_part_force_pressure``, ``_contact``, ``_total``), in ``mpsflood info`` and in
an ensemble's member table (``peak_pier_force``).

Physics (long): a round log held across the flow by two piers (tests/test_channel3d.py's coarse case, l0 =
0.2 m) gives them the streamwise load it gets from everything else (the water and its weight along the slope),
which a held body must pass on; and nothing before it touches them."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.kernels import mps as km
from mpsflood.physics.bodies import PartContact, cylinder_guard, rigid_guard
from mpsflood.simulation import Simulation

from .test_channel3d import DECK, FLOW, LOG, PIERS


def _pairs(n):
    """A full neighbour list of n particles (every other particle)."""
    nbr = np.array([j for i in range(n) for j in range(n) if j != i], np.uint32)
    return np.arange(0, n * (n - 1) + 1, n - 1, dtype=np.int64), nbr


def test_part_impulses_are_the_collisions_of_a_timbers_particles_with_each_parts_wall_particles():
    """Two timber particles (sigma = 700 kg/m^3) run into a wall particle each, of parts 0 and 1, and one also into
    a fluid particle: after km.collision and km.apply_collision (overlaps separated), km.part_impulses gives each
    part the momentum per volume (1 + e) sigma |u.n| n the particle lost to it (1.2 sigma along x; 0.6 sigma
    along x and y on the diagonal), none for the water's collision or a wall of no part it moves away from, to
    round-off: the pairs are those the collision saw."""
    e, dist, dt = 0.2, 0.1, 1e-3
    pos = np.array([[0.0, 0.0, 0.0], [0.08, 0.0, 0.0], [1.0, 0.0, 0.0], [1.05, 0.05, 0.0], [1.0, -0.05, 0.0],
                    [-0.07, 0.0, 0.0]])
    vel = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                    [0.0, 0.0, 0.0]])
    kind = np.array([K.TIMBER, K.WALL, K.TIMBER, K.WALL, K.FLUID, K.WALL], np.int8)
    body = np.array([0, -1, 1, -1, -1, -1], np.int32)
    rho = np.array([700.0, 1000.0, 700.0, 1000.0, 1000.0, 1000.0])
    part = np.array([2, 0, 2, 1, 2, 2], np.int32)  # 2: the row of the other solids
    start, nbr = _pairs(len(pos))
    dv, dx = np.zeros_like(pos), np.zeros_like(pos)
    km.collision(pos, vel, kind, body, rho, start, nbr, dist, e, dv, dx)
    assert np.abs(dx[0]).max() > 0.0 and dv[4, 1] != 0.0  # separated from both walls; the water was hit too
    km.apply_collision(pos, vel, dv, dx, dt, True)
    out = np.zeros((3, 3))
    km.part_impulses(pos, vel, dv, dx, dt, True, kind, part, rho, np.array([0, 2]), start, nbr, dist, e, out)
    np.testing.assert_allclose(out, [[1.2 * 700, 0, 0], [0.6 * 700, 0.6 * 700, 0], [0, 0, 0]], atol=1e-9)
    # the water's share of particle 2's change is not the part's: dv[2] holds both
    assert not np.allclose(-700.0 * dv[2], out[1])


def test_the_guards_share_a_push_between_the_piers_it_came_from():
    """A body 0.03 m into two square piers at once is pushed back by the first; the depths tell that both pushed
    it, as far, so PartContact gives each half the momentum removed into their faces (the move and the pushes'
    signs are those without depths). Two round piers: the same, by how far each would push it."""
    e = 0.005
    boxes = np.array([[1.0, 1.2, 0.0, 1.0, 0.0, 0.2], [1.0, 1.2, 0.0, 1.0, 0.8, 1.0]])
    pts = np.array([[1.03, 0.5, 0.1], [1.03, 0.5, 0.9], [0.9, 0.5, 0.5]])
    depths = np.zeros((2, 3))
    shift, push = rigid_guard(pts, None, None, None, False, e, boxes, depths)
    s0, p0 = rigid_guard(pts, None, None, None, False, e, boxes)
    assert np.array_equal(shift, s0) and np.array_equal(push, p0) and push[0] == -1
    np.testing.assert_allclose(depths, [[0.03 - e, 0, 0], [0.03 - e, 0, 0]])
    info = {"force_parts": [("deck", None, None), ("pier_0", None, None), ("pier_1", None, None)],
            "box_part": [1, 2], "boxes": [None, None], "cylinder_part": [1, 2], "cylinders": [None, None]}
    c = PartContact(info, 0.2, 1, 3)
    c.guard(0, np.array([600.0, 0.0, 0.0]), depths)
    cyls = np.array([[1.2, 0.1, 0.15, -0.5, 1.4], [1.2, 0.9, 0.15, -0.5, 1.4]])
    cd = np.zeros(2)
    cylinder_guard(np.array([[1.07, 0.5, 0.1], [1.07, 0.5, 0.9]]), e, cyls, cd)
    assert cd[0] == pytest.approx(cd[1]) and cd[0] == pytest.approx(0.02 - e)
    c.guard_cylinders(0, np.array([300.0, 0.0, 0.0]), cd)
    c.span = 0.5
    f = c.drain()
    np.testing.assert_allclose(f["parts"], [[0, 0, 0], [900.0, 0, 0], [900.0, 0, 0]])  # (300 + 150) / 0.5 s
    np.testing.assert_allclose(f["guard"], f["parts"])
    assert c.span == 0.0 and not c.guarded.any()


def test_peaks_of_each_parts_forces_after_the_moving_average():
    """events.peak_part_forces: per part the largest |F| of the three components' trailing moving average; a
    one-record spike is spread over the window's records. detect() gives them for the series the records have."""
    from mpsflood import events as E

    t = np.arange(0.0, 1.0001, 0.1)
    fx = np.zeros((len(t), 2))
    fx[:, 0] = 100.0
    fx[5, 1] = 300.0  # one record: averaged over the 3 records of a 0.3 s window
    fz = np.zeros_like(fx)
    fz[:, 0] = 100.0
    peak, when = E.peak_part_forces(t, fx, np.zeros_like(fx), fz, 0.3)
    np.testing.assert_allclose(peak, [100.0 * math.sqrt(2.0), 100.0])
    assert when[1] == pytest.approx(0.5)
    rec = {"time": t, "bridge_part_force_x": fx, "bridge_part_force_y": 0 * fx, "bridge_part_force_z": fz,
           "bridge_part_contact_x": fx, "bridge_part_contact_y": 0 * fx, "bridge_part_contact_z": 0 * fx}
    s = E.Settings(deck=E.Deck(0, 1, 1, 2), timber_length=np.zeros(0), timber_thickness=np.zeros(0),
                   approach_velocity=1.0, inflow_discharge=1.0)
    out = E.detect(rec, s)
    assert set(out.peak_part_force) == {"pressure", "contact"}
    np.testing.assert_allclose(out.peak_part_force["contact"][0], [100.0, 100.0])


def test_the_interval_mean_peaks_are_not_set_by_a_pressure_spike_at_one_record():
    """detect() with bridge_part_force_mean: peak_part_force_pressure_mean and total_mean (the mean plus the
    contact) from the interval means; a one-step spike in the record's pressure (part 1, record 5: 3 kN against
    a steady 1 kN whose interval mean stays 1 kN) sets the record's peak (averaged over the window's 3 records:
    5/3 kN) and not the mean's (1 kN, and 1 kN + the contact's 0.5 kN in the total)."""
    from mpsflood import events as E

    t = np.arange(0.0, 1.0001, 0.1)
    f = np.full((len(t), 2), 1000.0)
    mean = f.copy()
    f[5, 1] = 3000.0
    c = np.zeros_like(f)
    c[:, 1] = 500.0
    z = np.zeros_like(f)
    rec = {"time": t, "bridge_part_force_x": f, "bridge_part_force_mean_x": mean, "bridge_part_contact_x": c}
    for name in ("force", "force_mean", "contact"):
        rec[f"bridge_part_{name}_y"] = rec[f"bridge_part_{name}_z"] = z
    for k in ("x", "y", "z"):
        rec[f"bridge_part_total_{k}"] = rec[f"bridge_part_force_{k}"] + rec[f"bridge_part_contact_{k}"]
    s = E.Settings(deck=E.Deck(0, 1, 1, 2), timber_length=np.zeros(0), timber_thickness=np.zeros(0),
                   approach_velocity=1.0, inflow_discharge=1.0)
    out = E.detect(rec, s).peak_part_force
    assert set(out) == {"pressure", "contact", "total", "pressure_mean", "total_mean"}
    np.testing.assert_allclose(out["pressure"][0], [1000.0, 1000.0 + 2000.0 / 3.0])
    np.testing.assert_allclose(out["pressure_mean"][0], [1000.0, 1000.0])
    np.testing.assert_allclose(out["total_mean"][0], [1000.0, 1500.0])


def test_a_3d_channel_file_holds_each_parts_pressure_contact_and_total_and_their_peaks(tmp_path):
    """A short 3-D channel run with a deck on one pier and a floating log: the file has bridge_part_contact_{x,y,z}
    and bridge_part_total_{x,y,z} (N, over bridge_part) beside the pressure, the total their sum, the contact 0
    at the first record (and wherever the log is far from the bridge); the outcomes hold peak_part_force_pressure,
    _contact and _total per part with their times; mpsflood info shows them by part; the ensemble's member row
    has the peak pier force (the largest total over the piers) and the summary table a column for it."""
    import netCDF4

    from mpsflood.ensemble.report import summary_table
    from mpsflood.ensemble.stats import point_stats, read_member
    from mpsflood.output.info import summary
    from mpsflood.output.reader import Run
    from mpsflood.runner import run_to_file

    pier = "[[scene.bridge.piers]]\nz = 0.4\nwidth = 0.4\n"
    log = LOG.replace("length = 2.4", "length = 0.4").replace("z = 1.6", "z = 0.4")
    cfg = config.loads(FLOW + pier + log, ["scene.channel.width=0.8"] + DECK[1:]
                       + ["time.end=0.2", "time.output_interval=0.1"])
    out = tmp_path / "c.nc"
    run_to_file(cfg, out)
    with netCDF4.Dataset(out) as ds:
        assert ds.bridge_parts == "deck pier_1"  # numbered as scene.bridge.piers, from 1
        assert list(ds["bridge_part"][:]) == ["deck", "pier_1"]  # the dimension's coordinate
        assert list(ds["quaternion"][:]) == ["w", "x", "y", "z"]
        for ax in "xyz":
            p, c, tot = (ds[f"bridge_part_{k}_{ax}"] for k in ("force", "contact", "total"))
            for v in (p, c, tot):
                assert v.units == "N" and v.dimensions == ("time", "bridge_part") and v.long_name
            np.testing.assert_allclose(tot[:], p[:] + c[:])
            assert np.all(c[:] == 0.0)  # the log 3 m upstream of the deck
        for kind in ("pressure", "contact", "total"):
            v = ds[f"peak_part_force_{kind}"]
            assert v.units == "N" and v.dimensions == ("bridge_part",)
            assert ds[f"peak_part_force_{kind}_time"].units == "s"
        assert np.all(ds["peak_part_force_contact"][:] == 0.0) and ds["peak_part_force_total"][1] > 0.0
        pier_peak = float(ds["peak_part_force_total"][1])
        for kind in ("pressure_mean", "total_mean"):  # from bridge_part_force_mean (the contact is 0 here)
            assert ds[f"peak_part_force_{kind}"].units == "N"
        np.testing.assert_allclose(ds["peak_part_force_total_mean"][:], ds["peak_part_force_pressure_mean"][:])
        pier_mean = float(ds["peak_part_force_total_mean"][1])
        assert pier_mean > 0.0
    with Run(out) as run:
        text = summary(run)
    assert "peak_part_force_total" in text and "pier_1" in text
    xr = pytest.importorskip("xarray")
    with xr.open_dataset(out) as xds:  # a user's reading: the force on the pier by its name
        np.testing.assert_allclose(xds.bridge_part_total_x.sel(bridge_part="pier_1").values,
                                   xds.bridge_part_total_x.values[:, 1])
    row = read_member(out)
    assert row["peak_pier_force"] == pytest.approx(pier_peak) and row["peak_part_force"] >= pier_peak
    assert row["peak_pier_force_mean"] == pytest.approx(pier_mean)
    st = point_stats([row | {"status": "completed"}])
    assert st["peak_pier_force_q"][2] == pytest.approx(pier_peak)
    assert st["peak_pier_force_mean_q"][2] == pytest.approx(pier_mean)
    table = summary_table(SimpleNamespace(sweeps=[], points=[{}]), [st])
    assert "pier force kN" in table and f"{pier_peak / 1e3:.2f}" in table
    assert "interval mean" in table and f"{pier_mean / 1e3:.2f}" in table


def held_run(log: bool = True, end: float = 2.0, every: float = 0.05) -> dict:
    """The coarse held-log case of tests/test_channel3d.py (with ``log``, or the piers alone), recorded every
    ``every`` s to ``end``: arrays over the records of ``t``, the parts' (deck, pier_1, pier_2) ``pressure``,
    ``contact`` and its rigid guards' share ``guard`` (n, 3, 3; N), the other solids' ``rest`` (n, 3), the log's
    load besides contact ``other``, its ``centre`` and ``vel`` (n, 3), each record's ``span`` (s); the log's
    ``mass`` (kg) and the gravity vector ``g``. ``window(r, t0, t1)`` takes means over (t0, t1]."""
    from mpsflood.scene.common3d import part_forces

    sim = Simulation(config.loads(FLOW + PIERS + (LOG if log else ""),
                                  DECK + [f"time.end={end}", f"time.output_interval={every}"]))
    rows = []

    def rec(s):
        m = s.model
        p = part_forces(m.p, s.scene.info["force_parts"], m.l0)
        if m.timbers is None:
            rows.append((m.t, p))
            return
        c = m.timbers.drain_contact()
        b = m.timbers.bodies[0]
        rows.append((m.t, p, c["parts"], c["guard"], c["rest"], c["other"][0], b.centre.copy(), b.vel.copy(),
                     c["span"]))

    sim.run(None, on_record=rec)
    names = ("t", "pressure", "contact", "guard", "rest", "other", "centre", "vel", "span")
    out = {k: np.array([r[i] for r in rows]) for i, k in enumerate(names[:len(rows[0])])}
    out["g"] = np.asarray(sim.model.g, float)
    if log:
        b = sim.model.timbers.bodies[0]
        out["mass"] = sim.model.rho_i[b.index[0]] * sim.model.l0 ** 3 * len(b.index)
    return out


def window(r: dict, t0: float, t1: float) -> dict:
    """Means over the records in (t0, t1] of a :func:`held_run`: the pressure (the records' mean), and, with the
    log, the contact, its guards' share and the log's load besides contact (weighted by the records' spans: the
    window's impulse over its time), its momentum change over the time ``dp`` (N) and the time ``T``."""
    t = r["t"]
    s = (t > t0 + 1e-9) & (t <= t1 + 1e-9)
    out = {"pressure": r["pressure"][s].mean(axis=0)}
    if "span" in r:
        w = r["span"][s]
        T = w.sum()
        k0, k1 = np.flatnonzero(t <= t0 + 1e-9)[-1], np.flatnonzero(s)[-1]
        out.update(T=T, contact=(r["contact"][s] * w[:, None, None]).sum(axis=0) / T,
                   guard=(r["guard"][s] * w[:, None, None]).sum(axis=0) / T,
                   load=(r["other"][s, 0] * w).sum() / T, dp=r["mass"] * (r["vel"][k1, 0] - r["vel"][k0, 0]) / T)
    return out


@pytest.mark.long
def test_a_log_held_against_two_piers_gives_them_its_load():
    """The round log 2.4 m long (diameter 0.6 m, sg 0.7, 605 kg) across the flow of tests/test_channel3d.py reaches
    the two piers (0.4 m wide, inner faces 1.2 m apart) at about 0.9 s and is held there from 1.0 s (u within
    0.3 m/s of 0). Before it touches them (to 0.7 s) their contact is 0, and the other solids' (bed, walls, deck)
    stays 0. Held, over 1.0-2.0 s: the log's momentum balance closes in the bookkeeping (its load besides contact,
    less its momentum change, is the contact it gives all the solids, to 1e-9), and the piers take the streamwise
    load the log gets from the water and its weight along the slope: their contact along x is that load within
    15 % over the second (measured 3,680 N against 3,782 N, 198 N of it the weight: 0.973; at first 3,790 against
    3,881 N) and within 25 % over
    each half (measured 0.931 and 1.000: the log rocks on the piers, its momentum change over half a second up to
    183 N). The two piers take equal shares while the log is pressed steadily, over 1.0-1.5 s (within 5 %; measured
    within 0.1 % in every run below), and the deck none. Once it rocks, over 1.5-2.0 s, which pier takes more is
    the run's own story: over the whole second the two shares were 0.83-1.12 of each other in 12 runs that differ
    at round-off or in the list's rebuild steps (kernel.skin 0.3-1.2 l0, the soluble wall's reach, before and after
    the rebuild fixes of December 25, 2026), so the second is held to 25 % (measured now: 1,809 and 1,871 N; at
    first 1,903 and 1,887 N, the rigid guard's 1,765 and 1,750 N of them).

    The water's part of the load is the log's pressure and viscous force, which includes the pressure of the
    piers' wall particles on the log's particles next to them: what the log passes on that way is in the piers'
    pressure force (bridge_part_force, 4.50 kN on each pier with the log against 3.46 kN without it, over the
    same second), not in the contact. The split is sensitive to the run's steps: recorded every 0.01 s instead of
    0.05 s the log rides higher on the piers and gives them 364 N of contact each against a load of 725 N (ratio
    1.004). About 40 s on one core."""
    r = held_run()
    t, vel = r["t"], r["vel"]
    assert r["mass"] == pytest.approx(604.8)
    assert np.all(r["contact"][t <= 0.7 + 1e-9] == 0.0) and np.all(r["rest"] == 0.0)
    assert np.all(np.abs(vel[t >= 1.0 - 1e-9, 0]) < 0.3), vel[:, 0]
    w = window(r, 1.0, 2.0)
    c, load = w["contact"], w["load"]
    assert w["T"] == pytest.approx(1.0)
    assert load - w["dp"] == pytest.approx(c[:, 0].sum(), rel=1e-9, abs=1e-6)  # the bookkeeping
    piers = c[1:, 0].sum()
    assert piers == pytest.approx(load, rel=0.15), (piers, load, r["mass"] * r["g"][0])
    assert c[1, 0] == pytest.approx(c[2, 0], rel=0.25) and abs(c[0]).max() == 0.0
    assert 0.0 < w["guard"][1, 0] <= c[1, 0] + 1e-9
    for t0, t1 in ((1.0, 1.5), (1.5, 2.0)):
        h = window(r, t0, t1)
        assert h["contact"][1:, 0].sum() == pytest.approx(h["load"], rel=0.25), (t0, h["contact"], h["load"])
    steady = window(r, 1.0, 1.5)["contact"]  # pressed steadily, before it rocks: the symmetric split
    assert steady[1, 0] == pytest.approx(steady[2, 0], rel=0.05), steady[1:, 0]


@pytest.mark.long
def test_a_run_resumed_while_the_log_presses_on_the_piers_ends_bit_for_bit_as_the_uninterrupted_one(tmp_path):
    """The held-log case with the log released 1.1 m upstream of the piers (it strikes them at about 0.3 s): a run
    stopped at 0.5 s resumes from its checkpoint at 0.4 s, in contact; the contact sums restart there, as the
    uninterrupted run's did at that record, so the contact, the pressure force's mean, the total and their peaks come
    out bit for bit the same
    (measured: 7.33 kN of contact on each pier over 0.3-0.4 s, the strike). About 45 s on one core."""
    import netCDF4

    from .test_cli import mpsflood

    cfg = tmp_path / "c.toml"
    cfg.write_text(FLOW + PIERS + LOG.replace("x = 3.0", "x = 4.9"))
    base = [str(cfg), "--no-progress", "--set", "time.output_interval=0.1", "--set", "output.checkpoint_every=2"]
    base += [a for o in DECK for a in ("--set", o)]
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    for out, end in ((full, 0.6), (part, 0.5)):
        r = mpsflood("run", *base, "--set", f"time.end={end}", "-o", str(out))
        assert r.returncode == 0, r.stderr
    r = mpsflood("run", *base, "--set", "time.end=0.6", "--resume", str(part))
    assert r.returncode == 0 and "(record 4)" in r.stderr, r.stderr
    with netCDF4.Dataset(full) as a, netCDF4.Dataset(part) as b:
        c = np.asarray(a["bridge_part_contact_x"][:])
        assert c[4, 1] > 1000.0 and c[5, 1] > 0.0  # in contact on both sides of the checkpoint at record 4
        for name in ("bridge_part_force_x", "bridge_part_force_mean_x", "bridge_part_contact_x",
                     "bridge_part_contact_y", "bridge_part_total_x", "timber_x", "peak_part_force_contact",
                     "peak_part_force_total"):
            np.testing.assert_array_equal(a[name][:], b[name][:], err_msg=name)


def test_the_run_does_not_depend_on_the_steps_its_neighbour_lists_are_rebuilt_at():
    """The held-log case (soluble-wall inflow, two piers, a log) with the neighbour-list skin at 0.6 and 1.2 l0:
    the lists are rebuilt at other steps (about twice as often at 0.6 l0), and every kernel clips to its own
    radius, so the runs agree to round-off, step by step. Measured: 1e-13 m/s over the first 20 steps (then the AMG
    hierarchy's rebuilds fall on other steps and the solves differ within the PPE's tolerance, 1e-7 m/s). Before
    December 25, 2026 they differed by 1e-4 m/s from the fourth step: a wall beside a soluble-wall particle that
    turned into fluid between two rebuilds could not enter the solve until the next one, and the soluble wall's
    particles in the kernels stopped short of the farthest unknowns' neighbourhoods."""
    def model(skin):
        cfg = config.loads(FLOW + PIERS + LOG, list(DECK) + ["time.end=2.0", f"kernel.skin={skin}"])
        return Simulation(cfg).model

    a, b = model(0.6), model(1.2)
    for _ in range(20):
        dt = a.stable_dt()  # the same step for both (b's own differs at round-off)
        a.step(dt)
        b.step(dt)
        np.testing.assert_allclose(a.vel, b.vel, rtol=0, atol=1e-10)
        np.testing.assert_allclose(a.p, b.p, rtol=1e-12, atol=1e-6)
    assert a.nlist.builds > b.nlist.builds + 3  # the lists were rebuilt at other steps
