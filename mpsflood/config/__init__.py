"""TOML configuration: schema, defaults, units, ranges and validation.

Every physical and numerical choice of a run lives here, with its unit, default and allowed range.  The
loader turns a TOML file (plus ``--set`` overrides) into a nested, read-only :class:`Section` tree, or raises
:class:`ConfigError` whose message names the TOML key path, the value given and what is allowed.

The package is split by concern: :mod:`.schema` (the keys), :mod:`.parse` (values and overrides),
:mod:`.checks` (cross-key and scene checks), :mod:`.dims` (which keys apply in which dimension), :mod:`.text`
(TOML out); this module loads a config through all of
them and is what the rest of mpsflood imports.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from .checks import afloat_y, cross_check
from .dims import apply_3d_defaults, refuse_3d_keys
from .parse import Section, raw_table, validate_table
from .schema import (
    BOX_SCHEMA,
    FLIST,
    PIER_SCHEMA,
    POLY,
    PROBE_SCHEMA,
    RANGE,
    SCHEMA,
    SHAPES,
    SLIST,
    SOLID_SCHEMA,
    SUPPLY_SCHEMA,
    TIMBER_3D_KEYS,
    TIMBER_SCHEMA,
    TRAP_SCHEMA,
    VARY_SCHEMA,
    VEC,
    VLIST,
    B,
    F,
    Field,
    I,
    S,
)
from .text import OVERRIDES_MARK, dumps, split_embedded

__all__ = ["B", "BOX_SCHEMA", "FLIST", "OVERRIDES_MARK", "PIER_SCHEMA", "POLY", "PROBE_SCHEMA", "RANGE", "SCHEMA",
           "SHAPES", "SLIST", "SOLID_SCHEMA", "SUPPLY_SCHEMA", "TIMBER_3D_KEYS", "TIMBER_SCHEMA", "TRAP_SCHEMA",
           "VARY_SCHEMA", "VEC", "VLIST", "Config", "ConfigError", "F", "Field", "I", "S", "Section", "afloat_y",
           "cross_check", "dumps", "from_embedded", "load", "loads", "resolved_toml", "split_embedded"]


@dataclass
class Config:
    """A validated run configuration."""

    root: Section
    text: str  # the TOML text, with overrides appended as comments
    source: str

    def __getattr__(self, name):
        root = self.__dict__.get("root")
        if root is None:  # while copy / pickle rebuild the object
            raise AttributeError(name)
        return getattr(root, name)


def loads(text: str, overrides: tuple[str, ...] | list[str] = (), source: str = "<string>") -> Config:
    if isinstance(text, (bytes, bytearray)):
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as e:
            raise ConfigError("", f"{source}: not UTF-8 text: {e}") from None
    if not isinstance(text, str):
        raise ConfigError("", f"{source}: got {type(text).__name__}; allowed: TOML text (str)")
    if isinstance(overrides, str):
        overrides = [overrides]
    raw = raw_table(text, overrides, source)
    root = Section(validate_table(raw, SCHEMA, ""), "")
    sup = root.scene.timber_supply
    scene_raw = raw.get("scene")
    if (isinstance(scene_raw, dict) and "timber_supply" in scene_raw and sup.rate is None
            and sup.times is None):
        raise ConfigError("scene.timber_supply.rate", "missing; allowed: a rate in 1/s or a list of release times "
                          "(scene.timber_supply.times), one of the two")
    if root.scene.dimension == 3:
        apply_3d_defaults(root, raw)
    object.__setattr__(root, "config_file", source)  # where the config came from: a mesh's path is relative to it
    cross_check(root)  # its own messages first: they say more for the keys it knows
    if root.scene.dimension == 2:
        refuse_3d_keys(raw)
    full = text
    if overrides:
        full += OVERRIDES_MARK + "\n".join("# " + o.replace("\n", "\\n") for o in overrides) + "\n"
    return Config(root, full, source)


def from_embedded(text: str, source: str = "<embedded>", extra=()) -> Config:
    """The config of a run file's ``config_toml``: the file's text with its ``--set`` overrides (kept as the
    comment lines after ``# --set overrides``) applied again, so that the values are the ones the run used; then
    the ``extra`` overrides on top (its text records them all, so a rerun of the rerun is the same run)."""
    base, overrides = split_embedded(text)
    return loads(base, overrides + list(extra), source=source)


def resolved_toml(text: str, source: str = "<embedded>", extra=()) -> str:
    """A run file's ``config_toml`` (or any config text) with its recorded overrides and then ``extra`` applied,
    as plain TOML without overrides: ``mpsflood run`` on it runs the same config. Validated first, so a bad
    ``extra`` override raises :class:`ConfigError`. The text's head comment is kept, then a line saying what
    was applied."""
    base, overrides = split_embedded(text)
    overrides += list(extra)
    loads(base, overrides, source=source)
    head = []
    for line in base.splitlines():
        if not line.startswith("#"):
            break
        head.append(line)
    note = f"# the config of {source} with its --set overrides applied" if overrides else f"# the config of {source}"
    note += " (mpsflood info --config)"
    if overrides:
        note += ":\n" + "\n".join("#   " + o.replace("\n", "\\n") for o in overrides)
    return "\n".join([*head, note, "", ""]) + dumps(raw_table(base, overrides, source))


def load(path: str | Path, overrides=()) -> Config:
    p = Path(path)
    if not p.exists():
        raise ConfigError("", f"config file not found: {path}")
    if not p.is_file():
        raise ConfigError("", f"config path is not a file: {path}")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError("", f"cannot read {path}: {e}") from None
    return loads(text, overrides, source=str(path))
