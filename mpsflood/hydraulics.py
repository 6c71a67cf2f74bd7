"""Manning's uniform open-channel flow (mps_methods.md section 5): the relations between depth, velocity, slope
and roughness that a channel's bed resistance (:class:`mpsflood.physics.boundaries.BedResistance`) sustains, for
``mpsflood check`` and for ``scene.friction.solve`` (the Manning n or the slope solved for the stream a user has).

The bed resistance takes the shear u*^2 = g n^2 U^2 / R^(1/3) per unit bed area, which a uniform flow balances
against the drive g sin(theta) R per unit area (theta the bed's angle, tan(theta) = ``physics.slope``): U =
R^(2/3) sqrt(sin theta) / n. R is the hydraulic radius: the depth h on a wide bed (2-D, or 3-D without side-wall
friction); W h / (W + 2 h) in a 3-D channel whose side walls take Manning's law too (``scene.friction.side_walls``,
an estimate: the developed lateral profile is :mod:`mpsflood.physics.lateral`'s).
"""

from __future__ import annotations

import math


def sin_slope(slope: float) -> float:
    """sin(theta) of a bed with tan(theta) = ``slope``."""
    return slope / math.sqrt(1.0 + slope * slope)


def slope_of_sin(s: float) -> float:
    """tan(theta) of sin(theta) = ``s``."""
    return s / math.sqrt(1.0 - s * s)


def hydraulic_radius(depth: float, width: float | None = None, side_walls: bool = False) -> float:
    """R (m): the depth on a wide bed; W h / (W + 2 h) with rough side walls."""
    if width is None or not side_walls:
        return depth
    return width * depth / (width + 2.0 * depth)


def velocity(n: float, radius: float, slope: float) -> float:
    """U (m/s) of Manning's uniform flow: R^(2/3) sqrt(sin theta) / n."""
    return radius ** (2.0 / 3.0) * math.sqrt(sin_slope(slope)) / n if n > 0 else math.inf


def manning_n(u: float, radius: float, slope: float) -> float:
    """The n (s/m^(1/3)) for which the stream at U on the slope is uniform."""
    return radius ** (2.0 / 3.0) * math.sqrt(sin_slope(slope)) / u


def slope_for(u: float, radius: float, n: float) -> float:
    """The slope tan(theta) on which the stream at U with roughness n is uniform (None when it would be steeper
    than vertical)."""
    s = (n * u / radius ** (2.0 / 3.0)) ** 2
    return slope_of_sin(s) if s < 1.0 else None


def froude(u: float, depth: float, g: float) -> float:
    """Fr = U / sqrt(g h); infinite without gravity (g h = 0)."""
    gh = g * depth
    return u / math.sqrt(gh) if gh > 0 else math.inf
