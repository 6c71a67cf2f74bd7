"""In which dimensions each config key applies (``scene.dimension``): the reference's column
(:mod:`mpsflood.keys`) and the loader's refusal of 3-D keys in a 2-D config (:func:`refuse_3d_keys`)."""

from __future__ import annotations

import functools

from ..errors import ConfigError
from .schema import SCHEMA, Field

# In which dimensions a key applies (scene.dimension): "2-D, 3-D" unless listed here, by dotted prefix (the
# longest that matches); "(...)" says what one dimension refuses of the key's values, and why. The config's own
# checks (mpsflood.scene.tank3d.check_3d) refuse the rest, naming the key.
DIMENSIONS = {
    "scene.tank3d": "3-D",
    "scene.boxes": "3-D",
    "scene.channel.width": "3-D",
    "scene.bridge.piers": "3-D",
    "scene.friction.side_walls": "3-D (a 2-D channel has no side walls)",
    "scene.friction.eddy_coefficient": "3-D (the side walls' lateral eddy viscosity)",
    "scene.inflow.lateral_profile": "3-D (a 2-D channel has no width)",
    "scene.solids": "2-D, 3-D (in 3-D the polygon extruded over scene.solids.z)",
    "scene.solids.z": "3-D",
    "scene.solids.plan": "3-D",
    "scene.solids.y": "3-D",
    "scene.solids.mesh": "3-D",
    "scene.solids.scale": "3-D",
    "scene.solids.up": "3-D",
    "scene.solids.rotate": "3-D",
    "scene.solids.offset": "3-D",
    "scene.timbers.z": "3-D",
    "scene.timbers.width": "3-D",
    "scene.timbers.axis": "3-D",
    "scene.timbers.yaw": "3-D",
    "scene.timbers.roll": "3-D",
    "output.probes.z": "3-D",
    "scene.timber_supply.width": "3-D",
    "scene.timber_supply.yaw": "3-D",
    "scene.timber_supply.z": "3-D",
    "physics.gravity": "2-D, 3-D (two components in 2-D, three in 3-D)",
}


def dimensions(dotted: str) -> str:
    """In which dimensions the key ``dotted`` (``table.key``) applies (:data:`DIMENSIONS`)."""
    best = ""
    for p in DIMENSIONS:
        if (dotted == p or dotted.startswith(p + ".")) and len(p) > len(best):
            best = p
    return DIMENSIONS[best] if best else "2-D, 3-D"


# A key whose default differs in 3-D: the value a 3-D config gets where it does not give the key (the schema's
# default is the 2-D one; the key's doc says both)
DEFAULTS_3D = {
    "scene.outflow.removal": "past_weir",  # a 3-D channel has no tank past the weir: its only value
}


def apply_3d_defaults(root, raw: dict) -> None:
    """Give a 3-D config :data:`DEFAULTS_3D` for the keys it does not set itself (``raw``: its TOML tables)."""
    for dotted, value in DEFAULTS_3D.items():
        *tables, key = dotted.split(".")
        given, section = raw, root
        for t in tables:
            given = given.get(t) if isinstance(given, dict) else None
            section = getattr(section, t)
        if not (isinstance(given, dict) and key in given):
            section.set(key, value)


@functools.cache
def _defaults() -> dict:
    return defaults()


def defaults(schema: dict = SCHEMA, prefix: str = "") -> dict:
    """Every key's default by its dotted path (``table.key``; an array of tables' keys without an index)."""
    out = {}
    for k, spec in schema.items():
        dotted = f"{prefix}.{k}" if prefix else k
        if isinstance(spec, Field):
            out[dotted] = spec.default
        elif isinstance(spec, dict):
            out.update(defaults(spec, dotted))
        else:  # [TABLE_SCHEMA]: an array of tables
            out.update(defaults(spec[0], dotted))
    return out


def refuse_3d_keys(raw: dict) -> None:
    """A key that applies in 3-D only (:data:`DIMENSIONS`), given in a 2-D config with a value other than its
    default: refused, naming it, as 3-D refuses the 2-D-only values (a key that does nothing must not look as if it
    did; its default, or an empty list of 3-D tables, does nothing in either dimension)."""
    given_defaults = _defaults()  # the schema's, walked once

    def walk(d, path, shown):
        for k, v in d.items():
            dotted, here = f"{path}.{k}" if path else k, f"{shown}.{k}" if shown else k
            if isinstance(v, dict):
                walk(v, dotted, here)
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for i, x in enumerate(v, 1):
                    walk(x, dotted, f"{here}[{i}]")
            elif (dimensions(dotted).startswith("3-D") and v != [] and dotted in given_defaults
                  and v != given_defaults[dotted]):
                raise ConfigError(here, f"got {v!r} with scene.dimension = 2; allowed: only in 3-D "
                                  "(scene.dimension = 3), or its default")

    walk(raw, "", "")
