"""Config text out: TOML written from a table (``dumps``) and the ``--set`` overrides a run file's
``config_toml`` records after :data:`OVERRIDES_MARK`."""

from __future__ import annotations

import math
import re

OVERRIDES_MARK = "\n# --set overrides\n"


def split_embedded(text: str) -> tuple[str, list[str]]:
    """A run file's ``config_toml`` as (the config file's text, its ``--set`` overrides in order)."""
    base, mark, tail = text.partition(OVERRIDES_MARK)
    overrides = [line[2:] for line in tail.splitlines() if line.startswith("# ")] if mark else []
    return base, overrides


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")
_ESCAPES = {"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r", '"': '\\"', "\\": "\\\\"}


def _toml_key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _toml_str(k)


def _toml_str(s: str) -> str:
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # the shortest text that reads back as the same float
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if hasattr(v, "isoformat"):  # TOML dates and times
        return v.isoformat()
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def _is_table_array(v) -> bool:
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def dumps(data: dict) -> str:
    """TOML text of a dict as :func:`tomllib.loads` gives it (tables, arrays of tables, values); reads back equal."""
    lines: list[str] = []

    def table(d: dict, path: list[str]):
        for k, v in d.items():
            if not isinstance(v, dict) and not _is_table_array(v):
                lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for k, v in d.items():
            sub = [*path, _toml_key(k)]
            if isinstance(v, dict):
                lines.extend(["", f"[{'.'.join(sub)}]"])
                table(v, sub)
            elif _is_table_array(v):
                for item in v:
                    lines.extend(["", f"[[{'.'.join(sub)}]]"])
                    table(item, sub)

    table(data, [])
    return "\n".join(lines).lstrip("\n") + "\n"
