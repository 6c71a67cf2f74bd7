"""The files shipped inside the package: the configs (``mpsflood/configs``, the repository's top-level ``configs/``
through a symlink, so that folder stays the one source) and the reference curves (``mpsflood/reference_data``).

Both are read through :mod:`importlib.resources`, so they are found in a wheel installed anywhere as in a checkout.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from importlib.resources.abc import Traversable


def configs() -> Traversable:
    """The folder of shipped configs."""
    return resources.files("mpsflood").joinpath("configs")


def config_names() -> list[str]:
    """The shipped configs' names (file names without ``.toml``), sorted."""
    return sorted(p.name[:-5] for p in configs().iterdir() if p.name.endswith(".toml") and p.is_file())


def config(name: str) -> Traversable | None:
    """The shipped config ``name`` (``sg07`` or ``sg07.toml``), or None where there is none of that name."""
    name = name[:-5] if name.endswith(".toml") else name
    if not name or "/" in name or "\\" in name or name.startswith("."):
        return None
    p = configs().joinpath(f"{name}.toml")
    return p if p.is_file() else None


def config_text(name: str) -> str:
    p = config(name)
    if p is None:
        raise FileNotFoundError(f"no shipped config {name!r}; shipped: {', '.join(config_names())}")
    return p.read_text(encoding="utf-8")


def config_title(text: str) -> str:
    """A config's one-line title: its ``title`` key (which follows each shipped config's head comment), else the
    first line of the head comment."""
    try:
        title = tomllib.loads(text).get("title")
    except tomllib.TOMLDecodeError:
        title = None
    if isinstance(title, str) and title.strip():
        return title.strip()
    for line in text.splitlines():
        if line.startswith("#"):
            return line.lstrip("#").strip()
        if line.strip():
            break
    return ""


def reference_data(name: str) -> Traversable:
    """A reference curve, ``mpsflood/reference_data/NAME`` (e.g. ``martin_moyce_1952_front.csv``)."""
    return resources.files("mpsflood").joinpath("reference_data", name)
