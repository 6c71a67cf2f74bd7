"""3-D tank scenes (``scene.dimension = 3``): a rectangular tank, open or closed on top, with box solids
(``[[scene.boxes]]``) and a water column filling the tank around them; and the checks of the options a 3-D run
supports (:func:`check_3d`).

Axes: x along the tank, y up (the floor at y = 0), z across. One cubic lattice of spacing l0 with points at
((i + 1/2) l0, (j + 1/2) l0, (k + 1/2) l0), so the inner faces lie on lattice planes and water starts at n0. A solid
lattice point (the floor, the four walls, a lid when the top is closed, the boxes) is a wall particle within
``wall_layers`` lattice steps (chessboard distance) of the tank's inside, a dummy within ``wall_layers +
dummy_layers`` steps, and left out deeper (as the 2-D scenes, :mod:`mpsflood.scene.geometry`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..kinds import DUMMY, FLUID, TIMBER, WALL
from .base import Scene
from .common3d import (
    check_timbers_in,
    face_normals,
    grid_points,
    in_box,
    lattice,
    layer_depth,
    place_timbers,
    prisms,
)
from .supply import with_supply


def boxes(cfg) -> list:
    """The ``[[scene.boxes]]`` as ((x0, x1), (y0, y1), (z0, z1)), m."""
    return [(tuple(b.x), tuple(b.y), tuple(b.z)) for b in cfg.scene.boxes]


def build_tank3d(cfg):
    """The 3-D tank: walls, floor (and lid), boxes and the water column. Returns a :class:`~mpsflood.scene.Scene`
    with (N, 3) arrays."""
    l0 = cfg.particles.l0
    wl, dl = cfg.particles.wall_layers, cfg.particles.dummy_layers
    nl = wl + dl
    t, t3 = cfg.scene.tank, cfg.scene.tank3d
    W, H, S = t.width, t.height, t3.span
    th = (nl + 1) * l0
    top = H if t3.open_top else H + th
    xs = lattice(-th, W + th, l0)
    ys = lattice(-th, top, l0)
    zs = lattice(-th, S + th, l0)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    P = np.stack([X, Y, Z], axis=-1)
    inner = (X > 0) & (X < W) & (Y > 0) & (Z > 0) & (Z < S)
    if not t3.open_top:
        inner &= Y < H
    solid = ~inner
    bx = boxes(cfg)
    prs = prisms(cfg)  # the [[scene.solids]] extruded across
    for b in bx:
        solid |= in_box(P, b)
    for pr in prs:
        solid |= pr.contains(P)
    # the open space above an open tank lies outside the grid: count it as open beyond the top plane
    pad = np.pad(solid, ((0, 0), (0, 1), (0, 0)), constant_values=not t3.open_top)
    if t3.open_top:  # above the walls is open only over the tank's inside (the walls' tops are not faces)
        pad[:, -1, :] = ~inner[:, -1, :]
    depth = layer_depth(pad, nl)[:, :-1, :]
    keep = solid & (depth > 0)
    wpos = P[keep]
    wkind = np.where(depth[keep] <= wl, WALL, DUMMY).astype(np.int8)
    # water: the column's lattice points outside every box
    fz1 = S if t3.fluid_span is None else t3.fluid_span
    fx0 = t3.fluid_x
    fxs = lattice(fx0, fx0 + t.fluid_width, l0)
    fys = lattice(0.0, t.fluid_height, l0)
    fzs = lattice(0.0, fz1, l0)
    fpos = grid_points(fxs, fys, fzs)
    fpos = fpos[(fpos[:, 0] > 0) & (fpos[:, 0] < W) & (fpos[:, 2] > 0) & (fpos[:, 2] < S)]
    for b in bx:
        fpos = fpos[~in_box(fpos, b)]
    for pr in prs:
        fpos = fpos[~pr.contains(fpos)]
    fpos, tpos, bodies = place_timbers(cfg, fpos, len(fpos) + len(wpos))
    pos = np.vstack([fpos, wpos, tpos])
    kind = np.concatenate([np.full(len(fpos), FLUID, np.int8), wkind, np.full(len(tpos), TIMBER, np.int8)])
    pos, kind, schedule = with_supply(cfg, pos, kind, bodies)
    n = len(pos)
    body = np.full(n, -1, np.int32)
    vel = np.zeros((n, 3))
    for k, b in enumerate(bodies):
        body[b.index] = k
        if not b.held:  # a supplied timber rests, DORMANT, until its release
            vel[b.index] = b.vel
    parts, offsets, wall_part = _solid_parts(cfg, pos, kind, bx, prs)
    margin = 0.5 * l0
    ytop = math.inf if t3.open_top else H
    return Scene(
        pos=pos, vel=vel, kind=kind, body=body, bodies=bodies,
        bounds=(-margin, W + margin, -margin, ytop), open_domain=False, stations=np.zeros(0), supply=schedule,
        info={"fluid_height": t.fluid_height, "fluid_width": t.fluid_width, "tank_width": W, "tank_height": H,
              "tank_span": S, "open_top": bool(t3.open_top), "boxes": bx, "dimension": 3,
              # the drawn solids with a force (their pressure and the timbers' contact, as a channel's bridge parts)
              "force_parts": parts, "part_offsets": offsets, "wall_part": wall_part, "box_part": [-1] * len(bx),
              "cylinder_part": [],
              "bounds3d": (-margin, W + margin, -margin, ytop, -margin, S + margin)},
    )


def _solid_parts(cfg, pos, kind, bx, prs):
    """The drawn solids with ``force`` or ``bridge_part`` as force parts (as a channel's bridge parts,
    :func:`mpsflood.scene.channel3d._force_parts`): ([(name, face index, normals)], [offsets], each wall and dummy
    particle's part or -1)."""
    l0 = cfg.particles.l0
    t, t3 = cfg.scene.tank, cfg.scene.tank3d
    W, H, S = t.width, t.height, t3.span

    def solid_at(q):
        inner = (q[:, 0] > 0) & (q[:, 0] < W) & (q[:, 1] > 0) & (q[:, 2] > 0) & (q[:, 2] < S)
        if not t3.open_top:
            inner &= q[:, 1] < H
        out = ~inner
        for b in bx:
            out |= in_box(q, b)
        for pr in prs:
            out |= pr.contains(q)
        return out

    parts, offsets = [], []
    wall_part = np.full(len(pos), -1, np.int32)
    fixed = (kind == WALL) | (kind == DUMMY)
    for pr in prs:
        if not (pr.force or pr.bridge_part):
            continue
        member = pr.contains(pos) & fixed & (wall_part < 0)  # the first solid that claims a particle owns it
        wall_part[member] = len(parts)
        idx, nrm = face_normals(pos, np.flatnonzero(member & (kind == WALL)), solid_at, l0)
        parts.append((pr.name, idx, nrm))
        offsets.append(0.5 * l0 * nrm)
    return parts, offsets, wall_part


def count_estimate(cfg) -> int:
    """About how many particles the 3-D tank has (water plus wall and dummy layers), for the size check."""
    l0 = cfg.particles.l0
    t, t3 = cfg.scene.tank, cfg.scene.tank3d
    nl = cfg.particles.wall_layers + cfg.particles.dummy_layers
    fs = t3.span if t3.fluid_span is None else t3.fluid_span
    water = (t.fluid_width / l0) * (t.fluid_height / l0) * (fs / l0)
    shell = 2 * (t.width * t3.span + t.width * t.height + t3.span * t.height) / l0 ** 2 * nl
    return int(water + shell)


# options that do not (yet) generalize to three dimensions: key -> (allowed value, why)
# what 3-D refuses: options whose kernels are two-dimensional so far (mpsflood.kernels.stabilize, .surface); the
# value 3-D takes instead and why
def check_3d(c) -> None:
    """The cross-checks of a 3-D scene (called by mpsflood.config); refuses, naming the key, what 3-D does not
    support yet, and the 3-D keys in a 2-D scene."""
    s = c.scene
    if s.dimension != 3:
        if s.channel.width is not None or s.bridge.piers:
            key = "scene.channel.width" if s.channel.width is not None else "scene.bridge.piers"
            raise ConfigError(key, "given with scene.dimension = 2; allowed: only in a 3-D channel "
                              "(scene.dimension = 3)")
        if s.boxes:
            raise ConfigError("scene.boxes", "given with scene.dimension = 2; allowed: only in a 3-D scene "
                              "(scene.dimension = 3); a 2-D scene draws solids with [[scene.solids]]")
        if c.physics.gravity is not None and len(c.physics.gravity) != 2:
            raise ConfigError("physics.gravity", f"got {len(c.physics.gravity)} components with scene.dimension "
                              "= 2; allowed: [g_x, g_y] in m/s^2")
        if c.output.probes:
            _check_probes(c)
        if s.friction.side_walls:
            raise ConfigError("scene.friction.side_walls", "true with scene.dimension = 2; allowed: false (a 2-D "
                              "channel has no side walls)")
        if s.inflow.lateral_profile != "uniform":
            raise ConfigError("scene.inflow.lateral_profile", f"got {s.inflow.lateral_profile!r} with "
                              "scene.dimension = 2; allowed: 'uniform' (a 2-D channel has no width)")
        return
    if s.type == "tank":  # a 3-D channel's keys
        if s.channel.width is not None:
            raise ConfigError("scene.channel.width", "given with scene.type = 'tank'; allowed: only in a 3-D "
                              "channel (a 3-D tank's extent across is scene.tank3d.span)")
        if s.inflow.lateral_profile != "uniform":
            raise ConfigError("scene.inflow.lateral_profile", f"got {s.inflow.lateral_profile!r} with scene.type "
                              "= 'tank'; allowed: 'uniform' (only a 3-D channel has a soluble wall to feed a "
                              "profile)")
        if s.friction.side_walls:
            raise ConfigError("scene.friction.side_walls", "true with scene.type = 'tank'; allowed: false (the "
                              "walls' law is a 3-D channel's)")
    if s.solids:  # their own keys before the channel's layout builds them
        from .checks import check_solid_keys3d

        check_solid_keys3d(c)
    if c.physics.gravity is not None and len(c.physics.gravity) != 3:
        raise ConfigError("physics.gravity", f"got {len(c.physics.gravity)} components with scene.dimension = 3; "
                          "allowed: [g_x, g_y, g_z] in m/s^2 (z across), or not set (physics.g along -y, tilted "
                          "by physics.slope in the x-y plane)")
    if s.type == "channel":
        if s.boxes:
            raise ConfigError("scene.boxes", "given with scene.type = 'channel'; allowed: none in a 3-D channel "
                              "yet (its solids are the bed, side walls, weir, deck and [[scene.bridge.piers]])")
        from .channel3d import check_channel3d
        from .channel3d import count_estimate as channel_count

        check_channel3d(c)
        _check_count(c, channel_count(c))
        _check_probes(c)
        return
    l0 = c.particles.l0
    t, t3 = s.tank, s.tank3d
    if t3.fluid_x + t.fluid_width > t.width + 1e-9:
        raise ConfigError("scene.tank3d.fluid_x", f"got {t3.fluid_x:g}; allowed: 0 to scene.tank.width - "
                          f"scene.tank.fluid_width = {t.width - t.fluid_width:g} m (the column inside the tank)")
    if t3.fluid_span is not None and t3.fluid_span > t3.span + 1e-9:
        raise ConfigError("scene.tank3d.fluid_span", f"got {t3.fluid_span:g}; allowed: <= scene.tank3d.span = "
                          f"{t3.span:g} m")
    for key, val in (("scene.tank3d.span", t3.span), ("scene.tank3d.fluid_span", t3.fluid_span)):
        if val is not None and val < 2 * l0:
            raise ConfigError(key, f"got {val:g}; allowed: at least 2 l0 = {2 * l0:g} m")
    _check_count(c, count_estimate(c))
    lim = ((0.0, t.width), (0.0, t.height), (0.0, t3.span))
    for i, b in enumerate(s.boxes, 1):
        for ax, (lo, hi) in zip("xyz", lim, strict=True):
            v = b[ax]
            if v is None:
                raise ConfigError(f"scene.boxes[{i}].{ax}", f"missing; allowed: [{ax}0, {ax}1] in m within the "
                                  f"tank, {lo:g} to {hi:g}")
            if v[1] - v[0] < l0 - 1e-12:
                raise ConfigError(f"scene.boxes[{i}].{ax}", f"got {v}; allowed: at least l0 = {l0:g} m thick")
            if v[0] < lo - 1e-9 or v[1] > hi + 1e-9:
                raise ConfigError(f"scene.boxes[{i}].{ax}", f"got {v}; allowed: within the tank, {lo:g} to {hi:g} m")
    check_timbers3d(c)
    _check_probes(c)


def _check_count(c, n: int) -> None:
    if n > 5_000_000:
        raise ConfigError("particles.l0", f"got {c.particles.l0:g}; this 3-D scene would need about {n} particles; "
                          "allowed: at most 5,000,000")


def _check_probes(c) -> None:
    """The probes' names and coordinates: each point or gauge line inside the tank or the channel (to its weir)."""
    s = c.scene
    three = s.dimension == 3
    if s.type == "channel":
        from .common3d import width

        lim, where = ((0.0, s.channel.length), (0.0, s.channel.wall_height),
                      (0.0, width(c) if three else 0.0)), "channel"
    else:
        lim, where = ((0.0, s.tank.width), (0.0, s.tank.height), (0.0, s.tank3d.span)), "tank"
    names = set()
    for i, pb in enumerate(c.output.probes, 1):
        p = f"output.probes[{i}]"
        if pb.name is None or not pb.name.replace("_", "a").isalnum() or not pb.name.isascii():
            raise ConfigError(f"{p}.name", f"got {pb.name!r}; allowed: letters, digits and _")
        if pb.name in names:
            raise ConfigError(f"{p}.name", f"got {pb.name!r} twice; allowed: unique probe names")
        names.add(pb.name)
        need = ("x", "y", "z") if pb.type == "pressure" else ("x", "z")
        if not three:
            need = tuple(k for k in need if k != "z")
            if pb.z is not None:
                raise ConfigError(f"{p}.z", "given with scene.dimension = 2; allowed: x and y (a 2-D scene has no "
                                  "z)")
        for key in need:
            if pb[key] is None:
                raise ConfigError(f"{p}.{key}", f"missing; allowed: a number in m (a {pb.type} probe needs "
                                  f"{', '.join(need)})")
        if pb.type == "gauge" and pb.y is not None:
            raise ConfigError(f"{p}.y", f"given for a gauge; allowed: only {' and '.join(need)} (a gauge is a "
                              "vertical line)")
        for key in need:
            lo, hi = lim["xyz".index(key)]
            if not lo - 1e-9 <= pb[key] <= hi + 1e-9:
                raise ConfigError(f"{p}.{key}", f"got {pb[key]:g}; allowed: inside the {where}, {lo:g} to {hi:g} m")


def check_timbers3d(c) -> None:
    """The [[scene.timbers]] of a 3-D tank: :func:`check_timbers_in` the tank, clear of its boxes."""
    s = c.scene
    t, t3 = s.tank, s.tank3d
    l0 = c.particles.l0
    check_timbers_in(c, surface=t.fluid_height, lim=((0.0, t.width), (0.5 * l0, t.height), (0.0, t3.span)),
                     boxes=boxes(c), where="tank", z_default=0.5 * t3.span)
