"""Ensembles: the members' draws, their validation, runs on a Dask LocalCluster and on an external scheduler,
resume, failures, and the statistics (Wilson bounds against a hand computation)."""

import os
import signal
import socket
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import netCDF4
import numpy as np
import pytest

from mpsflood.config import ConfigError
from mpsflood.ensemble.spec import member_config, plan
from mpsflood.ensemble.stats import point_stats, wilson

from .helpers import CONFIGS, ROOT, same_run
from .test_cli import ENV, mpsflood

TINY = ROOT / "tests" / "data" / "ensemble_tiny.toml"
pytest.importorskip("distributed")


def _plan(text=None, overrides=(), members=None):
    return plan(text if text is not None else TINY.read_text(), list(overrides), str(TINY), members)


# --- statistics ---------------------------------------------------------------------------------------------------
def test_wilson_bounds_match_a_hand_computation():
    """3 of 10, z = 1.95996: centre (0.3 + z^2/20) / (1 + z^2/10) = 0.49207 / 1.38415 = 0.35550, half-width
    z sqrt(0.3 * 0.7 / 10 + z^2 / 400) / 1.38415 = 1.95996 * 0.174939 / 1.38415 = 0.24772: [0.10779, 0.60322].
    0 of 16: [0, z^2/16 / (1 + z^2/16)] = [0, 0.19361]."""
    p, lo, hi = wilson(3, 10)
    assert p == 0.3 and lo == pytest.approx(0.10779, abs=2e-5) and hi == pytest.approx(0.60322, abs=2e-5)
    p, lo, hi = wilson(0, 16)
    assert (p, lo) == (0.0, 0.0) and hi == pytest.approx(0.19361, abs=2e-5)
    p, lo, hi = wilson(16, 16)
    assert hi == 1.0 and lo == pytest.approx(1 - 0.19361, abs=2e-5)
    assert all(np.isnan(wilson(0, 0)))


def test_wilson_interval_holds_its_proportion_at_every_count():
    """low <= k/n <= high for every k of every n up to 100, exactly at the ends (0 of 6 rounded to a low of 3e-17
    above p = 0, and `mpsflood plot` of that summary raised 'yerr must not contain negative values')."""
    for n in range(1, 101):
        for k in range(n + 1):
            p, lo, hi = wilson(k, n)
            assert lo <= p <= hi, (k, n, lo, p, hi)
        assert wilson(0, n)[1] == 0.0 and wilson(n, n)[2] == 1.0


def test_point_statistics_count_completed_members_only():
    rows = [{"status": "completed", "jam": 1.0, "blocked": 0.0, "overtopped": 1.0, "peak_backwater": 1.2,
             "peak_bridge_force": 100.0},
            {"status": "completed", "jam": 0.0, "blocked": 0.0, "overtopped": 1.0, "peak_backwater": 1.4,
             "peak_bridge_force": 300.0},
            {"status": "failed", "jam": 1.0, "failure": "dt"}]
    st = point_stats(rows)
    assert (st["n_completed"], st["n_failed"], st["p_jam"], st["p_overtopped"]) == (2, 1, 0.5, 1.0)
    assert st["peak_backwater_q"][2] == pytest.approx(1.3)  # the median of 1.2 and 1.4


# --- the draws ---------------------------------------------------------------------------------------------------
def test_the_same_seed_gives_the_same_members_and_each_slot_its_own_draw():
    a, b = _plan(), _plan()
    assert [m.overrides for m in a.members] == [m.overrides for m in b.members]
    assert len(a.members) == 4 and a.points == [{"time.dt_min": 1e-6}, {"time.dt_min": 0.05}]
    # numbered slot by slot: member j * 2 + p is slot j at grid point p
    assert [(m.slot, m.point) for m in a.members] == [(0, 0), (0, 1), (1, 0), (1, 1)]
    xs = [m.drawn["scene.timbers.1.x"] for m in a.members]
    assert all(4.8 <= x <= 5.2 for x in xs)  # uniform +-0.2 m about x = 5.0 m
    assert xs[0] == xs[1] and xs[2] == xs[3] and xs[0] != xs[2]  # common random numbers across grid points
    grown = _plan(members=3)  # a grown ensemble keeps its first members, their draws and their numbers
    assert [m.overrides for m in grown.members[:4]] == [m.overrides for m in a.members]
    other = _plan(overrides=["ensemble.seed=8"])
    assert other.members[0].drawn != a.members[0].drawn
    cfg = member_config(a, a.members[1])
    assert cfg.time.dt_min == 0.05 and cfg.scene.timbers[0].x == a.members[1].drawn["scene.timbers.1.x"]


def test_nothing_drawn_means_one_member_per_grid_point():
    text = TINY.read_text().split("[[ensemble.vary]]")[0] + (
        '[[ensemble.vary]]\nkey = "scene.bridge.clearance"\nvalues = [1.1, 1.3]\n')
    pl = plan(text, [], "tiny")
    assert len(pl.members) == 2 and [m.overrides for m in pl.members] == [["scene.bridge.clearance=1.1"],
                                                                           ["scene.bridge.clearance=1.3"]]


def test_a_draw_over_every_timber_draws_each_apart():
    text = (CONFIGS / "sg07.toml").read_text().split("[ensemble]")[0] + (
        "\n[ensemble]\nmembers = 3\n\n[[ensemble.vary]]\nkey = \"scene.timbers.*.y\"\nperturb = \"normal\"\n"
        "sigma = 0.01\n")
    pl = plan(text, [], "sg07+ensemble")
    m = pl.members[0]
    assert sorted(m.drawn) == [f"scene.timbers.{i}.y" for i in range(1, 5)]
    assert len(set(m.drawn.values())) == 4 and all(abs(v - 0.9) < 0.06 for v in m.drawn.values())


BAD = [
    ('key = "scene.bridge.clerance"\nvalues = [1.0]', "ensemble.vary[1]", "clearance"),
    ('key = "scene.bridge.clearance"\nvalues = [1.0]\nperturb = "uniform"\nlow = 0.0\nhigh = 1.0',
     "ensemble.vary[1]", "not both"),
    ('key = "scene.bridge.clearance"', "ensemble.vary[1]", "not neither"),
    ('key = "scene.bridge.clearance"\nperturb = "uniform"\nlow = 1.0\nhigh = 1.0', "ensemble.vary[1].low",
     "low < high"),
    ('key = "scene.bridge.clearance"\nperturb = "normal"', "ensemble.vary[1].sigma", "missing"),
    ('key = "scene.timbers.*.specific_gravity"\nperturb = "uniform"\nlow = 2.0\nhigh = 3.0\nmode = "set"',
     "ensemble.vary[1]", "specific_gravity"),
    ('key = "scene.bridge.*"\nvalues = [1.0]', "ensemble.vary[1].key", "scene.timbers.*.KEY"),
    ('key = "scene.bridge.clearance"\nvalues = []', "ensemble.vary[1].values", "non-empty"),
    ('key = "scene.bridge"\nvalues = [1.0]', "ensemble.vary[1]", "table"),
    ('key = "scene.timbers.5.x"\nperturb = "uniform"\nlow = 0.0\nhigh = 1.0', "ensemble.vary[1].key", "N from 1 to 1"),
    ('key = "scene.bridge.clearance"\nvalues = [1' + "0" * 400 + ']', "ensemble.vary[1].values", "finite numbers"),
]


@pytest.mark.parametrize("entry, where, says", BAD)
def test_bad_vary_entries_exit_2_naming_the_entry(tmp_path, entry, where, says):
    cfg = tmp_path / "e.toml"
    cfg.write_text(TINY.read_text().split("[[ensemble.vary]]")[0] + "[[ensemble.vary]]\n" + entry + "\n")
    r = mpsflood("ensemble", str(cfg), "-o", str(tmp_path / "out"))
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"mpsflood: error: {where}") and says in lines[0], lines
    assert not (tmp_path / "out").exists()  # nothing ran


def test_more_workers_than_cores_is_refused(tmp_path):
    n = (os.cpu_count() or 1) + 1
    r = mpsflood("ensemble", str(TINY), "-o", str(tmp_path / "o"), "--workers", str(n))
    assert r.returncode == 2 and "exceeds this machine's" in r.stderr


# --- runs on a local cluster ----------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def local_ensemble(tmp_path_factory):
    out = tmp_path_factory.mktemp("ens") / "e"
    r = mpsflood("ensemble", str(TINY), "-o", str(out), "--workers", "2", "--no-progress")
    assert r.returncode == 0, r.stderr
    return out, r


def test_local_cluster_runs_every_member_and_records_the_failed_ones(local_ensemble):
    out, r = local_ensemble
    assert "on a local cluster of 2 worker processes" in r.stderr
    with netCDF4.Dataset(out / "ensemble.nc") as ds:
        status = list(ds["status"][:])
        meanings = ds["status"].flag_meanings.split()
        assert [meanings[s] for s in status] == ["completed", "failed", "completed", "failed"]
        assert "fell below time.dt_min" in ds["failure"][1]
        assert list(ds["n_completed"][:]) == [2, 0] and list(ds["n_failed"][:]) == [0, 2]
        # the summary holds each member's own outcomes
        for i in (0, 2):
            with netCDF4.Dataset(out / f"member_{i:04d}.nc") as dm:
                assert dm.status == "completed"
                assert float(ds["peak_backwater"][i]) == float(dm["peak_backwater"][...])
                assert int(ds["jam"][i]) == int(dm["jam"][...])
    for line in ("time.dt_min", "2/0", "0/2"):
        assert line in r.stdout  # the summary table


def test_a_member_file_equals_a_single_run_of_its_drawn_config(local_ensemble, tmp_path):
    out, _ = local_ensemble
    pl = _plan()
    m = pl.members[2]
    single = tmp_path / "single.nc"
    sets = [a for o in m.overrides for a in ("--set", o)]
    # the member ran with 1 numba thread; so does this run (the results do not depend on it, but pin it anyway)
    r = subprocess.run([sys.executable, "-m", "mpsflood.cli", "run", str(TINY), "-o", str(single), *sets],
                       capture_output=True, text=True, cwd=ROOT, env=dict(ENV, NUMBA_NUM_THREADS="1"), timeout=600)
    assert r.returncode == 0, r.stderr
    same_run(out / f"{m.name}.nc", single)


def test_a_member_reruns_from_its_own_file(local_ensemble, tmp_path):
    """`mpsflood run member.nc -o NEW.nc` runs the member's drawn config (not the base config of its text) and
    gives its records bit for bit; `mpsflood info member.nc --config` is TOML that runs the same."""
    out, _ = local_ensemble
    env = dict(ENV, NUMBA_NUM_THREADS="1")  # the members ran with --threads 1

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "mpsflood.cli", *map(str, args)], capture_output=True,
                              text=True, cwd=tmp_path, env=env, timeout=600)

    member = out / "member_0000.nc"
    r = cli("run", member, "-o", "again.nc")
    assert r.returncode == 0, r.stderr
    same_run(member, tmp_path / "again.nc")  # the config text with the member's draws included
    r = cli("info", member, "--config")
    assert r.returncode == 0, r.stderr
    drawn = float(_plan().members[0].overrides[0].split("=")[1])
    assert tomllib.loads(r.stdout)["scene"]["timbers"][0]["x"] == drawn != 5.0  # the member's, not the base's
    (tmp_path / "c.toml").write_text(r.stdout, encoding="utf-8")
    r = cli("run", "c.toml", "-o", "c.nc")
    assert r.returncode == 0, r.stderr
    with netCDF4.Dataset(member) as da, netCDF4.Dataset(tmp_path / "c.nc") as db:
        assert set(da.variables) == set(db.variables)
        for name in da.variables:
            np.testing.assert_array_equal(np.asarray(da[name][...]), np.asarray(db[name][...]), err_msg=name)


def test_a_rerun_skips_finished_members_and_resumes_the_rest(local_ensemble, tmp_path):
    out, _ = local_ensemble
    before = {p.name: p.stat().st_mtime_ns for p in out.glob("member_*.nc")}
    # member 2 as if the ensemble had been killed in it: status 'running'; it resumes from its last checkpoint
    with netCDF4.Dataset(out / "member_0002.nc", "a") as ds:
        ds.status = "running"
    r = mpsflood("ensemble", str(TINY), "-o", str(out), "--workers", "2", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "3 of 4 members already finished" in r.stderr and "1 members run, 3 skipped" in r.stderr
    assert "member_0002 completed (1 of the 1 to run)" in r.stderr  # counted against what this call runs
    after = {p.name: p.stat().st_mtime_ns for p in out.glob("member_*.nc")}
    assert all(after[n] == before[n] for n in before if n != "member_0002.nc")
    with netCDF4.Dataset(out / "member_0002.nc") as ds:
        assert ds.status == "completed" and "resumed_from" in ds.ncattrs()


def test_a_folder_of_another_ensemble_is_refused(local_ensemble):
    out, _ = local_ensemble
    r = mpsflood("ensemble", str(TINY), "-o", str(out), "--set", "ensemble.seed=99", "--no-progress")
    assert r.returncode == 2
    assert "was made by a different ensemble" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_a_config_whose_comments_changed_resumes_the_same_folder(local_ensemble, tmp_path):
    """An edit of the config's comments or title (a cost note brought up to date) changes no member: the folder is
    the same ensemble and its finished members are skipped; a changed value is still refused."""
    out, _ = local_ensemble
    edited = tmp_path / "tiny.toml"
    text = TINY.read_text(encoding="utf-8").replace("\n#", "\n# edited:", 1)
    assert '\ntitle = "' in text
    edited.write_text("# a new first line\n" + text.replace('\ntitle = "', '\ntitle = "renamed: ', 1), encoding="utf-8")
    r = mpsflood("ensemble", str(edited), "-o", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    assert "4 of 4 members already finished" in r.stderr
    r = mpsflood("ensemble", str(edited), "-o", str(out), "--set", "time.end=0.5", "--no-progress")
    assert r.returncode == 2 and "was made by a different ensemble" in r.stderr


def test_a_second_ensemble_on_the_machine_runs_without_a_port_warning(tmp_path):
    """Port 8787 taken (by another ensemble's scheduler, or here by a socket): the local cluster's scheduler
    serves its HTTP endpoint elsewhere, as Dask does, and the ensemble's output has no warning of it."""
    import socket

    sock = socket.socket()
    try:
        sock.bind(("127.0.0.1", 8787))
        sock.listen(1)
    except OSError:  # taken already: the case itself
        pass
    try:
        r = mpsflood("ensemble", str(TINY), "-o", str(tmp_path / "e"), "--workers", "1", "--members", "1",
                     "--no-progress")
    finally:
        sock.close()
    assert r.returncode == 0, r.stderr
    assert "8787" not in r.stderr and "Warning" not in r.stderr, r.stderr


def test_sigint_stops_the_ensemble_and_keeps_finished_members(tmp_path):
    """Interrupted once the first member has completed: exit 130, the summary written, the count of members that
    finished (not of those started), a re-run skips the finished members (their files untouched) and finishes
    the rest."""
    from mpsflood.ensemble.stats import read_member

    out = tmp_path / "e"
    args = ["ensemble", str(TINY), "-o", str(out), "--workers", "1", "--no-progress", "--members", "3",
            "--set", "time.end=6"]
    # started with SIGINT ignored, as a shell starts a background job: the ensemble still stops on it
    p = subprocess.Popen([sys.executable, "-m", "mpsflood.cli", *args], cwd=ROOT, env=ENV,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    def first_done() -> bool:  # the file may be half written while we look: unreadable counts as not yet
        try:
            return read_member(out / "member_0000.nc")["status"] == "completed"
        except Exception:  # noqa: BLE001 - a file caught mid-write by another process
            return False

    # generous: on a loaded 2-core machine (CI beside other tests) the first member can take minutes; a SIGINT sent
    # before it completed would fail the test for the machine's load, not for the code (seen once, Dec 2026)
    deadline = time.time() + 600
    while time.time() < deadline and p.poll() is None and not first_done():
        time.sleep(0.2)
    if not first_done():
        p.kill()
        _, err = p.communicate(timeout=60)
        pytest.fail(f"the first member did not complete in 600 s (exit {p.returncode}): {err[-2000:]}")
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "run the same command again to resume" in err
    import re

    ran = re.search(r"(\d+) members run \((\d+) not finished", err)  # what finished, not what was started
    assert ran and int(ran[1]) >= 1 and int(ran[1]) + int(ran[2]) == 6, err
    assert (out / "ensemble.nc").exists()
    kept = (out / "member_0000.nc").stat().st_mtime_ns
    r = mpsflood(*args)
    assert r.returncode == 0, r.stderr
    assert "members already finished" in r.stderr
    assert (out / "member_0000.nc").stat().st_mtime_ns == kept
    with netCDF4.Dataset(out / "ensemble.nc") as ds:
        meanings = ds["status"].flag_meanings.split()
        assert [meanings[s] for s in ds["status"][:]] == ["completed", "failed"] * 3
        wall = ds["run_wall_s"][:]  # each member's wall time (a resumed one's parts summed): what a member costs
        assert ds["run_wall_s"].units == "s" and np.all(np.isfinite(wall[::2])) and np.all(wall[::2] > 0), wall


# --- an external scheduler ------------------------------------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_an_external_scheduler_runs_the_same_command(tmp_path):
    """`dask scheduler` and two `dask worker` processes started by hand, then `--scheduler tcp://...`."""
    dask = str(Path(sys.executable).parent / "dask")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = dict(ENV, PYTHONPATH=str(ROOT))
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.time() + 60
        while time.time() < deadline:  # until the scheduler listens
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        for _ in range(2):
            procs.append(subprocess.Popen([dask, "worker", addr, "--nthreads", "1", "--no-dashboard"], cwd=ROOT,
                                          env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out = tmp_path / "e"
        r = mpsflood("ensemble", str(TINY), "-o", str(out), "--scheduler", addr, "--no-progress",
                     "--set", "time.end=0.3")
        assert r.returncode == 0, r.stderr
        assert f"on {addr}" in r.stderr
        with netCDF4.Dataset(out / "ensemble.nc") as ds:
            meanings = ds["status"].flag_meanings.split()
            assert [meanings[s] for s in ds["status"][:]] == ["completed", "failed", "completed", "failed"]
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path):
    r = mpsflood("ensemble", str(TINY), "-o", str(tmp_path / "e"), "--scheduler", f"tcp://127.0.0.1:{_free_port()}",
                 "--set", "time.end=0.1")
    assert r.returncode == 2, r.stderr
    last = r.stderr.strip().splitlines()[-1]  # after the one line that announces the members
    assert last.startswith("mpsflood: error: --scheduler") and "cannot reach it" in last and "Traceback" not in r.stderr


def test_member_config_errors_are_config_errors():
    with pytest.raises(ConfigError, match=r"--members"):
        _plan(members=0)


def test_info_and_plot_read_the_ensemble(local_ensemble, tmp_path):
    out, _ = local_ensemble
    r = mpsflood("info", str(out / "ensemble.nc"))
    assert r.returncode == 0, r.stderr
    assert "4 (2 completed, 2 failed)" in r.stdout and "time.dt_min = 0.05: 0 completed" in r.stdout
    r = mpsflood("plot", str(out / "ensemble.nc"), "-o", str(tmp_path))
    assert r.returncode == 0, r.stderr
    from PIL import Image

    for name in ("fragility.png", "peaks.png"):
        with Image.open(tmp_path / name) as im:
            assert im.size[0] > 500 and im.size[1] > 300


def test_plot_reads_a_summary_whose_interval_low_is_a_hair_above_its_proportion(local_ensemble, tmp_path):
    """A summary written before wilson() was exact at 0 of n holds p_*_low = 3e-17 above p = 0: `mpsflood plot`
    draws it (it raised 'yerr must not contain negative values')."""
    import shutil

    out, _ = local_ensemble
    old = tmp_path / "old.nc"
    shutil.copy(out / "ensemble.nc", old)
    with netCDF4.Dataset(old, "a") as ds:
        ds["p_jam_low"][:] = np.asarray(ds["p_jam"][:], float) + 2.8e-17
    r = mpsflood("plot", str(old), "-o", str(tmp_path / "fig"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "fig" / "fragility.png").is_file()


def test_report_of_the_ensemble_is_one_page_with_its_figures(local_ensemble, tmp_path):
    """`mpsflood report ensemble.nc -o DIR`: index.html with the members' counts, the probabilities' figures beside
    it (every image the page names exists) and the config (issue 38)."""
    import re

    out, _ = local_ensemble
    r = mpsflood("report", str(out / "ensemble.nc"), "-o", str(tmp_path / "rep"))
    assert r.returncode == 0, r.stderr
    page = (tmp_path / "rep" / "index.html").read_text(encoding="utf-8")
    imgs = re.findall(r'<img src="([^"]+)"', page)
    assert set(imgs) == {"fragility.png", "peaks.png"} and all((tmp_path / "rep" / f).is_file() for f in imgs)
    assert "4 (2 completed, 2 failed)" in page and "[ensemble]" in page


def test_the_3d_fragility_config_sweeps_gap_over_length_and_the_summary_stores_it(tmp_path):
    """configs/fragility_piers_3d.toml (issue 39): the drift supply's length swept as one number a point (a range
    [lo, hi] takes v as [v, v]), 16 members a point; every member's log has its point's length, and the summary's
    gap_over_length is the piers' clear gap (2.25 - 0.75 - 0.3 = 1.2 m) over it: 0.5, 0.75, 1.0, 1.25, 1.5 to 1e-12,
    with the swept length as its coordinate."""
    import netCDF4

    from mpsflood.ensemble.stats import write_summary

    path = CONFIGS / "fragility_piers_3d.toml"
    pl = plan(path.read_text(), source=str(path))
    lengths = [pt["scene.timber_supply.length"] for pt in pl.points]
    assert lengths == [2.4, 1.6, 1.2, 0.96, 0.8] and len(pl.members) == 5 * 16
    for m in pl.members[::7]:
        assert member_config(pl, m).scene.timber_supply.length == [lengths[m.point]] * 2
    small = plan(path.read_text(), source=str(path), members=1)
    write_summary(tmp_path / "ensemble.nc", small, [{"status": "not_run"} for _ in small.members])
    with netCDF4.Dataset(tmp_path / "ensemble.nc") as ds:
        g = ds["gap_over_length"]
        np.testing.assert_allclose(g[:], [0.5, 0.75, 1.0, 1.25, 1.5], rtol=1e-12)
        assert g.coordinates == "scene.timber_supply.length"
        from mpsflood.ensemble.report import fragility_axis

        key, x, label = fragility_axis(ds)  # the figures' x axis: the ratio, not the swept length
        assert key == "scene.timber_supply.length" and "gap" in label
        np.testing.assert_allclose(x, [0.5, 0.75, 1.0, 1.25, 1.5], rtol=1e-12)
        # a 3-D summary holds the piers' and parts' force peaks (N), not the 2-D deck's per metre
        assert ds["peak_pier_force"].units == "N" and "peak_pier_force_mean_q" in ds.variables
        assert "peak_bridge_force" not in ds.variables and "peak_bridge_force_q" not in ds.variables
    from mpsflood.ensemble.report import ensemble_info

    assert "length = 1.2 (gap / log length 1)" in ensemble_info(tmp_path / "ensemble.nc")


def test_a_completed_member_keeps_its_series_and_outcomes_without_its_checkpoint(local_ensemble, tmp_path):
    """drop_checkpoint (mpsflood ensemble --drop-checkpoints): a completed member's file rewritten without the
    ckpt_* variables holds every other variable with the same values, reads back as the same completed member
    (status, outcomes) and is skipped by the folder check of the same ensemble; run_member with the flag drops
    it itself, and its outcomes equal the member's with its checkpoint."""
    import shutil

    from mpsflood.ensemble.run import check_folder, run_member
    from mpsflood.ensemble.stats import read_member
    from mpsflood.output.netcdf import drop_checkpoint

    out, _ = local_ensemble
    src = out / "member_0000.nc"
    copy = tmp_path / "e" / "member_0000.nc"
    copy.parent.mkdir()
    shutil.copyfile(src, copy)
    before, after = drop_checkpoint(copy)
    assert after < before
    with netCDF4.Dataset(src) as a, netCDF4.Dataset(copy) as b:
        kept = [v for v in a.variables if not v.startswith("ckpt_")]
        assert any(v.startswith("ckpt_") for v in a.variables)
        assert sorted(b.variables) == sorted(kept)
        for v in kept:
            np.testing.assert_array_equal(np.ma.filled(a[v][...], -999), np.ma.filled(b[v][...], -999))
        assert {k: a.getncattr(k) for k in a.ncattrs()} == {k: b.getncattr(k) for k in b.ncattrs()}
    ra, rb = read_member(src), read_member(copy)
    assert rb["status"] == "completed"
    for k in ("jam", "peak_backwater", "peak_bridge_force", "t"):
        assert rb[k] == ra[k] or (np.isnan(ra[k]) and np.isnan(rb[k]))
    rows = check_folder(_plan(), copy.parent)
    assert rows[0]["status"] == "completed" and rows[1]["status"] == "not_run"
    again = tmp_path / "again"  # a folder whose member an earlier call completed: --drop-checkpoints drops it too
    again.mkdir()
    shutil.copyfile(src, again / "member_0000.nc")
    from mpsflood.ensemble.run import drop_finished_checkpoints

    pl = _plan()
    assert drop_finished_checkpoints(again, pl, check_folder(pl, again)) == 1
    assert drop_finished_checkpoints(again, pl, check_folder(pl, again)) == 0
    with netCDF4.Dataset(again / "member_0000.nc") as ds:
        assert not any(v.startswith("ckpt_") for v in ds.variables)
    m = pl.members[0]
    fresh = tmp_path / "fresh.nc"
    row = run_member(pl.text, pl.overrides + m.overrides, pl.base.source, str(fresh), 1, drop_checkpoint=True)
    assert row["status"] == "completed" and row["peak_backwater"] == ra["peak_backwater"]
    with netCDF4.Dataset(fresh) as ds:
        assert not any(v.startswith("ckpt_") for v in ds.variables)
