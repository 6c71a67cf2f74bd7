"""The paper's channel in three dimensions (``scene.type = "channel"``, ``scene.dimension = 3``): the 2-D channel
(bed-aligned frame, slope in the gravity vector, soluble-wall inflow, deck, weir) drawn out across a width
``scene.channel.width`` between two side walls, with the deck spanning the channel on piers
(``[[scene.bridge.piers]]``, from the bed to the soffit: boxes, or vertical cylinders with ``shape = "round"``).

Axes: x down the bed, y normal to it (the bed at y = 0), z across (the side walls' inner faces at z = 0 and z =
width). One cubic lattice of spacing l0 with points at ((i + 1/2) l0, (j + 1/2) l0, (k + 1/2) l0), as the 3-D
tank (:mod:`mpsflood.scene.tank3d`): a solid lattice point is a wall particle within ``wall_layers`` lattice
steps (chessboard distance) of the open space, a dummy within ``wall_layers + dummy_layers``, and left out
deeper. A face that is no whole number of l0 from the lattice origin lies at the nearest lattice plane (the 2-D
scenes' placement of faces at their values is not carried over yet).

The tank past the weir is skipped (as ``scene.outflow.removal = "past_weir"`` does in 2-D): particles are
removed ``scene.outflow.removal_distance`` past the weir's downstream face, or sooner once they have fallen past
it below the bed's underside. Every solid is an axis-aligned box (bed, side walls, weir, deck, rectangular piers)
or a vertical cylinder (a round pier: its lattice points within the radius of its axis, a staircase of wall
particles); the water's and the timbers' wall guards use them (:func:`mpsflood.kernels.guards.guard_boxes`,
:func:`mpsflood.kernels.guards.guard_cylinders`, :func:`mpsflood.physics.bodies.rigid_guard`,
:func:`mpsflood.physics.bodies.cylinder_guard`).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..kinds import DUMMY, FLUID, INFLOW, TIMBER, WALL
from .base import Scene
from .common3d import (
    check_timbers_in,
    face_normals,
    grid_points,
    in_box,
    lattice,
    layer_depth,
    pier_boxes,
    place_timbers,
    prisms,
    width,
)
from .layout import channel_layout
from .supply import with_supply


def in_cylinder(pts, cyl):
    """Points strictly inside the vertical cylinder ``cyl`` = (x_c, z_c, r, y0, y1): within r of the axis through
    (x_c, z_c) and between y0 and y1 (as :func:`mpsflood.scene.common3d.in_box`)."""
    xc, zc, r, y0, y1 = cyl
    return (((pts[..., 0] - xc) ** 2 + (pts[..., 2] - zc) ** 2 < r * r) & (pts[..., 1] > y0)
            & (pts[..., 1] < y1))


def in_solids(pts, boxes, cylinders, prisms=()):
    """Points inside any of the ``boxes`` (:func:`mpsflood.scene.common3d.in_box`), ``cylinders``
    (:func:`in_cylinder`) or ``prisms`` (the drawn [[scene.solids]], :meth:`mpsflood.scene.common3d.Solid3D.contains`).
    """
    solid = np.zeros(pts.shape[:-1], bool)
    for b in boxes:
        solid |= in_box(pts, b)
    for c in cylinders:
        solid |= in_cylinder(pts, c)
    for pr in prisms:
        solid |= pr.contains(pts)
    return solid


def layout3d(cfg) -> dict:
    """The channel's solids as boxes ((x0, x1), (y0, y1), (z0, z1)) and the extents the builder needs."""
    l0 = cfg.particles.l0
    nl = cfg.particles.wall_layers + cfg.particles.dummy_layers
    th = (nl + 1) * l0
    s = cfg.scene
    ch, o = s.channel, s.outflow
    W = width(cfg)
    lay = channel_layout(cfg)
    L, x_up, weir_len = ch.length, lay["x_up"], lay["weir_len"]
    x_weir1 = L + weir_len if o.enabled else L + th  # the weir's downstream face, or the end wall's outer face
    x_end = x_weir1 + th
    top = ch.wall_height
    zs = (-th, W + th)
    # boxes that meet overlap (the bed runs under the weir, a pier up into the deck): each box is shrunk by the
    # guard depth, so two boxes that only touched would leave a seam that water could fall through
    bx = {"bed": ((x_up, x_weir1), (-th, 0.0), zs),
          "side_0": ((x_up, x_end), (-th, top), (-th, 0.0)),
          "side_1": ((x_up, x_end), (-th, top), (W, W + th))}
    if not s.inflow.enabled:
        bx["upstream_wall"] = ((x_up, 0.0), (-th, top), zs)
    bx["weir" if o.enabled else "end_wall"] = ((L, x_weir1), (-th, o.weir_height if o.enabled else top), zs)
    cyl = {}  # the round piers: (x_c, z_c, r, y0, y1), from inside the bed up into the deck
    if s.bridge.enabled:
        b = s.bridge
        bx["deck"] = ((b.x, b.x + b.length), (b.clearance, b.clearance + b.thickness), zs)
        for i, ((px, py, pz), pr) in enumerate(zip(pier_boxes(cfg), b.piers, strict=True), 1):  # pier_1: piers[1]
            if pr.shape == "round":
                cyl[f"pier_{i}"] = (0.5 * (px[0] + px[1]), pr.z, 0.5 * pr.width, -th, b.clearance + b.thickness)
            else:
                bx[f"pier_{i}"] = (px, (py[0], b.clearance + b.thickness), pz)
    reach = lay["reach"]
    x_remove = x_weir1 + o.removal_distance if o.enabled else x_end
    return {"boxes": bx, "cylinders": cyl, "prisms": prisms(cfg), "x_weir1": x_weir1, "x_up": x_up, "x_end": x_end,
            "top": top, "width": W, "th": th, "reach": reach, "x_remove": x_remove}


def build_channel3d(cfg) -> Scene:
    """The 3-D channel: bed, side walls, weir, deck and piers as wall and dummy particles; the water at depth h
    moving at U; the soluble wall's block upstream; the timbers (:func:`mpsflood.scene.common3d.place_timbers`)."""
    l0 = cfg.particles.l0
    wl, dl = cfg.particles.wall_layers, cfg.particles.dummy_layers
    nl = wl + dl
    s = cfg.scene
    ch = s.channel
    L, h, U = ch.length, ch.depth, ch.velocity
    lay = layout3d(cfg)
    W, th, top = lay["width"], lay["th"], lay["top"]
    boxes = list(lay["boxes"].values())
    cyls = list(lay["cylinders"].values())
    prs = lay["prisms"]
    xs = lattice(lay["x_up"], lay["x_end"] + th, l0)
    ys = lattice(-th, top, l0)
    zs = lattice(-th, W + th, l0)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    P = np.stack([X, Y, Z], axis=-1)
    solid = in_solids(P, boxes, cyls, prs)
    # beyond the grid: solid upstream, downstream and below (no faces there); open above, over the channel only
    pad = np.pad(solid, ((0, 0), (0, 1), (0, 0)), constant_values=True)
    pad[:, -1, :] = ~solid[:, -1, :]
    depth = layer_depth(pad, nl)[:, :-1, :]
    keep = solid & (depth > 0)
    wpos = P[keep]
    wkind = np.where(depth[keep] <= wl, WALL, DUMMY).astype(np.int8)
    # the water: the channel full at depth h, outside every box
    fy, fz = lattice(0.0, h, l0), lattice(0.0, W, l0)
    fpos = grid_points(lattice(0.0, L, l0), fy, fz)
    fpos = fpos[~in_solids(fpos, boxes, cyls, prs)]
    n_block = 0
    bpos = np.zeros((0, 3))
    if s.inflow.enabled:
        bpos = grid_points(lattice(-s.inflow.block_length, 0.0, l0), fy, fz)
        # outside the side walls as the water is: a width that is no whole number of l0 puts the lattice's last
        # column past the wall's face, on the wall's own points (two particles at one place: a blow-up at the
        # first step)
        bpos = bpos[~in_solids(bpos, boxes, cyls, prs)]
        n_block = len(bpos)
    fr = None
    if s.friction.enabled and s.friction.manning_n > 0:
        fr = {"x0": 0.0, "x1": L, "n": s.friction.manning_n, "bin": s.friction.bin,
              "min_depth": s.friction.min_depth, "width": W}
        if s.friction.side_walls:  # Manning on the side walls and the eddy viscosity nu_t = lambda u* h
            g = cfg.physics.g * math.cos(math.atan(cfg.physics.slope))
            u_star = math.sqrt(g) * s.friction.manning_n * abs(U) / h ** (1.0 / 6.0)
            fr["side_walls"] = True
            fr["nu_t"] = s.friction.eddy_coefficient * u_star * h
    # the stream velocity across: U, or the developed profile of the walls' law with U far from the walls
    stream = _lateral_profile(cfg, fr, fz) if s.inflow.lateral_profile == "side_walls" else None

    def u_at(z):
        return np.full(np.shape(z), U) if stream is None else np.interp(z, *stream)

    # order: fluid, walls, the soluble wall's block, timbers (place_timbers shifts the bodies' indices by the water the
    # timbers displace)
    fpos, tpos, bodies = place_timbers(cfg, fpos, len(fpos) + len(wpos) + n_block,
                                       u_default=lambda z: float(u_at(z)))
    pos = np.vstack([fpos, wpos, bpos, tpos])
    kind = np.concatenate([np.full(len(fpos), FLUID, np.int8), wkind, np.full(n_block, INFLOW, np.int8),
                           np.full(len(tpos), TIMBER, np.int8)])
    pos, kind, schedule = with_supply(cfg, pos, kind, bodies)
    n = len(pos)
    vel = np.zeros((n, 3))
    moving = (kind == FLUID) | (kind == INFLOW)
    vel[moving, 0] = u_at(pos[moving, 2])
    body = np.full(n, -1, np.int32)
    for k, b in enumerate(bodies):
        body[b.index] = k
        if not b.held:  # a supplied timber rests, DORMANT, until its release
            vel[b.index] = b.vel
    inflow = {"x": 0.0, "u": U, "h": h, "reach": lay["reach"]} if s.inflow.enabled else None
    if stream is not None:
        inflow["profile"] = stream
    o = s.outflow
    x_lo = lay["x_up"] - s.inflow.block_length - 1.0 if s.inflow.enabled else lay["x_up"] - l0
    ymin = -o.tank_depth - th if o.enabled else -th
    ytop = max(top, 10.0 * h)
    margin = 0.5 * l0
    bounds = (x_lo, lay["x_remove"] + margin, ymin - margin, ytop)
    box_arr = [(tuple(b[0]), tuple(b[1]), tuple(b[2])) for b in boxes]
    parts, offsets = _force_parts(cfg, pos, kind, boxes, lay["cylinders"], prs, l0)
    names = [name for name, _, _ in parts]
    wall_part = wall_parts(cfg, pos, kind, lay["cylinders"], prs)
    return Scene(
        pos=pos, vel=vel, kind=kind, body=body, bodies=bodies, bounds=bounds, open_domain=True,
        stations=np.arange(0.5 * cfg.output.station_dx, L, cfg.output.station_dx), inflow=inflow, friction=fr,
        supply=schedule,
        info={"depth": h, "velocity": U, "width": W, "dimension": 3, "channel3d": True,
              # the deck (x0, x1, underside, top), as the 2-D scene's: the discharge under and over it
              "bridge": ((s.bridge.x, s.bridge.x + s.bridge.length, s.bridge.clearance,
                          s.bridge.clearance + s.bridge.thickness) if s.bridge.enabled else None),
              "side_top": top, "drop": (lay["x_weir1"], -th) if o.enabled else None,
              "boxes": box_arr, "cylinders": [tuple(c) for c in cyls], "x_remove": lay["x_remove"],
              "piers": pier_boxes(cfg) if s.bridge.enabled else [],
              "force_parts": parts,
              # a drawn solid's face particles' offsets to their faces (the hydrostatic carry; None: the deck's
              # and the piers', their particles' own pressure)
              "part_offsets": offsets,
              # the timbers' contact on the same parts (mpsflood.physics.bodies.Timbers.collided): each wall
              # and dummy particle's part (the index in force_parts, -1: none), and each box's and cylinder's
              "wall_part": wall_part,
              "box_part": [names.index(k) if k in names else -1 for k in lay["boxes"]],
              "cylinder_part": [names.index(k) if k in names else -1 for k in lay["cylinders"]],
              # the run's check (simulation.py): a particle past the removal line waits for the next neighbour-list
              # rebuild to be removed, so the check's downstream bound lies 2 m beyond it
              "bounds3d": (bounds[0], bounds[1] + 2.0, bounds[2], ytop, -th - margin, W + th + margin)},
    )


def _lateral_profile(cfg, fr, fz) -> tuple[np.ndarray, np.ndarray]:
    """(z, u) at the water's columns across: the walls' law's developed profile (:mod:`mpsflood.physics.lateral`,
    its nu_t the friction's) of a stream that far from the walls runs at scene.channel's velocity U: solved with
    the drive that holds U against the bed, G = c_b U^2 (Manning's U for the slope when U is the channel's uniform
    flow; the paper's 3.6 m/s against 3.58), so the profile is a solution for the given U, not one rescaled."""
    from ..physics import lateral

    l0 = cfg.particles.l0
    ch = cfg.scene.channel
    c_b, c_w, _ = lateral.coefficients(cfg.physics.g, 0.0, fr["n"], ch.depth)
    z, u = lateral.profile(fr["width"], l0, fr["nu_t"], c_b, c_w, c_b * ch.velocity ** 2)
    if len(z) != len(fz) or not np.allclose(z, fz, atol=1e-9):  # the lattice's columns are the cells' centres
        u = np.interp(fz, z, u)
        z = np.asarray(fz, float)
    return z, u


def _part_members(cfg, cylinders, prs=()) -> list:
    """[(name, member)] of the deck, each pier and each drawn solid with ``force`` or ``bridge_part``: ``member(q)``
    tells the points (..., 3) that belong to the part (the deck's box over the channel's width; a pier's box from
    the bed to the soffit, a round one's cylinder within it; a solid's prism). ``cylinders``: the round piers by
    name (:func:`layout3d`); ``prs``: the prisms (:func:`mpsflood.scene.common3d.prisms`)."""
    own = []
    b = cfg.scene.bridge
    if b.enabled:
        W = width(cfg)
        deck = ((b.x, b.x + b.length), (b.clearance, b.clearance + b.thickness), (0.0, W))
        own.append(("deck", lambda q: in_box(q, deck)))
        for i, pb in enumerate(pier_boxes(cfg), 1):
            c = cylinders.get(f"pier_{i}")
            if c is not None:
                own.append((f"pier_{i}", lambda q, c=c, pb=pb: in_cylinder(q, c) & in_box(q, pb)))
            else:
                own.append((f"pier_{i}", lambda q, pb=pb: in_box(q, pb)))
    for pr in prs:
        if pr.force or pr.bridge_part:  # force = true, or a part of the bridge
            own.append((pr.name, lambda q, pr=pr: pr.contains(q)))
    return own


def wall_parts(cfg, pos, kind, cylinders, prs=()) -> np.ndarray:
    """(n,) int32: the part (index in :func:`_force_parts`' list: deck, pier_1, ..., the drawn solids with a force)
    of each wall and dummy particle, by the parts' own geometry (:func:`_part_members`); -1 for every other
    particle. The timbers' collisions with these particles are the contact force on the part."""
    out = np.full(len(pos), -1, np.int32)
    fixed = (kind == WALL) | (kind == DUMMY)
    for k, (_, member) in enumerate(_part_members(cfg, cylinders, prs)):
        out[member(pos) & fixed & (out < 0)] = k
    return out


def _force_parts(cfg, pos, kind, boxes, cylinders, prs, l0) -> tuple[list, list]:
    """The deck's, each pier's and each drawn solid's (with ``force`` or ``bridge_part``) face particles and their
    outward normals, for the pressure force on each part: ([(name, index (n,), normal (n, 3))], [offsets]). A face
    particle is a wall particle of the part whose neighbour lattice point one l0 outwards along an axis lies in no
    solid (the outermost layer of an exposed face); a particle on an edge has the sum of its faces' normals (each
    face element l0^2), as the 2-D deck's. A round pier's faces are its staircase's: their normals along x sum to
    its diameter's projection, as a cylinder's do. ``offsets``: per part, None (the deck and the piers: their face
    particles' own pressure) or, for a drawn solid, each face particle's offset (n, 3) to its face, l0 / 2 along
    each normal, over which its pressure is carried hydrostatically as in 2-D (:func:`.common3d.part_forces`)."""
    cyls = list(cylinders.values())
    out, offsets = [], []
    drawn = {pr.name for pr in prs}
    taken = np.zeros(len(pos), bool)  # a particle belongs to the first part that claims it (as in wall_parts)
    for name, member in _part_members(cfg, cylinders, prs):
        own = member(pos) & (kind == WALL) & ~taken
        taken |= own
        idx, nrm = face_normals(pos, np.flatnonzero(own), lambda q: in_solids(q, boxes, cyls, prs), l0)
        out.append((name, idx, nrm))
        offsets.append(0.5 * l0 * nrm if name in drawn else None)
    return out, offsets


def count_estimate(cfg) -> int:
    """About how many particles the 3-D channel has (water, the soluble wall's block, the wall and dummy shell)."""
    l0 = cfg.particles.l0
    s = cfg.scene
    ch = s.channel
    W = width(cfg)
    nl = cfg.particles.wall_layers + cfg.particles.dummy_layers
    block = s.inflow.block_length if s.inflow.enabled else 0.0
    water = (ch.length + block) * ch.depth * W / l0 ** 3
    shell = (ch.length * (W + 2 * ch.wall_height)) / l0 ** 2 * nl
    return int(water + shell)


def check_channel3d(c) -> None:
    """The cross-checks of a 3-D channel (called by :func:`mpsflood.scene.tank3d.check_3d`): its width, the
    outflow without the tank, the piers under the deck and inside the channel, and the timbers in the water."""
    s = c.scene
    l0 = c.particles.l0
    W = width(c)
    if W < 2 * l0 - 1e-12:
        raise ConfigError("scene.channel.width", f"got {W:g}; allowed: at least 2 l0 = {2 * l0:g} m")
    o = s.outflow
    if o.enabled and o.removal != "past_weir":
        raise ConfigError("scene.outflow.removal", f"got {o.removal!r} with scene.dimension = 3; allowed: "
                          "'past_weir' (the 3-D channel skips the tank past the weir)")
    if o.enabled and o.tank_fill > 0:
        raise ConfigError("scene.outflow.tank_fill", f"got {o.tank_fill:g} with scene.dimension = 3; allowed: 0 "
                          "(the 3-D channel has no tank)")
    if s.inflow.lateral_profile == "side_walls":
        fr = s.friction
        if not (fr.side_walls and fr.enabled and fr.manning_n > 0 and fr.eddy_coefficient > 0):
            raise ConfigError("scene.inflow.lateral_profile", "'side_walls' needs the walls' law; allowed: "
                              "'uniform', or 'side_walls' with scene.friction.enabled = true, manning_n > 0, "
                              "side_walls = true and eddy_coefficient > 0")
        if not s.inflow.enabled:
            raise ConfigError("scene.inflow.lateral_profile", "'side_walls' with scene.inflow.enabled = false; "
                              "allowed: 'uniform' (no soluble wall to feed it)")
        if s.channel.velocity <= 0.0:
            raise ConfigError("scene.inflow.lateral_profile", "'side_walls' with scene.channel.velocity = 0; "
                              "allowed: 'uniform', or 'side_walls' with a velocity above 0 (a still channel has "
                              "no profile)")
    b = s.bridge
    if b.piers and not b.enabled:
        raise ConfigError("scene.bridge.piers", "given with scene.bridge.enabled = false; allowed: piers only "
                          "under a deck")
    spans = []
    for i, pr in enumerate(b.piers, 1):
        p = f"scene.bridge.piers[{i}]"
        if pr.z is None:
            raise ConfigError(f"{p}.z", f"missing; allowed: the pier's centre across, in m, within 0 to "
                              f"scene.channel.width = {W:g}")
        z0, z1 = pr.z - 0.5 * pr.width, pr.z + 0.5 * pr.width
        if z0 < -1e-9 or z1 > W + 1e-9:
            raise ConfigError(f"{p}.z", f"got {pr.z:g} (width {pr.width:g} m); allowed: the pier inside the "
                              f"channel, {0.5 * pr.width:g} <= z <= {W - 0.5 * pr.width:g} m")
        for key, v in (("width", pr.width), ("length", pr.length)):
            if v is not None and v < l0 - 1e-12:
                raise ConfigError(f"{p}.{key}", f"got {v:g}; allowed: at least l0 = {l0:g} m")
        if pr.shape == "round":
            if pr.length is not None:
                raise ConfigError(f"{p}.length", f"got {pr.length:g} with shape = 'round'; allowed: not given (a "
                                  "round pier is a cylinder of diameter width)")
            if pr.width < 2 * l0 - 1e-12:
                raise ConfigError(f"{p}.width", f"got {pr.width:g} with shape = 'round'; allowed: at least 2 l0 = "
                                  f"{2 * l0:g} m (a round pier at least two particles across)")
            if pr.width > b.length + 1e-9:
                raise ConfigError(f"{p}.width", f"got {pr.width:g} with shape = 'round'; allowed: at most the "
                                  f"deck's length scene.bridge.length = {b.length:g} m (the pier stands under the "
                                  "deck)")
        if pr.length is not None and pr.length > b.length + 1e-9:
            raise ConfigError(f"{p}.length", f"got {pr.length:g}; allowed: at most the deck's length "
                              f"scene.bridge.length = {b.length:g} m (the pier stands under the deck)")
        for k, (a0, a1) in enumerate(spans):
            if z0 < a1 and z1 > a0:
                raise ConfigError(f"{p}.z", f"got {pr.z:g}; allowed: a pier clear of scene.bridge.piers[{k + 1}]")
        spans.append((z0, z1))
    lay = layout3d(c)
    # the deck and each pier's box (a round pier's: its bounding square)
    solids = ([lay["boxes"]["deck"]] + pier_boxes(c)) if b.enabled else []
    check_timbers_in(c, surface=s.channel.depth, lim=((0.0, s.channel.length), (0.5 * l0, s.channel.wall_height),
                                                      (0.0, W)),
                     boxes=solids, where="channel", z_default=0.5 * W)
