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

import numpy as np

from ..kinds import DUMMY, FLUID, INFLOW, TIMBER, WALL
from . import geometry as geo
from .base import Scene
from .geometry import fluid_block
from .layout import channel_layout, tank_faces, tank_rects
from .timbers import Body, timber_particles


def solid_particles(rects, l0, wall_layers, dummy_layers, extra=(), faces=None):
    """Wall and dummy particles for a union of solid rectangles (x0, x1, y0, y1), m, and polygons ``extra``;
    ``faces``: per rectangle, the (x, y) of the faces its lattice is laid from (geometry.solid_layout).

    Returns (pos (n, 2), kind (n,) int8).
    """
    polys = [geo.rectangle(*r) for r in rects] + [np.asarray(v, float) for v in extra]
    f = (list(faces) if faces is not None else [None] * len(rects)) + [None] * len(extra)
    return geo.solid_particles(polys, l0, wall_layers, dummy_layers, f)


def user_solids(cfg) -> list:
    """The ``[[scene.solids]]`` of the config as geometry.Solid objects."""
    return [geo.Solid(sd.name, geo.closed(sd.polygon), bool(sd.force or sd.bridge_part), user=True,
                      bridge=bool(sd.bridge_part)) for sd in cfg.scene.solids]


def _finish_solids(sc: Scene, cfg) -> Scene:
    """Attach the user's solids to a built scene and the face elements of those that report a force; for a
    bridge with drawn parts, the column where discharge under and over it is measured."""
    sc.polygons = user_solids(cfg)
    allp = [geo.rectangle(*r) for r in sc.solids] + [s.vertices for s in sc.polygons]
    for s in sc.polygons:
        if s.force:
            s.faces = geo.face_weights(s.vertices, sc.pos, sc.kind, [p for p in allp if p is not s.vertices],
                                       cfg.particles.l0)
    parts = [s for s in sc.polygons if s.bridge]
    if parts and cfg.scene.type == "channel":
        sc.info["bridge"] = _bridge_column(cfg, sc, parts)
        sc.info["bridge_parts"] = ([("deck",)] if cfg.scene.bridge.enabled else []) + [(s.name,) for s in parts]
    sc.info["notes"] = built_notes(cfg, sc)
    return sc


def _bridge_column(cfg, sc, parts) -> tuple:
    """(x0, x1, y0, y1) for the discharge series of a bridge with drawn parts: x0, x1 the bridge's extent (its
    middle metre is measured), y0, y1 the lowest and highest face of the bridge's particles in that metre."""
    from ..events import bridge_deck

    d = bridge_deck(cfg)
    l0 = cfg.particles.l0
    xm = 0.5 * (d.x0 + d.x1)
    col = (sc.pos[:, 0] >= xm - 0.5) & (sc.pos[:, 0] < xm + 0.5) & ((sc.kind == WALL) | (sc.kind == DUMMY))
    mine = np.zeros(len(sc.pos), bool)
    sel = np.flatnonzero(col)
    polys = [s.vertices for s in parts]
    if cfg.scene.bridge.enabled:
        polys.append(geo.rectangle(*sc.info["bridge_rect"]))
    for v in polys:
        mine[sel[geo.inside(v, sc.pos[sel])]] = True
    if not mine.any():
        return d.x0, d.x1, d.y_under, d.y_top
    y = sc.pos[mine, 1]
    return d.x0, d.x1, float(y.min() - 0.5 * l0), float(y.max() + 0.5 * l0)


def built_notes(cfg, sc) -> list:
    """Lines for ``check`` and ``run``: where a face of the deck or of a drawn rectangle was built elsewhere than
    the config puts it (a length or thickness that is no whole number of l0: the face opposite the one the
    lattice is laid from moves to the nearest row), and where a part is thinner than its wall and dummy layers."""
    l0 = cfg.particles.l0
    nl = cfg.particles.wall_layers + cfg.particles.dummy_layers
    solid = (sc.kind == WALL) | (sc.kind == DUMMY)
    sp = sc.pos[solid]
    items = []
    br = sc.info.get("bridge_rect")
    if br is not None:
        items.append(("scene.bridge", br))
    for i, s in enumerate(sc.polygons, 1):
        r = geo.as_rectangle(s.vertices)
        if r is not None:
            items.append((f"scene.solids[{i}] ({s.name})", r))
    out = []
    for key, (x0, x1, y0, y1) in items:
        own = sp[geo.inside(geo.rectangle(x0, x1, y0, y1), sp)]
        if len(own) == 0:
            out.append(f"{key}: x {x0:g} to {x1:g}, y {y0:g} to {y1:g} m holds no particle (thinner than l0 = "
                       f"{l0:g} m)")
            continue
        bx0, bx1 = own[:, 0].min() - 0.5 * l0, own[:, 0].max() + 0.5 * l0
        by0, by1 = own[:, 1].min() - 0.5 * l0, own[:, 1].max() + 0.5 * l0
        tol = 1e-6 * l0
        xm, ym = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        others = [geo.rectangle(*r) for r in sc.solids if tuple(r) != (x0, x1, y0, y1)] + [
            w.vertices for w in sc.polygons if geo.as_rectangle(w.vertices) != (x0, x1, y0, y1)]
        moved = False
        for asked, built, probe in ((x0, bx0, (x0 - 0.25 * l0, ym)), (x1, bx1, (x1 + 0.25 * l0, ym)),
                                    (y0, by0, (xm, y0 - 0.25 * l0)), (y1, by1, (xm, y1 + 0.25 * l0))):
            wet = not any(geo.inside(w, np.array([probe]))[0] for w in others)
            moved |= wet and abs(built - asked) > tol
        if moved:
            out.append(f"{key}: built at x {bx0:.6g} to {bx1:.6g}, y {by0:.6g} to {by1:.6g} m (the config gives "
                       f"x {x0:g} to {x1:g}, y {y0:g} to {y1:g} m; a face whose distance from the opposite one is "
                       f"no whole number of l0 = {l0:g} m moves to the nearest particle row)")
        thin = min(x1 - x0, y1 - y0)
        if key == "scene.bridge" and thin < nl * l0 - tol:  # (a drawn solid that thin is refused by check)
            out.append(f"{key}: {thin:g} m thick, thinner than (particles.wall_layers + particles.dummy_layers) "
                       f"l0 = {nl * l0:g} m: built with {int(round(min(bx1 - bx0, by1 - by0) / l0))} particle rows "
                       "across; where water lies on both sides its particles see through the part")
    return out


def gravity_vector(g: float, slope: float) -> tuple[float, float]:
    """Gravity in the bed-aligned frame: x down the bed, y normal to it (mps_methods.md section 5)."""
    th = math.atan(slope)
    return g * math.sin(th), -g * math.cos(th)


def build(cfg) -> Scene:
    if cfg.scene.dimension == 3:
        if cfg.scene.type == "channel":
            from .channel3d import build_channel3d

            return build_channel3d(cfg)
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
    wpos, wkind = solid_particles(rects, l0, cfg.particles.wall_layers, cfg.particles.dummy_layers, users,
                                  tank_faces(cfg))
    fpos = fluid_block(0.0, t.fluid_width, 0.0, t.fluid_height, l0)
    # the water fills the tank around the walls and the user's solids
    fpos = fpos[geo.clear_of_solids(fpos, [geo.rectangle(*r) for r in rects] + users, wpos, l0)]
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


def _add_timbers(cfg, fpos, u0):
    """Timber particles and bodies; removes the fluid they occupy. Returns (fpos, [(pos, q0, centre, tb, vel)])."""
    l0 = cfg.particles.l0
    out = []
    keep = np.ones(len(fpos), bool)
    for tb in cfg.scene.timbers:
        tp, q0, centre, tv = timber_particles(tb, l0, u0)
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
    wpos, wkind = solid_particles(rects, l0, wl, dl, users, lay["faces"])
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
    # the water fills the channel around the deck, the weir and the user's solids
    fpos = fpos[geo.clear_of_solids(fpos, [geo.rectangle(*r) for r in rects] + users, wpos, l0)]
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
        # (rows lie at the soffit and upstream face + l0 / 2; the top and downstream rows within l0 of theirs)
        e = 1e-6 * l0
        outer = (p[:, 1] < y0 + l0) | (p[:, 1] > y1 - l0 - e) | (p[:, 0] < x0 + l0) | (p[:, 0] > x1 - l0 - e)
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
              "bridge": bridge_rect, "bridge_rect": bridge_rect, "weir_x": L if o.enabled else None,
              "x_remove": x_remove},
    ), cfg)
