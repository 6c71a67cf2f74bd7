"""No input ends in a traceback (issue 27): corruptions of every key of every shipped config, of ``--set`` and of
the ``[ensemble]`` table are answered with exit 2 and one line naming the key, or accepted (exit 0) where the
corrupted value is still a valid one; never anything else.

``mpsflood check`` runs in-process through click's CliRunner. The default tier draws a sample of the cases
with hypothesis (derandomized: the same cases on every run; ``MPSFLOOD_FUZZ_EXAMPLES`` sets how many per test);
the slow tier walks the whole grid of keys and values.
"""

import copy
import math
import os
import re
import tomllib

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpsflood.cli import main
from mpsflood.config import SCHEMA, ConfigError
from mpsflood.ensemble.spec import plan

from .helpers import ROOT

settings.register_profile("fuzz", max_examples=int(os.environ.get("MPSFLOOD_FUZZ_EXAMPLES", "250")), deadline=None,
                          derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
FUZZ = settings.get_profile("fuzz")

SHIPPED = sorted((ROOT / "configs").glob("*.toml")) + [ROOT / "tests" / "data" / "ensemble_tiny.toml"]
RAW = {p.name: tomllib.loads(p.read_text(encoding="utf-8")) for p in SHIPPED}
ERROR = re.compile(r"^mpsflood: error: (\S+): ")
COUNT = {"cases": 0, "tracebacks": 0}


# --- TOML text of a (corrupted) table, and its keys --------------------------------------------------------------
def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + "}"


def _tables(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dump(d: dict, prefix: str = "", lines: list | None = None, where: dict | None = None, at=()) -> str:
    """TOML text of ``d``; ``where`` gets each leaf's (path tuple) line index."""
    lines = [] if lines is None else lines
    for k, v in d.items():
        if not isinstance(v, dict) and not _tables(v):
            if where is not None:
                where[at + (k,)] = len(lines)
            lines.append(f"{k} = {_value(v)}")
    for k, v in d.items():
        p = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict):
            lines.append(f"[{p}]")
            dump(v, p, lines, where, at + (k,))
        elif _tables(v):
            for i, it in enumerate(v):
                lines.append(f"[[{p}]]")
                dump(it, p, lines, where, at + (k, i))
    return "\n".join(lines) + "\n"


def leaves(d: dict, path=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from leaves(v, path + (k,))
        elif _tables(v):
            for i, it in enumerate(v):
                yield from leaves(it, path + (k, i))
        else:
            yield path + (k,)


def shown(path) -> str:
    """A key path as the validator names it: scene.timbers[1].x (entries numbered from 1, as --set numbers them)."""
    out = ""
    for p in path:
        out += f"[{p + 1}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _get(d, path):
    for p in path:
        d = d[p]
    return d


def _set(d, path, value):
    d = _get(d, path[:-1])
    if value is _MISSING:
        del d[path[-1]]
    else:
        d[path[-1]] = value


_MISSING = object()
LEAVES = [(name, path) for name, raw in RAW.items() for path in leaves(raw)]
NONFINITE = [math.nan, math.inf, -math.inf]
HUGE = [1e300, -1e300, 10 ** 30, -(10 ** 30), 1e200]


def wrong_types(v) -> list:
    if isinstance(v, bool):
        return ["yes", 1, [True], {"a": True}]
    if isinstance(v, str):
        return [1.5, True, [v], {"a": v}]
    if isinstance(v, (int, float)):
        return ["abc", str(v), True, [v], {"a": v}]
    return ["abc", 2.5, True, {"a": 1}]  # a list


def strict_values(v) -> list:
    """Values that no key accepts in place of ``v`` (a list gets them as its first element too)."""
    out = wrong_types(v) + NONFINITE + HUGE
    if isinstance(v, list) and v:
        out += [[x] + v[1:] for x in NONFINITE + HUGE + ["abc"]]
    return out


def loose_values(v) -> list:
    """Values that some keys accept: negative, zero, tiny, the key missing."""
    out = [_MISSING, 0, -1, -1e-9, 1e-300]
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        out += [-v, 10 * v, v / 1000]
    return out


# --- the checks --------------------------------------------------------------------------------------------------
RUNNER = CliRunner()


def run_check(tmp, text: str, *sets: str):
    f = tmp / "fuzz.toml"
    f.write_text(text, encoding="utf-8")
    args = ["check", str(f)] + [a for s in sets for a in ("--set", s)]
    r = RUNNER.invoke(main, args)
    COUNT["cases"] += 1
    if r.exit_code not in (0, 2) or (r.exception is not None and not isinstance(r.exception, SystemExit)):
        COUNT["tracebacks"] += 1
        raise AssertionError(f"exit {r.exit_code}, {r.exception!r} for {args} with\n{text}")
    return r


def assert_names(r, key: str | None, text: str = ""):
    """Exit 2 with one line that names ``key`` (None: some key, the line's prefix)."""
    err = r.stderr.strip()
    assert r.exit_code == 2, f"exit {r.exit_code} ({r.output.strip()[-200:]}); expected an error naming {key}\n{text}"
    assert err.count("\n") == 0 and "Traceback" not in err, err
    m = ERROR.match(err)
    assert m, err
    if key is not None:
        assert key in err, f"{key!r} not named in {err!r}"


def assert_ok_or_names(r, key: str | None = None):
    if r.exit_code != 0:
        assert_names(r, key)


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    yield tmp_path_factory.mktemp("fuzz")
    print(f"\nfuzz: {COUNT['cases']} cases, {COUNT['tracebacks']} tracebacks")


# --- every key of every shipped config -----------------------------------------------------------------------------
@FUZZ
@given(data=st.data())
def test_a_corrupted_value_of_any_key_is_named_or_accepted(tmp, data):
    name, path = data.draw(st.sampled_from(LEAVES), label="key")
    raw = copy.deepcopy(RAW[name])
    orig = _get(raw, path)
    strict = data.draw(st.booleans(), label="strict")
    value = data.draw(st.sampled_from(strict_values(orig) if strict else loose_values(orig)), label="value")
    _set(raw, path, value)
    text = dump(raw)
    r = run_check(tmp, text)
    if strict:
        assert_names(r, shown(path), text)
    else:
        assert_ok_or_names(r)


@FUZZ
@given(data=st.data())
def test_duplicated_and_malformed_toml_is_named(tmp, data):
    """A key given twice, a table declared twice, a line broken: exit 2 naming the key (table.key) or the
    table."""
    name, path = data.draw(st.sampled_from(LEAVES), label="key")
    where = {}
    lines = dump(RAW[name], where=where).splitlines()
    i = where[path]
    line = lines[i]
    key, _, value = line.partition(" = ")
    how = data.draw(st.sampled_from(["duplicate", "no-equals", "no-value", "unclosed", "stray", "table-twice"]),
                    label="how")
    if how == "duplicate":
        lines.insert(i + 1, line)
    elif how == "no-equals":
        lines[i] = f"{key} {value}"
    elif how == "no-value":
        lines[i] = f"{key} ="
    elif how == "unclosed":
        lines[i] = f"{key} = [{value}" if not value.startswith('"') else f"{key} = {value[:-1]}"
    elif how == "stray":
        lines[i] = f"{key} = {value} ]"
    else:  # the key's table declared again, with the key (an array of tables may repeat: a key given twice)
        k = i
        while k >= 0 and not lines[k].startswith("["):
            k -= 1
        if k < 0 or lines[k].startswith("[["):
            lines.insert(i + 1, line)
            how = "duplicate"
        else:
            lines += [lines[k], line]
    text = "\n".join(lines) + "\n"
    r = run_check(tmp, text)
    table = ".".join(p for p in path[:-1] if isinstance(p, str))
    assert_names(r, (f"{table}.{key}" if table else key) if how != "table-twice" else table, text)


# --- --set -----------------------------------------------------------------------------------------------------------
def _schema_keys(s, p=""):
    for k, v in s.items():
        q = f"{p}.{k}" if p else k
        if isinstance(v, dict):
            yield from _schema_keys(v, q)
        elif isinstance(v, list):
            yield from _schema_keys(v[0], q + ".1")
        else:
            yield q


SET_KEYS = sorted(_schema_keys(SCHEMA)) + ["nope", "scene.timbers.9.x", "scene..x", "title.x", "scene.tank",
                                           "ensemble.vary.1.key", "scene.timbers.0.x", "particles.l0.x"]
SET_VALUES = ["nan", "inf", "-inf", "1e400", "1e300", "-1e300", "abc", "[1", "{", '"', "", "true", "-1", "0",
              "999999999999999999999999999", "[]", "[1, 2]", "{a = 1}", "1979-05-27", "[nan]", "[1e300, 1]"]
SET_CONFIGS = ["sg07_jam.toml", "dambreak.toml", "fragility_clearance.toml", "drift_supply.toml", "girder_bridge.toml"]


@FUZZ
@given(name=st.sampled_from(SET_CONFIGS), key=st.sampled_from(SET_KEYS), value=st.sampled_from(SET_VALUES))
def test_a_corrupted_set_is_named_or_accepted(tmp, name, key, value):
    r = run_check(tmp, (ROOT / "configs" / name).read_text(encoding="utf-8"), f"{key}={value}")
    if r.exit_code != 0:
        assert_names(r, None)
        first = key.split(".")[0]
        assert first in r.stderr or "--set" in r.stderr, r.stderr


# --- the [ensemble] table (mpsflood ensemble plans the members before it starts anything) --------------------------
ENSEMBLES = [n for n, raw in RAW.items() if raw.get("ensemble", {}).get("vary")]
ENS_LEAVES = [(n, ("ensemble",) + p) for n in ENSEMBLES for p in leaves(RAW[n]["ensemble"])]


@FUZZ
@given(data=st.data())
def test_a_corrupted_ensemble_table_is_named_or_planned(data):
    name, path = data.draw(st.sampled_from(ENS_LEAVES), label="key")
    raw = copy.deepcopy(RAW[name])
    orig = _get(raw, path)
    strict = data.draw(st.booleans(), label="strict")
    extra = ["scene.nope", "scene.timbers.*.x", "time.end", "uniform", "normal", "set", [], [1e300]]
    value = data.draw(st.sampled_from(strict_values(orig) if strict else loose_values(orig) + extra), label="value")
    _set(raw, path, value)
    COUNT["cases"] += 1
    try:
        plan(dump(raw), [], name, None)
    except ConfigError as e:
        msg = str(e)
        assert "\n" not in msg and msg.startswith("ensemble"), msg
        if strict:
            assert shown(path) in msg, msg
        return
    except Exception as e:  # noqa: BLE001
        COUNT["tracebacks"] += 1
        raise AssertionError(f"{type(e).__name__}: {e} for {shown(path)} = {value!r} in {name}") from e
    assert not strict, f"{shown(path)} = {value!r} in {name} was accepted"


# --- the whole grid (slow) ----------------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_whole_grid_of_corruptions_ends_in_no_traceback(tmp):
    """Every key of every shipped config with every strict and loose value, and every --set key with every
    value on one config: exit 2 naming the key, or 0."""
    for name, path in LEAVES:
        orig = _get(RAW[name], path)
        for strict, values in ((True, strict_values(orig)), (False, loose_values(orig))):
            for value in values:
                raw = copy.deepcopy(RAW[name])
                _set(raw, path, value)
                r = run_check(tmp, dump(raw))
                if strict:
                    assert_names(r, shown(path))
                else:
                    assert_ok_or_names(r)
    text = (ROOT / "configs" / "sg07_jam.toml").read_text(encoding="utf-8")
    for key in SET_KEYS:
        for value in SET_VALUES:
            assert_ok_or_names(run_check(tmp, text, f"{key}={value}"))
