"""Solids as polygons on the particle lattice: wall and dummy layers by distance from the boundary.

Every scene uses one square lattice of spacing l0 whose cell centres sit at ((i + 1/2) l0, (j + 1/2) l0). A
solid is a closed polygon (metres, the scene frame). Its particles are the lattice points strictly inside the
union of all solids of the scene; each is classed by its distance to the open space (the lattice points outside
every solid), measured on the lattice in the chessboard (L-infinity) metric: a point k steps from the nearest
open point is in layer k. Layers 1..wall_layers are wall particles (they enter the pressure solve), the next
dummy_layers are dummies (number density only), deeper points are left out.

Why the chessboard metric: a solid point that some fluid particle can see lies within re of an open point in
the Euclidean metric, and the chessboard distance never exceeds the Euclidean one, so every solid point within
(wall_layers + dummy_layers) l0 >= re of the water is kept: a sharp corner or a sloping face has its full wall
and dummies behind it (at a concave corner or a 45 degree face a few more than strictly needed). For unions of
lattice-aligned rectangles it is the erosion the scene builders used before polygons, so the paper's scenes
keep exactly their particles (tests/test_geometry.py).

Pure numpy; nothing here is compiled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from ..kinds import DUMMY, WALL


@dataclass
class Solid:
    """A closed polygon (n, 2), m; ``force``: report the pressure force on it; ``user``: drawn in the config."""

    name: str
    vertices: np.ndarray
    force: bool = False
    user: bool = False
    bridge: bool = False  # a part of the bridge (bridge_part): its force is summed into the bridge force
    faces: dict = field(default_factory=dict)  # filled by face_weights: {"index", "weight"}


def rectangle(x0, x1, y0, y1) -> np.ndarray:
    """The corners of an axis-aligned rectangle, counter-clockwise."""
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)


def as_rectangle(v: np.ndarray):
    """(x0, x1, y0, y1) when the polygon is an axis-aligned rectangle, else None."""
    v = np.asarray(v, float)
    if len(v) != 4:
        return None
    xs, ys = np.unique(v[:, 0]), np.unique(v[:, 1])
    if len(xs) != 2 or len(ys) != 2:
        return None
    for k in range(4):  # every edge axis-parallel
        a, b = v[k], v[(k + 1) % 4]
        if a[0] != b[0] and a[1] != b[1]:
            return None
    return float(xs[0]), float(xs[1]), float(ys[0]), float(ys[1])


# --- polygon primitives --------------------------------------------------------------------------------------
def signed_area(v) -> float:
    v = np.asarray(v, float)
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def inside(v, pts) -> np.ndarray:
    """Points (m, 2) strictly inside the polygon v (n, 2): the even-odd crossing rule, with points on the
    boundary (within 1e-9 of the polygon's size) outside. One test for rectangles and polygons alike."""
    pts = np.asarray(pts, float)
    v = np.asarray(v, float)
    r = as_rectangle(v)
    if r is not None:  # the same rule, in closed form
        x0, x1, y0, y1 = r
        return (pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 1] > y0) & (pts[:, 1] < y1)
    x, y = pts[:, 0], pts[:, 1]
    res = np.zeros(len(pts), bool)
    for k in range(len(v)):
        (xa, ya), (xb, yb) = v[k], v[(k + 1) % len(v)]
        if ya == yb:
            continue
        cross = (ya > y) != (yb > y)
        xc = xa + (y - ya) * (xb - xa) / (yb - ya)
        res ^= cross & (x < xc)
    if res.any():
        tol = 1e-9 * max(float(np.ptp(v[:, 0])), float(np.ptp(v[:, 1])), 1e-300)
        sel = np.flatnonzero(res)
        res[sel[boundary_distance(v, pts[sel]) <= tol]] = False
    return res


def in_union(polys, pts, eps) -> np.ndarray:
    """Points (m, 2) of the solid made by the union of polygons: strictly inside one of them, or on a face where
    solids meet (every one of four diagonal probes ``eps`` away strictly inside some polygon), so two solids that
    touch or overlap are one solid with no slot along their seam."""
    pts = np.asarray(pts, float)
    polys = [np.asarray(v, float) for v in polys]
    res = np.zeros(len(pts), bool)
    for v in polys:
        res |= inside(v, pts)
    rest = np.flatnonzero(~res)
    if len(rest) == 0 or len(polys) < 2:
        return res
    on = np.zeros(len(rest), bool)
    q = pts[rest]
    for v in polys:
        lo, hi = v.min(axis=0) - eps, v.max(axis=0) + eps
        box = np.flatnonzero((q[:, 0] >= lo[0]) & (q[:, 0] <= hi[0]) & (q[:, 1] >= lo[1]) & (q[:, 1] <= hi[1]))
        if len(box):
            on[box[boundary_distance(v, q[box]) <= eps]] = True
    cand = rest[on]
    if len(cand) == 0:
        return res
    ok = np.ones(len(cand), bool)
    for dx, dy in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        q = pts[cand] + eps * np.array([dx, dy], float)
        hit = np.zeros(len(cand), bool)
        for v in polys:
            hit |= inside(v, q)
        ok &= hit
    res[cand[ok]] = True
    return res


def boundary_distance(v, pts) -> np.ndarray:
    """Euclidean distance of points (m, 2) from the polygon's boundary, m."""
    v = np.asarray(v, float)
    pts = np.asarray(pts, float)
    d = np.full(len(pts), np.inf)
    for k in range(len(v)):
        a, b = v[k], v[(k + 1) % len(v)]
        d = np.minimum(d, _seg_dist(pts, a, b))
    return d


def _closest(pts, a, ab, L2):
    """The point of segment a + t ab (t in [0, 1], |ab|^2 = L2 > 0) nearest to each of pts, and its distance."""
    t = np.clip(((pts - a) @ ab) / L2, 0.0, 1.0)
    q = a + t[:, None] * ab
    return q, np.hypot(pts[:, 0] - q[:, 0], pts[:, 1] - q[:, 1])


def _seg_dist(pts, a, b):
    ab = b - a
    L2 = float(ab @ ab)
    if L2 > 0:
        return _closest(pts, a, ab, L2)[1]
    return np.hypot(pts[:, 0] - a[0], pts[:, 1] - a[1])


def _edges(v):
    """The polygon's edges of non-zero length, each as (a, ab, L, outward unit normal)."""
    sign = 1.0 if signed_area(v) > 0 else -1.0
    for k in range(len(v)):
        a, b = v[k], v[(k + 1) % len(v)]
        ab = b - a
        L = math.hypot(*ab)
        if L == 0:
            continue
        yield a, ab, L, np.array([ab[1], -ab[0]]) / L * sign


def nearest_on_boundary(v, pts):
    """For each point, the nearest boundary point (m, 2) and that edge's outward unit normal (m, 2)."""
    v = np.asarray(v, float)
    pts = np.asarray(pts, float)
    best = np.full(len(pts), np.inf)
    q_out = np.zeros_like(pts)
    n_out = np.zeros_like(pts)
    for a, ab, L, nrm in _edges(v):
        q, d = _closest(pts, a, ab, L * L)
        sel = d < best
        best[sel] = d[sel]
        q_out[sel] = q[sel]
        n_out[sel] = nrm
    return q_out, n_out


def _segments_cross(p1, p2, p3, p4) -> bool:
    """Do the closed segments p1p2 and p3p4 intersect (touching included)?"""
    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 0 if abs(v) < 1e-12 else (1 if v > 0 else -1)

    def on(a, b, c):
        return min(a[0], b[0]) - 1e-12 <= c[0] <= max(a[0], b[0]) + 1e-12 and \
            min(a[1], b[1]) - 1e-12 <= c[1] <= max(a[1], b[1]) + 1e-12

    o1, o2, o3, o4 = orient(p1, p2, p3), orient(p1, p2, p4), orient(p3, p4, p1), orient(p3, p4, p2)
    if o1 != o2 and o3 != o4:
        return True
    return (o1 == 0 and on(p1, p2, p3)) or (o2 == 0 and on(p1, p2, p4)) or (o3 == 0 and on(p3, p4, p1)) or \
        (o4 == 0 and on(p3, p4, p2))


def self_intersection(v):
    """The first pair of non-adjacent edges (i, j) that meet, or None."""
    n = len(v)
    for i in range(n):
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue
            if _segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]):
                return i, j
    return None


def polygon_distance(a, b) -> float:
    """Distance between two polygons (0 when they overlap or touch)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    for i in range(len(a)):
        for j in range(len(b)):
            if _segments_cross(a[i], a[(i + 1) % len(a)], b[j], b[(j + 1) % len(b)]):
                return 0.0
    if inside(a, b[:1]).any() or inside(b, a[:1]).any():
        return 0.0
    return float(min(boundary_distance(a, b).min(), boundary_distance(b, a).min()))


# --- the lattice ----------------------------------------------------------------------------------------------
def lattice(x0, x1, y0, y1, l0):
    """Cell centres of the global lattice inside [x0, x1) x [y0, y1)."""
    i0 = math.floor(x0 / l0 + 1e-9)
    i1 = math.ceil(x1 / l0 - 1e-9)
    j0 = math.floor(y0 / l0 + 1e-9)
    j1 = math.ceil(y1 / l0 - 1e-9)
    xs = (np.arange(i0, i1) + 0.5) * l0
    ys = (np.arange(j0, j1) + 0.5) * l0
    return xs, ys


def fluid_block(x0, x1, y0, y1, l0):
    xs, ys = lattice(x0, x1, y0, y1, l0)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel()])


def closed(v) -> np.ndarray:
    """The polygon's vertices (n, 2) without a repeated first point at the end."""
    v = np.asarray(v, float)
    return v[:-1] if len(v) > 3 and np.allclose(v[0], v[-1]) else v


def _grid(polys, l0, margin_layers, window=None):
    if window is None:
        allv = np.vstack(polys)
        m = (margin_layers + 2) * l0
        xs, ys = lattice(allv[:, 0].min() - m, allv[:, 0].max() + m, allv[:, 1].min() - m, allv[:, 1].max() + m, l0)
    else:
        (xa, ya), (xb, yb) = window
        xs, ys = lattice(xa, xb, ya, yb, l0)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    solid = np.zeros(X.shape, bool)
    pts = np.column_stack([X.ravel(), Y.ravel()])
    for v in polys:
        solid |= inside(v, pts).reshape(X.shape)
    return X, Y, solid


def layer_depth(solid, n_layers):
    """Chessboard lattice distance of each solid point to the nearest open point (1 = next to it), up to
    n_layers; 0 for open points and for solid points deeper than n_layers."""
    depth = np.zeros(solid.shape, np.int64)
    cur = solid.copy()
    st = np.ones((3, 3), bool)
    for layer in range(1, n_layers + 1):
        nxt = ndimage.binary_erosion(cur, structure=st, border_value=1)
        depth[cur & ~nxt] = layer
        cur = nxt
    return depth


def _fraction(c, l0) -> float:
    """Where c falls between lattice lines, as a fraction of l0 in [0, 1) (0 within 1e-6 of a line)."""
    f = c / l0 - math.floor(c / l0 + 1e-9)
    return 0.0 if f < 1e-6 or f > 1 - 1e-6 else f


def lattice_offset(v, others, l0) -> tuple[float, float]:
    """The shift (fx, fy), in l0, of the solid's own lattice ((i + 1/2 + fx) l0, (j + 1/2 + fy) l0), so its wall
    rows lie at face + (k + 1/2) l0 from its lowest wet level face (a deck's soffit, a step's top) and its most
    upstream wet upright face (0, 0 for a solid whose faces lie on lattice lines). A face is wet where the
    point l0 / 4 outside its middle is in no other solid. Without a wet level (upright) face the shift in y (x)
    is 0: a sloping face is best built on the water's lattice, where no water point comes nearer than l0 to a
    solid point and none is left a void."""
    v = np.asarray(v, float)
    fy = fx = None
    best_y = best_x = math.inf
    for a_, ab, _len, nrm in _edges(v):
        mid = a_ + 0.5 * ab
        probe = (mid + 0.25 * l0 * nrm)[None, :]
        if any(inside(w, probe)[0] for w in others):
            continue
        if ab[1] == 0 and mid[1] < best_y:
            best_y, fy = mid[1], _fraction(mid[1], l0)
        if ab[0] == 0 and mid[0] < best_x:
            best_x, fx = mid[0], _fraction(mid[0], l0)
    # no level (upright) wet face: the water's own lattice in y (x), which keeps sloping faces gap-free
    return (0.0 if fx is None else fx), (0.0 if fy is None else fy)


def solid_layout(polys, l0, wall_layers, dummy_layers, faces=None):
    """Wall and dummy particles of the union of polygons, each solid on its own lattice (``lattice_offset``).

    Solids that share a lattice (all of them when every face lies on a lattice line, as in the paper's scenes)
    are built together: their lattice points in the union (``in_union``: seams between touching solids
    included) are classed by chessboard distance to the open lattice points (``layer_depth``). A solid on
    another lattice is built the same way on its own lattice (the union of all solids decides what is open), and
    keeps its points that lie in it, not strictly inside a solid built before it, and farther than l0 / 2 from
    every particle kept before it (a seam between two lattices). Returns (pos (n, 2), kind (n,) int8, owner
    (n,) int index of the polygon each particle was built for), the shared-lattice group with offset (0, 0)
    first, each group in lattice order (x major, then y). ``faces``: per polygon, None or the (x, y) of the
    upright and level face its lattice is laid from (the scene's own walls, bed and deck name theirs)."""
    nl = wall_layers + dummy_layers
    polys = [np.asarray(v, float) for v in polys]
    faces = faces or [None] * len(polys)
    offs = [lattice_offset(v, [w for w in polys if w is not v], l0) if f is None
            else (_fraction(f[0], l0), _fraction(f[1], l0)) for v, f in zip(polys, faces, strict=True)]
    groups, exact = {}, {}  # solids whose shifts agree to 1e-6 l0 share one lattice (1.05 and 41.35 m at 0.1 m)
    for i, o in enumerate(offs):
        key = (round(o[0], 6), round(o[1], 6))
        groups.setdefault(key, []).append(i)
        exact.setdefault(key, o)
    order = sorted(groups, key=lambda o: (o != (0.0, 0.0), min(groups[o])))
    eps = 1e-6 * l0
    out_pos, out_kind, out_owner = [], [], []
    done = []
    for o in order:
        members = groups[o]
        allv = np.vstack([polys[i] for i in members])
        m = (nl + 2) * l0
        fx, fy = exact[o]
        xs, ys = lattice(allv[:, 0].min() - m - fx * l0, allv[:, 0].max() + m - fx * l0,
                         allv[:, 1].min() - m - fy * l0, allv[:, 1].max() + m - fy * l0, l0)
        xs, ys = xs + fx * l0, ys + fy * l0
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        pts = np.column_stack([X.ravel(), Y.ravel()])
        lo, hi = pts.min(axis=0) - l0, pts.max(axis=0) + l0
        near = [v for v in polys if (v.max(axis=0) >= lo).all() and (v.min(axis=0) <= hi).all()]
        solid = in_union(near, pts, eps).reshape(X.shape)
        depth = layer_depth(solid, nl)
        keep = solid & (depth > 0)
        cand = np.flatnonzero(keep.ravel())
        cpos = pts[cand]
        owner = np.full(len(cand), -1, np.int64)
        for i in members:  # strictly inside one of the group's solids, else on a seam of one
            free = owner < 0
            owner[np.flatnonzero(free)[inside(polys[i], cpos[free])]] = i
        for i in members:
            free = np.flatnonzero(owner < 0)
            if len(free):
                owner[free[boundary_distance(polys[i], cpos[free]) <= eps]] = i
        ok = owner >= 0
        for j in done:
            ok &= ~inside(polys[j], cpos)
        if out_pos and ok.any():
            from scipy.spatial import cKDTree

            d, _ = cKDTree(np.vstack(out_pos)).query(cpos[ok], k=1)
            sel = np.flatnonzero(ok)
            ok[sel[d <= 0.5 * l0 + eps]] = False
        dk = depth.ravel()[cand][ok]
        out_pos.append(cpos[ok])
        out_kind.append(np.where(dk <= wall_layers, WALL, DUMMY).astype(np.int8))
        out_owner.append(owner[ok])
        done += members
    if not out_pos:
        return np.zeros((0, 2)), np.zeros(0, np.int8), np.zeros(0, np.int64)
    return np.vstack(out_pos), np.concatenate(out_kind), np.concatenate(out_owner)


def solid_particles(polys, l0, wall_layers, dummy_layers, faces=None):
    """Wall and dummy particles of a union of polygons (``solid_layout``). Returns (pos (n, 2), kind (n,) int8)."""
    pos, kind, _ = solid_layout(polys, l0, wall_layers, dummy_layers, faces)
    return pos, kind


def clear_of_solids(pts, polys, solid_pos=None, l0=None):
    """Mask of the lattice points the water may take: outside every polygon (``in_union``; a point on a face
    counts as the solid's where a solid particle is nearer than l0) and, given the solid particles, farther than
    l0 / 2 from each. At a face off the
    fluid's lattice the water row nearest it is the last one outside the face, so from it to the wall row
    (l0 / 2 inside the face) there is more than l0 / 2 and at most 3 l0 / 2, l0 on average; on the lattice,
    exactly l0 as before. Solid and water particles of the paper's scenes are
    points of one lattice, so no water particle comes closer than l0 to a solid particle and none is left a void
    (a rule by distance from the face would empty the lattice points beside a sloping face)."""
    keep = np.ones(len(pts), bool)
    if len(pts) == 0:
        return keep
    near_any = np.zeros(len(pts), bool)
    near_polys = []
    for v in polys:
        allv = np.asarray(v, float)
        near = ((pts[:, 0] >= allv[:, 0].min()) & (pts[:, 0] <= allv[:, 0].max())
                & (pts[:, 1] >= allv[:, 1].min()) & (pts[:, 1] <= allv[:, 1].max()))
        if near.any():
            near_any |= near
            near_polys.append(allv)
    if near_any.any():
        sel = np.flatnonzero(near_any)
        eps = 1e-6 * (l0 if l0 else max(float(np.ptp(np.vstack(near_polys))), 1.0) * 1e-3)
        out = in_union(near_polys, pts[sel], eps)
        if l0 and solid_pos is not None and len(solid_pos):
            # a point on a face is the solid's where a solid particle is nearer than l0 (an upright or level face
            # off the water's lattice: its wall row lies l0 / 2 inside); it stays water where the solid's points
            # are lattice neighbours (a sloping face through lattice points)
            on = np.zeros(len(sel), bool)
            for v in near_polys:
                on |= boundary_distance(v, pts[sel]) <= eps
            on &= ~out
            if on.any():
                from scipy.spatial import cKDTree

                d, _ = cKDTree(solid_pos).query(pts[sel[on]], k=1, distance_upper_bound=2 * l0)
                out[np.flatnonzero(on)[d < l0 * (1 - 1e-6)]] = True
        keep[sel[out]] = False
    if solid_pos is not None and len(solid_pos) and l0:
        from scipy.spatial import cKDTree

        sel = np.flatnonzero(keep)
        d, _ = cKDTree(solid_pos).query(pts[sel], k=1, distance_upper_bound=l0)
        keep[sel[d <= 0.5 * l0 * (1 + 1e-6)]] = False
    return keep


def thin_spot(poly_index, polys, l0, wall_layers, dummy_layers):
    """Where solid ``poly_index`` (within the union of ``polys``) is thinner than (wall_layers + dummy_layers) l0
    with water on both sides: (x, y, thickness m) of the thinnest place found, or None.

    From points every l0 / 2 along each wet edge (one whose outside is not inside another solid), a ray goes in
    along the edge's inward normal; the thickness there is where it first leaves the union of the solids
    (sampled every l0 / 4). Points within (wall_layers + dummy_layers) l0 of a vertex are not examined: a
    corner, however sharp, gets its layers from the distance rule and is not a plate.
    """
    nl = wall_layers + dummy_layers
    need = nl * l0
    v = np.asarray(polys[poly_index], float)
    others = [w for k, w in enumerate(polys) if k != poly_index]
    starts, inward = [], []
    for a, ab, L, nrm in _edges(v):
        if L <= 2 * need:
            continue
        t = np.arange(need, L - need + 1e-12, 0.5 * l0) / L
        starts.append(a + t[:, None] * ab)
        inward.append(np.tile(-nrm, (len(t), 1)))
    if not starts:
        return None
    p0 = np.vstack(starts)
    nin = np.vstack(inward)
    wet = np.ones(len(p0), bool)
    for w in others:
        wet &= ~inside(w, p0 - 0.25 * l0 * nin)
    p0, nin = p0[wet], nin[wet]
    if len(p0) == 0:
        return None
    steps = np.concatenate([np.arange(1, 4 * nl) * 0.25 * l0, [need - 0.01 * l0]])
    exit_at = np.full(len(p0), np.inf)
    for s_ in steps:
        q = p0 + s_ * nin
        out = ~inside(v, q)
        for w in others:
            out &= ~inside(w, q)
        exit_at = np.where(out & ~np.isfinite(exit_at), s_, exit_at)
    k = int(np.argmin(exit_at))
    if np.isfinite(exit_at[k]):
        c = p0[k] + 0.5 * exit_at[k] * nin[k]
        return float(c[0]), float(c[1]), float(exit_at[k])
    return None


def face_weights(v, pos, kind, solid_polys, l0):
    """Face elements of polygon v for its pressure force, the way the bridge deck's is taken (each face element
    carries the pressure of the outermost wall particle under it): for each wet face element (length <= l0
    along an edge, not inside another solid), the nearest outermost wall particle of v, the offset from that
    particle to the element's middle (m) and n ds (outward normal times length, m). See
    diagnostics.solid_force."""
    v = np.asarray(v, float)
    mids, nds = [], []
    for a, ab, L, nrm in _edges(v):
        m = max(int(math.ceil(L / l0 - 1e-9)), 1)
        t = (np.arange(m) + 0.5) / m
        mids.append(a + t[:, None] * ab)
        nds.append(np.tile(nrm * (L / m), (m, 1)))
    mids = np.vstack(mids)
    nds = np.vstack(nds)
    probe = mids + 0.5 * l0 * nds / np.hypot(nds[:, 0], nds[:, 1])[:, None]
    wet = np.ones(len(mids), bool)
    for w in solid_polys:
        wet &= ~inside(w, probe)
    mids, nds = mids[wet], nds[wet]
    walls = np.flatnonzero(kind == WALL)
    wp = pos[walls]
    own = inside(v, wp)
    walls, wp = walls[own], wp[own]
    if len(walls) == 0 or len(mids) == 0:
        return {"index": np.zeros(0, np.int64), "offset": np.zeros((0, 2)), "nds": np.zeros((0, 2))}
    i1 = np.empty(len(mids), np.int64)
    for s in range(len(mids)):
        i1[s] = walls[np.argmin(np.hypot(wp[:, 0] - mids[s, 0], wp[:, 1] - mids[s, 1]))]
    return {"index": i1, "offset": mids - pos[i1], "nds": nds}
