"""The config error and the rendering of values in its messages, shared by the config loader and the scene checks.

Pure Python: importing it loads neither numpy nor any other part of mpsflood.
"""

from __future__ import annotations

import datetime
import re


class ConfigError(ValueError):
    """A config problem, reported as one line naming the key path."""

    def __init__(self, key: str, message: str):
        self.key = key
        text = f"{key}: {message}" if key else message
        super().__init__(text.replace("\r", "\\r").replace("\n", "\\n"))  # always one line


BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def show(v, depth: int = 0) -> str:
    """A short, one-line, TOML-like rendering of a value for error messages."""
    if isinstance(v, bool):
        out = "true" if v else "false"
    elif isinstance(v, int):
        out = str(v) if v.bit_length() <= 128 else f"<an integer of {v.bit_length()} bits>"
    elif isinstance(v, float):
        out = repr(v)
    elif isinstance(v, str):
        out = repr(v[:60] + "..." if len(v) > 60 else v)
    elif isinstance(v, (datetime.date, datetime.time)):  # datetime is a subclass of date
        out = v.isoformat()
    elif isinstance(v, list):
        if depth > 3:
            return "[...]"
        out = "[" + ", ".join(show(x, depth + 1) for x in v[:6]) + (", ..." if len(v) > 6 else "") + "]"
    elif isinstance(v, dict):
        if depth > 3:
            return "{...}"
        items = [f"{toml_key(str(k))} = {show(x, depth + 1)}" for k, x in list(v.items())[:6]]
        out = "a table {" + ", ".join(items) + (", ..." if len(v) > 6 else "") + "}"
    else:
        out = repr(v)
    return out if len(out) <= 100 else out[:97] + "..."


def toml_key(k: str) -> str:
    """One key as TOML writes it: bare, or quoted when it has other characters."""
    return k if BARE_KEY.fullmatch(k) else show(k)
