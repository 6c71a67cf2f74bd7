"""A drift supply (``[scene.timber_supply]``): timbers released near the inflow during the run.

The release times come from ``rate`` (start, start + 1 / rate, ... up to ``until`` and ``count``) or from the
list ``times``. Timber k of the supply draws its shape, size, specific gravity and angle uniformly from the
configured ranges with its own generator, seeded by (seed, k): a timber's draws do not depend on how many
timbers there are. Every supplied timber's particles are allocated when the scene is built, after all other
particles, as ``DORMANT`` particles at the release point: frozen and out of every kernel until the release
(:class:`mpsflood.physics.supply.Supply`). Supplied timbers are numbered after the ``[[scene.timbers]]`` ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConfigError, show
from ..kinds import DORMANT
from ..shapes import corners, segment_draft
from . import geometry as geo
from .layout import base_rects
from .timbers import Body, round_offsets, timber_particles

MAX_TIMBERS = 1000
MAX_PARTICLES = 2_000_000
KEY = "scene.timber_supply"


@dataclass(frozen=True)
class Drawn:
    """One supplied timber: release time (s), shape and size (m), specific gravity, angle (rad), release centroid
    (m) and velocity (m/s). Duck-types a ``[[scene.timbers]]`` entry for the scene builder."""

    time: float
    shape: str
    length: float
    thickness: float
    diameter: float | None
    specific_gravity: float
    angle: float
    x: float
    y: float
    u: float
    v: float


@dataclass(frozen=True)
class Drawn3D:
    """One supplied timber of a 3-D scene: as :class:`Drawn` with the width across, the yaw about the vertical and
    the release z; a round log lies along its length (body x, ``axis = 'x'``), so the yaw turns it. Duck-types a
    3-D ``[[scene.timbers]]`` entry (mpsflood.scene.timbers)."""

    time: float
    shape: str
    length: float
    thickness: float
    width: float | None
    diameter: float | None
    specific_gravity: float
    angle: float  # pitch about z (the 2-D angle)
    yaw: float
    x: float
    y: float
    z: float
    u: float
    v: float
    roll: float = 0.0
    axis: str = "x"


def given(sup) -> bool:
    """Whether the config has a supply (a rate or a list of times)."""
    return sup.rate is not None or sup.times is not None


def release_times(sup) -> list[float]:
    """The release times (s), at most MAX_TIMBERS + 1 of them (one more tells that there are too many)."""
    cap = MAX_TIMBERS + 1 if sup.count is None else min(sup.count, MAX_TIMBERS + 1)
    if sup.times is not None:
        ts = [t for t in sup.times if sup.until is None or t <= sup.until + 1e-9]
        return ts[:cap]
    ts = []
    while len(ts) < cap:
        t = sup.start + len(ts) / sup.rate
        if sup.until is not None and t > sup.until + 1e-9:
            break
        ts.append(t)
    return ts


def half_extents(shape, length, thickness, diameter, angle, l0) -> tuple[float, float]:
    """Half extents (m) of the timber's bounding box, at the particle extent (whole particles of l0)."""
    if shape == "round":
        return 0.5 * diameter, 0.5 * diameter
    le = max(round(length / l0), 1) * l0
    te = max(round(thickness / l0), 1) * l0
    ca, sa = abs(math.cos(angle)), abs(math.sin(angle))
    return 0.5 * (ca * le + sa * te), 0.5 * (sa * le + ca * te)


def _surface(cfg) -> float:
    s = cfg.scene
    return s.channel.depth if s.type == "channel" else s.tank.fluid_height


def _draw_each(sup):
    """Per release time: (time, (shape, length, thickness, diameter, specific gravity, angle), the timber's
    generator after those draws): timber k draws from the generator of (seed, k) alone, in this order."""
    for k, t in enumerate(release_times(sup)[:MAX_TIMBERS]):
        rng = np.random.default_rng([sup.seed, k])
        shape = sup.shapes[int(rng.integers(len(sup.shapes)))]
        length, thickness, diameter, sg, angle = (float(rng.uniform(*r)) for r in (
            sup.length, sup.thickness, sup.diameter, sup.specific_gravity, sup.angle))
        yield t, (shape, length, thickness, diameter, sg, angle), rng


def draws(cfg) -> list:
    """The supplied timbers of the config, in release order (:class:`Drawn`; in 3-D :class:`Drawn3D`)."""
    if cfg.scene.dimension == 3:
        return draws3d(cfg)
    sup = cfg.scene.timber_supply
    l0 = cfg.particles.l0
    raw = [(t, *drawn[:6]) for t, drawn, _ in _draw_each(sup)]
    hxs = [half_extents(sh, L, T, D, a, l0)[0] for _, sh, L, T, D, _, a in raw]
    if sup.x is not None:
        x = sup.x
    elif cfg.scene.type == "channel":
        x = 1.0 + max(hxs, default=0.0)
    else:
        x = 0.5 * cfg.scene.tank.fluid_width
    u = sup.u if sup.u is not None else (cfg.scene.channel.velocity if cfg.scene.type == "channel" else 0.0)
    out = []
    for t, shape, length, thickness, diameter, sg, angle in raw:
        if sup.y is not None:
            y = sup.y
        else:  # floating at its Archimedes draft in the undisturbed surface (exact for a level rectangle)
            hy = half_extents(shape, length, thickness, diameter, angle, l0)[1]
            draft = segment_draft(diameter, sg) if shape == "round" else sg * 2 * hy
            y = _surface(cfg) - draft + hy
        rnd = shape == "round"
        out.append(Drawn(t, shape, math.nan if rnd else length, math.nan if rnd else thickness,
                         diameter if rnd else None, sg, angle, x, y, u, sup.v))
    return out


def _room3d(cfg) -> tuple[float, float, float]:
    """(x of the release by default, z0, z1 of the space across) of a 3-D channel or tank."""
    sc = cfg.scene
    if sc.type == "channel":
        from .common3d import width

        return math.nan, 0.0, width(cfg)
    return sc.tank3d.fluid_x + 0.5 * sc.tank.fluid_width, 0.0, sc.tank3d.span


def draws3d(cfg) -> list[Drawn3D]:
    """The supplied timbers of a 3-D config, in release order. Timber k draws, with the generator of (seed, k), its
    shape, length, thickness, diameter, specific gravity and pitch as in 2-D (the same numbers), then its width, yaw
    and its place across: z uniform over ``z`` when given, else over where the turned timber fits across the
    channel (or tank) clear of the side walls by l0 / 2. x: ``x``, else 1 m plus half the longest drawn timber's
    extent along x downstream of the inflow line (a tank: the middle of its water). y: ``y``, else floating at its
    Archimedes draft in the undisturbed surface (:func:`mpsflood.scene.common3d.afloat_y3d`; NaN where that has no
    answer, a round log pitched: the check asks for y)."""
    from .common3d import afloat_y3d
    from .timbers import half_sizes, orientation

    sup = cfg.scene.timber_supply
    l0 = cfg.particles.l0
    x_def, z0, z1 = _room3d(cfg)
    raw = []
    for t, (shape, length, thickness, diameter, sg, angle), rng in _draw_each(sup):
        width = float(rng.uniform(*sup.width)) if sup.width is not None else thickness
        yaw = float(rng.uniform(*sup.yaw))
        zf = float(rng.uniform())
        rnd = shape == "round"
        d = Drawn3D(t, shape, length, math.nan if rnd else thickness, None if rnd else width,
                    diameter if rnd else None, sg, angle, yaw, math.nan, math.nan, math.nan, 0.0, sup.v)
        h = np.abs(orientation(d)) @ half_sizes(d, l0)  # the turned timber's half extents
        raw.append((d, h, zf))
    if sup.x is not None:
        x = sup.x
    elif cfg.scene.type == "channel":
        x = 1.0 + max((h[0] for _, h, _ in raw), default=0.0)
    else:
        x = x_def
    u = sup.u if sup.u is not None else (cfg.scene.channel.velocity if cfg.scene.type == "channel" else 0.0)
    surface = cfg.scene.channel.depth if cfg.scene.type == "channel" else cfg.scene.tank.fluid_height
    out = []
    for d, h, zf in raw:
        lo, hi = sup.z if sup.z is not None else (z0 + h[2] + 0.5 * l0, z1 - h[2] - 0.5 * l0)
        d = replace(d, x=x, z=lo + zf * (hi - lo), u=u)
        y = sup.y if sup.y is not None else afloat_y3d(cfg, d, surface)
        out.append(replace(d, y=math.nan if y is None else y))
    return out


def outline(d) -> np.ndarray:
    """The nominal outline polygon of a timber (a drawn one or a ``[[scene.timbers]]`` entry)."""
    if d.shape == "round":
        r = 0.5 * d.diameter
        a = np.linspace(0, 2 * math.pi, 33)[:-1]
        return np.column_stack([d.x + r * np.cos(a), d.y + r * np.sin(a)])
    return np.array(corners(d.x, d.y, 0.5 * d.length, 0.5 * d.thickness, d.angle))


def footprint(pts, d, centre, angle, grow: float = 0.0) -> np.ndarray:
    """Points (m, 2) inside the timber ``d`` (its nominal shape, grown by ``grow``, m) at ``centre``, ``angle``."""
    c, s = math.cos(angle), math.sin(angle)
    dx = pts[:, 0] - centre[0]
    dy = pts[:, 1] - centre[1]
    xi = dx * c + dy * s
    eta = -dx * s + dy * c
    if d.shape == "round":
        return np.hypot(xi, eta) < 0.5 * d.diameter + grow
    return (np.abs(xi) < 0.5 * d.length + grow) & (np.abs(eta) < 0.5 * d.thickness + grow)


def timber_shapes(cfg) -> list:
    """Every timber of the run in output order: the ``[[scene.timbers]]``, then the supplied ones (Drawn)."""
    out = list(cfg.scene.timbers)
    if given(cfg.scene.timber_supply):
        out += draws(cfg)
    return out


def append_supply(cfg, parts_pos, parts_kind, parts_vel, parts_body, bodies, n_before) -> list:
    """Allocate the supplied timbers' particles (DORMANT, at the release point, at rest) and their bodies (held).

    Returns the release schedule [(time, body number)]."""
    l0 = cfg.particles.l0
    schedule = []
    if cfg.scene.dimension == 3:
        return _append_supply3d(cfg, parts_pos, parts_kind, parts_vel, parts_body, bodies, n_before)
    for d in draws(cfg):
        tp, q0, centre, tv = timber_particles(d, l0, d.u)
        k = len(bodies)
        idx = np.arange(n_before, n_before + len(tp))
        n_before += len(tp)
        parts_pos.append(tp)
        parts_kind.append(np.full(len(tp), DORMANT, np.int8))
        parts_vel.append(np.zeros((len(tp), 2)))
        parts_body.append(np.full(len(tp), k, np.int32))
        bodies.append(Body(index=idx, q0=q0, centre=centre.copy(), angle=float(d.angle), sg=float(d.specific_gravity),
                           vel=tv.copy(), held=True))
        schedule.append((d.time, k))
    return schedule


def _append_supply3d(cfg, parts_pos, parts_kind, parts_vel, parts_body, bodies, n_before) -> list:
    from .timbers import matrix_quat, timber_particles3d

    l0 = cfg.particles.l0
    schedule = []
    for d in draws3d(cfg):
        centre = np.array([d.x, d.y, d.z], float)
        tp, q0, rot, ax = timber_particles3d(d, l0, centre)
        k = len(bodies)
        parts_pos.append(tp)
        parts_kind.append(np.full(len(tp), DORMANT, np.int8))
        parts_vel.append(np.zeros((len(tp), 3)))
        parts_body.append(np.full(len(tp), k, np.int32))
        bodies.append(Body(index=np.arange(n_before, n_before + len(tp)), q0=q0, centre=centre, quat=matrix_quat(rot),
                             sg=float(d.specific_gravity), vel=np.array([d.u, d.v, 0.0]), axis=ax, held=True))
        n_before += len(tp)
        schedule.append((d.time, k))
    return schedule


def with_supply(cfg, pos, kind, bodies):
    """A 3-D scene's particles with the drift supply's (``[scene.timber_supply]``, DORMANT at their release points,
    after every other particle; their bodies appended to ``bodies``, held): (positions, kinds, release schedule or
    None)."""
    got = supply_arrays(cfg, len(pos), bodies)
    if got is None:
        return pos, kind, None
    spos, skind, _, _, schedule = got
    return np.vstack([pos, spos]), np.concatenate([kind, skind]), schedule


def supply_arrays(cfg, n_before: int, bodies: list):
    """A 3-D scene's supplied timbers after its other particles: (positions, kinds, velocities, body numbers,
    schedule), the bodies appended to ``bodies``; None without a supply."""
    if not given(cfg.scene.timber_supply):
        return None
    pp, pk, pv, pb = [], [], [], []
    schedule = append_supply(cfg, pp, pk, pv, pb, bodies, n_before)
    d = cfg.scene.dimension
    if not pp:
        return np.zeros((0, d)), np.zeros(0, np.int8), np.zeros((0, d)), np.zeros(0, np.int32), schedule
    return np.vstack(pp), np.concatenate(pk), np.vstack(pv), np.concatenate(pb), schedule


# --- checks before anything runs --------------------------------------------------------------------------------
def check_supply(c) -> int:
    """Check ``[scene.timber_supply]`` (each problem one ConfigError naming the key); returns the number of supplied
    timbers."""
    sup = c.scene.timber_supply
    l0 = c.particles.l0
    if sup.rate is not None and sup.times is not None:
        raise ConfigError(f"{KEY}.times", f"got {show(sup.times)} with rate = {sup.rate:g}; allowed: either rate "
                          "(timbers per second) or times (a list of release times), not both")
    if sup.rate is not None and sup.until is None and sup.count is None:
        raise ConfigError(f"{KEY}.until", "missing; allowed: a time in s, or scene.timber_supply.count (a supply at "
                          "a rate needs an end)")
    ts = release_times(sup)
    if len(ts) > MAX_TIMBERS:
        key = f"{KEY}.rate" if sup.rate is not None else f"{KEY}.times"
        raise ConfigError(key, f"this supply would release more than {MAX_TIMBERS} timbers; allowed: at most "
                          f"{MAX_TIMBERS} (lower the rate, or set until or count)")
    if not ts:
        raise ConfigError(f"{KEY}.until", f"got {sup.until:g}; allowed: at or after the first release time "
                          f"({sup.start if sup.rate is not None else sup.times[0]:g} s): this supply releases nothing")
    if sup.specific_gravity[1] >= 1.0:
        raise ConfigError(f"{KEY}.specific_gravity", f"got {show(sup.specific_gravity)}; allowed: a range below 1 "
                          "(a supplied timber is released floating at the surface; one with sg >= 1 sinks)")
    shapes = set(sup.shapes)
    mins = ([("length", 2), ("thickness", 2)] if "rectangle" in shapes else []) + (
        [("diameter", 3)] if "round" in shapes else [])
    for key, n in mins:
        if sup[key][0] < n * l0 - 1e-12:
            raise ConfigError(f"{KEY}.{key}", f"got {show(sup[key])}; allowed: lo at least {n} l0 = {n * l0:g} m, "
                              f"so a timber is at least {'two' if n == 2 else 'three'} particles across")
    three = c.scene.dimension == 3
    if not three:
        for key, default in (("width", None), ("z", None), ("yaw", [-0.5 * math.pi, 0.5 * math.pi])):
            if sup[key] is not None and (default is None or not np.allclose(sup[key], default)):
                raise ConfigError(f"{KEY}.{key}", f"got {show(sup[key])} with scene.dimension = 2; allowed: not set "
                                  "(the drawn width, yaw and z across are a 3-D supply's)")
    elif sup.width is not None and "rectangle" in shapes and sup.width[0] < 2 * l0 - 1e-12:
        raise ConfigError(f"{KEY}.width", f"got {show(sup.width)}; allowed: lo at least 2 l0 = {2 * l0:g} m, so a "
                          "timber is at least two particles across")
    ds = draws(c)
    if three:
        _check_places3d(c, ds)
    else:
        _check_places(c, ds)
    npart = 0
    for d in ds:
        if three:
            from .timbers import body_offsets

            npart += len(body_offsets(d, l0)[0])
        elif d.shape == "round":
            npart += len(_round_count(d.diameter, l0))
        else:
            npart += max(round(d.length / l0), 1) * max(round(d.thickness / l0), 1)
    if npart > MAX_PARTICLES:
        raise ConfigError(f"{KEY}.count", f"the supplied timbers would need {npart} particles; allowed: at most "
                          f"{MAX_PARTICLES:,} (fewer or smaller timbers, or a larger l0)")
    return len(ds)


def _round_count(diameter, l0):
    return round_offsets(diameter, l0)


def _check_places(c, ds) -> None:
    """Each drawn timber at the release point must lie inside the domain and clear of every solid by l0 / 2."""
    s = c.scene
    sup = s.timber_supply
    l0 = c.particles.l0
    if s.type == "tank":
        x_lo, x_hi, y_hi, where = 0.0, s.tank.width, s.tank.height, "the tank"
    else:
        x_lo, x_hi, y_hi, where = 0.0, s.channel.length, math.inf, "the channel, downstream of the inflow line"
    solids = [("the scene's walls, bed, deck or weir", geo.rectangle(*r)) for r in base_rects(c)]
    solids += [(f"scene.solids[{i}]", geo.closed(sd.polygon)) for i, sd in enumerate(s.solids, 1)]
    for k, d in enumerate(ds):
        hx, hy = half_extents(d.shape, d.length, d.thickness, d.diameter, d.angle, l0)
        what = f"supplied timber {k + 1} ({_describe(d)})"
        if d.x - hx < x_lo - 1e-9 or d.x + hx > x_hi + 1e-9:
            got = f"got {d.x:g}" if sup.x is not None else f"the default {d.x:g} m"
            raise ConfigError(f"{KEY}.x", f"{got}; allowed: {what} inside {where}, {x_lo + hx:g} <= x <= "
                              f"{x_hi - hx:g} m")
        ykey = f"{KEY}.y"
        if d.y - hy < 0.5 * l0 - 1e-9 or d.y + hy > y_hi + 1e-9:
            got = f"got {d.y:g}" if sup.y is not None else f"the default {d.y:g} m"
            raise ConfigError(ykey, f"{got}; allowed: {what} above the bed and inside {where}, "
                              f"{hy + 0.5 * l0:g} <= y <= {y_hi - hy:g} m")
        ol = outline(d)
        for name, v in solids:
            into = geo.inside(v, ol).any() or geo.inside(ol, v).any()
            if into or geo.polygon_distance(ol, v) < 0.5 * l0 - 1e-9:
                key = f"{KEY}.x" if sup.x is not None or sup.y is None else ykey
                raise ConfigError(key, f"releases {what} at x = {d.x:g}, y = {d.y:g} m into {name}; allowed: a "
                                  "release point where every drawn timber is clear of every solid by l0 / 2")


def _check_places3d(c, ds) -> None:
    """Each drawn 3-D timber at its release point: afloat where y is not given, inside the channel (downstream of
    the inflow line) or the tank along each axis, and clear of the solids (the deck, the piers, the tank's boxes:
    their bounding boxes)."""
    from .timbers import half_sizes, orientation

    s = c.scene
    sup = s.timber_supply
    l0 = c.particles.l0
    _, z0, z1 = _room3d(c)
    if s.type == "channel":
        from .common3d import pier_boxes

        where = "the channel, downstream of the inflow line"
        lim = ((0.0, s.channel.length), (0.5 * l0, math.inf), (z0, z1))
        br = s.bridge
        solids = []
        if br.enabled:
            solids.append(("the bridge deck", ((br.x, br.x + br.length), (br.clearance, br.clearance + br.thickness),
                                               (z0, z1))))
            solids += [(f"scene.bridge.piers[{i}]", tuple(tuple(a) for a in b))
                       for i, b in enumerate(pier_boxes(c), 1)]
    else:
        where = "the tank"
        lim = ((0.0, s.tank.width), (0.5 * l0, s.tank.height), (z0, z1))
        solids = [(f"scene.boxes[{i}]", (tuple(b.x), tuple(b.y), tuple(b.z))) for i, b in enumerate(s.boxes, 1)]
    from .common3d import prisms

    solids += [(f"scene.solids[{i}]", pr.box) for i, pr in enumerate(prisms(c), 1)]  # their bounding boxes
    for k, d in enumerate(ds):
        what = f"supplied timber {k + 1} ({_describe(d)}, yaw {d.yaw:.3g} rad)"
        if not math.isfinite(d.y):
            raise ConfigError(f"{KEY}.y", f"missing for {what}: a round log pitched has no afloat height; allowed: a "
                              "number in m")
        h = np.abs(orientation(d)) @ half_sizes(d, l0)
        c0 = (d.x, d.y, d.z)
        for a, ax in enumerate("xyz"):
            lo, hi = lim[a]
            if c0[a] - h[a] < lo - 1e-9 or c0[a] + h[a] > hi + 1e-9:
                given_ = sup[ax] is not None
                got = f"got {show(sup[ax])}" if given_ else f"the default {c0[a]:g} m"
                room = f"{lo + h[a]:g} <= {ax} <= {hi - h[a]:g} m" if hi - lo >= 2 * h[a] else (
                    f"none: it spans {2 * h[a]:g} m along {ax}, more than the {hi - lo:g} m there")
                raise ConfigError(f"{KEY}.{ax}", f"{got}; allowed: {what} inside {where}, {room}")
        for name, b in solids:
            if all(c0[a] + h[a] + 0.5 * l0 > b[a][0] and c0[a] - h[a] - 0.5 * l0 < b[a][1] for a in range(3)):
                raise ConfigError(f"{KEY}.x", f"releases {what} at x = {d.x:g}, y = {d.y:g}, z = {d.z:g} m into "
                                  f"{name}; allowed: a release point where every drawn timber is clear of every "
                                  "solid by l0 / 2")


def _describe(d) -> str:
    size = (f"round, diameter {d.diameter:.3g} m" if d.shape == "round"
            else f"{d.length:.3g} x {d.thickness:.3g} m")
    return f"{size}, sg {d.specific_gravity:.3g}, at t = {d.time:g} s"
