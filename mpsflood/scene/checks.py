"""Geometry checks of ``[[scene.solids]]`` before anything runs: each problem is one ConfigError naming the key.

Called by ``config.checks.cross_check`` once the values are valid one by one. A solid must be a simple polygon (3 or
more points spanning an area, no two edges crossing), inside the domain (the tank's inside, or the channel from
its inflow line to the weir and up to its wall height) and clear of the timbers (by l0 / 2); solids that touch or
overlap make one wall (no slot along the seam); where it does not touch another solid or the scene's own walls
(bed, tank walls, deck, weir) the gap must hold at least one particle row (l0); and wherever water can reach
both sides it must be at least (wall_layers + dummy_layers) l0 thick, so each face has its full wall and dummy
layers and no particle sees through it.
"""

from __future__ import annotations

import math
import re

import numpy as np

from ..errors import ConfigError
from ..shapes import corners
from . import geometry as geo
from .layout import base_rects

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,39}")
MAX_SAMPLES = 200_000  # perimeter of one solid in l0 (its thickness check samples it every l0 / 2)


def _timber_outline(tb):
    if tb.shape == "round":
        r = 0.5 * tb.diameter
        a = np.linspace(0, 2 * math.pi, 33)[:-1]
        return np.column_stack([tb.x + r * np.cos(a), tb.y + r * np.sin(a)])
    return np.array(corners(tb.x, tb.y, 0.5 * tb.length, 0.5 * tb.thickness, tb.angle))


def _domain(c):
    s = c.scene
    if s.type == "tank":
        return 0.0, s.tank.width, 0.0, s.tank.height, "the tank's inside: 0 <= x <= scene.tank.width, 0 <= y <= " \
            "scene.tank.height"
    ch = s.channel
    return 0.0, ch.length, 0.0, max(ch.wall_height, 10.0 * ch.depth), "the channel: 0 <= x <= " \
        "scene.channel.length, 0 <= y <= scene.channel.wall_height (or 10 x depth)"


def _check_name_and_polygon(key, sd, names, i, l0):
    """A solid's name (present, well formed, unique) and polygon (simple, spanning an area); returns its vertices."""
    if sd.name is None:
        raise ConfigError(f"{key}.name", "missing; allowed: a name of letters, digits and _ (every solid "
                          "needs one)")
    if not _NAME.fullmatch(sd.name) or sd.name == "bridge":
        raise ConfigError(f"{key}.name", f"got {sd.name!r}; allowed: a letter, then up to 39 letters, digits "
                          "or _, and not 'bridge' (it names the series <name>_force_x)")
    if sd.name in names:
        raise ConfigError(f"{key}.name", f"got {sd.name!r}; allowed: a name no other solid has "
                          f"(scene.solids[{names[sd.name]}] has it)")
    names[sd.name] = i
    if sd.mesh is not None:  # a 3-D solid from a drawing (mpsflood.scene.common3d.load_mesh)
        if sd.polygon is not None:
            raise ConfigError(f"{key}.polygon", "given with mesh; allowed: either polygon or mesh, not both")
        for k_ in ("plan", "y", "z"):
            if sd[k_]:
                raise ConfigError(f"{key}.{k_}", f"got {sd[k_]} with mesh; allowed: not set (a mesh is placed by "
                                  "scale, up, rotate and offset)")
        return None
    if sd.polygon is None:
        raise ConfigError(f"{key}.polygon", "missing; allowed: a list of 3 to 200 points [[x, y], ...] in m")
    v = geo.closed(sd.polygon)
    cross = geo.self_intersection(v)
    if cross is not None:
        a, b = cross
        raise ConfigError(f"{key}.polygon", f"edges {a} (points {a}-{(a + 1) % len(v)}) and {b} (points {b}-"
                          f"{(b + 1) % len(v)}) cross; allowed: a simple polygon (no edge crossing another)")
    area = abs(geo.signed_area(v))
    if len(v) < 3 or area < 0.25 * l0 * l0:
        raise ConfigError(f"{key}.polygon", f"got {len(v)} distinct points spanning {area:.3g} m^2; allowed: at "
                          "least three points that span an area (not all on one line)")
    return v


def check_solids(c) -> None:
    s = c.scene
    if s.dimension == 3:
        return check_solids3d(c)
    p_ = c.particles
    l0 = p_.l0
    nl = p_.wall_layers + p_.dummy_layers
    x0, x1, y0, y1, where = _domain(c)
    names = {}
    polys = []
    for i, sd in enumerate(s.solids, 1):
        key = f"scene.solids[{i}]"
        for k_, bad in (("z", sd.z is not None), ("y", sd.y is not None), ("plan", bool(sd.plan)),
                        ("mesh", sd.mesh is not None)):
            if bad:
                raise ConfigError(f"{key}.{k_}", f"got {sd[k_]}; allowed: not set with scene.dimension = 2 (a 2-D "
                                  "solid is its elevation over the whole width; z, y, plan and mesh shape a 3-D solid)")
        v = _check_name_and_polygon(key, sd, names, i, l0)
        area = abs(geo.signed_area(v))
        if area / (l0 * l0) > 5_000_000:
            raise ConfigError("particles.l0", f"got {l0:g}; {key} would need {area / l0 ** 2:.3g} particles; "
                              "allowed: at most 5,000,000")
        lo, hi = v.min(axis=0), v.max(axis=0)
        if lo[0] < x0 - 1e-9 or hi[0] > x1 + 1e-9 or lo[1] < y0 - 1e-9 or hi[1] > y1 + 1e-9:
            raise ConfigError(f"{key}.polygon", f"spans x {lo[0]:g} to {hi[0]:g}, y {lo[1]:g} to {hi[1]:g} m; "
                              f"allowed: every point inside {where} (x {x0:g} to {x1:g}, y {y0:g} to {y1:g} m)")
        for k, tb in enumerate(s.timbers):
            if geo.polygon_distance(v, _timber_outline(tb)) < 0.5 * l0 - 1e-9:
                raise ConfigError(f"{key}.polygon", f"overlaps scene.timbers[{k + 1}] (x = {tb.x:g}, y = {tb.y:g}); "
                                  "allowed: a solid clear of every timber by l0 / 2")
        for k, w in enumerate(polys):
            d = geo.polygon_distance(v, w)
            if 0.0 < d < l0 - 1e-9:  # touching or overlapping solids make one wall (geometry.in_union)
                raise ConfigError(f"{key}.polygon", f"leaves a gap of {d:.3g} m to scene.solids[{k + 1}]; allowed: a "
                                  f"gap of at least l0 = {l0:g} m (one particle row) or one polygon")
        for r in base_rects(c):
            d = geo.polygon_distance(v, geo.rectangle(*r))
            if 0.0 < d < l0 - 1e-9:
                raise ConfigError(f"{key}.polygon", f"leaves a gap of {d:.3g} m to the scene's wall or deck at x "
                                  f"{r[0]:g} to {r[1]:g}, y {r[2]:g} to {r[3]:g} m; allowed: touching it, or a gap "
                                  f"of at least l0 = {l0:g} m (one particle row)")
        polys.append(v)
    base = [geo.rectangle(*r) for r in base_rects(c)]
    for i, v in enumerate(polys, 1):
        key = f"scene.solids[{i}]"
        lo, hi = v.min(axis=0) - (nl + 3) * l0, v.max(axis=0) + (nl + 3) * l0
        perimeter = float(np.sum(np.hypot(*(np.roll(v, -1, axis=0) - v).T)))
        if perimeter / l0 > MAX_SAMPLES:
            raise ConfigError("particles.l0", f"got {l0:g}; {key} is {perimeter / l0:.3g} l0 around; allowed: "
                              f"at most {MAX_SAMPLES:,} l0 (a coarser l0 or a smaller solid)")
        near = [w for w in base + polys if (w.max(axis=0) >= lo).all() and (w.min(axis=0) <= hi).all()]
        k = next(j for j, w in enumerate(near) if w is v)
        spot = geo.thin_spot(k, near, l0, p_.wall_layers, p_.dummy_layers)
        if spot is not None:
            x, y, t = spot
            raise ConfigError(f"{key}.polygon", f"is {t:.3g} m thick near ({x:.3g}, {y:.3g}) m with water on both "
                              f"sides; allowed: at least (particles.wall_layers + particles.dummy_layers) l0 = "
                              f"{nl * l0:.3g} m thick, so each face has its wall and dummy layers")


def check_solid_keys3d(c) -> None:
    """Each 3-D solid's own keys (name, polygon or mesh), before anything builds their prisms
    (:func:`mpsflood.scene.common3d.prisms`)."""
    names = {}
    for i, sd in enumerate(c.scene.solids, 1):
        key = f"scene.solids[{i}]"
        _check_name_and_polygon(key, sd, names, i, c.particles.l0)
        if sd.name == "deck" or re.fullmatch(r"pier_\d+", sd.name):
            raise ConfigError(f"{key}.name", f"got {sd.name!r}; allowed: a name other than the bridge's parts' (deck, "
                              "pier_1, pier_2, ...)")


def check_solids3d(c) -> None:
    """The [[scene.solids]] of a 3-D scene, each a polygon in x-y extruded across over z0 < z < z1, or with ``plan``
    a polygon in x-z extruded upwards over y0 < y < y1: name and polygon as in 2-D; the polygon inside the channel
    (0 <= x <= its length, 0 <= y <= its wall height, 0 <= z <= its width) or the tank; an elevation's z range at
    least (wall_layers + dummy_layers) l0 across unless it meets a side wall, so that each face has its full wall and
    dummy layers; clear of the timbers by l0 / 2 (their bounding boxes)."""
    from .common3d import prisms
    from .timbers import half_sizes, orientation

    s = c.scene
    l0 = c.particles.l0
    nl = c.particles.wall_layers + c.particles.dummy_layers
    if s.type == "channel":
        from .common3d import width

        x0, x1, y0, y1, across = 0.0, s.channel.length, 0.0, s.channel.wall_height, width(c)
        where = "the channel: 0 <= x <= scene.channel.length, 0 <= y <= scene.channel.wall_height"
    else:
        x0, x1, y0, y1, across = 0.0, s.tank.width, 0.0, s.tank.height, s.tank3d.span
        where = "the tank's inside: 0 <= x <= scene.tank.width, 0 <= y <= scene.tank.height"
    prs = prisms(c)  # their own keys were checked by check_3d (check_solid_keys3d), which cross_check runs first
    for i, (sd, pr) in enumerate(zip(s.solids, prs, strict=True), 1):
        key = f"scene.solids[{i}]"
        (bx0, bx1), (by0, by1), (bz0, bz1) = pr.box
        plan = pr.plan
        if pr.triangles is not None:
            lo_, hi_ = (x0, -math.inf, 0.0), (x1, y1, across)
            for a, ax in enumerate("xyz"):
                b0, b1 = pr.box[a]
                if b0 < lo_[a] - 1e-9 or b1 > hi_[a] + 1e-9:
                    raise ConfigError(f"{key}.offset", f"places the mesh over {ax} {b0:g} to {b1:g} m; allowed: "
                                      f"inside {where}, 0 <= z <= {across:g} m (check scale, up, rotate and offset)")
        elif (sd.z is not None and plan) or (sd.y is not None and not plan):
            k_, other = ("z", "y") if plan else ("y", "z")
            raise ConfigError(f"{key}.{k_}", f"given with plan = {str(plan).lower()}; allowed: {other} (the "
                              f"extent of {'a plan' if plan else 'an elevation'} solid is along {other})")
        elif plan:
            if bx0 < x0 - 1e-9 or bx1 > x1 + 1e-9 or bz0 < -1e-9 or bz1 > across + 1e-9:
                raise ConfigError(f"{key}.polygon", f"spans x {bx0:g} to {bx1:g}, z {bz0:g} to {bz1:g} m; allowed: "
                                  f"every point [x, z] of a plan inside x {x0:g} to {x1:g}, z 0 to {across:g} m")
            if by1 <= by0 or by1 > y1 + 1e-9:
                raise ConfigError(f"{key}.y", f"got [{by0:g}, {by1:g}]; allowed: y0 < y1 <= {y1:g} m")
        else:
            if bx0 < x0 - 1e-9 or bx1 > x1 + 1e-9 or by0 < y0 - 1e-9 or by1 > y1 + 1e-9:
                raise ConfigError(f"{key}.polygon", f"spans x {bx0:g} to {bx1:g}, y {by0:g} to {by1:g} m; allowed: "
                                  f"every point inside {where} (x {x0:g} to {x1:g}, y {y0:g} to {y1:g} m)")
            if bz0 < -1e-9 or bz1 > across + 1e-9 or bz1 <= bz0:
                raise ConfigError(f"{key}.z", f"got [{bz0:g}, {bz1:g}]; allowed: 0 <= z0 < z1 <= {across:g} m "
                                  "(across the channel's width or the tank's span)")
            meets = bz0 <= 1e-9 or bz1 >= across - 1e-9
            if not meets and bz1 - bz0 < nl * l0 - 1e-9:
                raise ConfigError(f"{key}.z", f"got [{bz0:g}, {bz1:g}], {bz1 - bz0:g} m across; allowed: at least "
                                  f"(wall_layers + dummy_layers) l0 = {nl * l0:g} m, or reaching a side wall (each "
                                  "face needs its wall and dummy layers)")
        if (bx1 - bx0) * (by1 - by0) * (bz1 - bz0) / l0 ** 3 > 5_000_000:
            raise ConfigError("particles.l0", f"got {l0:g}; {key} would need more than 5,000,000 particles")
        for k, tb in enumerate(s.timbers, 1):
            if tb.x is None or tb.y is None or tb.z is None:
                continue
            h = np.abs(orientation(tb)) @ half_sizes(tb, l0) + 0.5 * l0
            if (tb.x + h[0] > bx0 and tb.x - h[0] < bx1 and tb.y + h[1] > by0 and tb.y - h[1] < by1
                    and tb.z + h[2] > bz0 and tb.z - h[2] < bz1):
                raise ConfigError(f"{key}.polygon", f"overlaps scene.timbers[{k}] (x = {tb.x:g}, y = {tb.y:g}, z = "
                                  f"{tb.z:g}); allowed: a solid clear of every timber by l0 / 2")
    _check_prism_gaps(prs, l0)
    _check_thin_prisms(c, prs, across)


def _check_prism_gaps(prs, l0) -> None:
    """Two polygon solids of a 3-D scene drawn in the same plane over overlapping extrusion ranges either touch or
    overlap (one wall) or leave a gap of at least l0 in that plane (one particle row), as in 2-D; solids in other
    planes, or whose ranges do not overlap, are not compared (a mesh is not examined)."""
    for i, pr in enumerate(prs, 1):
        if pr.poly is None:
            continue
        for k, q in enumerate(prs[:i - 1], 1):
            if q.poly is None or q.plan != pr.plan or not (q.rng[0] < pr.rng[1] and q.rng[1] > pr.rng[0]):
                continue
            d = geo.polygon_distance(pr.poly, q.poly)
            if 0.0 < d < l0 - 1e-9:
                raise ConfigError(f"scene.solids[{i}].polygon", f"leaves a gap of {d:.3g} m to scene.solids[{k}] "
                                  f"in the {'plan' if pr.plan else 'elevation'}; allowed: a gap of at least l0 = "
                                  f"{l0:g} m (one particle row), or touching it")


def _check_thin_prisms(c, prs, across) -> None:
    """Each polygon solid of a 3-D scene at least 2 l0 thick in its own plane wherever water can reach both sides
    (:func:`mpsflood.scene.geometry.thin_spot`), as a round pier must be two particles across: thinner, its two
    faces' wall particles merge into one row with no inside. An elevation is taken within the union of the scene's
    bed, walls and deck (x-y) and the other elevations over an overlapping z range; a plan within the side walls
    (x-z) and the other plans over an overlapping y range. A mesh is not examined.

    2-D asks for (wall_layers + dummy_layers) l0 (tests/test_geometry.py); 3-D asks for what its piers are allowed
    (scene.bridge.piers: a box at least l0, a cylinder 2 l0), whose forces are validated at 3 l0 across
    (tests/test_pier_contact.py, docs/three_d.md)."""
    l0 = c.particles.l0
    far = 1e3 * (1.0 + across)
    e = 0.01 * l0  # the side walls reach e into the channel: a solid against a wall is one with it
    side = [geo.rectangle(-far, far, -4 * l0, e), geo.rectangle(-far, far, across - e, across + 4 * l0)]
    bed = [geo.rectangle(*r) for r in base_rects(c)]
    for i, pr in enumerate(prs, 1):
        if pr.poly is None:
            continue
        same = [q for q in prs if q is not pr and q.poly is not None and q.plan == pr.plan
                and q.rng[0] < pr.rng[1] and q.rng[1] > pr.rng[0]]
        near = [pr.poly] + [q.poly for q in same] + (side if pr.plan else bed)
        spot = geo.thin_spot(0, near, l0, 1, 1)
        if spot is not None:
            a, b, t = spot
            plane = "(x, z)" if pr.plan else "(x, y)"
            raise ConfigError(f"scene.solids[{i}].polygon", f"is {t:.3g} m thick near {plane} = ({a:.3g}, {b:.3g}) m "
                              f"with water on both sides; allowed: at least 2 l0 = {2 * l0:.3g} m thick in 3-D (two "
                              "particles across, as a round pier), or touching a wall or another solid")
