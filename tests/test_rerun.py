"""A run file is enough to rerun it (``mpsflood run RUN.nc``, ``mpsflood info RUN.nc --config``), the shipped
configs are package data (``mpsflood run NAME``, ``mpsflood example``), and run files record the software."""

import os
import shutil
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import netCDF4
import numpy as np
import pytest

import mpsflood
from mpsflood import config, resources

from .helpers import ROOT

ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", HDF5_USE_FILE_LOCKING="FALSE", NUMBA_NUM_THREADS="1")
SETS = ["--set", "time.end=0.05", "--set", "time.output_interval=0.025"]


def mpsflood_cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "mpsflood.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=ENV, timeout=600)


def records(path) -> dict:
    """Every variable of a run file (records, checkpoints, outcomes) as arrays."""
    with netCDF4.Dataset(path) as ds:
        return {name: np.asarray(ds[name][...]) for name in ds.variables}


def assert_same_records(a, b):
    ra, rb = records(a), records(b)
    assert set(ra) == set(rb)
    for name in ra:
        np.testing.assert_array_equal(ra[name], rb[name], err_msg=name)  # bit for bit (NaN equal to NaN)


@pytest.fixture(scope="module")
def dam(tmp_path_factory):
    """The shipped dam break by name, from a folder without such a file, shortened by --set: 3 records."""
    d = tmp_path_factory.mktemp("rerun")
    r = mpsflood_cli("run", "dambreak", "-o", "a.nc", *SETS, cwd=d)
    assert r.returncode == 0, r.stderr
    return d


def test_a_shipped_config_runs_by_name(dam):
    with netCDF4.Dataset(dam / "a.nc") as ds:
        base, overrides = config.split_embedded(ds.config_toml)
        assert base == (ROOT / "configs" / "dambreak.toml").read_text(encoding="utf-8")
        assert overrides == ["time.end=0.05", "time.output_interval=0.025"]
        assert ds.config_source == "dambreak.toml (shipped)" and len(ds["time"]) == 3


def test_a_rerun_from_the_run_file_gives_the_same_records(dam):
    r = mpsflood_cli("run", "a.nc", "-o", "b.nc", cwd=dam)
    assert r.returncode == 0, r.stderr
    assert "differs" not in r.stderr  # same versions, thread count and platform: no note
    assert_same_records(dam / "a.nc", dam / "b.nc")
    with netCDF4.Dataset(dam / "a.nc") as da, netCDF4.Dataset(dam / "b.nc") as db:
        assert da.config_toml == db.config_toml  # the same text and overrides: a rerun of the rerun is the same


def test_info_config_is_toml_that_runs_the_same_run(dam):
    r = mpsflood_cli("info", "a.nc", "--config", cwd=dam)
    assert r.returncode == 0, r.stderr
    (dam / "c.toml").write_text(r.stdout, encoding="utf-8")
    resolved = tomllib.loads(r.stdout)
    assert resolved["time"]["end"] == 0.05 and resolved["time"]["output_interval"] == 0.025
    assert "# --set overrides" not in r.stdout  # the overrides are applied, not left as comments
    r = mpsflood_cli("run", "c.toml", "-o", "c.nc", cwd=dam)
    assert r.returncode == 0, r.stderr
    assert_same_records(dam / "a.nc", dam / "c.nc")


def test_a_rerun_takes_new_overrides_on_top_and_says_what_differs(dam):
    """--set on a rerun goes on top of the recorded overrides; a run file made with other versions or threads
    gets a note naming them (here the file is edited to say so)."""
    src = dam / "other.nc"
    shutil.copy(dam / "a.nc", src)
    with netCDF4.Dataset(src, "a") as ds:
        ds.numba_threads = np.int32(7)
        ds.numba_version = "0.0.1"
    r = mpsflood_cli("run", src, "-o", "d.nc", "--set", "time.end=0.075", cwd=dam)
    assert r.returncode == 0, r.stderr
    assert "numba_threads 7 -> 1" in r.stderr and "numba_version 0.0.1 -> " in r.stderr
    a, d = records(dam / "a.nc"), records(dam / "d.nc")
    assert len(d["time"]) == 4
    for name in ("x", "y", "u", "v", "p", "kind", "time", "dt", "steps"):
        np.testing.assert_array_equal(d[name][:3], a[name], err_msg=name)  # the first 0.05 s, bit for bit
    with netCDF4.Dataset(dam / "d.nc") as ds:
        assert config.split_embedded(ds.config_toml)[1] == ["time.end=0.05", "time.output_interval=0.025",
                                                            "time.end=0.075"]


@pytest.mark.parametrize("args, says", [
    (["run", "a.nc"], "pass -o NEW.nc"),
    (["run", "a.nc", "-o", "a.nc", "--overwrite"], "the run file being rerun"),
    (["run", "a.nc", "-o", "e.nc", "--set", "time.end=-1"], "time.end"),
    (["run", "nosuchconfig"], "nor a shipped config"),
    (["example", "nosuchconfig"], "no shipped config"),
    (["example", "dambreak", "-o", "a.nc"], "exists"),
])
def test_bad_reruns_and_names_exit_2_with_one_line(dam, args, says):
    r = mpsflood_cli(*args, cwd=dam)
    assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_run_files_record_the_software_and_info_shows_it(dam):
    import numba

    with netCDF4.Dataset(dam / "a.nc") as ds:
        for name in ("numba", "numpy", "scipy", "pyamg", "netCDF4"):
            assert getattr(ds, f"{name}_version") == metadata.version(name)
        assert ds.mpsflood_version == mpsflood.__version__ and int(ds.numba_threads) == 1
        assert ds.platform and numba.config.NUMBA_NUM_THREADS >= 1
    r = mpsflood_cli("info", "a.nc", cwd=dam)
    assert r.returncode == 0, r.stderr
    assert f"mpsflood {mpsflood.__version__}, numba {metadata.version('numba')}" in r.stdout
    assert "threads     1 (numba)" in r.stdout and "platform" in r.stdout


def test_the_version_comes_from_one_place():
    r = mpsflood_cli("--version", cwd=ROOT)
    assert r.returncode == 0 and r.stdout.split()[-1] == mpsflood.__version__ == metadata.version("mpsflood")
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert tomllib.loads(text)["project"]["dynamic"] == ["version"]


def test_the_shipped_configs_are_the_repository_configs_and_the_reference_data_package_data():
    """The package's configs are the top-level configs/ (the same files: mpsflood/configs links to it), and the
    wheel's package data takes both them (with the meshes they read) and the reference curves."""
    here = sorted(p.stem for p in (ROOT / "configs").glob("*.toml"))
    assert resources.config_names() == here
    for name in here:
        assert resources.config_text(name) == (ROOT / "configs" / f"{name}.toml").read_text(encoding="utf-8")
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    assert set(data["package-data"]["mpsflood"]) == {"configs/*.toml", "configs/meshes/*.stl", "reference_data/*.csv"}
    meshes = sorted(p.name for p in (ROOT / "configs" / "meshes").glob("*.stl"))
    assert meshes and all(resources.configs().joinpath("meshes", n).is_file() for n in meshes)
    csvs = sorted(p.name for p in (ROOT / "mpsflood" / "reference_data").glob("*.csv"))
    assert csvs and all(resources.reference_data(n).is_file() for n in csvs)


def test_example_lists_the_shipped_configs_and_writes_one_out(tmp_path):
    r = mpsflood_cli("example", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert [line.split()[0] for line in lines] == resources.config_names()
    sg07 = next(line for line in lines if line.startswith("sg07 "))
    assert "sg07: timbers pass the bridge" in sg07  # its title
    r = mpsflood_cli("example", "sg07", "-o", "mine.toml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "mine.toml").read_text(encoding="utf-8") == (ROOT / "configs" / "sg07.toml").read_text(
        encoding="utf-8")
    r = mpsflood_cli("example", "hydrostatic", cwd=tmp_path)
    assert r.returncode == 0 and r.stdout == (ROOT / "configs" / "hydrostatic.toml").read_text(encoding="utf-8")


def test_dumps_reads_back_equal_for_every_shipped_config_and_awkward_values():
    for name in resources.config_names():
        raw = tomllib.loads(resources.config_text(name))
        assert tomllib.loads(config.dumps(raw)) == raw, name
    odd = {"a b": "tab\tquote\"back\\slash\x7f\u00e9\n", "f": [1.5, float("inf"), -0.0, 1e-300, 0.1 + 0.2],
           "t": {"u": {}}, "arr": [{"x": 1, "s": {"q": [{"z": 2}]}}, {"x": 2}], "e": [], "m": [1, {"a": 1}]}
    assert tomllib.loads(config.dumps(odd)) == odd


def test_resolved_toml_loads_to_the_same_config():
    text = resources.config_text("sg07")
    cfg = config.loads(text, ["time.end=0.3", "scene.timbers.2.x=20.5", "pressure.solver=sa_cg"])
    back = config.loads(config.resolved_toml(cfg.text, source="x.nc"), source="c.toml")
    assert back.root.to_dict() == cfg.root.to_dict()
    assert back.scene.timbers[1].x == 20.5 and back.time.end == 0.3


def test_a_run_file_path_is_not_taken_for_a_name(tmp_path):
    """A file of the given name wins over a shipped config of that name."""
    (tmp_path / "hydrostatic").write_text("title = 'mine'\n[time]\nend = -1\n", encoding="utf-8")
    r = mpsflood_cli("check", "hydrostatic", cwd=tmp_path)
    assert r.returncode == 2 and "time.end" in r.stderr
    assert Path(tmp_path / "hydrostatic").is_file()
