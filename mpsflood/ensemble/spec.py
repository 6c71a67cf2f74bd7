"""The members of an ensemble: grid points from the sweeps, random draws per member, each as ``--set`` overrides.

An ``[ensemble]`` table (``members``, ``seed``) with ``[[ensemble.vary]]`` entries. An entry names a config
``key`` (``scene.timbers.*.KEY`` addresses every timber, each drawn apart) and either a random perturbation
(``perturb = "uniform"`` with ``low``/``high``, or ``"normal"`` with ``mean``/``sigma``; ``mode = "add"`` to the
config's value or ``"set"``) or ``values = [...]`` to sweep. Several sweeps make a grid; ``members`` members run
at each grid point. The members are numbered slot by slot: member ``j * P + p`` is slot ``j`` at grid point ``p``
(of ``P``), and it draws from ``numpy.random.default_rng([seed, j])`` alone. So the same seed gives the same
members whatever the number of workers; every grid point sees the same draws (common random numbers: a
fragility curve compares like with like); and a grown ensemble (more ``members``) keeps its first members and
their files. Without any random entry every member of a grid point would be the same run, so there is one.

Every member's config is the base config plus its overrides, loaded through :func:`mpsflood.config.loads` (the
same validation as ``--set``): a bad key or an out-of-range draw fails before anything runs, naming the entry.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from ..config import Config, ConfigError, loads


@dataclass(frozen=True)
class Vary:
    """One expanded entry: a single config key (a ``*`` already resolved)."""

    entry: int  # index of the [[ensemble.vary]] entry
    key: str
    perturb: str  # none | uniform | normal
    mode: str  # add | set
    low: float | None
    high: float | None
    mean: float
    sigma: float | None
    values: tuple | None
    base: object  # the config's value of the key


@dataclass
class Member:
    index: int
    point: int  # grid point
    slot: int = 0  # the member's number within its grid point (its draws)
    text: str = ""  # its config's text (file, overrides, draws), set when the plan validates it
    overrides: list[str] = field(default_factory=list)
    drawn: dict = field(default_factory=dict)  # key -> value set in this member

    @property
    def name(self) -> str:
        return f"member_{self.index:04d}"


@dataclass
class Plan:
    base: Config  # the config without the members' overrides
    text: str  # the config file's text
    overrides: list[str]  # the command line's --set overrides, applied to every member before its own
    varies: list[Vary]
    sweeps: list[str]  # swept keys, in entry order
    points: list[dict]  # grid point -> {swept key: value}
    members_per_point: int
    members: list[Member]
    seed: int


def _entry(i: int) -> str:
    return f"ensemble.vary[{i + 1}]"  # 1-based, as --set ensemble.vary.N.KEY


def _lookup(cfg: Config, key: str):
    """The value of a dotted key in a loaded config (``scene.timbers.2.x``: timber 2, 1-based)."""
    node = cfg.root
    for part in key.split("."):
        if isinstance(node, list):
            node = node[int(part) - 1]
        else:
            node = node[part]
    return node


def _expand(cfg: Config, i: int, key: str) -> list[str]:
    if key.count("*") == 0:
        return [key]
    parts = key.split(".")
    if key.count("*") > 1 or parts[:2] != ["scene", "timbers"] or len(parts) != 4 or parts[2] != "*":
        raise ConfigError(f"{_entry(i)}.key", f"got {key!r}; allowed: a config key, or scene.timbers.*.KEY for every "
                          "timber")
    n = len(cfg.scene.timbers)
    if n == 0:
        raise ConfigError(f"{_entry(i)}.key", f"got {key!r}, but the config has no [[scene.timbers]]")
    return [f"scene.timbers.{j}.{parts[3]}" for j in range(1, n + 1)]


def _format(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(float(v))
    return str(v)


def _check_entry(i: int, e) -> None:
    where = _entry(i)
    if not e.key:
        raise ConfigError(f"{where}.key", "missing; allowed: a config key such as scene.bridge.clearance")
    if (e.values is None) == (e.perturb == "none"):
        raise ConfigError(where, "give either perturb = 'uniform' | 'normal' or values = [...], not "
                          + ("both" if e.values is not None else "neither"))
    if e.perturb == "uniform" and (e.low is None or e.high is None or not e.low < e.high):
        raise ConfigError(f"{where}.low", f"got low = {e.low}, high = {e.high}; allowed: two numbers with low < high "
                          "for perturb = 'uniform'")
    if e.perturb == "normal" and e.sigma is None:
        raise ConfigError(f"{where}.sigma", "missing; allowed: a number > 0 for perturb = 'normal'")


def plan(text: str, overrides=(), source: str = "<string>", members: int | None = None) -> Plan:
    """Every member of the ensemble in the config ``text`` with the command line's ``overrides`` (``members``
    overrides ``ensemble.members``); each member's config is loaded once here, so a bad key or draw raises
    :class:`ConfigError` before anything runs."""
    cfg = loads(text, list(overrides), source=source)
    ens = cfg.ensemble
    n_per = int(members if members is not None else ens.members)
    if n_per < 1:
        raise ConfigError("--members", f"got {n_per}; allowed: an integer >= 1")
    varies: list[Vary] = []
    for i, e in enumerate(ens.vary):
        _check_entry(i, e)
        for key in _expand(cfg, i, e.key):
            try:
                base = _lookup(cfg, key)
            except (KeyError, AttributeError, IndexError, ValueError, TypeError):
                try:  # let the config say what is wrong with the key (unknown key, no such timber)
                    loads(text, list(overrides) + [f"{key}=0"], source=source)
                except ConfigError as e:
                    raise ConfigError(f"{_entry(i)}.key", f"got {key!r}: {e}") from None
                raise ConfigError(f"{_entry(i)}.key", f"got {key!r}; allowed: a key of the config") from None
            # a range [lo, hi] takes one number as [v, v] (a drift supply's fixed length at each grid point)
            is_range = isinstance(base, list) and len(base) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in base)
            if isinstance(base, (dict, list)) and not is_range or hasattr(base, "to_dict"):
                raise ConfigError(f"{_entry(i)}.key", f"got {key!r}, a table; allowed: a key that holds a value")
            if e.perturb != "none" and e.mode == "add" and not isinstance(base, (int, float)):
                raise ConfigError(f"{_entry(i)}.mode", f"'add' needs a number at {key} (it holds {base!r}); allowed: "
                                  "mode = 'set', or a numeric key")
            varies.append(Vary(i, key, e.perturb, e.mode, e.low, e.high, e.mean, e.sigma,
                               tuple(e.values) if e.values is not None else None, base))
    sweeps = [v for v in varies if v.values is not None]
    keys = [v.key for v in sweeps]
    if len(set(v.key for v in varies)) != len(varies):
        dup = next(k for k in (v.key for v in varies) if [w.key for w in varies].count(k) > 1)
        raise ConfigError("ensemble.vary", f"the key {dup} is varied by more than one entry; allowed: one entry "
                          "per key")
    points = [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(v.values for v in sweeps))]
    seed = int(ens.seed)
    out: list[Member] = []
    if not any(v.values is None for v in varies):
        n_per = 1  # nothing drawn: the members of a grid point would be the same run
    for j in range(n_per):
        for p, point in enumerate(points):
            m = Member(index=j * len(points) + p, point=p, slot=j)
            rng = np.random.default_rng([seed, j])
            for v in varies:
                if v.values is not None:
                    val = point[v.key]
                else:
                    d = rng.uniform(v.low, v.high) if v.perturb == "uniform" else rng.normal(v.mean, v.sigma)
                    val = float(v.base) + float(d) if v.mode == "add" else float(d)
                    if isinstance(v.base, int) and not isinstance(v.base, bool):
                        val = int(round(val))
                m.drawn[v.key] = val
                m.overrides.append(f"{v.key}={_format(val)}")
            out.append(m)
    result = Plan(cfg, text, list(overrides), varies, keys, points, n_per, out, seed)
    for m in out:  # the same validation as --set, before anything runs
        m.text = member_config(result, m).text
    return result


def member_config(pl: Plan, m: Member) -> Config:
    """The member's config: the file's text with the command line's overrides, then the member's, validated:
    exactly what ``mpsflood run CONFIG --set ... --set ...`` loads with the same overrides."""
    try:
        return loads(pl.text, pl.overrides + m.overrides, source=pl.base.source)
    except ConfigError as e:
        where = "ensemble.vary"  # a combination of draws (two timbers overlapping), unless one entry alone fails
        for entry in sorted({v.entry for v in pl.varies}):
            own = [o for v, o in zip(pl.varies, m.overrides, strict=True) if v.entry == entry]
            try:
                loads(pl.text, pl.overrides + own, source=pl.base.source)
            except ConfigError:
                where = _entry(entry)
                break
        raise ConfigError(where, f"{m.name} ({', '.join(m.overrides)}): {e}") from None
