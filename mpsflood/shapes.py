"""Rectangles as corner lists and the timber shape keys, shared by the config's timber checks (2-D and 3-D) and the
scene's checks (pure Python)."""

from __future__ import annotations

import math

from .errors import ConfigError


def corners(cx, cy, hx, hy, angle):
    """The four corners of a rectangle of half-sizes (hx, hy) centred at (cx, cy), turned by ``angle`` (rad,
    counter-clockwise), in the order (-,-), (+,-), (+,+), (-,+) of the body frame."""
    c, sn = math.cos(angle), math.sin(angle)
    return [(cx + a * c - b * sn, cy + a * sn + b * c) for a, b in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]


def check_timber_shape(p: str, tb, rect_sizes: str) -> bool:
    """The keys every timber, 2-D or 3-D, needs by its shape: x given; a diameter for a round one and none for a
    rectangular one (which has ``rect_sizes``, e.g. "length and thickness"). ``p`` is the timber's TOML key. Returns
    whether it is round."""
    if tb["x"] is None:
        raise ConfigError(f"{p}.x", "missing; allowed: a number in m (every timber needs x)")
    round_ = tb.shape == "round"
    if round_ and tb.diameter is None:
        raise ConfigError(f"{p}.diameter", "missing; allowed: a number in (0, 10] m (a round timber needs its "
                          "diameter)")
    if not round_ and tb.diameter is not None:
        raise ConfigError(f"{p}.diameter", f"got {tb.diameter:g}; allowed: only with shape = 'round' (a "
                          f"rectangular timber has {rect_sizes})")
    return round_


def segment_draft(diameter: float, sg: float) -> float:
    """Draft d of a floating disk: the circular segment of depth d holds sg of the disk's area (bisection)."""
    r = 0.5 * diameter
    target = sg * math.pi * r * r
    lo, hi = 0.0, 2 * r
    for _ in range(80):
        d = 0.5 * (lo + hi)
        seg = r * r * math.acos((r - d) / r) - (r - d) * math.sqrt(max(2 * r * d - d * d, 0.0))
        lo, hi = (d, hi) if seg < target else (lo, d)
    return 0.5 * (lo + hi)
