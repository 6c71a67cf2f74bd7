"""What the 3-D scenes share (the tank, :mod:`mpsflood.scene.tank3d`; the channel, :mod:`mpsflood.scene.channel3d`):
the cubic lattice, boxes, the wall and dummy layers, the timbers' particles and bodies, their afloat height and
their checks."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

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


@dataclass(frozen=True)
class Solid3D:
    """A drawn solid of a 3-D scene (``[[scene.solids]]``): an elevation polygon (x-y) extruded across over z =
    ``rng``, a plan polygon (x-z) extruded upwards over y = ``rng``, or a closed triangle mesh (``triangles``
    (T, 3, 3), m, in the scene frame). ``box``: its bounding box ((x0, x1), (y0, y1), (z0, z1))."""

    name: str
    force: bool
    bridge_part: bool
    box: tuple
    poly: np.ndarray | None = None
    rng: tuple = ()
    plan: bool = False
    triangles: np.ndarray | None = None

    def contains(self, pts) -> np.ndarray:
        """Points (..., 3) strictly inside the solid (a mesh: by the winding number, :func:`inside_mesh`)."""
        from . import geometry as geo

        flat = pts.reshape(-1, 3)
        (x0, x1), (y0, y1), (z0, z1) = self.box
        out = ((flat[:, 0] > x0) & (flat[:, 0] < x1) & (flat[:, 1] > y0) & (flat[:, 1] < y1) & (flat[:, 2] > z0)
               & (flat[:, 2] < z1))
        if out.any():
            if self.triangles is not None:
                out[out] = inside_mesh(self.triangles, flat[out])
            else:
                out[out] = geo.inside(self.poly, flat[out][:, [0, 2] if self.plan else [0, 1]])
        return out.reshape(pts.shape[:-1])


def inside_mesh(tri: np.ndarray, pts: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """Points (n, 3) inside the closed triangle mesh ``tri`` (T, 3, 3): the winding number, the sum of the solid
    angles of the triangles seen from the point over 4 pi (Van Oosterom and Strackee's formula), above one half.
    Exact for a watertight mesh of either orientation; a point on the surface counts as either."""
    out = np.zeros(len(pts), bool)
    for s in range(0, len(pts), chunk):
        p = pts[s:s + chunk, None, None, :]
        a, b, c = (tri[None, :, k, :] - p[:, :, 0, :] for k in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=-1) for v in (a, b, c))
        det = np.einsum("ntk,ntk->nt", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("ntk,ntk->nt", a, b) * lc + np.einsum("ntk,ntk->nt", a, c) * lb
               + np.einsum("ntk,ntk->nt", b, c) * la)
        w = np.arctan2(det, den).sum(axis=1) / (2.0 * np.pi)
        out[s:s + chunk] = np.abs(w) > 0.5
    return out


def load_mesh(path, scale: float = 1.0, up: str = "z", rotate=None, offset=None) -> np.ndarray:
    """:func:`_load_mesh`, read once per file version and placement (the checks, the layout, the outcomes and the
    build each ask for the solids)."""
    import os

    try:
        stamp = os.stat(path).st_mtime_ns
    except OSError:
        stamp = None
    return _load_mesh_cached(str(path), stamp, float(scale), up, None if rotate is None else tuple(rotate),
                             None if offset is None else tuple(offset)).copy()


@functools.lru_cache(maxsize=16)
def _load_mesh_cached(path, stamp, scale, up, rotate, offset):
    return _load_mesh(path, scale, up, rotate, offset)


def _load_mesh(path, scale: float = 1.0, up: str = "z", rotate=None, offset=None) -> np.ndarray:
    """The triangles (T, 3, 3) of a mesh file in the scene frame: read with trimesh, scaled by ``scale`` (the
    file's unit in m), its vertical axis ``up`` turned to y ('z': the file's (x, y, z) to (x, z, -y)), turned by
    ``rotate`` = [yaw, pitch, roll] (R = R_y(yaw) R_z(pitch) R_x(roll)) and moved to ``offset``. ValueError when the
    file cannot be read or the mesh is not watertight (a closed surface is what has an inside)."""
    try:
        import trimesh
    except ImportError:
        raise ValueError("needs the trimesh package to read a mesh: pip install 'mpsflood[mesh]'") from None
    from .timbers import euler_matrix

    try:
        m = trimesh.load(str(path), force="mesh")
    except Exception as e:  # trimesh raises many kinds for a file it cannot read
        raise ValueError(f"cannot read {path}: {e}") from None
    if len(m.faces) == 0:
        raise ValueError(f"{path} holds no triangles")
    if not m.is_watertight:
        raise ValueError(f"{path} is not watertight (its surface has holes or open edges, so it has no inside); "
                         "close it in the drawing (or trimesh's repair) first")
    v = np.asarray(m.vertices, float) * scale
    if up == "z":
        v = np.column_stack([v[:, 0], v[:, 2], -v[:, 1]])
    if rotate is not None:
        v = v @ euler_matrix(*rotate).T
    if offset is not None:
        v = v + np.asarray(offset, float)
    return v[np.asarray(m.faces)]


def mesh_path(cfg, name: str):
    """Where a solid's mesh file is: an absolute path as given; a relative one in the config's folder (a run
    file's: its folder), else the current folder, else the shipped configs' (``mpsflood run NAME``)."""
    from pathlib import Path

    from ..resources import configs

    p = Path(name)
    if p.is_absolute():
        return p
    tries = []
    own = getattr(cfg, "__dict__", {})  # a Config has its source; the parsed root Section its config_file
    src = own.get("source") or own.get("config_file")
    if src and not str(src).startswith("<"):
        tries.append(Path(src).parent / p)
    tries += [Path.cwd() / p, Path(str(configs().joinpath(name)))]
    return next((t for t in tries if t.is_file()), tries[0])


def mesh_sources(cfg) -> list:
    """The mesh files a scene's ``[[scene.solids]]`` read, for the run file (attribute ``mesh_sources``): per mesh
    solid its name, the path as given, the path it was read from and the file's SHA-256 and size, so that a rerun
    from the embedded config can be told whether it reads the same drawing. Empty for a scene without meshes."""
    import hashlib

    out = []
    for sd in cfg.scene.solids:
        if sd.mesh is None:
            continue
        path = mesh_path(cfg, sd.mesh)
        data = path.read_bytes() if path.is_file() else b""
        out.append({"solid": sd.name, "mesh": sd.mesh, "path": str(path.resolve()),
                    "sha256": hashlib.sha256(data).hexdigest() if data else "", "bytes": len(data)})
    return out


def mesh_changes(recorded: str, cfg) -> list:
    """What differs between the drawings a run read (its file's ``mesh_sources``, JSON) and those ``cfg`` reads
    now: one line per solid whose file is missing or whose content differs (by its SHA-256), or that reads no
    mesh now. The same content at another path is the same drawing and says nothing."""
    import json

    was = {m["solid"]: m for m in json.loads(recorded or "[]")}
    now = {m["solid"]: m for m in mesh_sources(cfg)}
    out = []
    for name, m in was.items():
        n = now.get(name)
        if n is None:
            out.append(f"solid {name!r} read {m['path']} then, and no mesh now")
        elif not n["sha256"]:
            out.append(f"solid {name!r}: its drawing {n['path']} is not found (the run read {m['path']})")
        elif n["sha256"] != m["sha256"]:
            out.append(f"solid {name!r}: {n['path']} is not the drawing the run read ({m['path']}, SHA-256 "
                       f"{m['sha256'][:12]}..., now {n['sha256'][:12]}...)")
    return out


def file_mesh_changes(path, cfg) -> list:
    """:func:`mesh_changes` between the drawings the run in file ``path`` read (its ``mesh_sources`` attribute) and
    those ``cfg`` reads now; empty when the file records none or cannot be read."""
    import netCDF4

    try:
        with netCDF4.Dataset(path) as ds:
            recorded = str(getattr(ds, "mesh_sources", ""))
    except OSError:
        return []
    return mesh_changes(recorded, cfg) if recorded else []


def prisms(cfg) -> list:
    """The ``[[scene.solids]]`` of a 3-D scene as :class:`Solid3D`: an elevation polygon extruded across over z
    (default: the channel's width or the tank's span); a plan polygon extruded upwards over y (default: from the
    bed's underside up to the deck's top in a channel with a bridge, else to the wall height; a tank: its floor to
    its height); a mesh from its file (relative to the config's folder)."""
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
    for i, sd in enumerate(s.solids, 1):
        common = {"name": sd.name, "force": bool(sd.force), "bridge_part": bool(sd.bridge_part)}
        if sd.mesh is not None:
            path = mesh_path(cfg, sd.mesh)
            try:
                tri = load_mesh(path, sd.scale, sd.up, sd.rotate, sd.offset)
            except ValueError as e:
                raise ConfigError(f"scene.solids[{i}].mesh", f"got {sd.mesh!r}: {e}") from None
            lo, hi = tri.reshape(-1, 3).min(axis=0), tri.reshape(-1, 3).max(axis=0)
            out.append(Solid3D(**common, box=tuple(zip(lo, hi, strict=True)), triangles=tri))
            continue
        poly = geo.closed(sd.polygon)
        plan = bool(sd.plan)
        given = sd.y if plan else sd.z
        rng = tuple(given) if given is not None else (up if plan else across)
        a, c = poly.min(axis=0), poly.max(axis=0)
        box = ((a[0], c[0]), rng, (a[1], c[1])) if plan else ((a[0], c[0]), (a[1], c[1]), rng)
        out.append(Solid3D(**common, box=box, poly=poly, rng=rng, plan=plan))
    return out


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


def part_forces(p, parts, l0, offsets=None, rho=1000.0, g=None) -> np.ndarray:
    """(n_parts, 3) pressure force on each part, N (:func:`mpsflood.diagnostics.face_force`, l0^2 a particle). A
    part with ``offsets`` (a drawn solid) takes each face particle's pressure carried to its face,
    p_face = max(p_i + rho g . offset, 0), as a 2-D drawn solid does (:func:`mpsflood.diagnostics.solid_force`)."""
    from ..diagnostics import face_force

    out = np.zeros((len(parts), 3))
    for k, (_, idx, nrm) in enumerate(parts):
        if not len(idx):
            continue
        off = offsets[k] if offsets is not None else None
        if off is None:
            out[k] = face_force(p, idx, nrm, l0 ** 2)
        else:
            pf = np.maximum(p[idx] + rho * (off @ np.asarray(g, float)), 0.0)
            out[k] = -(pf[:, None] * nrm).sum(axis=0) * l0 ** 2
    return out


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
