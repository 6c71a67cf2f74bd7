"""Every reading command on every kind of run file (issue 38): `info`, `plot`, `report`, `export`, `animate` and the
rerun (`mpsflood run RUN.nc -o NEW.nc`) on a 2-D channel with two timbers, a 2-D tank with probes, a 3-D tank with
probes, a 3-D channel with a log, a deck and a gauge, an interrupted run and that run resumed to its end. Each exits
0 without a traceback. The run files are tiny (l0 = 0.2 m channels, a 0.2 m cube of 3-D water, two to seven records),
each made once for the module and in this process (the kernels compiled once); the commands run through click's
CliRunner. About 18 s on one core with numba's cache warm (55 s cold, most of it the kernels' compilation that the
other tests' runs share).

Also here: the progress bar's rate and ETA after a resume count only the steps of this process."""

from __future__ import annotations

import shutil
import signal
import traceback

import netCDF4
import pytest
from click.testing import CliRunner

from mpsflood import config
from mpsflood.cli import main
from mpsflood.runner import run_to_file
from mpsflood.simulation import ProgressBar, Simulation

from .helpers import CONFIGS, ROOT, SMALL_TANK_3D
from .test_channel3d import FLOW, LOG

# tests/data/ensemble_tiny.toml without its [ensemble]: a 12 m channel at l0 = 0.2 m with a deck at x = 8 m and
# its timber at x = 5 m; a second timber at x = 3 m
CHANNEL_2D = (ROOT / "tests" / "data" / "ensemble_tiny.toml").read_text(encoding="utf-8").split("[ensemble]")[0] + """
[[scene.timbers]]
x = 3.0
y = 0.9
length = 1.6
thickness = 0.4
specific_gravity = 0.7
"""
# the 3-D channel of tests/test_channel3d.py, 0.8 m wide, with a short floating log, a deck and a gauge
CHANNEL_3D = FLOW + LOG.replace("length = 2.4", "length = 0.4").replace("z = 1.6", "z = 0.4") + """
[[output.probes]]
name = "g"
type = "gauge"
x = 4.0
z = 0.4
"""
DECK_3D = ["scene.channel.width=0.8", "scene.bridge.enabled=true", "scene.bridge.x=6.0", "scene.bridge.clearance=1.4",
           "scene.bridge.length=1.2", "scene.bridge.thickness=0.4"]

THREE_D = ("tank3", "channel3")
NAMES = ("channel2", "tank2", "tank3", "channel3", "interrupted", "resumed")


def _invoke(*args):
    """``mpsflood ARGS`` in this process: (exit code, stdout and stderr together); a raised exception's traceback
    is in the text, so that the assertions below show it."""
    r = CliRunner().invoke(main, [str(a) for a in args])
    text = r.output  # stdout and stderr, interleaved
    if r.exception is not None and not isinstance(r.exception, SystemExit):
        text += "".join(traceback.format_exception(*r.exc_info))
    return r.exit_code, text


def _ok(*args):
    code, text = _invoke(*args)
    assert code == 0 and "Traceback" not in text, f"mpsflood {' '.join(map(str, args))}: exit {code}\n{text}"
    return text


def _interrupt_after(t_stop):
    """An ``_after_step`` for Simulation that stops the run as SIGINT does once it passes ``t_stop`` (s)."""

    def after_step(sim):
        if sim.model.t >= t_stop:
            sim._on_signal(signal.SIGINT, None)

    return after_step


CONFIGS_OF = {
    "channel2": lambda: config.loads(CHANNEL_2D, ["time.end=0.2", "time.dt_min=1e-6"]),
    "tank2": lambda: config.load(CONFIGS / "hydrostatic.toml", ["time.end=0.1", "time.output_interval=0.05",
                                                                "output.probes=[{name = 'p', x = 0.2, y = 0.2}, "
                                                                "{name = 'h', type = 'gauge', x = 0.2}]"]),
    "tank3": lambda: config.load(CONFIGS / "hydrostatic_3d.toml", [*SMALL_TANK_3D, "time.end=0.02",
                                                                   "time.output_interval=0.01",
                                                                   "output.probe_interval=0"]),
    "channel3": lambda: config.loads(CHANNEL_3D, [*DECK_3D, "time.end=0.2", "time.output_interval=0.1"]),
}


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    """``run_file(name)``: the path of the matrix's run file ``name``, made on first use and kept for the module
    (the resumed run is a copy of the interrupted one; one test per file, so that each is made once even where
    pytest-xdist spreads the tests over workers)."""
    d = tmp_path_factory.mktemp("matrix")
    made = {}

    def get(name):
        if name in made:
            return made[name]
        out = d / f"{name}.nc"
        if name in CONFIGS_OF:
            res = run_to_file(CONFIGS_OF[name](), out)
            assert res.status == "completed", (name, res.messages)
        elif name == "interrupted":  # the 2-D channel to 0.3 s, a checkpoint at every record, stopped after 0.12 s
            cfg = config.loads(CHANNEL_2D, ["time.end=0.3", "time.dt_min=1e-6", "time.output_interval=0.05",
                                            "output.checkpoint_every=1"])
            with pytest.MonkeyPatch.context() as mp:
                mp.setattr(Simulation, "_after_step", _interrupt_after(0.12))
                res = run_to_file(cfg, out)
            assert res.status == "interrupted" and res.exit_code == 130, res.messages
            with netCDF4.Dataset(out) as ds:
                assert ds.status == "interrupted" and len(ds["time"]) == 3  # 0, 0.05, 0.1
        else:  # resumed: a copy of the interrupted run continued to its end by the command line (its own config)
            shutil.copy(get("interrupted"), out)
            text = _ok("run", out, "--resume", out, "--no-progress")
            assert "resuming" in text
            with netCDF4.Dataset(out) as ds:
                assert ds.status == "completed" and len(ds["time"]) == 7
                assert float(ds["time"][-1]) == pytest.approx(0.3)
        made[name] = out
        return out

    return get


EXPECTED_PLOTS = {
    "channel2": {"snapshots", "depth_profiles", "timber_tracks"},
    "tank2": {"snapshots", "depth_profiles", "probes"},
    "tank3": {"snapshots", "probes"},
    "channel3": {"snapshots", "depth_profiles", "timber_tracks", "probes"},
    "interrupted": {"snapshots", "depth_profiles", "timber_tracks"},
    "resumed": {"snapshots", "depth_profiles", "timber_tracks"},
}


def _commands(name, path, d):
    """(label, args, check) of every reading command on the run file ``path``; ``check(text)`` of the output,
    or None; the commands whose optional packages are missing left out (and named in the second list)."""
    import importlib.util

    def have(module):
        return importlib.util.find_spec(module) is not None

    def info(text):  # every run file records its versions and thread count, 3-D files too (issue 38)
        assert "records" in text and "software    mpsflood" in text and "threads     " in text

    def plot(text):  # a 3-D channel's timber has no timber_angle: its track is x, y, z and yaw / pitch / roll
        assert {p.stem for p in (d / "plot").glob("*.png")} == EXPECTED_PLOTS[name]

    def report(text):  # one page whose figures are all beside it, with the outcomes and the config as run
        import re

        page = (d / "report" / "index.html").read_text(encoding="utf-8")
        imgs = re.findall(r'<img src="([^"]+)"', page)
        assert imgs and all((d / "report" / f).is_file() for f in imgs), imgs
        assert "Config as run" in page and "[particles]" in page
        if name in ("channel2", "channel3", "resumed"):
            assert "timber fates" in page and "forces.png" in imgs

    def rerun(text):
        assert "does not record its software versions" not in text

    cmds = [("info", ["info", path], info), ("info --config", ["info", path, "--config"], None),
            ("export csv", ["export", path, "-o", d / "csv", "--format", "csv", "--every", 2, "--no-progress"], None),
            ("rerun", ["run", path, "-o", d / "again.nc", "--no-progress"], rerun)]
    missing = []
    for label, module, args, check in [
            ("plot", "matplotlib", ["plot", path, "-o", d / "plot"], plot),
            ("report", "matplotlib", ["report", path, "-o", d / "report"], report),
            ("export vtk", "vtkmodules", ["export", path, "-o", d / "vtk", "--every", 2, "--no-progress"], None),
            ("animate gif", "PIL", ["animate", path, "-o", d / "a.gif", "--size", "320x160", "--no-progress"], None),
            ("animate plan", "PIL", ["animate", path, "-o", d / "plan.gif", "--view", "plan", "--size", "320x160",
                                     "--no-progress"], None),
            ("animate mp4", "imageio_ffmpeg", ["animate", path, "-o", d / "a.mp4", "--size", "320x160",
                                               "--no-progress"], None)]:
        if label == "animate plan" and name not in THREE_D:
            continue  # a 2-D run has only the side view (refused with exit 2: tests/test_output.py)
        if not (have(module) and (not label.startswith("animate") or have("matplotlib"))):
            missing.append(label)
            continue
        cmds.append((label, args, check))
    return cmds, missing


@pytest.mark.parametrize("name", NAMES)
def test_every_reading_command_reads_the_run_file(run_file, name, tmp_path):
    """Each command exits 0 without a traceback; the failures of all of them reported together."""
    path = run_file(name)
    cmds, missing = _commands(name, path, tmp_path)
    failures = []
    for label, args, check in cmds:
        code, text = _invoke(*args)
        try:
            assert code == 0 and "Traceback" not in text, f"exit {code}"
            if check is not None:
                check(text)
        except AssertionError as e:
            failures.append(f"--- mpsflood {label} on {name}: {e}\n{text[-3000:]}")
    assert not failures, "\n".join(failures)
    with netCDF4.Dataset(tmp_path / "again.nc") as ds:  # the rerun ran the file's config to its end
        assert ds.status == "completed"
    if missing:
        pytest.skip(f"{', '.join(missing)}: optional packages not installed (the other commands passed)")


def test_progress_after_a_resume_counts_only_this_process():
    """Resumed at t = 0.8 s of 1 s after 800 steps, 100 steps and 0.1 s on in 10 s: 10 steps/s and 10 s to go
    (counting the 800 steps before the resume gave 90 steps/s and 1 s)."""
    line = ProgressBar(1.0, 0.8, 800).line(0.9, 900, 10.0)
    assert "10.0 steps/s" in line and "ETA     10 s" in line, line
    assert "t =   0.9000 / 1 s" in line and line.count("#") == 27  # the bar shows the whole run
    fresh = ProgressBar(1.0).line(0.5, 50, 5.0)
    assert "10.0 steps/s" in fresh and "ETA      5 s" in fresh, fresh


def test_a_report_without_particle_fields_says_why_it_has_no_views(tmp_path):
    """A run written with output.particles = false (as ensemble members are): the report has its outcome and
    series figures and says why it has no side view, naming the key that gives it one (it left the views out
    without a word)."""
    pytest.importorskip("matplotlib")
    out = tmp_path / "bare.nc"
    res = run_to_file(config.loads(CHANNEL_2D, ["time.end=0.1", "time.dt_min=1e-6", "output.particles=false"]), out)
    assert res.status == "completed", res.messages
    _ok("report", out, "-o", tmp_path / "rep")
    page = (tmp_path / "rep" / "index.html").read_text(encoding="utf-8")
    assert "view_" not in page and "No side or plan view" in page and "output.particles = true" in page
