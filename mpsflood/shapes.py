"""Rectangles as corner lists, shared by the config's timber checks and the scene's checks (pure Python)."""

from __future__ import annotations

import math


def corners(cx, cy, hx, hy, angle):
    """The four corners of a rectangle of half-sizes (hx, hy) centred at (cx, cy), turned by ``angle`` (rad,
    counter-clockwise), in the order (-,-), (+,-), (+,+), (-,+) of the body frame."""
    c, sn = math.cos(angle), math.sin(angle)
    return [(cx + a * c - b * sn, cy + a * sn + b * c) for a, b in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]
