"""What the 3-D scenes share (the tank, :mod:`mpsflood.scene.tank3d`; the channel, :mod:`mpsflood.scene.channel3d`):
the cubic lattice, boxes, the wall and dummy layers, the timbers' particles and bodies, their afloat height and
their checks."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..shapes import check_timber_shape


def lattice(lo, hi, l0):
    """Lattice coordinates (i + 1/2) l0 inside [lo, hi) (as geometry.lattice)."""
    i0 = math.floor(lo / l0 + 1e-9)
    i1 = math.ceil(hi / l0 - 1e-9)
    return (np.arange(i0, i1) + 0.5) * l0


def grid_points(xs, ys, zs) -> np.ndarray:
    """The (n, 3) points of the lattice xs x ys x zs, x slowest, z fastest."""
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])


def in_box(pts, box):
    (x0, x1), (y0, y1), (z0, z1) = box
    return ((pts[..., 0] > x0) & (pts[..., 0] < x1) & (pts[..., 1] > y0) & (pts[..., 1] < y1)
            & (pts[..., 2] > z0) & (pts[..., 2] < z1))


DEFAULT_WIDTH = 2.0  # m, scene.channel.width when not given


def width(cfg) -> float:
    w = cfg.scene.channel.width
    return DEFAULT_WIDTH if w is None else float(w)


def pier_boxes(cfg) -> list:
    """The piers' boxes ((x0, x1), (y0, y1), (z0, z1)), m: under the deck, from the bed to the soffit, centred
    along the deck; a round pier's is the square around its circle (its bounding box)."""
    b = cfg.scene.bridge
    out = []
    for pr in b.piers:
        ln = pr.width if pr.shape == "round" else (b.length if pr.length is None else pr.length)
        x0 = b.x + 0.5 * (b.length - ln)
        out.append(((x0, x0 + ln), (0.0, b.clearance), (pr.z - 0.5 * pr.width, pr.z + 0.5 * pr.width)))
    return out


def prisms(cfg) -> list:
    """The ``[[scene.solids]]`` of a 3-D scene as prisms: [(name, polygon (k, 2), (lo, hi), force, bridge_part,
    plan)]. An elevation solid (``plan = false``): the polygon in x-y extruded across over z = (lo, hi) (default:
    the channel's width or the tank's span); a plan solid: the polygon in x-z extruded upwards over y = (lo, hi)
    (default: from the bed's underside up to the deck's top in a channel with a bridge, else to the wall height;
    a tank: its floor to its height)."""
    from . import geometry as geo

    s = cfg.scene
    nl = cfg.particles.wall_layers + cfg.particles.dummy_layers
    th = (nl + 1) * cfg.particles.l0
    if s.type == "channel":
        across = (0.0, width(cfg))
        b = s.bridge
        up = (-th, b.clearance + b.thickness if b.enabled else s.channel.wall_height)
    else:
        across = (0.0, s.tank3d.span)
        up = (-th, s.tank.height)
    out = []
    for sd in s.solids:
        plan = bool(sd.plan)
        given = sd.y if plan else sd.z
        rng = tuple(given) if given is not None else (up if plan else across)
        out.append((sd.name, geo.closed(sd.polygon), rng, bool(sd.force), bool(sd.bridge_part), plan))
    return out


def prism_box(prism) -> tuple:
    """The bounding box ((x0, x1), (y0, y1), (z0, z1)) of a prism of :func:`prisms`."""
    _, poly, (lo, hi), _, _, plan = prism
    a, b = poly.min(axis=0), poly.max(axis=0)
    if plan:
        return (a[0], b[0]), (lo, hi), (a[1], b[1])
    return (a[0], b[0]), (a[1], b[1]), (lo, hi)


def in_prism(pts, prism) -> np.ndarray:
    """Points (..., 3) strictly inside a prism of :func:`prisms`: inside its polygon (in x-y, or in x-z for a plan
    solid) and strictly within its extrusion's range (z, or y)."""
    from . import geometry as geo

    _, poly, (lo, hi), _, _, plan = prism
    flat = pts.reshape(-1, 3)
    along, across = (1, (0, 2)) if plan else (2, (0, 1))
    out = (flat[:, along] > lo) & (flat[:, along] < hi)
    if out.any():
        out[out] = geo.inside(poly, flat[out][:, across])
    return out.reshape(pts.shape[:-1])


def face_normals(pos, idx, solid_at, l0) -> tuple[np.ndarray, np.ndarray]:
    """The exposed faces among the wall particles ``idx``: (their indices, outward normals (n, 3)). A face particle
    has a lattice neighbour one l0 outwards along an axis in no solid (``solid_at(q)``: points (n, 3) -> bool);
    one on an edge has the sum of its faces' normals (each face element l0^2)."""
    p = pos[idx]
    nrm = np.zeros((len(idx), 3))
    for a in range(3):
        for sgn in (-1.0, 1.0):
            q = p.copy()
            q[:, a] += sgn * l0
            nrm[~solid_at(q), a] += sgn
    face = np.any(nrm != 0.0, axis=1)
    return idx[face], nrm[face]


def layer_depth(solid, n_layers):
    """Chessboard lattice distance of each solid point to the nearest open point, up to n_layers (0: open, or
    deeper)."""
    from scipy import ndimage

    depth = np.zeros(solid.shape, np.int8)
    cur = solid.copy()
    st = np.ones((3, 3, 3), bool)
    for layer in range(1, n_layers + 1):
        nxt = ndimage.binary_erosion(cur, structure=st, border_value=1)
        depth[cur & ~nxt] = layer
        cur = nxt
    return depth


def place_timbers(cfg, fpos, n_before, u_default=0.0):
    """The 3-D timbers' particles (after every other particle) and bodies; the water lattice points inside a
    timber or closer than l0 / 2 to one of its particles are removed. A timber without ``u`` starts at
    ``u_default`` (m/s), or at ``u_default(z)`` of its centre across when that is a function. Returns (fpos,
    timber positions, bodies)."""
    from scipy.spatial import cKDTree

    from .timbers import Body, inside, matrix_quat, timber_particles3d

    l0 = cfg.particles.l0
    keep = np.ones(len(fpos), bool)
    parts, bodies = [], []
    for tb in cfg.scene.timbers:
        centre = np.array([tb.x, tb.y, tb.z], float)
        tp, q0, rot, ax = timber_particles3d(tb, l0, centre)
        keep &= ~inside(tb, l0, centre, rot, fpos)
        if len(fpos):
            d, _ = cKDTree(tp).query(fpos, distance_upper_bound=0.5 * l0)
            keep &= ~np.isfinite(d)
        idx = np.arange(n_before, n_before + len(tp))
        n_before += len(tp)
        u = (u_default(tb.z) if callable(u_default) else u_default) if tb.u is None else tb.u
        bodies.append(Body(index=idx, q0=q0, centre=centre, quat=matrix_quat(rot), sg=float(tb.specific_gravity),
                             vel=np.array([u, tb.v, 0.0]), axis=ax))
        parts.append(tp)
    tpos = np.vstack(parts) if parts else np.zeros((0, 3))
    # the removed water shifts the timbers' indices down
    shift = int(np.count_nonzero(~keep))
    for b in bodies:
        b.index = b.index - shift
    return fpos[keep], tpos, bodies


def afloat_y3d(c, tb, surface=None) -> float:
    """The centroid y of a 3-D timber floating at its Archimedes draft in the undisturbed surface ``surface``
    (default scene.tank.fluid_height), as :func:`mpsflood.config.checks.afloat_y` in 2-D: the submerged share of
    its vertical particle extent is its specific gravity (a box: exact when level), or, for a round log whose axis is
    horizontal, the circular segment holding that share of the section's area; specific gravity 1 or more: on the
    floor (its lowest particle l0 / 2 above it). None for a round log with a tilted axis (give y)."""
    from ..shapes import segment_draft
    from .timbers import half_sizes, log_axis, orientation

    l0 = c.particles.l0
    rot = orientation(tb)
    hy = float(np.abs(rot[1]) @ half_sizes(tb, l0))
    if tb.specific_gravity >= 1.0:
        return hy + 0.5 * l0
    if tb.shape == "round":
        ax = 2 if log_axis(tb) == "z" else 0
        if abs(rot[1, ax]) > 1e-9:
            return None
        draft = segment_draft(tb.diameter, tb.specific_gravity)
    else:
        draft = tb.specific_gravity * 2 * hy
    if surface is None:
        surface = c.scene.tank.fluid_height
    return max(surface - draft + hy, hy + 0.5 * l0)


def check_timbers_in(c, surface, lim, boxes, where, z_default) -> None:
    """The [[scene.timbers]] of a 3-D scene: sizes against l0, the afloat y (in the surface at height
    ``surface``), each inside the limits ``lim`` ((x0, x1), (y0, y1), (z0, z1)) of the tank or channel
    (``where``), clear of the solid ``boxes`` and of each other (their bounding boxes, at the particle extent)."""
    from .timbers import half_sizes, orientation

    s = c.scene
    l0 = c.particles.l0
    placed = []
    for i, tb in enumerate(s.timbers, 1):
        p = f"scene.timbers[{i}]"
        round_ = check_timber_shape(p, tb, "length, thickness and width")
        if round_ and tb.width is not None:
            raise ConfigError(f"{p}.width", f"got {tb.width:g}; allowed: only with shape = 'rectangle' (a round "
                              "timber has diameter and length)")
        sizes = (("diameter", 3), ("length", 2)) if round_ else (("length", 2), ("thickness", 2), ("width", 2))
        for key, k in sizes:
            v = tb.thickness if key == "width" and tb.width is None else tb[key]
            if v < k * l0 - 1e-12:
                raise ConfigError("particles.l0", f"got {l0:g}; allowed: at most 1/{k} of the {key} of {p} "
                                  f"({v:g} m), so the timber is at least {k} particles across")
        if tb["z"] is None:
            tb.set("z", z_default)
        if tb["y"] is None:
            y = afloat_y3d(c, tb, surface)
            if y is None:
                raise ConfigError(f"{p}.y", "missing with the log's axis tilted (roll or angle); allowed: a number "
                                  "in m (afloat needs a horizontal axis)")
            tb.set("y", y)
        h = np.abs(orientation(tb)) @ half_sizes(tb, l0)  # half extents of the rotated timber
        c0 = np.array([tb.x, tb.y, tb.z])
        for a, (ax, (lo, hi)) in enumerate(zip("xyz", lim, strict=True)):
            if 2.0 * h[a] > hi - lo + 1e-9:
                raise ConfigError(f"{p}.{ax}", f"got {c0[a]:g}; allowed: none, the timber spans {2.0 * h[a]:g} m "
                                  f"along {ax}, more than the {where}'s {hi - lo:g} m (make it smaller or turn it)")
            if c0[a] - h[a] < lo - 1e-9 or c0[a] + h[a] > hi + 1e-9:
                raise ConfigError(f"{p}.{ax}", f"got {c0[a]:g}; allowed: the timber inside the {where}, "
                                  f"{lo + h[a]:g} <= {ax} <= {hi - h[a]:g} m")
        for k, b in enumerate(boxes):
            if all(c0[a] + h[a] > b[a][0] and c0[a] - h[a] < b[a][1] for a in range(3)):
                what = f"scene.boxes[{k + 1}]" if where == "tank" else "the deck and the piers"
                raise ConfigError(f"{p}.x", f"got {tb.x:g}; allowed: a timber clear of {what}")
        for k, (o, oh) in enumerate(placed):
            if np.all(np.abs(c0 - o) < h + oh - 1e-9):
                raise ConfigError(f"{p}.x", f"got {tb.x:g} (y = {tb.y:g}, z = {tb.z:g}); allowed: a timber clear "
                                  f"of scene.timbers[{k + 1}]; their bounding boxes overlap")
        placed.append((c0, h))
