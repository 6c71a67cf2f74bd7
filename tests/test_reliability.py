"""Reliability (issue 27): splashes that leave the domain are removed and counted, not failures; a full disk or
a file-size limit while writing a record is survived (clear message, earlier records readable, ``--resume``
finishes the run); no input ends in a traceback (tests/test_fuzz.py)."""

import netCDF4
import numpy as np
import pytest

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.output.space import eoa
from mpsflood.simulation import Simulation, SimulationError

from .helpers import CONFIGS, ROOT
from .test_cli import mpsflood

# the wide dam break of test_cli's overtopping test: the run-up splashes over walls barely above the column
SPILL = [str(CONFIGS / "dambreak.toml"), "--set", "particles.l0=0.0146", "--set", "scene.tank.height=0.3",
         "--set", "scene.tank.fluid_width=0.3", "--set", "time.end=0.8", "--set", "time.dt_max=0.003",
         "--set", "time.output_interval=0.02", "--set", "output.checkpoint_every=2"]


# --- escapes ----------------------------------------------------------------------------------------------------
def test_a_splash_over_a_wall_top_is_removed_and_counted_and_the_run_completes(tmp_path):
    """Fluid conserved record by record: n_fluid + n_escaped = the initial fluid, exactly; every escaped
    particle is frozen (kind 'removed', at rest) where it left: outside the tank's x range, above its walls."""
    out = tmp_path / "spill.nc"
    r = mpsflood("run", *SPILL, "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "over the top of a wall" in r.stderr and "removed and counted in n_escaped" in r.stderr
    assert "Traceback" not in r.stderr
    with netCDF4.Dataset(out) as ds:
        assert ds.status == "completed"
        assert float(ds["time"][-1]) == pytest.approx(0.8)
        nf, ne = np.asarray(ds["n_fluid"][:]), np.asarray(ds["n_escaped"][:])
        assert ne[0] == 0 and ne[-1] > 0 and np.all(np.diff(ne) >= 0)
        np.testing.assert_array_equal(nf + ne, nf[0])
        assert ne[-1] < 0.05 * nf[0]  # within the default escapes.max_fraction
        kind, x, y = ds["kind"][-1], ds["x"][-1], ds["y"][-1]
        gone = kind == K.REMOVED
        assert np.count_nonzero(gone) == ne[-1]
        assert np.all(y[gone] > 0.3)  # over the walls' top, scene.tank.height
        assert np.all((x[gone] < 0.0) | (x[gone] > 0.584))  # past a wall's inner face
        np.testing.assert_array_equal(ds["u"][-1][gone], 0.0)
        # frozen: an escaped particle stays where it left, record after record
        k = int(np.flatnonzero(ne > 0)[0])
        first = np.flatnonzero(ds["kind"][k] == K.REMOVED)
        np.testing.assert_array_equal(ds["x"][k][first], x[first])
        np.testing.assert_array_equal(ds["y"][k][first], y[first])
    # a run stopped after the first escapes and resumed from its checkpoint ends where the whole run does
    part = tmp_path / "part.nc"
    r = mpsflood("run", *SPILL, "-o", str(part), "--set", "time.end=0.6")
    assert r.returncode == 0, r.stderr
    r = mpsflood("run", *SPILL, "--resume", str(part))
    assert r.returncode == 0, r.stderr
    with netCDF4.Dataset(out) as a, netCDF4.Dataset(part) as b:
        assert int(b["n_escaped"][30]) > 0  # the checkpoint resumed from (0.6 s) holds escapes
        for name in ("x", "y", "u", "v", "p", "kind", "n_fluid", "n_escaped"):
            np.testing.assert_array_equal(a[name][:], b[name][:], err_msg=name)


def test_escapes_beyond_the_limit_stop_the_run_with_the_diagnosis(tmp_path):
    out = tmp_path / "spill.nc"
    r = mpsflood("run", *SPILL, "-o", str(out), "--set", "escapes.max_fraction=0.001")
    assert r.returncode == 3, r.stderr
    assert "escapes.max_fraction = 0.001" in r.stderr and "over the top of a wall" in r.stderr
    with netCDF4.Dataset(out) as ds:
        assert ds.status == "failed" and ds.failure_check == "overtop"


def _tiny_channel(*overrides):
    cfg = config.load(ROOT / "tests" / "data" / "ensemble_tiny.toml", ["time.dt_min=1e-6", *overrides])
    return Simulation(cfg, log=lambda line: None)


def test_a_splash_above_the_channel_domain_is_removed_and_a_timber_leaving_still_fails():
    """A fluid particle thrown above the open domain's top (the fragility ensemble's 10 m splash) is removed at
    the next neighbour-list rebuild and counted apart from the outflow's removals; the run goes on. A timber
    leaving the same way is still a failure ('domain'), and so is the splash with escapes.action = 'fail'."""
    sim = _tiny_channel("time.end=0.2")
    m = sim.model
    top = sim.scene.bounds[3]
    i = int(np.flatnonzero(m.kind == K.FLUID)[-1])
    m.pos[i] = [6.0, top + 0.5]
    m.vel[i] = [0.0, 2.0]
    m.nlist.invalidate()
    summ = sim.run(t_end=0.2)
    assert summ.status == "completed" and m.t == pytest.approx(0.2)
    assert m.n_escaped == 1 and m.kind[i] == K.REMOVED
    assert m.outflow.removed == int(np.count_nonzero(m.kind == K.REMOVED)) - 1
    np.testing.assert_array_equal(m.pos[i], [6.0, top + 0.5])  # frozen where it left
    assert sim.record()["n_escaped"] == 1

    sim = _tiny_channel("time.end=0.2", "escapes.action=fail")
    m = sim.model
    m.pos[i] = [6.0, top + 0.5]
    m.nlist.invalidate()
    with pytest.raises(SimulationError) as e:
        sim.run(t_end=0.2)
    assert e.value.check == "domain"

    sim = _tiny_channel("time.end=0.2")
    m = sim.model
    j = int(np.flatnonzero(m.kind == K.TIMBER)[0])
    m.pos[m.body == m.body[j]] += [0.0, top + 1.0]
    m.nlist.invalidate()
    with pytest.raises(SimulationError) as e:
        sim.run(t_end=0.2)
    assert e.value.check == "domain" and m.n_escaped == 0


@pytest.mark.slow
def test_the_low_tank_dam_break_completes_with_its_escapes_counted(tmp_path):
    """The issue's case: the standard dam break in a tank 0.32 m high (the column is 0.292 m) to 1 s."""
    out = tmp_path / "low.nc"
    r = mpsflood("run", str(CONFIGS / "dambreak.toml"), "--set", "scene.tank.height=0.32", "--set", "time.end=1",
                 "-o", str(out))
    assert r.returncode == 0, r.stderr
    with netCDF4.Dataset(out) as ds:
        assert ds.status == "completed" and float(ds["time"][-1]) == pytest.approx(1.0)
        nf, ne = np.asarray(ds["n_fluid"][:]), np.asarray(ds["n_escaped"][:])
        assert ne[-1] > 0
        np.testing.assert_array_equal(nf + ne, nf[0])


# --- a full disk, imitated by a file-size limit -------------------------------------------------------------------
def _limited(nbytes):
    """preexec_fn of a child under a file-size limit of ``nbytes``: a write past it fails with EFBIG (SIGXFSZ
    ignored, as Python does anyway, so the process is not killed by it)."""
    import resource
    import signal

    def set_limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))

    return set_limit


DAMBREAK = [str(CONFIGS / "dambreak.toml"), "--set", "particles.l0=0.0073", "--set", "time.end=0.3",
            "--set", "time.output_interval=0.005", "--set", "output.checkpoint_every=5"]


def _records_equal(a, b, n=None):
    with netCDF4.Dataset(a) as da, netCDF4.Dataset(b) as db:
        n = len(db["time"]) if n is None else n
        for name in ("time", "x", "y", "u", "v", "p", "kind", "depth", "n_fluid", "n_escaped", "steps"):
            np.testing.assert_array_equal(da[name][:n], db[name][:n], err_msg=name)


def test_a_file_size_limit_stops_the_run_cleanly_and_resume_finishes_it(tmp_path):
    """The run meets the limit mid-way: exit 4 with one line naming the file and the command that continues it,
    no traceback; the records before the limit read back bit for bit equal to an unlimited run's; `--resume`
    once there is room ends where the unlimited run ends, record for record."""
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    r = mpsflood("run", *DAMBREAK, "-o", str(full))
    assert r.returncode == 0, r.stderr
    size = full.stat().st_size
    assert eoa(full) == size  # the room reserved past HDF5's end of allocated space is cut off at close
    r = mpsflood("run", *DAMBREAK, "-o", str(part), preexec_fn=_limited(3 * size // 4))
    assert r.returncode == 4, r.stderr
    assert "Traceback" not in r.stderr
    err = [line for line in r.stderr.splitlines() if line.startswith("mpsflood: error:")]
    assert len(err) == 1 and str(part) in err[0] and "File too large" in err[0], r.stderr
    assert "are kept and readable" in err[0] and f"--resume {part}" in err[0]
    assert part.stat().st_size <= 3 * size // 4
    with netCDF4.Dataset(part) as ds:
        n = len(ds["time"])
        assert ds.status == "running"  # not finished: an ensemble resumes it
        assert 5 < n < 61
    _records_equal(full, part)
    r = mpsflood("run", *DAMBREAK, "--resume", str(part))
    assert r.returncode == 0, r.stderr
    with netCDF4.Dataset(part) as ds:
        assert ds.status == "completed" and len(ds["time"]) == 61
    _records_equal(full, part)
    # resuming it again: nothing to run, said so, and the file untouched (it reran from its last checkpoint)
    before = part.read_bytes()
    r = mpsflood("run", *DAMBREAK, "--resume", str(part))
    assert r.returncode == 0 and "already completed" in r.stderr and "resuming" not in r.stderr, r.stderr
    assert part.read_bytes() == before


def test_no_room_for_even_the_header_leaves_no_file(tmp_path):
    out = tmp_path / "none.nc"
    r = mpsflood("run", *DAMBREAK, "-o", str(out), preexec_fn=_limited(4096))
    assert r.returncode == 4, r.stderr
    assert "Traceback" not in r.stderr and str(out) in r.stderr
    assert not out.exists()


def test_an_ensemble_member_without_room_is_failed_with_the_message_and_rerun_later(tmp_path):
    """Under a file-size limit too small for any member file (ensemble.nc still fits), every member is
    recorded failed with the run's message, the command exits 4; the same command once there is room runs
    them again: the tiny ensemble's outcome (the member with the time-step floor fails, the other completes)."""
    out = tmp_path / "e"
    args = ["ensemble", str(ROOT / "tests" / "data" / "ensemble_tiny.toml"), "-o", str(out), "--workers", "1",
            "--members", "1", "--no-progress"]
    r = mpsflood(*args, preexec_fn=_limited(150_000))
    assert r.returncode == 4, r.stderr
    assert "Traceback" not in r.stderr and "run the same command again" in r.stderr
    with netCDF4.Dataset(out / "ensemble.nc") as ds:
        meanings = ds["status"].flag_meanings.split()
        assert [meanings[s] for s in ds["status"][:]] == ["failed", "failed"]
        for i in range(2):
            assert "File too large" in ds["failure"][i] and f"member_{i:04d}.nc" in ds["failure"][i]
    r = mpsflood(*args)
    assert r.returncode == 0, r.stderr
    with netCDF4.Dataset(out / "ensemble.nc") as ds:
        meanings = ds["status"].flag_meanings.split()
        assert [meanings[s] for s in ds["status"][:]] == ["completed", "failed"]
        assert "fell below time.dt_min" in ds["failure"][1]
    with netCDF4.Dataset(out / "member_0000.nc") as ds:
        assert ds.status == "completed" and float(ds["time"][-1]) == pytest.approx(0.6)


# --- what already held: SIGKILL of a Dask worker, a truncated member file -------------------------------------------
def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _records(path) -> int:
    try:
        with netCDF4.Dataset(path) as ds:
            return len(ds["time"])
    except (OSError, KeyError, IndexError):
        return 0


@pytest.mark.slow
def test_sigkill_of_a_dask_worker_loses_no_member_and_a_truncated_member_is_rerun(tmp_path):
    """A scheduler and two workers (no nanny: each worker is its own process) started here on 127.0.0.1; one
    worker is killed (SIGKILL) while both run a member: the ensemble completes on the other, and each member
    file equals an undisturbed single run of its config, bit for bit. A member file then cut to half its size
    is run again by the same command (the others skipped) and again equals the single run. Every process is
    stopped by its id, within bounded waits."""
    import shutil
    import signal
    import subprocess
    import sys
    import time
    from pathlib import Path

    from mpsflood.ensemble.spec import plan

    from .helpers import same_run
    from .test_cli import ENV

    tiny = ROOT / "tests" / "data" / "ensemble_tiny.toml"
    dask = str(Path(sys.executable).parent / "dask")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = dict(ENV, PYTHONPATH=str(ROOT))
    out = tmp_path / "e"
    args = [sys.executable, "-m", "mpsflood.cli", "ensemble", str(tiny), "-o", str(out), "--scheduler", addr,
            "--no-progress", "--set", "time.end=2"]
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        import socket

        deadline = time.time() + 60
        while time.time() < deadline:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.2)
        workers = [subprocess.Popen([dask, "worker", addr, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                     "--host", "127.0.0.1"], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.DEVNULL) for _ in range(2)]
        procs += workers
        ens = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        procs.append(ens)
        deadline = time.time() + 240
        while time.time() < deadline and not (_records(out / "member_0000.nc") >= 2
                                              and _records(out / "member_0002.nc") >= 2):
            assert ens.poll() is None, ens.communicate()
            time.sleep(0.2)
        assert _records(out / "member_0000.nc") < 21 and _records(out / "member_0002.nc") < 21
        workers[0].send_signal(signal.SIGKILL)
        workers[0].wait(timeout=30)
        _, err = ens.communicate(timeout=300)
        assert ens.returncode == 0, err
        with netCDF4.Dataset(out / "ensemble.nc") as ds:
            meanings = ds["status"].flag_meanings.split()
            assert [meanings[s] for s in ds["status"][:]] == ["completed", "failed", "completed", "failed"]
        pl = plan(tiny.read_text(), ["time.end=2"], str(tiny), None)
        for i in (0, 2):
            single = tmp_path / f"single_{i}.nc"
            sets = [a for o in ["time.end=2", *pl.members[i].overrides] for a in ("--set", o)]
            r = subprocess.run([sys.executable, "-m", "mpsflood.cli", "run", str(tiny), "-o", str(single), *sets],
                               capture_output=True, text=True, cwd=ROOT, env=dict(ENV, NUMBA_NUM_THREADS="1"),
                               timeout=300)
            assert r.returncode == 0, r.stderr
            same_run(out / f"member_{i:04d}.nc", single)
        # a member file cut short (a disk that lost its tail): unreadable, so run again by the same command
        f = out / "member_0002.nc"
        keep = tmp_path / "member_0002_before.nc"
        shutil.copy(f, keep)
        with open(f, "r+b") as fh:
            fh.truncate(f.stat().st_size // 2)
        r = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, env=env, timeout=300)
        assert r.returncode == 0, r.stderr
        assert "3 of 4 members already finished" in r.stderr and "1 members run, 3 skipped" in r.stderr
        same_run(f, tmp_path / "single_2.nc")
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=20)
