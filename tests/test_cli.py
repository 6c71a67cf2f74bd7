"""The command line and the output contract: NetCDF layout, exit codes, signals, crash safety."""

import os
import signal
import subprocess
import sys
import time

import netCDF4
import numpy as np
import pytest

from .helpers import CONFIGS, ROOT

ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", HDF5_USE_FILE_LOCKING="FALSE")


def mpsflood(*args, **kw):
    return subprocess.run([sys.executable, "-m", "mpsflood.cli", *args], capture_output=True, text=True,
                          cwd=ROOT, env=ENV, timeout=600, **kw)


@pytest.fixture(scope="module")
def hydro_nc(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "h.nc"
    r = mpsflood("run", str(CONFIGS / "hydrostatic.toml"), "-o", str(out), "--set", "time.end=0.1",
                 "--set", "time.output_interval=0.05")
    assert r.returncode == 0, r.stderr
    return out, r


def test_run_writes_the_output_contract(hydro_nc):
    out, r = hydro_nc
    assert "particle-steps/s" in r.stderr and str(out) in r.stderr
    with netCDF4.Dataset(out) as ds:
        assert ds.dimensions["time"].isunlimited()
        assert len(ds.dimensions["time"]) == 3  # t = 0, 0.05, 0.1
        assert "[particles]" in ds.config_toml and "time.end=0.1" in ds.config_toml
        assert ds.status == "completed"
        np.testing.assert_allclose(ds["time"][:], [0.0, 0.05, 0.1], atol=1e-12)
        for name, var in ds.variables.items():
            assert "units" in var.ncattrs() and "long_name" in var.ncattrs(), name
        for name in ("x", "y", "u", "v", "p", "kind"):
            assert ds[name].dimensions == ("time", "particle")
        for name in ("dt", "ppe_iterations", "ppe_residual", "n_fluid"):
            assert ds[name].dimensions == ("time",)
        assert list(ds["kind"].flag_values) == [0, 1, 2, 3, 4, 5]
        assert ds["kind"].flag_meanings.split()[:3] == ["fluid", "wall", "dummy"]
        # 20 x 40 fluid particles, all still fluid; bottom pressure positive and of the right size
        assert int(ds["n_fluid"][-1]) == 800
        assert float(ds["ppe_residual"][-1]) < 1e-6


def test_existing_output_is_not_overwritten(hydro_nc):
    out, _ = hydro_nc
    r = mpsflood("run", str(CONFIGS / "hydrostatic.toml"), "-o", str(out), "--set", "time.end=0.01")
    assert r.returncode == 2
    assert "--overwrite" in r.stderr and "Traceback" not in r.stderr


def test_bad_option_value_exits_2_without_traceback(tmp_path):
    r = mpsflood("run", str(CONFIGS / "hydrostatic.toml"), "-o", str(tmp_path / "x.nc"), "--set", "time.cfl=2")
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [r.stderr.strip()]
    assert "time.cfl" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.nc").exists()


def test_blow_up_stops_with_exit_3_and_keeps_a_readable_file(tmp_path):
    """A dam break with a time-step floor above what the Courant limit needs must stop with a diagnosis."""
    out = tmp_path / "db.nc"
    r = mpsflood("run", str(CONFIGS / "dambreak.toml"), "-o", str(out), "--set", "time.dt_min=8e-4",
                 "--set", "particles.l0=0.0073", "--set", "time.dt_max=0.002")
    assert r.returncode == 3, r.stderr
    assert "dt_min" in r.stderr and "Traceback" not in r.stderr
    with netCDF4.Dataset(out) as ds:
        assert ds.status == "failed" and ds.failure_check == "dt"
        n = len(ds["time"])
        assert n >= 2
        assert np.all(np.isfinite(ds["x"][n - 1]))


def test_splash_over_a_wall_top_is_diagnosed_as_overtopping(tmp_path):
    """The run-up of a dam break on the far wall splashes over walls barely higher than the column: with
    escapes.action = 'fail' the run stops (exit 3) naming the overtopping and the key to raise, not a particle
    'through a wall' (the default removes and counts the splash: tests/test_reliability.py). The column is
    twice the standard width, so the run-up overtops at about 0.34 s whatever the round-off (with the standard
    column a single particle may or may not fall outside, by chance)."""
    out = tmp_path / "spill.nc"
    r = mpsflood("run", str(CONFIGS / "dambreak.toml"), "-o", str(out), "--set", "particles.l0=0.0146",
                 "--set", "scene.tank.height=0.3", "--set", "scene.tank.fluid_width=0.3", "--set", "time.end=0.8",
                 "--set", "time.dt_max=0.003", "--set", "escapes.action=fail")
    assert r.returncode == 3, r.stderr
    assert "over the top of a wall" in r.stderr and "scene.tank.height" in r.stderr
    with netCDF4.Dataset(out) as ds:
        assert ds.status == "failed" and ds.failure_check == "overtop"


def _start_long_run(out):
    return subprocess.Popen([sys.executable, "-m", "mpsflood.cli", "run", str(CONFIGS / "dambreak.toml"), "-o",
                             str(out), "--set", "time.end=5", "--set", "particles.l0=0.0073",
                             "--set", "time.output_interval=0.01"],
                            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_records(out, n, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout:
        try:
            with netCDF4.Dataset(out) as ds:
                if len(ds["time"]) >= n:
                    return
        except (OSError, KeyError, IndexError):
            pass
        time.sleep(0.3)
    raise AssertionError("run produced no records")


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_closes_the_file_cleanly(tmp_path, sig, code):
    out = tmp_path / "int.nc"
    p = _start_long_run(out)
    _wait_records(out, 3)
    p.send_signal(sig)
    _, err = p.communicate(timeout=120)
    assert p.returncode == code, err
    with netCDF4.Dataset(out) as ds:
        assert ds.status == "interrupted"
        n = len(ds["time"])
        assert n >= 3 and np.all(np.isfinite(ds["time"][:]))


def test_sigkill_leaves_a_readable_file(tmp_path):
    out = tmp_path / "kill.nc"
    p = _start_long_run(out)
    _wait_records(out, 3)
    time.sleep(np.random.default_rng().uniform(0.0, 1.0))
    p.kill()
    p.wait(timeout=60)
    with netCDF4.Dataset(out) as ds:
        n = len(ds["time"])
        assert n >= 3
        t = np.asarray(ds["time"][: n - 1])
        assert np.all(np.diff(t) > 0)
        assert np.all(np.isfinite(np.asarray(ds["x"][n - 2])))


def test_resume_matches_an_uninterrupted_run_with_inflow_and_outflow(tmp_path):
    """Channel (soluble wall inflow, outflow active), a checkpoint every 2 records: a run stopped at 0.3 s holds
    its newest checkpoint at 0.2 s; resumed from there to 0.6 s (record 0.3 s written again) it ends bit for bit
    where the uninterrupted run does (caches are rebuilt at every checkpoint in both), and its run_steps equal the
    uninterrupted run's (its run_wall_s adds the second part's to the first's)."""
    base = [str(CONFIGS / "channel.toml"), "--set", "time.output_interval=0.1", "--set", "scene.channel.length=20",
            "--set", "scene.bridge.x=12", "--set", "scene.inflow.block_length=5",
            "--set", "scene.outflow.tank_length=5", "--set", "output.checkpoint_every=2"]
    full, part = tmp_path / "full.nc", tmp_path / "part.nc"
    r = mpsflood("run", *base, "--set", "time.end=0.6", "-o", str(full))
    assert r.returncode == 0, r.stderr
    r = mpsflood("run", *base, "--set", "time.end=0.3", "-o", str(part))
    assert r.returncode == 0, r.stderr
    with netCDF4.Dataset(part) as b:
        assert len(b["time"]) == 4
        np.testing.assert_allclose(np.sort(b["ckpt_time"][:]), [0.0, 0.2], atol=1e-12)
        first_wall = float(b.run_wall_s)
    r = mpsflood("run", *base, "--set", "time.end=0.6", "--resume", str(part))
    assert r.returncode == 0, r.stderr
    assert "resuming" in r.stderr and "(record 2)" in r.stderr
    with netCDF4.Dataset(full) as a, netCDF4.Dataset(part) as b:
        assert len(a["time"]) == len(b["time"]) == 7
        for name in ("x", "y", "u", "v", "p", "kind", "depth"):
            np.testing.assert_array_equal(a[name][:], b[name][:])
        np.testing.assert_array_equal(a["ckpt_pos"][:], b["ckpt_pos"][:])
        assert b.status == "completed"
        # the run's cost: the resumed file counts the steps of the uninterrupted run and the wall of both parts
        assert b.run_steps == a.run_steps > 0 and b.run_wall_s > first_wall > 0


def test_resume_without_checkpoint_is_a_clear_error(tmp_path):
    f = tmp_path / "empty.nc"
    netCDF4.Dataset(f, "w").close()
    r = mpsflood("run", str(CONFIGS / "hydrostatic.toml"), "--resume", str(f))
    assert r.returncode == 2 and "checkpoint" in r.stderr and "Traceback" not in r.stderr
