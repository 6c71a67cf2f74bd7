"""TOML text to a validated, read-only :class:`Section` tree: the values one by one against the schema, the
``--set`` overrides, and TOML errors that name the key and line. Knows nothing of scenes (the checks that need
several keys at once: :mod:`mpsflood.config.checks`)."""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from typing import Any

from ..errors import ConfigError, show, toml_key
from .schema import FLIST, POLY, RANGE, SCHEMA, SHAPES, SLIST, VEC, VLIST, Field


class Section:
    """Read-only attribute view of one config table."""

    def __init__(self, data: dict, path: str = ""):
        object.__setattr__(self, "_data", data)
        object.__setattr__(self, "_path", path)

    def __getattr__(self, name):
        data = self.__dict__.get("_data")
        if data is None or name not in data:  # also while copy / pickle rebuild the object
            path = self.__dict__.get("_path", "")
            raise AttributeError(f"{path}.{name}" if path else name)
        return data[name]

    def __setattr__(self, name, value):
        raise AttributeError("config sections are read-only")

    def __getitem__(self, name):
        return self._data[name]

    def set(self, name, value):
        """Fill a value the validator derives (a timber's afloat ``y``); the sections are read-only otherwise."""
        self._data[name] = value

    def to_dict(self) -> dict:
        def conv(v):
            if isinstance(v, Section):
                return v.to_dict()
            if isinstance(v, list):
                return [conv(x) for x in v]
            return v

        return {k: conv(v) for k, v in self._data.items()}


def _join(path: str, k: str) -> str:
    return f"{path}.{toml_key(k)}" if path else toml_key(k)


def _suggest(name: str, options) -> str:
    options = list(options)
    m = difflib.get_close_matches(name[:100], options, n=1, cutoff=0.5)
    hint = f" (did you mean {m[0]!r}?)" if m else ""
    return hint + ("; allowed: " + ", ".join(options) if options else "")


def _finite(x) -> bool:
    """A finite number (not a bool; an integer beyond the float range is not)."""
    try:
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))
    except OverflowError:
        return False


def check_value(path: str, f: Field, v):
    def bad(allowed: str | None = None):
        return ConfigError(path, f"got {show(v)}; allowed: {allowed or f.allowed()}")

    if f.kind is bool:
        if not isinstance(v, bool):
            raise bad("true or false")
        return v
    if f.kind is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise bad()
    elif f.kind is float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise bad()
        try:
            x = float(v)
        except OverflowError:  # an integer beyond the float range
            raise bad() from None
        if not math.isfinite(x):
            raise bad("a finite" + f.allowed()[1:])
        v = x
    elif f.kind is str:
        if not isinstance(v, str) or (f.choices and v not in f.choices):
            raise bad()
        return v
    elif f.kind == SLIST:
        if not isinstance(v, list) or not all(isinstance(x, int) and not isinstance(x, bool) for x in v) or not v:
            raise bad("a non-empty list of timber numbers (integers from 1)")
        return list(v)
    elif f.kind == VLIST:
        def finite(x):
            try:
                return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))
            except OverflowError:  # an integer beyond the float range
                return False

        same = isinstance(v, list) and v and (all(finite(x) and abs(float(x)) <= 1e12 for x in v)
                                              or all(isinstance(x, bool) for x in v)
                                              or all(isinstance(x, str) for x in v))
        if not same:
            raise bad("a non-empty list of finite numbers within +-1e12 (or of booleans, or of strings)")
        return list(v)
    elif f.kind == POLY:
        ok = isinstance(v, list) and 3 <= len(v) <= 200 and all(
            isinstance(p, list) and len(p) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))
                and abs(float(x)) <= 1e5 for x in p) for p in v)
        if not ok:
            raise bad("a list of 3 to 200 points [[x, y], ...], each two finite numbers in m (|x|, |y| <= 1e5)")
        return [[float(x), float(y)] for x, y in v]
    elif f.kind == VEC:
        ok = isinstance(v, list) and len(v) in (2, 3) and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))
            and abs(float(x)) <= 100.0 for x in v)
        if not ok:
            raise bad("a list of finite numbers [g_x, g_y] (2-D) or [g_x, g_y, g_z] (3-D) in m/s^2, each within +-100")
        return [float(x) for x in v]
    elif f.kind == FLIST:
        ok = isinstance(v, list) and 1 <= len(v) <= 1000 and all(_finite(x) and 0.0 <= float(x) <= 1e6 for x in v)
        if not ok:
            raise bad("a list of 1 to 1000 times in s, each in [0, 1e6]")
        v = [float(x) for x in v]
        if any(b < a for a, b in zip(v, v[1:], strict=False)):
            raise bad("a list of times in s in ascending order")
        return v
    elif f.kind == SHAPES:
        if not isinstance(v, list) or not v or not all(isinstance(x, str) and x in f.choices for x in v):
            raise bad("a non-empty list of " + ", ".join(repr(c) for c in f.choices))
        return list(v)
    elif f.kind == RANGE:
        units = f" {f.units}" if f.units else ""
        lb = "(" if f.lo_open else "["
        within = f"{lb}{f.lo:g}, {f.hi:g}]{units}"
        if _finite(v):  # one number: a fixed value, [v, v] (so that an ensemble can sweep it)
            v = [v, v]
        ok = isinstance(v, list) and len(v) == 2 and all(_finite(x) for x in v)
        if ok:
            lo, hi = float(v[0]), float(v[1])
            ok = all(f.lo < x if f.lo_open else f.lo <= x for x in (lo, hi)) and lo <= f.hi and hi <= f.hi
        if not ok:
            raise bad(f"a range [lo, hi] of two numbers in {within} (or one number v for [v, v])")
        if lo > hi:
            raise bad(f"a range [lo, hi] with lo <= hi, both in {within}")
        return [lo, hi]
    if f.lo is not None and (v < f.lo or (f.lo_open and v == f.lo)):
        raise bad()
    if f.hi is not None and v > f.hi:
        raise bad()
    return v


def validate_table(raw: dict, schema: dict, path: str) -> dict:
    if not isinstance(raw, dict):
        raise ConfigError(path, f"got {show(raw)}; allowed: a table")
    out = {}
    for k in raw:
        if k not in schema:
            raise ConfigError(_join(path, k), "unknown key" + _suggest(k, schema.keys()))
    for k, spec in schema.items():
        p = _join(path, k)
        if isinstance(spec, dict):
            out[k] = Section(validate_table(raw.get(k, {}), spec, p), p)
        elif isinstance(spec, list):
            items = raw.get(k, [])
            if not isinstance(items, list):
                raise ConfigError(p, f"got {show(items)}; allowed: an array of tables ([[{p}]])")
            out[k] = [Section(validate_table(it, spec[0], f"{p}[{i}]"), f"{p}[{i}]") for i, it in enumerate(items, 1)]
        else:
            if k in raw:
                out[k] = check_value(p, spec, raw[k])
            else:
                out[k] = spec.default
    return out


def parse_override(item: str) -> tuple[list[str], Any]:
    if not isinstance(item, str) or "=" not in item:
        raise ConfigError("--set", f"got {show(item)}; allowed: dotted.key=value, e.g. time.end=0.5")
    key, text = item.split("=", 1)
    parts = [part.strip() for part in key.split(".")]
    if not all(parts):
        raise ConfigError("--set", f"got {show(item)}; allowed: dotted.key=value with a key such as time.end "
                          "before the '='")
    text = text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except (tomllib.TOMLDecodeError, ValueError, RecursionError):
        value = text  # bare string
    return parts, value


def apply_override(raw: dict, parts: list[str], value, full: str, schema: Any = SCHEMA, prefix: str = ""):
    node = raw
    for i, part in enumerate(parts):
        path = ".".join(([prefix] if prefix else []) + [toml_key(q) for q in parts[: i + 1]])
        if not isinstance(schema, dict):
            parent = ".".join(([prefix] if prefix else []) + [toml_key(q) for q in parts[:i]])
            raise ConfigError(path, f"unknown key in --set {show(full)}: {parent} is a value, not a table; "
                              f"allowed: --set {parent}=VALUE")
        if part not in schema:
            raise ConfigError(path, "unknown key in --set" + _suggest(part, schema.keys()))
        schema = schema[part]
        if i == len(parts) - 1:
            if isinstance(schema, list) and isinstance(value, list) and all(isinstance(it, dict) for it in value):
                node[part] = value  # an array of tables replaced whole: [] for none, or [{x = 1.0, ...}, ...]
                return
            if isinstance(schema, list):
                raise ConfigError(path, f"got {show(value)} in --set {show(full)}; allowed: --set {path}=[] (no "
                                  f"entries), a list of inline tables, or --set {path}.N.KEY=VALUE for entry N "
                                  f"(from 1), KEY one of {', '.join(schema[0])}")
            if isinstance(schema, dict):
                sub = ", ".join(schema)
                raise ConfigError(path, f"is a table, not a value; allowed: --set {path}.KEY=VALUE, KEY one of {sub}")
            node[part] = value
        else:
            if isinstance(schema, list):  # an entry of an array of tables, by its 1-based number
                items = node.get(part, [])
                if not isinstance(items, list) or not all(isinstance(it, dict) for it in items):
                    raise ConfigError(path, f"got {show(items)}; allowed: an array of tables ([[{path}]])")
                idx = parts[i + 1]
                if not (idx.isdigit() and 1 <= int(idx) <= len(items)) or i + 2 >= len(parts):
                    raise ConfigError(path, f"is an array of tables ([[{path}]]) with {len(items)} entries; allowed: "
                                      f"--set {path}.N.KEY=VALUE with N from 1 to {len(items)}" if items else
                                      f"is an array of tables ([[{path}]]) with no entries; allowed: edit the "
                                      f"config file, or --set '{path}=[{{KEY = VALUE, ...}}, ...]'")
                apply_override(items[int(idx) - 1], parts[i + 2:], value, full, schema[0], f"{path}.{idx}")
                return
            nxt = node.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise ConfigError(path, f"got {show(nxt)}; allowed: a table")
            node = nxt


def _where(text: str, message: str) -> str:
    """tomllib's message, with the line and column of the end where it says 'at end of document', and the
    offending line's text."""
    if "(at end of document)" in message:
        line = text.count("\n") + 1
        col = len(text) - (text.rfind("\n") + 1) + 1
        message = message.replace("(at end of document)", f"(at end of document, line {line}, column {col})")
    m = re.search(r"line (\d+), column \d+\)", message)
    lines = text.splitlines()
    if m and 1 <= int(m.group(1)) <= len(lines) and lines[int(m.group(1)) - 1].strip():
        message += f": {show(lines[int(m.group(1)) - 1].strip())}"
    return message


_HEADER = re.compile(r"^\[\[?\s*([^\]#]*?)\s*\]")


def _key_at(text: str, message: str) -> str:
    """The dotted key of the line a TOML error points at (its table's header and the key before '='), or ''."""
    m = re.search(r"line (\d+), column (\d+)", message)
    if not m:
        return ""
    lines = text.splitlines()
    n = int(m.group(1))
    if "Unclosed" in message:  # the array or inline table was opened on the last key line before where it says
        n -= int(m.group(2)) == 1  # (at the start of a line: the line after the one it was opened on, or later)
        n = min(n, len(lines))
        while n > 1 and ("=" not in lines[n - 1] or _HEADER.match(lines[n - 1].strip())):
            n -= 1
    if not 1 <= n <= len(lines):
        return ""
    table = ""
    for line in lines[: n - 1]:
        h = _HEADER.match(line.strip())
        if h:
            table = h.group(1)
    line = lines[n - 1].strip()
    h = _HEADER.match(line)
    if h:
        return h.group(1)[:100]
    key = line.partition("=")[0].strip() if "=" in line else re.match(r"[A-Za-z0-9_.-]*", line).group(0)
    if not key or len(key) > 100:
        return ""
    return f"{table}.{key}" if table else key


def raw_table(text: str, overrides, source: str) -> dict:
    """The TOML ``text`` parsed, with the ``--set`` ``overrides`` applied in order (not yet validated)."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        where = _where(text, str(e))
        raise ConfigError(_key_at(text, where), f"{source}: invalid TOML: {where}") from None
    except ValueError as e:  # e.g. an integer literal beyond Python's digit limit
        raise ConfigError("", f"{source}: invalid TOML: {e}") from None
    except RecursionError:
        raise ConfigError("", f"{source}: invalid TOML: arrays or inline tables nested too deeply") from None
    for item in overrides:
        parts, value = parse_override(item)
        apply_override(raw, parts, value, item)
    return raw
