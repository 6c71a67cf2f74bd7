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


# --- a contraction across the stream (a bridge's piers): does it choke the approach flow? -----------------------
# Henderson (1966), Open Channel Flow, sections 2.8 and 3.3 (specific energy through a width contraction,
# choking; the moving hydraulic jump; mps_methods.md section 5 has the uniform flow only). A frictionless, level
# contraction: the specific energy E = h + U^2 / 2g is kept through it, the discharge per unit width grows by the
# ratio of the widths.


def specific_energy(depth: float, u: float, g: float) -> float:
    """E = h + U^2 / 2g (m)."""
    return depth + u * u / (2.0 * g)


def critical_energy(q: float, g: float) -> float:
    """The least specific energy (m) that passes q (m^2/s) per unit width: 3/2 of the critical depth (q^2 / g)^(1/3)."""
    return 1.5 * (q * q / g) ** (1.0 / 3.0)


def limiting_contraction(fr: float) -> float:
    """The ratio of widths b_gap / b (<= 1) below which a stream of Froude number ``fr`` chokes:
    sqrt(27 Fr^2 / (2 + Fr^2)^3), from E = h (1 + Fr^2 / 2) equal to the critical energy of q b / b_gap. 1 at
    Fr = 1 (a stream at critical depth chokes at any contraction), 1 / sqrt(2) at Fr = 2."""
    return math.sqrt(27.0 * fr * fr / (2.0 + fr * fr) ** 3)


def subcritical_depth(energy: float, q: float, g: float) -> float:
    """The subcritical (deeper) root h > h_c of h + q^2 / (2 g h^2) = ``energy`` (m), by bisection; NaN when the
    energy is below the critical energy of q (no depth carries q)."""
    hc = (q * q / g) ** (1.0 / 3.0)
    if energy < 1.5 * hc * (1.0 - 1e-12):
        return math.nan
    lo, hi = hc, max(energy, hc)  # E(h) rises from 1.5 h_c at h_c to above E by h = E
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid + q * q / (2.0 * g * mid * mid) < energy:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def sequent_depth(depth: float, u: float, g: float) -> float:
    """Belanger's sequent depth (m) of a standing hydraulic jump on a stream of depth h and velocity U:
    h / 2 (sqrt(1 + 8 Fr^2) - 1)."""
    fr = froude(u, depth, g)
    return 0.5 * depth * (math.sqrt(1.0 + 8.0 * fr * fr) - 1.0)


def surge_speed(depth: float, u: float, behind: float, g: float) -> float:
    """The speed (m/s, positive upstream) of a jump with ``behind`` (m) of water behind it running up a stream of
    depth h and velocity U: in the jump's frame the stream arrives at U + c, and mass and momentum across it give
    (U + c)^2 = g h2 (h + h2) / (2 h). 0 when ``behind`` is the sequent depth (a standing jump)."""
    return math.sqrt(g * behind * (depth + behind) / (2.0 * depth)) - u


def contraction(depth: float, u: float, ratio: float, g: float) -> dict:
    """Does a contraction to ``ratio`` of the width (the clear width between the piers over the channel's) choke a
    stream of depth h and velocity U (Henderson 1966, 2.8)? A level, frictionless
    estimate: ``energy`` E = h + U^2 / 2g of the approach, ``critical`` the least energy that passes q / ratio
    through the gap, ``limit`` the ratio at which it just chokes (:func:`limiting_contraction`). Where
    ``chokes``, the water backs up until it has the critical energy: ``pool`` the subcritical depth upstream with
    that energy at the stream's q (its velocity head included, no loss), and a jump runs up the approach at
    ``surge`` m/s (:func:`surge_speed`; negative: it stands or is swept down)."""
    q = depth * u
    e = specific_energy(depth, u, g)
    ec = critical_energy(q / ratio, g) if ratio > 0 else math.inf
    fr = froude(u, depth, g)
    out = {"energy": e, "critical": ec, "froude": fr, "limit": limiting_contraction(fr) if fr > 0 else 0.0,
           "chokes": ec > e, "pool": math.nan, "surge": math.nan}
    if out["chokes"] and math.isfinite(ec):
        h = subcritical_depth(ec, q, g)
        out["pool"] = h
        out["surge"] = surge_speed(depth, u, h, g) if fr > 1.0 else math.nan
    return out
