"""Scene builders: particle lattices for tanks, columns, the sloped channel, bridge, weir, tank and timbers.

All scenes use one square lattice of spacing l0 whose cell centres sit at ((i + 1/2) l0, (j + 1/2) l0), so
solid faces lie on lattice lines (the bed at y = 0) and fluid starts at number density n0 everywhere. A scene is
a base (the tank's walls, or the channel's bed, end walls, deck, weir and tank, as rectangles) plus the solids
the user draws (``[[scene.solids]]`` polygons); both become particles the same way, by ``geometry``: a solid
lattice point is a wall particle when it lies within ``wall_layers`` lattice steps (chessboard distance) of the
open space, a dummy particle within ``wall_layers + dummy_layers`` steps, and is left out deeper inside. The
initial water fills the tank or channel around every solid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..kinds import DUMMY, FLUID, INFLOW, TIMBER, WALL
from . import geometry as geo
from .geometry import fluid_block


@dataclass
class Body:
    """A rigid timber: particle indices, body-frame offsets, centroid, angle and velocities."""

    index: np.ndarray  # int64 particle indices
    q0: np.ndarray  # (n, 2) body-frame offsets from the centroid, m
    centre: np.ndarray  # (2,) m
    angle: float  # rad, counter-clockwise from the bed direction
    sg: float  # specific gravity sigma / rho
    vel: np.ndarray = field(default_factory=lambda: np.zeros(2))  # m/s
    omega: float = 0.0  # rad/s
    trapped: bool = False
    held: bool = False  # a supplied timber not yet released (its particles DORMANT)


@dataclass
class Scene:
    pos: np.ndarray
    vel: np.ndarray
    kind: np.ndarray
    body: np.ndarray  # int32 body number per particle, -1 for none
    bodies: list
    bounds: tuple  # (xmin, xmax, ymin, ymax): particles leaving it are removed (channel) or flagged (tank)
    open_domain: bool  # True when particles may leave (outflow); False for closed tanks
    stations: np.ndarray  # x of depth stations, m
    inflow: dict | None = None  # {"x": line, "u": speed, "h": depth}
    friction: dict | None = None  # {"x0", "x1", "n", "bin", "min_depth"}
    bridge_index: np.ndarray | None = None  # wall particles on the deck faces
    bridge_normal: np.ndarray | None = None  # (nb, 2) outward face normal per deck wall particle
    info: dict = field(default_factory=dict)
    solids: list = field(default_factory=list)  # base solid rectangles (x0, x1, y0, y1), m: no fluid may enter them
    polygons: list = field(default_factory=list)  # the user's solids (geometry.Solid), in config order
    supply: list | None = None  # release schedule [(time s, body number)] of scene.timber_supply, or None


def solid_particles(rects, l0, wall_layers, dummy_layers, extra=()):
    """Wall and dummy particles for a union of solid rectangles (x0, x1, y0, y1), m, and polygons ``extra``.

    Returns (pos (n, 2), kind (n,) int8).
    """
    polys = [geo.rectangle(*r) for r in rects] + [np.asarray(v, float) for v in extra]
    return geo.solid_particles(polys, l0, wall_layers, dummy_layers)


def user_solids(cfg) -> list:
    """The ``[[scene.solids]]`` of the config as geometry.Solid objects."""
    return [geo.Solid(sd.name, geo.closed(sd.polygon), bool(sd.force), user=True) for sd in cfg.scene.solids]


def tank_rects(cfg) -> list:
    """The tank's walls and floor as rectangles (x0, x1, y0, y1), m."""
    t = cfg.scene.tank
    th = (cfg.particles.wall_layers + cfg.particles.dummy_layers + 1) * cfg.particles.l0
    return [(-th, 0.0, -th, t.height), (t.width, t.width + th, -th, t.height), (-th, t.width + th, -th, 0.0)]


def _finish_solids(sc: Scene, cfg) -> Scene:
    """Attach the user's solids to a built scene and the face elements of those that report a force."""
    sc.polygons = user_solids(cfg)
    allp = [geo.rectangle(*r) for r in sc.solids] + [s.vertices for s in sc.polygons]
    for s in sc.polygons:
        if s.force:
            s.faces = geo.face_weights(s.vertices, sc.pos, sc.kind, [p for p in allp if p is not s.vertices],
                                       cfg.particles.l0)
    return sc


def gravity_vector(g: float, slope: float) -> tuple[float, float]:
    """Gravity in the bed-aligned frame: x down the bed, y normal to it (mps_methods.md section 5)."""
    th = math.atan(slope)
    return g * math.sin(th), -g * math.cos(th)


def build(cfg) -> Scene:
    if cfg.scene.dimension == 3:
        from .tank3d import build_tank3d

        return build_tank3d(cfg)
    if cfg.scene.type == "tank":
        return build_tank(cfg)
    return build_channel(cfg)


def build_tank(cfg) -> Scene:
    """A tank with a fluid column at its left wall: the still tank (full width) or a dam break."""
    l0 = cfg.particles.l0
    t = cfg.scene.tank
    rects = tank_rects(cfg)
    users = [sd.vertices for sd in user_solids(cfg)]
    wpos, wkind = solid_particles(rects, l0, cfg.particles.wall_layers, cfg.particles.dummy_layers, users)
    fpos = fluid_block(0.0, t.fluid_width, 0.0, t.fluid_height, l0)
    if users:  # the water fills the tank around the user's solids
        fpos = fpos[geo.clear_of_solids(fpos, users)]
    fpos, timbers = _add_timbers(cfg, fpos, 0.0)
    parts_pos = [fpos, wpos]
    parts_kind = [np.full(len(fpos), FLUID, np.int8), wkind]
    parts_vel = [np.zeros((len(fpos), 2)), np.zeros((len(wpos), 2))]
    parts_body = [np.full(len(fpos), -1, np.int32), np.full(len(wpos), -1, np.int32)]
    bodies = _append_timbers(parts_pos, parts_kind, parts_vel, parts_body, timbers, len(fpos) + len(wpos))
    schedule = _append_supply(cfg, parts_pos, parts_kind, parts_vel, parts_body, bodies)
    pos = np.vstack(parts_pos)
    kind = np.concatenate(parts_kind)
    # only particles within wall_layers of the inner faces are walls; the outer faces become dummies
    wl = cfg.particles.wall_layers * l0
    outer = (pos[:, 0] < -wl) | (pos[:, 0] > t.width + wl) | (pos[:, 1] < -wl)
    kind[(kind == WALL) & outer] = DUMMY
    margin = 0.5 * l0
    stations = np.arange(0.5 * l0, t.width, max(cfg.output.station_dx, l0))
    return _finish_solids(Scene(
        pos=pos, vel=np.vstack(parts_vel), kind=kind, body=np.concatenate(parts_body), bodies=bodies,
        bounds=(-margin, t.width + margin, -margin, math.inf), open_domain=False,
        stations=stations, solids=rects, supply=schedule,
        info={"fluid_height": t.fluid_height, "fluid_width": t.fluid_width, "tank_width": t.width,
              "tank_height": t.height},
    ), cfg)


def round_offsets(diameter, l0):
    """Body-frame offsets of a round timber: the points of an l0 grid centred on the disk (a particle at the
    centre when round(D / l0) is odd, else the centre between four) that lie within D / 2 of it."""
    n = max(int(round(diameter / l0)), 1) + 2
    xi = (np.arange(n) - (n - 1) / 2) * l0
    XI, ETA = np.meshgrid(xi, xi, indexing="ij")
    q0 = np.column_stack([XI.ravel(), ETA.ravel()])
    return q0[np.hypot(q0[:, 0], q0[:, 1]) <= 0.5 * diameter + 1e-9 * l0]


def _timber(tb, l0, u0):
    if tb.shape == "round":
        q0 = round_offsets(tb.diameter, l0)
    else:
        nx = max(int(round(tb.length / l0)), 1)
        ny = max(int(round(tb.thickness / l0)), 1)
        xi = (np.arange(nx) - (nx - 1) / 2) * l0
        eta = (np.arange(ny) - (ny - 1) / 2) * l0
        XI, ETA = np.meshgrid(xi, eta, indexing="ij")
        q0 = np.column_stack([XI.ravel(), ETA.ravel()])
    c, s = math.cos(tb.angle), math.sin(tb.angle)
    rot = np.array([[c, -s], [s, c]])
    centre = np.array([tb.x, tb.y], float)
    pos = centre + q0 @ rot.T
    u = u0 if tb.u is None else tb.u
    return pos, q0, centre, np.array([u, tb.v], float)


def _add_timbers(cfg, fpos, u0):
    """Timber particles and bodies; removes the fluid they occupy. Returns (fpos, [(pos, q0, centre, tb, vel)])."""
    l0 = cfg.particles.l0
    out = []
    keep = np.ones(len(fpos), bool)
    for tb in cfg.scene.timbers:
        tp, q0, centre, tv = _timber(tb, l0, u0)
        c, sn = math.cos(tb.angle), math.sin(tb.angle)
        d = fpos - centre
        xi = d[:, 0] * c + d[:, 1] * sn
        eta = -d[:, 0] * sn + d[:, 1] * c
        if tb.shape == "round":  # the disk, and any lattice point closer than l0 / 2 to a timber particle
            keep &= np.hypot(xi, eta) >= 0.5 * tb.diameter
            near = np.flatnonzero(keep & (np.hypot(xi, eta) < 0.5 * tb.diameter + l0))
            if near.size:
                dd = np.hypot(*(fpos[near, None, :] - tp[None, :, :]).transpose(2, 0, 1)).min(axis=1)
                keep[near[dd < 0.5 * l0]] = False
        else:
            keep &= ~((np.abs(xi) < 0.5 * tb.length) & (np.abs(eta) < 0.5 * tb.thickness))
        out.append((tp, q0, centre, tb, tv))
    return fpos[keep], out


def _append_timbers(parts_pos, parts_kind, parts_vel, parts_body, timbers, n_before):
    bodies = []
    for k, (tp, q0, centre, tb, tv) in enumerate(timbers):
        idx = np.arange(n_before, n_before + len(tp))
        n_before += len(tp)
        parts_pos.append(tp)
        parts_kind.append(np.full(len(tp), TIMBER, np.int8))
        parts_vel.append(np.tile(tv, (len(tp), 1)))
        parts_body.append(np.full(len(tp), k, np.int32))
        bodies.append(Body(index=idx, q0=q0, centre=centre.copy(), angle=float(tb.angle),
                           sg=float(tb.specific_gravity), vel=tv.copy()))
    return bodies


def _append_supply(cfg, parts_pos, parts_kind, parts_vel, parts_body, bodies):
    """The supplied timbers (scene.timber_supply), allocated after every other particle; None without a supply."""
    from . import supply

    if not supply.given(cfg.scene.timber_supply):
        return None
    n_before = sum(len(p) for p in parts_pos)
    return supply.append_supply(cfg, parts_pos, parts_kind, parts_vel, parts_body, bodies, n_before)


def channel_layout(cfg) -> dict:
    """The channel's base solids as rectangles (x0, x1, y0, y1), m, and the extents the builder needs."""
    l0 = cfg.particles.l0
    nl = cfg.particles.wall_layers + cfg.particles.dummy_layers
    s = cfg.scene
    ch = s.channel
    L = ch.length
    th = (nl + 1) * l0
    reach = (max(cfg.kernel.re_n, cfg.kernel.re_lap, cfg.kernel.re_grad) + 2.0) * l0
    x_up = -(reach + 2 * l0) if s.inflow.enabled else 0.0
    rects = []
    if not s.inflow.enabled:  # a closed upstream end wall instead of the soluble wall
        rects.append((-th, 0.0, -th, ch.wall_height))
        x_up = -th
    o = s.outflow
    weir_len = max(5 * l0, 0.5)
    x_tank0 = x_tank1 = None
    if o.enabled:
        x_tank0 = L + weir_len
        x_tank1 = x_tank0 + o.tank_length
        rects += [
            (x_up, L, -th, 0.0),  # channel bed
            (L, x_tank0, -o.tank_depth - th, o.weir_height),  # weir and the tank's upstream wall
            (x_tank0, x_tank1, -o.tank_depth - th, -o.tank_depth),  # tank floor
            (x_tank1, x_tank1 + th, -o.tank_depth - th, o.weir_height + 1.0),  # tank end wall
        ]
        x_end = x_tank1 + th
        ymin = -o.tank_depth - th
    else:
        rects += [(x_up, L, -th, 0.0), (L, L + th, -th, ch.wall_height)]
        x_end = L + th
        ymin = -th
    bridge_rect = None
    if s.bridge.enabled:
        b = s.bridge
        bridge_rect = (b.x, b.x + b.length, b.clearance, b.clearance + b.thickness)
        rects.append(bridge_rect)
    return {"rects": rects, "reach": reach, "x_up": x_up, "weir_len": weir_len, "x_tank0": x_tank0,
            "x_tank1": x_tank1, "x_end": x_end, "ymin": ymin, "bridge": bridge_rect}


def build_channel(cfg) -> Scene:
    """The paper's sloped channel (bed-aligned frame), soluble-wall inflow, bridge deck, weir, tank, timbers,
    and the user's solids."""
    l0 = cfg.particles.l0
    wl, dl = cfg.particles.wall_layers, cfg.particles.dummy_layers
    nl = wl + dl
    s = cfg.scene
    ch = s.channel
    L, h, U = ch.length, ch.depth, ch.velocity
    lay = channel_layout(cfg)
    rects, reach, x_up, weir_len = lay["rects"], lay["reach"], lay["x_up"], lay["weir_len"]
    x_tank0, x_tank1, x_end, ymin, bridge_rect = (lay[k] for k in ("x_tank0", "x_tank1", "x_end", "ymin", "bridge"))
    o = s.outflow
    users = [sd.vertices for sd in user_solids(cfg)]
    wpos, wkind = solid_particles(rects, l0, wl, dl, users)
    # faces no fluid can reach (under the bed, outside the tank) become dummies
    under = wpos[:, 1] < -nl * l0
    if o.enabled:
        under &= ~((wpos[:, 0] > L + weir_len) & (wpos[:, 0] < L + weir_len + o.tank_length)
                   & (wpos[:, 1] > -o.tank_depth - 0.01 * l0 - wl * l0))
        under |= wpos[:, 1] < -o.tank_depth - wl * l0
        under |= wpos[:, 0] > L + weir_len + o.tank_length + wl * l0
    wkind[(wkind == WALL) & under] = DUMMY
    # fluid: the channel full at depth h, moving at U
    fpos = fluid_block(0.0, L, 0.0, h, l0)
    # timbers replace the fluid they occupy
    fpos, timbers = _add_timbers(cfg, fpos, U)
    if bridge_rect is not None:
        x0, x1, y0, y1 = bridge_rect
        fpos = fpos[~((fpos[:, 0] > x0) & (fpos[:, 0] < x1) & (fpos[:, 1] > y0) & (fpos[:, 1] < y1))]
    if users:  # the water fills the channel around the user's solids
        fpos = fpos[geo.clear_of_solids(fpos, users)]
    fvel = np.tile([U, 0.0], (len(fpos), 1))
    if o.enabled and o.tank_fill > 0:  # still water in the tank (the paper's particle count suggests one)
        tpos = fluid_block(x_tank0, x_tank1, -o.tank_depth, -o.tank_depth + o.tank_fill, l0)
        fpos = np.vstack([fpos, tpos])
        fvel = np.vstack([fvel, np.zeros((len(tpos), 2))])
    parts_pos = [fpos, wpos]
    parts_kind = [np.full(len(fpos), FLUID, np.int8), wkind]
    parts_vel = [fvel, np.zeros((len(wpos), 2))]
    parts_body = [np.full(len(fpos), -1, np.int32), np.full(len(wpos), -1, np.int32)]
    n_before = len(fpos) + len(wpos)
    inflow = None
    if s.inflow.enabled:
        bpos = fluid_block(-s.inflow.block_length, 0.0, 0.0, h, l0)
        parts_pos.append(bpos)
        parts_kind.append(np.full(len(bpos), INFLOW, np.int8))
        parts_vel.append(np.tile([U, 0.0], (len(bpos), 1)))
        parts_body.append(np.full(len(bpos), -1, np.int32))
        inflow = {"x": 0.0, "u": U, "h": h, "reach": reach}
        n_before += len(bpos)
    bodies = _append_timbers(parts_pos, parts_kind, parts_vel, parts_body, timbers, n_before)
    schedule = _append_supply(cfg, parts_pos, parts_kind, parts_vel, parts_body, bodies)
    pos = np.vstack(parts_pos)
    kind = np.concatenate(parts_kind)
    vel = np.vstack(parts_vel)
    body = np.concatenate(parts_body)
    bridge_index = bridge_normal = None
    if bridge_rect is not None:
        x0, x1, y0, y1 = bridge_rect
        inside = (pos[:, 0] > x0) & (pos[:, 0] < x1) & (pos[:, 1] > y0) & (pos[:, 1] < y1) & (kind == WALL)
        bi = np.flatnonzero(inside)
        normals = np.zeros((len(bi), 2))
        p = pos[bi]
        normals[p[:, 1] < y0 + wl * l0, 1] -= 1.0
        normals[p[:, 1] > y1 - wl * l0, 1] += 1.0
        normals[p[:, 0] < x0 + wl * l0, 0] -= 1.0
        normals[p[:, 0] > x1 - wl * l0, 0] += 1.0
        # the outermost layer carries the face: l0 of face length per particle
        outer = (p[:, 1] < y0 + l0) | (p[:, 1] > y1 - l0) | (p[:, 0] < x0 + l0) | (p[:, 0] > x1 - l0)
        bridge_index = bi[outer]
        bridge_normal = normals[outer]
    fr = None
    if s.friction.enabled and s.friction.manning_n > 0:
        fr = {"x0": 0.0, "x1": L, "n": s.friction.manning_n, "bin": s.friction.bin,
              "min_depth": s.friction.min_depth}
    stations = np.arange(0.5 * cfg.output.station_dx, L, cfg.output.station_dx)
    bounds = (x_up - s.inflow.block_length - 1.0 if s.inflow.enabled else x_up - l0, x_end + 0.5 * l0,
              ymin - 0.5 * l0, max(ch.wall_height, 10.0 * h))
    x_remove = bounds[1]  # particles leave through the tank's far end, or ...
    if o.enabled and o.removal == "past_weir":  # ... once they have fallen past the weir
        x_remove = L + weir_len + o.removal_distance
    return _finish_solids(Scene(
        pos=pos, vel=vel, kind=kind, body=body, bodies=bodies, bounds=bounds, open_domain=True,
        stations=stations, inflow=inflow, friction=fr, solids=rects, supply=schedule,
        bridge_index=bridge_index, bridge_normal=bridge_normal,
        info={"channel_length": L, "depth": h, "velocity": U,
              "bridge": bridge_rect, "weir_x": L if o.enabled else None, "x_remove": x_remove},
    ), cfg)
