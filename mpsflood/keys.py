"""The config reference, generated from :data:`mpsflood.config.SCHEMA`: every key with its unit, default, allowed
values and meaning (``mpsflood keys [PREFIX]``; ``mpsflood keys --markdown`` writes ``docs/reference/config.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .config import SCHEMA, Field
from .config.dims import DIMENSIONS, dimensions  # noqa: F401 (the reference's, re-exported)

KINDS = {"vec2": "[x, y] or [x, y, z]", "floatlist": "list of numbers", "strlist": "list of integers",
         "valuelist": "list of values", "polygon": "list of [x, y] points", "range": "[lo, hi]",
         "shapelist": "list of strings"}
TABLE_DOC = {  # what each table is; a key's own doc says the rest
    "particles": "the particle lattice", "physics": "fluid properties and gravity",
    "kernel": "the weight function's radii (units of l0)", "free_surface": "the free-surface test and its pressure",
    "collision": "particle collisions and wetted solid-solid contacts", "pressure": "the pressure Poisson equation, "
    "its solver and the pressure gradient", "shifting": "particle shifting (off by default)",
    "stabilization": "dynamic stabilization (off by default)", "initial": "a damped relaxation before t = 0",
    "time": "time stepping and output records", "ensemble": "mpsflood ensemble: members and their draws",
    "ensemble.vary": "one swept or drawn key per entry", "output": "the NetCDF file",
    "events": "the outcomes of a run (jam, blocked, overtopped, fates)", "scene": "the scene builder",
    "scene.tank": "a closed tank with a fluid column", "scene.channel": "the paper's sloped channel",
    "scene.inflow": "the soluble-wall inflow", "scene.bridge": "the bridge deck", "scene.outflow": "the weir and the "
    "downstream tank", "scene.friction": "Manning bed resistance", "scene.timbers": "one timber per entry",
    "scene.trap": "timbers fixed from a time on (the paper's jam case)", "scene.solids": "user solids as polygons",
    "scene.timber_supply": "timbers released during the run",
}


# In which dimensions a key applies: mpsflood.config.dims (the loader refuses 3-D keys in 2-D by it)


@dataclass(frozen=True)
class Key:
    table: str  # "time", "scene.timbers" ...
    array: bool  # an array of tables ([[table]])
    name: str
    field: Field

    @property
    def path(self) -> str:
        if not self.table:
            return self.name
        return f"{self.table}[i].{self.name}" if self.array else f"{self.table}.{self.name}"

    @property
    def dotted(self) -> str:
        return f"{self.table}.{self.name}" if self.table else self.name


def walk(schema: dict = SCHEMA, prefix: str = "", array: bool = False) -> list[Key]:
    """Every key of the schema, tables in schema order (an array of tables as ``table[i].key``)."""
    out = []
    for k, spec in schema.items():
        if isinstance(spec, Field):
            out.append(Key(prefix, array, k, spec))
    for k, spec in schema.items():
        p = f"{prefix}.{k}" if prefix else k
        if isinstance(spec, dict):
            out += walk(spec, p, False)
        elif isinstance(spec, list):
            out += walk(spec[0], p, True)
    return out


def _number(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, float):
        if x == math.pi:
            return "pi"
        if x == -math.pi:
            return "-pi"
        return f"{x:g}".replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")
    if isinstance(x, int) and x >= 2**62:
        return f"2^{x.bit_length()} - 1" if x == 2 ** x.bit_length() - 1 else str(x)
    return repr(x) if isinstance(x, str) else str(x)


def default(f: Field) -> str:
    if f.default is None:
        return "unset"
    if isinstance(f.default, list):
        return "[" + ", ".join(_number(x) for x in f.default) + "]"
    return _number(f.default)


def kind(f: Field) -> str:
    return KINDS.get(f.kind, {float: "number", int: "integer", str: "string", bool: "boolean"}.get(f.kind, ""))


def allowed(f: Field) -> str:
    """The allowed values as the loader checks them (the same text as its error messages)."""
    if f.choices:
        return ", ".join(repr(c) for c in f.choices)
    if f.lo is None and f.hi is None:
        return "any"
    lo = "-inf" if f.lo is None else _number(f.lo)
    hi = "inf" if f.hi is None else _number(f.hi)
    return f"{'(' if f.lo_open else '['}{lo}, {hi}]"


def select(prefix: str = "") -> list[Key]:
    """The keys whose dotted path starts with ``prefix`` (a table, e.g. ``pressure``, or one key); ValueError
    naming the tables when none does."""
    keys = walk()
    if not prefix:
        return keys
    import re

    # the reference's table[i].key, an error message's table[2].key and --set's table.2.key all name table.key
    p = re.sub(r"\.\d+(?=\.|$)", "", re.sub(r"\[(i|\d+)\]", "", prefix))
    hit = [k for k in keys if k.dotted == p or k.dotted.startswith(p + ".")]
    if not hit:
        import difflib

        names = sorted({k.dotted for k in keys} | {k.table for k in keys})
        near = difflib.get_close_matches(p, names, n=3, cutoff=0.75)
        tables = sorted({k.dotted.split(".")[0] for k in keys})
        hint = f"; did you mean {' or '.join(near)}?" if near else ""
        raise ValueError(f"no config key starts with {prefix!r}{hint} (tables: {', '.join(tables)})")
    return hit


def text(keys: list[Key]) -> str:
    """Plain text: one line per key (path = default  (type, unit; allowed)), its meaning indented below."""
    lines = []
    for k in keys:
        unit = f", {k.field.units}" if k.field.units and k.field.units != "1" else ""
        lines.append(f"{k.path} = {default(k.field)}  ({kind(k.field)}{unit}; allowed {allowed(k.field)}; "
                     f"{dimensions(k.dotted)})")
        if k.field.doc:
            lines.append(f"    {k.field.doc}")
    return "\n".join(lines)


def _cell(s: str) -> str:
    return s.replace("|", "\\|").replace("\n", " ")


def markdown() -> str:
    """The reference page: one table per TOML table, every key of SCHEMA."""
    out = ["# Config reference", "",
           "<!-- generated from mpsflood.config.SCHEMA by `make docs-ref` (mpsflood keys --markdown); "
           "do not edit -->", "",
           "Every key of the TOML config, generated from the schema the loader validates against. Units are SI "
           "(m, s, kg, Pa); radii are in units of l0; \"unset\" means the key has no default (it is optional, or "
           "computed from other keys as its text says). A value outside its range stops the run before anything "
           "is built, with one line naming the key and what is allowed (exit code 2). `mpsflood keys PREFIX` "
           "prints the same on the terminal, e.g. `mpsflood keys pressure`.", ""]
    keys = walk()
    tables = list(dict.fromkeys(k.table for k in keys))
    for t in tables:
        ks = [k for k in keys if k.table == t]
        head = (f"[[{t}]]" if ks[0].array else f"[{t}]") if t else "top level"
        out += [f"## `{head}`" if t else "## Top level", ""]
        if t in TABLE_DOC:
            out += [TABLE_DOC[t][0].upper() + TABLE_DOC[t][1:] + ".", ""]
        out += ["| key | type | unit | default | allowed | dimensions | meaning |",
                "|---|---|---|---|---|---|---|"]
        for k in ks:
            f = k.field
            out.append(f"| `{k.path}` | {kind(f)} | {_cell(f.units) if f.units not in ('', '1') else ''} | "
                       f"`{_cell(default(f))}` | {_cell(allowed(f))} | {_cell(dimensions(k.dotted))} | "
                       f"{_cell(f.doc)} |")
        out.append("")
    return "\n".join(out)
