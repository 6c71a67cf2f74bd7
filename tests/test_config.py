"""Config validation: a corpus of broken configs, the CLI's error path, and a fuzz test of ``config.loads``.

Every bad input must raise :class:`mpsflood.config.ConfigError` (never TypeError, KeyError, ...) with a one-line
message that names the TOML key path; the CLI turns it into ``mpsflood: error: ...`` and exit code 2.
"""

from __future__ import annotations

import copy
import datetime
import math
import pickle
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpsflood import config, resources
from mpsflood.config import SCHEMA, ConfigError

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = resources.configs()
HYDRO = (CONFIGS / "hydrostatic.toml").read_text()  # tank, l0 = 0.02, 0.4 x 1.0 tank full width 0.8 deep
SG07 = (CONFIGS / "sg07.toml").read_text()  # channel, l0 = 0.1, bridge at x = 40, four timbers
JAM = (CONFIGS / "sg07_jam.toml").read_text()  # sg07 with a trap rule
ARCH = (CONFIGS / "archimedes.toml").read_text()  # tank with one timber


def edit(text: str, old: str, new: str) -> str:
    """Replace ``old`` (which must occur exactly once) by ``new``."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


@dataclass(frozen=True)
class Case:
    id: str
    text: str
    key: str  # must appear in the message
    overrides: tuple = ()
    extra: tuple = ()  # further substrings the message must contain


T0 = "x = 31.3\ny = 0.9"  # the first timber of sg07
T1 = "x = 29.1\ny = 0.9"  # the second

CORPUS = [
    # unknown keys, top level and nested: the message suggests the nearest valid key
    Case("unknown-top-key", "titel = 'x'\n" + HYDRO, "titel", extra=("did you mean 'title'?",)),
    Case("unknown-top-table", HYDRO + "\n[physic]\nrho = 1000.0\n", "physic", extra=("did you mean 'physics'?",)),
    Case("unknown-nested", edit(HYDRO, "[particles]\n", "[particles]\nlo = 0.02\n"), "particles.lo",
         extra=("did you mean 'l0'?",)),
    Case("unknown-deep", edit(HYDRO, "\nwidth = 0.4\n", "\nwidht = 0.4\n"), "scene.tank.widht",
         extra=("did you mean 'width'?",)),
    Case("unknown-timber-key", edit(SG07, T0, T0 + "\nlenght = 2.0"), "scene.timbers[1].lenght",
         extra=("did you mean 'length'?",)),
    Case("unknown-pressure-key", HYDRO + "\n[pressure]\nsolvr = 'rs_cg'\n", "pressure.solvr",
         extra=("did you mean 'solver'?",)),
    Case("unknown-trap-key", edit(JAM, "time = 2.2\n", "time = 2.2\ntimber = [1]\n"), "scene.trap[1].timber",
         extra=("did you mean 'timbers'?",)),
    # wrong types
    Case("string-for-number", edit(HYDRO, "l0 = 0.02\n", "l0 = \"0.02\"\n"), "particles.l0", extra=("'0.02'",)),
    Case("bool-for-number", HYDRO + "\n[physics]\nrho = true\n", "physics.rho", extra=("got true",)),
    Case("number-for-string", edit(HYDRO, 'title = "hydrostatic tank"', "title = 5"), "title",
         extra=("got 5", "a string")),
    Case("number-for-choice", edit(HYDRO, 'type = "tank"', "type = 1"), "scene.type", extra=("'tank'",)),
    Case("table-for-value", edit(HYDRO, "end = 3.0\n", "end = {value = 3.0}\n"), "time.end",
         extra=("a table",)),
    Case("value-for-table", "physics = 3\n" + HYDRO, "physics", extra=("got 3", "a table")),
    Case("value-for-array-of-tables", edit(HYDRO, 'type = "tank"', 'type = "tank"\ntimbers = 3'),
         "scene.timbers", extra=("array of tables",)),
    Case("value-in-array-of-tables", edit(HYDRO, 'type = "tank"', 'type = "tank"\ntimbers = [1, 2]'),
         "scene.timbers[1]", extra=("a table",)),
    Case("float-for-int", edit(HYDRO, "l0 = 0.02\n", "l0 = 0.02\nwall_layers = 2.5\n"), "particles.wall_layers",
         extra=("integer",)),
    Case("int-for-bool", HYDRO + "\n[collision]\nenabled = 1\n", "collision.enabled", extra=("true or false",)),
    Case("date-for-number", edit(HYDRO, "end = 3.0\n", "end = 1979-05-27\n"), "time.end", extra=("1979-05-27",)),
    Case("nan", edit(HYDRO, "end = 3.0\n", "end = nan\n"), "time.end", extra=("finite",)),
    Case("inf", HYDRO + "\n[physics]\ng = inf\n", "physics.g", extra=("finite",)),
    Case("huge-int-for-float", HYDRO + "\n[physics]\nrho = 0x" + "f" * 400 + "\n", "physics.rho",
         extra=("bits",)),
    Case("string-for-trap-list", edit(JAM, "timbers = [1, 2]", 'timbers = "1, 2"'), "scene.trap[1].timbers"),
    Case("empty-trap-list", edit(JAM, "timbers = [1, 2]", "timbers = []"), "scene.trap[1].timbers"),
    # values out of range
    Case("negative-density", HYDRO + "\n[physics]\nrho = -1000.0\n", "physics.rho", extra=("-1000.0",)),
    Case("slope-too-steep", edit(SG07, "slope = 0.0333333333333333", "slope = 0.8"), "physics.slope",
         extra=("0.8", "[0, 0.5]")),
    Case("cfl-above-half", edit(HYDRO, "end = 3.0\n", "end = 3.0\ncfl = 0.6\n"), "time.cfl", extra=("0.6",)),
    Case("dt-min-above-dt-max", edit(SG07, "dt_max = 0.01\n", "dt_max = 0.01\ndt_min = 0.1\n"), "time.dt_min",
         extra=("time.dt_max",)),
    Case("zero-end-time", edit(HYDRO, "end = 3.0\n", "end = 0.0\n"), "time.end", extra=("(0, 1e+06]",)),
    Case("l0-above-half-timber-thickness", edit(ARCH, "l0 = 0.05\n", "l0 = 0.25\n"), "particles.l0",
         extra=("0.25", "scene.timbers[1]")),
    Case("timber-thinner-than-2-l0", edit(SG07, T0 + "\nlength = 2.0\nthickness = 0.4", T0 + "\nlength = 2.0\n"
                                          "thickness = 0.15"), "particles.l0", extra=("scene.timbers[1]",)),
    Case("unknown-solver", HYDRO + "\n[pressure]\nsolver = 'gmres'\n", "pressure.solver",
         extra=("'gmres'", "'rs_cg'", "'sa_cg'", "'direct'")),
    Case("unknown-criterion", HYDRO + "\n[free_surface]\ncriterion = 'count'\n", "free_surface.criterion"),
    Case("kernel-radius", HYDRO + "\n[kernel]\nre_n = 6.0\n", "kernel.re_n", extra=("[1.5, 5] l0",)),
    Case("too-few-wall-layers", edit(HYDRO, "l0 = 0.02\n", "l0 = 0.02\nwall_layers = 1\ndummy_layers = 1\n"),
         "particles.dummy_layers"),
    Case("timber-angle", edit(SG07, T0, T0 + "\nangle = 4.0"), "scene.timbers[1].angle"),
    Case("too-many-particles", edit(HYDRO, "l0 = 0.02\n", "l0 = 0.00002\n"), "particles.l0",
         extra=("5,000,000",)),
    # geometry that cannot be built
    Case("timber-outside-channel", edit(SG07, T0, "x = 59.5\ny = 0.9"), "scene.timbers[1].x", extra=("59.5",)),
    Case("timber-upstream-of-inflow", edit(SG07, T0, "x = 0.5\ny = 0.9"), "scene.timbers[1].x"),
    Case("timber-outside-tank", edit(ARCH, "x = 3.0\n", "x = 5.5\n"), "scene.timbers[1].x"),
    Case("timber-below-bed", edit(SG07, T0, "x = 31.3\ny = 0.1"), "scene.timbers[1].y", extra=("0.1",)),
    Case("timber-in-bridge", edit(SG07, T0, "x = 41.0\ny = 1.2"), "scene.timbers[1].y", extra=("bridge deck",)),
    Case("timber-touching-bridge", edit(SG07, T0, "x = 40.5\ny = 0.9"), "scene.timbers[1].y",
         extra=("bridge deck",)),
    Case("timbers-overlap", edit(SG07, T1, "x = 30.5\ny = 0.9"), "scene.timbers[2].x",
         extra=("scene.timbers[1]",)),
    Case("rotated-timbers-overlap", edit(SG07, T1, "x = 32.4\ny = 1.5\nangle = 1.5707963"), "scene.timbers[2].x",
         extra=("scene.timbers[1]",)),
    Case("timber-missing-x", edit(SG07, T0, "y = 0.9"), "scene.timbers[1].x", extra=("missing",)),
    Case("bridge-below-bed", edit(SG07, "clearance = 1.1", "clearance = -0.5"), "scene.bridge.clearance",
         extra=("-0.5",)),
    Case("bridge-on-bed", edit(SG07, "clearance = 1.1", "clearance = 0.05"), "scene.bridge.clearance",
         extra=("0.05",)),
    Case("bridge-outside-channel", edit(SG07, "[scene.bridge]\nx = 40.0", "[scene.bridge]\nx = 59.0"),
         "scene.bridge.x", extra=("59",)),
    Case("bridge-at-inflow", edit(SG07, "[scene.bridge]\nx = 40.0", "[scene.bridge]\nx = 0.0"), "scene.bridge.x"),
    Case("bridge-too-thin", edit(SG07, "thickness = 0.4\n\n[scene.outflow]", "thickness = 0.1\n\n[scene.outflow]"),
         "scene.bridge.thickness"),
    Case("no-fluid-width", edit(HYDRO, "fluid_width = 0.4", "fluid_width = 0.01"), "scene.tank.fluid_width",
         extra=("no fluid",)),
    Case("no-fluid-height", edit(HYDRO, "fluid_height = 0.8\n", "fluid_height = 0.0\n"),
         "scene.tank.fluid_height"),
    Case("fluid-wider-than-tank", edit(HYDRO, "fluid_width = 0.4", "fluid_width = 0.5"),
         "scene.tank.fluid_width", extra=("scene.tank.width",)),
    Case("fluid-higher-than-tank", edit(HYDRO, "fluid_height = 0.8\n", "fluid_height = 1.2\n"),
         "scene.tank.fluid_height", extra=("scene.tank.height",)),
    Case("weir-above-water", edit(SG07, "weir_height = 0.2", "weir_height = 1.5"), "scene.outflow.weir_height",
         extra=("scene.channel.depth",)),
    Case("channel-too-shallow", edit(SG07, "depth = 1.0", "depth = 0.15"), "scene.channel.depth"),
    Case("tank-fill-removed-past-weir", edit(SG07, "weir_height = 0.2", "weir_height = 0.2\ntank_fill = 1.0"),
         "scene.outflow.tank_fill", extra=("past_weir", "tank_end")),
    Case("removal-beyond-tank", edit(SG07, "weir_height = 0.2", "weir_height = 0.2\nremoval_distance = 40.0"),
         "scene.outflow.removal_distance", extra=("tank_length",)),
    Case("unknown-removal", edit(SG07, 'removal = "past_weir"', 'removal = "weir"'), "scene.outflow.removal",
         extra=("'weir'", "past_weir")),
    Case("unknown-scene-type", edit(SG07, 'type = "channel"', 'type = "river"'), "scene.type",
         extra=("'river'",)),
    # trap rules
    Case("trap-unknown-timber", edit(JAM, "timbers = [1, 2]", "timbers = [1, 5]"), "scene.trap[1].timbers",
         extra=("got 5", "1 to 4")),
    Case("trap-timber-zero", edit(JAM, "timbers = [1, 2]", "timbers = [0]"), "scene.trap[1].timbers"),
    Case("trap-without-timbers", HYDRO + "\n[[scene.trap]]\ntimbers = [1]\ntime = 1.0\n", "scene.trap[1].timbers",
         extra=("no [[scene.timbers]]",)),
    Case("trap-missing-time", edit(JAM, "time = 2.2\n", ""), "scene.trap[1].time", extra=("missing",)),
    # --set problems
    Case("set-unknown-key", HYDRO, "physics.rhoo", ("physics.rhoo=1000",), ("did you mean 'rho'?",)),
    Case("set-unknown-section", HYDRO, "physic", ("physic.rho=1000",), ("did you mean 'physics'?",)),
    Case("set-table", HYDRO, "physics", ("physics=1",), ("is a table",)),
    Case("set-array-of-tables", SG07, "scene.timbers", ("scene.timbers.x=3",), ("array of tables",)),
    Case("set-below-a-value", HYDRO, "physics.rho.x", ("physics.rho.x=1",), ("physics.rho is a value",)),
    Case("set-no-equals", HYDRO, "--set", ("time.end",), ("'time.end'",)),
    Case("set-no-key", HYDRO, "--set", ("=1",), ("'=1'",)),
    Case("set-empty-part", HYDRO, "--set", ("time..end=1",)),
    Case("set-bad-value", HYDRO, "physics.rho", ("physics.rho=heavy",), ("'heavy'",)),
    Case("set-out-of-range", HYDRO, "time.cfl", ("time.cfl=0.9",), ("0.9",)),
    Case("set-empty-value", HYDRO, "time.end", ("time.end=",)),
    Case("set-makes-cross-check-fail", SG07, "scene.bridge.x", ("scene.bridge.x=70",)),
]


def check_message(e: ConfigError, *needles: str):
    msg = str(e)
    assert "\n" not in msg and msg.strip() == msg, msg
    for n in needles:
        assert n in msg, f"{n!r} not in {msg!r}"


@pytest.mark.parametrize("case", CORPUS, ids=[c.id for c in CORPUS])
def test_bad_config(case: Case):
    with pytest.raises(ConfigError) as info:  # any other exception fails the test
        config.loads(case.text, list(case.overrides), source="bad.toml")
    assert type(info.value) is ConfigError
    check_message(info.value, case.key, *case.extra)
    assert "allowed" in str(info.value), str(info.value)
    assert info.value.key == case.key


# invalid TOML: (id, text, line of the error); tomllib's message gives line and column and ``loads`` keeps it
SYNTAX = [
    ("missing-value", edit(HYDRO, "l0 = 0.02\n", "l0 = \n"), 7),
    ("two-values", edit(HYDRO, "l0 = 0.02\n", "l0 = 0.02 0.03\n"), 7),
    ("bare-string", HYDRO + "\n[pressure]\nsolver = rs_cg\n", HYDRO.count("\n") + 3),
    ("unclosed-header", edit(HYDRO, "[time]\n", "[time\n"), 9),
    ("duplicate-table", HYDRO + "\n[time]\ncfl = 0.1\n", HYDRO.count("\n") + 2),
    ("duplicate-key", edit(HYDRO, "end = 3.0\n", "end = 3.0\nend = 2.0\n"), 11),
    ("unterminated-string", HYDRO + 'title2 = "abc', HYDRO.count("\n") + 1),  # tomllib: "at end of document"
    ("control-character", edit(HYDRO, 'title = "hydrostatic tank"', 'title = "a\x01b"'), 4),
]


@pytest.mark.parametrize("case_id, text, line", SYNTAX, ids=[s[0] for s in SYNTAX])
def test_invalid_toml(case_id, text, line):
    with pytest.raises(tomllib.TOMLDecodeError) as raw:
        tomllib.loads(text)
    tmsg = str(raw.value)
    with pytest.raises(ConfigError) as info:
        config.loads(text, source="bad.toml")
    check_message(info.value, "bad.toml", "invalid TOML", f"line {line}, column ")
    m = re.search(r"line (\d+), column (\d+)", tmsg)
    if m:  # tomllib's own position is passed on unchanged
        assert int(m.group(1)) == line
        assert tmsg in str(info.value)
    else:
        assert "end of document" in tmsg


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ConfigError) as info:
        config.load(missing)
    check_message(info.value, str(missing), "not found")
    with pytest.raises(ConfigError) as info:
        config.load(tmp_path)
    check_message(info.value, str(tmp_path), "not a file")
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b'title = "caf\xe9"\n')
    with pytest.raises(ConfigError) as info:
        config.load(bad)
    check_message(info.value, str(bad))


def test_deep_nesting_and_huge_literals():
    for text in ["v = " + "[" * 3000 + "]" * 3000, "title = " + "1" * 5000, "a = {" * 2000]:
        with pytest.raises(ConfigError) as info:
            config.loads(text)
        check_message(info.value, "invalid TOML")


# valid edge cases that the checks must not reject
GOOD = [
    ("timber-above-deck", edit(SG07, T0, "x = 41.0\ny = 2.0")),
    ("vertical-timber-near-wall", edit(ARCH, "x = 3.0\n", "x = 0.25\nangle = 1.5707963\n").replace(
        "y = 0.9 ", "y = 1.1 ")),
    ("rotated-timbers-apart", edit(SG07, T1, "x = 32.6\ny = 1.5\nangle = 1.5707963")),
]


@pytest.mark.parametrize("case_id, text", GOOD, ids=[g[0] for g in GOOD])
def test_good_edge_cases(case_id, text):
    config.loads(text)


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_configs_load(path):
    cfg = config.load(path, ["time.end=0.5"])
    assert cfg.time.end == 0.5
    assert "# time.end=0.5" in cfg.text


def test_config_copy_and_pickle():
    cfg = config.load(CONFIGS / "sg07_jam.toml")
    for clone in (copy.copy(cfg), copy.deepcopy(cfg), pickle.loads(pickle.dumps(cfg))):
        assert clone.scene.trap[0].timbers == [1, 2]
        assert clone.root.to_dict() == cfg.root.to_dict()
    with pytest.raises(AttributeError, match="physics.nope"):
        cfg.physics.nope  # noqa: B018


# ---------------------------------------------------------------------------------------------- the CLI


def cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "mpsflood.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=120)


CLI_BAD = [
    ("unknown-key", edit(HYDRO, "[particles]\n", "[particles]\nlo = 0.02\n"), (), "particles.lo"),
    ("wrong-type", edit(HYDRO, "l0 = 0.02\n", "l0 = \"fine\"\n"), (), "particles.l0"),
    ("timber-outside", edit(SG07, T0, "x = 59.5\ny = 0.9"), (), "scene.timbers[1].x"),
    ("syntax", edit(HYDRO, "l0 = 0.02\n", "l0 = \n"), (), "line 7, column"),
    ("set-unknown", HYDRO, ("--set", "time.ends=1"), "time.ends"),
]


@pytest.mark.parametrize("case_id, text, extra, key", CLI_BAD, ids=[c[0] for c in CLI_BAD])
def test_cli_bad_config(tmp_path, case_id, text, extra, key):
    path = tmp_path / f"{case_id}.toml"
    path.write_text(text)
    r = cli("check", path, *extra)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("mpsflood: error:")
    assert key in lines[0]


def test_cli_missing_file(tmp_path):
    r = cli("check", tmp_path / "nope.toml")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert r.stderr.startswith("mpsflood: error:") and "nope.toml" in r.stderr


def test_cli_valid_config(tmp_path):
    path = tmp_path / "hydro.toml"
    path.write_text(HYDRO)
    r = cli("check", path, "--set", "time.end=0.1")
    assert r.returncode == 0, r.stderr
    assert "valid" in r.stdout
    assert re.search(r"particles = \d+", r.stdout)
    assert re.search(r"fluid\s+800\b", r.stdout)  # 20 x 40 at l0 = 0.02 m


def test_check_says_how_a_3d_pier_run_stands_against_the_resolution_studys_answer():
    """The resolution study (issue 39) answers 1/12 m at two piers: 4.8 particles across the 0.4 m log, 3.6
    across the 0.3 m pier, 12 in the 1 m depth. fragility_piers_3d at its 0.125 m is coarser (3.2, 2.4, 8), and
    said so with what the study saw there; at 1/12 m it is at the answer; a channel without piers has no line."""
    from mpsflood.config.checks import STUDY_ACROSS, resolution_line

    path = CONFIGS / "fragility_piers_3d.toml"
    coarse = resolution_line(config.load(path))
    assert coarse.startswith("resolution   3.2 across the thinnest timber, 2.4 across the narrowest pier, 8 across "
                             "the depth: coarser") and "0.7x" in coarse
    fine = resolution_line(config.load(path, ["particles.l0=0.08333333333333333"]))
    assert "4.8 across the thinnest timber, 3.6 across the narrowest pier, 12 across the depth: at or finer" in fine
    assert STUDY_ACROSS == pytest.approx({"log": 0.4 * 12, "pier": 0.3 * 12, "depth": 12.0})
    assert resolution_line(config.load(CONFIGS / "channel_3d.toml")) is None
    assert resolution_line(config.load(CONFIGS / "sg07.toml")) is None


def test_check_of_an_empty_config_says_it_is_every_default(tmp_path):
    """An empty file is a valid config (every default: a 2-D tank), and check says so rather than nothing."""
    path = tmp_path / "empty.toml"
    path.write_text("")
    r = cli("check", path)
    assert r.returncode == 0 and "note: the config sets no key" in r.stdout, r.stdout
    assert "note: the config sets no key" not in cli("check", CONFIGS / "hydrostatic.toml").stdout


def test_check_counts_the_records_and_warns_where_the_outcomes_cannot_see_or_the_file_grows_huge():
    """sg07 as shipped: 63 records (6.2 s every 0.1 s), no warning; records 100 s apart cannot hold an event of
    0.3 s (events.blocked_duration), and records 0.1 ms apart make a file of tens of GiB: both warned, the config
    still valid (exit 0). The size is the raw bound: 62,001 records of the 2-D fields (4 x 5 + 1 bytes a particle)."""
    r = cli("check", CONFIGS / "sg07.toml")
    assert r.returncode == 0 and "records: 63 (time.output_interval = 0.1 s)" in r.stdout
    assert "warning: time.output_interval" not in r.stdout and "warning: the file" not in r.stdout
    far = cli("check", CONFIGS / "sg07.toml", "--set", "time.output_interval=100")
    assert far.returncode == 0 and "more than half the shortest event duration (0.3 s" in far.stdout
    assert "records: 2 (" in far.stdout  # t = 0 and the run's end, off the records' grid
    none = cli("check", CONFIGS / "sg07.toml", "--set", "events.jam_duration=0", "--set", "events.blocked_duration=0",
               "--set", "events.average_window=0")
    assert none.returncode == 0 and "Traceback" not in none.stderr, none.stderr  # no duration: nothing to warn of
    dense = cli("check", CONFIGS / "sg07.toml", "--set", "time.output_interval=0.0001")
    n = int(re.search(r"particles = (\d+)", dense.stdout).group(1))
    gib = float(re.search(r"the file may reach ([\d.]+) GiB", dense.stdout).group(1))
    assert dense.returncode == 0 and gib == pytest.approx(62001 * 21 * n / 2**30, rel=0.05)


# ---------------------------------------------------------------------------------------------- fuzzing


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml_str(k)


def render(v) -> str:
    """A value as inline TOML."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(render(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {render(x)}" for k, x in v.items()) + "}"
    raise AssertionError(type(v))


def render_doc(d: dict) -> str:
    return "".join(f"{_toml_key(k)} = {render(v)}\n" for k, v in d.items())


scalars = st.one_of(
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.integers(min_value=-(2**70), max_value=2**70).map(lambda x: x * 2**300),  # beyond float range
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.text(max_size=12),
    st.dates(),
    st.times(),
)
anything = st.recursive(scalars, lambda kids: st.lists(kids, max_size=3)
                        | st.dictionaries(st.text(max_size=6), kids, max_size=3), max_leaves=6)


def _plausible(f: config.Field):
    if f.choices:
        return st.sampled_from(f.choices)
    if f.kind is bool:
        return st.booleans()
    if f.kind is int:
        return st.integers(int(f.lo if f.lo is not None else -5) - 1, int(f.hi if f.hi is not None else 10) + 1)
    if f.kind is float:
        lo = f.lo if f.lo is not None else -5.0
        hi = f.hi if f.hi is not None else 70.0
        return st.floats(lo - abs(lo) * 0.1 - 0.01, min(hi * 1.1 + 0.01, 1e6))
    if f.kind == config.SLIST:
        return st.lists(st.integers(-1, 6), max_size=4)
    return anything


@st.composite
def table(draw, schema: dict, depth: int = 0):
    keys = draw(st.lists(st.sampled_from(sorted(schema)), unique=True, max_size=len(schema)))
    out = {}
    for k in keys:
        spec = schema[k]
        if isinstance(spec, dict):
            out[k] = draw(st.one_of(table(spec, depth + 1), table(spec, depth + 1), anything))
        elif isinstance(spec, list):
            out[k] = draw(st.one_of(st.lists(table(spec[0], depth + 1), max_size=3), anything))
        else:
            out[k] = draw(st.one_of(_plausible(spec), _plausible(spec), _plausible(spec), anything))
    if draw(st.integers(0, 9)) == 0:  # now and then a key the schema does not have
        out[draw(st.text(max_size=8))] = draw(anything)
    return out


def _dotted(schema, prefix=""):
    for k, spec in schema.items():
        p = f"{prefix}.{k}" if prefix else k
        yield p
        if isinstance(spec, dict):
            yield from _dotted(spec, p)
        elif isinstance(spec, list):
            yield from _dotted(spec[0], p)


DOTTED = sorted(_dotted(SCHEMA))
override = st.one_of(
    st.builds(lambda k, v: f"{k}={v}", st.sampled_from(DOTTED), st.one_of(scalars.map(render), st.text(max_size=8))),
    st.text(max_size=20),
)

TOKENS = ["[", "]", "[[", "]]", "=", " = ", "\n", '"', "'", ",", "{", "}", ".", "#", "0.1", "-1", "1e400", "nan",
          "true", "0x1f", "1979-05-27", '"""', "[scene.timbers]", "[[scene.timbers]]", "[[scene.trap]]",
          "timbers = [1, 9]", "[particles]", "[scene]", "type = 'channel'", "[scene.tank]", "[scene.bridge]",
          *sorted({p.split(".")[-1] for p in DOTTED})]
tomlish = st.one_of(st.text(max_size=60), st.lists(st.one_of(st.sampled_from(TOKENS), st.text(max_size=3)),
                                                    max_size=30).map("".join))

FUZZ = settings(max_examples=300, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])


def only_config_errors(text, overrides=()):
    try:
        cfg = config.loads(text, list(overrides))
    except ConfigError as e:
        assert type(e) is ConfigError
        msg = str(e)
        assert msg and "\n" not in msg and "\r" not in msg
        return None
    assert isinstance(cfg, config.Config)
    return cfg


@FUZZ
@given(tomlish)
def test_fuzz_tomlish_text(text):
    only_config_errors(text)


@FUZZ
@given(table(SCHEMA), st.lists(override, max_size=2))
def test_fuzz_structured(doc, overrides):
    text = render_doc(doc)
    only_config_errors(text, overrides)


def _fields(schema, prefix=""):
    for k, spec in schema.items():
        p = f"{prefix}.{k}" if prefix else k
        if isinstance(spec, dict):
            yield from _fields(spec, p)
        elif isinstance(spec, list):
            yield from _fields(spec[0], p)
        else:
            yield p, spec


FIELDS = dict(_fields(SCHEMA))  # dotted path -> Field; arrays of tables appear as e.g. scene.timbers.x
BASES = [tomllib.loads(t) for t in (HYDRO, SG07, JAM, ARCH)]


@st.composite
def mutated(draw):
    """A valid config with one to four values changed, so that most examples reach the cross-checks."""
    doc = copy.deepcopy(draw(st.sampled_from(BASES)))
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(sorted(FIELDS)))
        value = draw(st.one_of(_plausible(FIELDS[path]), _plausible(FIELDS[path]), anything))
        node = doc
        parts = path.split(".")
        for part in parts[:-1]:
            nxt = node.setdefault(part, {})
            if isinstance(nxt, list):  # an array of tables: change one entry, or add one
                if not nxt or draw(st.integers(0, 4)) == 0:
                    nxt.append({})
                nxt = nxt[draw(st.integers(0, len(nxt) - 1))]
            if not isinstance(nxt, dict):
                break
            node = nxt
        else:
            node[parts[-1]] = value
    return doc


@FUZZ
@given(mutated())
def test_fuzz_mutated_valid_configs(doc):
    only_config_errors(render_doc(doc))


@FUZZ
@given(st.sampled_from([HYDRO, SG07, JAM, ARCH]), st.lists(override, min_size=1, max_size=3))
def test_fuzz_overrides_on_valid_configs(base, overrides):
    only_config_errors(base, overrides)


def test_set_addresses_one_timber_by_its_number():
    """--set scene.timbers.N.KEY changes timber N (1-based, as in the output) and only it; the change is
    validated like any other (the overlap check included) and recorded in the embedded text."""
    path = CONFIGS / "sg07.toml"
    base = config.load(path)
    cfg = config.load(path, ["scene.timbers.3.x=24.9"])
    assert [t.x for t in cfg.scene.timbers] == [base.scene.timbers[0].x, base.scene.timbers[1].x, 24.9,
                                                base.scene.timbers[3].x]
    assert "# scene.timbers.3.x=24.9" in cfg.text
    for bad, says in (("scene.timbers.5.x=1", "N from 1 to 4"), ("scene.timbers.x=1", "N from 1 to 4"),
                      ("scene.timbers.1.colour=1", "unknown key"), ("scene.timbers.2.x=31.0", "overlap")):
        with pytest.raises(ConfigError, match=says):
            config.load(path, [bad])


@pytest.mark.parametrize("override, key", [
    ("scene.bridge.piers.1.width=-0.3", "scene.bridge.piers[1].width"),  # the value's range (the validator)
    ("scene.bridge.piers.2.width=-0.3", "scene.bridge.piers[2].width"),
    ("scene.bridge.piers.2.z=1.0", "scene.bridge.piers[2].z"),  # clear of the other pier (the 3-D scene check)
    ("scene.timbers.2.diameter=0.1", "particles.l0"),  # names scene.timbers[2] in its message
    ("scene.timbers.3.x=99.0", "scene.timbers[3].x"),  # inside the channel
])
def test_messages_number_entries_as_set_does(override, key):
    """An entry of an array of tables is entry N in a message exactly when --set addresses it as .N. (both
    1-based, as the timber numbers of scene.trap and the output): --set scene.bridge.piers.1.width=-0.3 is
    answered about scene.bridge.piers[1].width, the first pier."""
    with pytest.raises(ConfigError) as e:
        config.load(CONFIGS / "pier_jam_3d.toml", [override])
    assert e.value.key == key
    table, n = re.match(r"(.+?)\.(\d+)\.", override).groups()
    assert str(e.value).startswith(key + ":") and f"{table}[{n}]" in str(e.value), str(e.value)


def test_cli_message_names_the_pier_the_user_set():
    r = cli("check", "configs/pier_jam_3d.toml", "--set", "scene.bridge.piers.1.width=-0.3")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.startswith("mpsflood: error: scene.bridge.piers[1].width: got -0.3"), r.stderr


def test_set_replaces_an_array_of_tables_whole():
    """--set 'scene.timbers=[]' leaves no timbers (the stream without them); a list of inline tables is a new
    array, validated as the file's [[scene.timbers]] are; anything else names the ways to set the array."""
    path = CONFIGS / "pier_jam_3d.toml"
    assert len(config.load(path).scene.timbers) == 3
    cfg = config.load(path, ["scene.timbers=[]"])
    assert cfg.scene.timbers == [] and "# scene.timbers=[]" in cfg.text
    assert config.loads(config.resolved_toml(cfg.text)).scene.timbers == []  # info --config writes it back
    one = ("scene.timbers=[{x = 3.0, z = 1.5, shape = 'round', diameter = 0.4, length = 2.0, "
           "specific_gravity = 0.7, yaw = 1.5707963}]")
    cfg = config.load(path, [one])
    assert [(t.x, t.z, t.diameter) for t in cfg.scene.timbers] == [(3.0, 1.5, 0.4)]
    with pytest.raises(ConfigError) as e:
        config.load(path, ["scene.timbers=[{x = 3.0, z = 1.5, colour = 1}]"])
    assert e.value.key == "scene.timbers[1].colour"
    for bad in ("scene.timbers=3", "scene.timbers=[1, 2]", "scene.timbers={x = 3.0}"):
        with pytest.raises(ConfigError) as e:
            config.load(path, [bad])
        assert e.value.key == "scene.timbers"
        check_message(e.value, "--set scene.timbers=[]", "scene.timbers.N.KEY=VALUE")
    with pytest.raises(ConfigError, match=r"--set 'scene.timbers=\[\{KEY = VALUE"):  # no entries to address
        config.load(path, ["scene.timbers=[]", "scene.timbers.1.x=3.0"])


def test_piers_that_choke_the_stream_are_named_with_the_pool_and_the_jump_that_runs_up():
    """mpsflood.hydraulics.contraction against closed forms (Henderson 1966, 2.8 and 3.3): a stream of Froude
    number Fr chokes in a gap narrower than sqrt(27 Fr^2 / (2 + Fr^2)^3) of its width (1 at Fr = 1, 1/sqrt(2) at
    Fr = 2, to 1e-12), where its energy h (1 + Fr^2 / 2) just equals 1.5 (q^2 / g)^(1/3) of the gap's q; a choked
    stream's pool is the subcritical depth with the gap's critical energy at the stream's q (E(h) to 1e-9, h above
    the critical depth); a jump with Belanger's sequent depth behind it stands (surge 0 to 1e-12), a deeper one
    runs up. The fragility scene (1 m at 3.6 m/s, two 0.3 m piers in 3 m) needs 1.910 m against 1.661 m: it chokes,
    to a pool of 1.674 m (hand-computed from the closed forms), and `check` says so; at 6 m/s it passes; a 2-D
    channel has no line."""
    from click.testing import CliRunner

    from mpsflood import hydraulics as hy
    from mpsflood.cli import main
    from mpsflood.config.checks import contraction_line

    g = 9.81
    assert hy.limiting_contraction(1.0) == pytest.approx(1.0, abs=1e-12)
    assert hy.limiting_contraction(2.0) == pytest.approx(1 / math.sqrt(2), abs=1e-12)
    for fr in (0.5, 1.15, 2.0, 3.0):
        h = 1.0
        u = fr * math.sqrt(g * h)
        lim = hy.limiting_contraction(fr)
        assert hy.critical_energy(h * u / lim, g) == pytest.approx(hy.specific_energy(h, u, g), rel=1e-12)
        assert hy.contraction(h, u, lim * 0.99, g)["chokes"] and not hy.contraction(h, u, lim * 1.01, g)["chokes"]
    r = hy.contraction(1.0, 3.6, 2.4 / 3.0, g)
    assert r["chokes"] and r["critical"] == pytest.approx(1.5 * (4.5 ** 2 / g) ** (1 / 3), rel=1e-12)
    assert r["critical"] == pytest.approx(1.910, abs=5e-4) and r["energy"] == pytest.approx(1.661, abs=5e-4)
    assert r["pool"] + 3.6 ** 2 / (2 * g * r["pool"] ** 2) == pytest.approx(r["critical"], abs=1e-9)
    assert r["pool"] > (3.6 ** 2 / g) ** (1 / 3) and r["pool"] == pytest.approx(1.674, abs=5e-4)
    h2 = hy.sequent_depth(1.0, 3.6, g)
    assert hy.surge_speed(1.0, 3.6, h2, g) == pytest.approx(0.0, abs=1e-12)
    assert r["surge"] > 0 and hy.surge_speed(1.0, 3.6, h2 * 1.2, g) > 0
    assert not hy.contraction(1.0, 3.6, 0.99, g)["chokes"]
    cfg = config.load(CONFIGS / "fragility_piers_3d.toml")
    line = contraction_line(cfg)
    assert "leave 2.4 of the 3 m width" in line and "it chokes" in line and "1.67 m" in line
    assert "above the deck's soffit (1.4 m)" in line
    fast = contraction_line(config.load(CONFIGS / "fragility_piers_3d.toml", ["scene.channel.velocity=6.0"]))
    assert "passes the gap" in fast  # Fr 1.92 chokes only below 0.735 of the width
    assert contraction_line(config.load(CONFIGS / "sg07.toml")) is None
    out = CliRunner().invoke(main, ["check", str(CONFIGS / "pier_jam_3d.toml")])
    assert out.exit_code == 0 and "it chokes" in out.output, out.output


def test_the_stream_you_have_is_made_uniform_by_solving_manning_n_or_the_slope():
    """scene.friction.solve: sg07's stream (1.0 m deep at 3.6 m/s on 1/30) is uniform under Manning's law, the
    bed's shear g n^2 U^2 / h^(1/3) balancing g sin(theta) h, for n = h^(2/3) sqrt(sin theta) / U = 0.050701
    (hand-computed; the paper's 0.051 gives 3.58 m/s); with n = 0.04 the slope that holds it is tan(theta) =
    s / sqrt(1 - s^2), s = (n U / h^(2/3))^2 = 0.020736. In a 3-D channel 3 m wide with rough side walls the
    hydraulic radius W h / (W + 2 h) = 0.6 m enters instead. `check` prints the stream with its Froude number."""
    import math

    from click.testing import CliRunner

    from mpsflood.cli import main

    cfg = config.load(CONFIGS / "sg07.toml", ["scene.friction.solve=manning_n"])
    theta = math.atan(1 / 30)
    assert cfg.scene.friction.manning_n == pytest.approx(math.sqrt(math.sin(theta)) / 3.6, rel=1e-12)
    assert cfg.scene.friction.manning_n == pytest.approx(0.050701, abs=1e-6)
    cfg = config.load(CONFIGS / "sg07.toml", ["scene.friction.solve=slope", "scene.friction.manning_n=0.04"])
    s = (0.04 * 3.6) ** 2
    assert cfg.physics.slope == pytest.approx(s / math.sqrt(1 - s * s), rel=1e-12)
    cfg = config.load(CONFIGS / "channel_3d.toml", ["scene.friction.solve=manning_n", "scene.channel.width=3.0",
                                                     "scene.friction.side_walls=true"])
    assert cfg.scene.friction.manning_n == pytest.approx(0.6 ** (2 / 3) * math.sqrt(math.sin(math.atan(
        cfg.physics.slope))) / cfg.scene.channel.velocity, rel=1e-12)
    r = CliRunner().invoke(main, ["check", str(CONFIGS / "sg07.toml"), "--set", "scene.friction.solve=manning_n"])
    assert r.exit_code == 0 and "Fr = 1.15" in r.output and "manning_n solved" in r.output
    for over in (["scene.friction.solve=manning_n", "physics.slope=0"],
                 ["scene.friction.solve=slope", "scene.friction.manning_n=0"]):
        with pytest.raises(ConfigError) as e:
            config.load(CONFIGS / "sg07.toml", over)
        assert e.value.key == "scene.friction.solve"
