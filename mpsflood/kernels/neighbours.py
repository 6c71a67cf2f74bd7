"""Cell-linked neighbour search producing a compressed (CSR) neighbour list, in two or three dimensions.

The list holds, for every active particle i, the active particles j != i with |r_j - r_i| < radius at the
positions given. Kernels that use it clamp their weight to zero beyond their own radius, so a list built with a
skin stays valid while no two particles can have closed on each other by the skin (:func:`pair_closing_bound`).

Cells are radius / SUB wide, numbered x fastest, then y, then z (in 3-D), so that a row of cells along x is one
contiguous run of cell-sorted particles and the (2 SUB + 1)^(d - 1) runs of a particle's stencil are read in
order. Each kernel that reads coordinates is written once for any dimension (``@by_dim``, as in
:mod:`.mps`); a 2-D search is the 3-D one with one layer of cells across. Axes: x along, y up, z across.
"""

from __future__ import annotations

# the @by_dim kernels here compile under a name of their own per dimension (jit.distinct_symbol, December 25,
# 2026); the edit of this module at that change also dropped its numba cache, compiled under the old names
import numpy as np

from .jit import CHUNKS, by_dim, chunk_rows, jit, pjit, prange

NBR_DTYPE = np.uint32  # neighbour indices: unsigned, so kernels gather without numba's wrap-around test
SUB = 2  # cells are radius / SUB wide and the search spans SUB cells each way: (2 SUB + 1)^2 / SUB^2 radius^2 of
#          candidates in 2-D (6.25 at 2, against 9 with cells one radius wide)
# m: the run cuts' margin over rounding (coordinates up to 1e4 m, the soluble wall's block upstream, round at
# about 2e-12 m)
SLACK = 1e-9


@by_dim
def bin_particles(D):
    """Counting sort of the active particles by cell; ``lo`` (3,) the grid's corner, ``nc`` (3,) its cells per
    axis (one across in 2-D).

    Out: ``cell_of[i]`` (-1 when inactive), ``order`` (particle indices sorted by cell; the active ones first),
    ``cell_start`` (nx ny nz + 1 offsets into ``order``)."""
    @jit
    def kernel(pos, active, cell, lo, nc, cell_of, order, cell_start):
        n = pos.shape[0]
        ncell = nc[0] * nc[1] * nc[2]
        counts = np.zeros(ncell + 1, np.int64)
        for i in range(n):
            if active[i]:
                c = 0
                for a in range(D - 1, -1, -1):
                    ca = min(max(int((pos[i, a] - lo[a]) / cell), 0), nc[a] - 1)
                    c = c * nc[a] + ca
                cell_of[i] = c
                counts[c + 1] += 1
            else:
                cell_of[i] = -1
        for c in range(ncell):
            counts[c + 1] += counts[c]
        for c in range(ncell + 1):
            cell_start[c] = counts[c]
        fill = counts[:ncell].copy()
        for i in range(n):
            c = cell_of[i]
            if c >= 0:
                order[fill[c]] = i
                fill[c] += 1
    return kernel


@by_dim
def active_bounds(D):
    """(lo, hi), each (3,), over the active particles (0 along z in 2-D); lo > hi when none is active."""
    @jit
    def kernel(pos, active):
        lo = np.zeros(3)
        hi = np.zeros(3)
        for a in range(D):
            lo[a] = np.inf
            hi[a] = -np.inf
        for i in range(pos.shape[0]):
            if active[i]:
                for a in range(D):
                    lo[a] = min(lo[a], pos[i, a])
                    hi[a] = max(hi[a], pos[i, a])
        return lo, hi
    return kernel


@by_dim
def fill_strided(D):
    """Neighbours of each particle that owns a row (``owner``) into its fixed-width slot of ``buf`` (``cap`` + 1
    entries from i (cap + 1)), in one pass; ``counts[i]`` gets their number, which may exceed ``cap`` (the caller
    then retries wider). Candidates come from the runs of cells along x around the particle's cell, one per row
    of cells ((2 SUB + 1)^(d - 1) of them at most). A run whose cells lie wholly beyond the radius in y (and z)
    is skipped, and each run is cut to the cells along x that the circle (sphere) reaches in it: the cuts are
    widened by ``SLACK`` and take the binning's rounding, so that they drop only particles the distance test
    rejects, and the list and its order are those of the full stencil. Branch-free: every candidate is written at
    the next free slot, clamped to the slot's last entry, and the slot is kept only if it is a neighbour."""
    @pjit
    def kernel(pos, spos, cell_of, order, cell_start, lo, cell, nc, r2max, owner, cap, buf, counts):
        n = pos.shape[0]
        nx, ny, nz = nc[0], nc[1], nc[2]
        for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
            i0_, i1_ = chunk_rows(n, s_)
            for i in range(i0_, i1_):
                c = cell_of[i]
                if c < 0 or not owner[i]:
                    counts[i] = 0
                    continue
                cx = c % nx
                cy = (c // nx) % ny
                cz = c // (nx * ny)
                x0 = max(cx - SUB, 0)
                x1 = min(cx + SUB, nx - 1)
                xi = pos[i, 0]
                yi = pos[i, 1]
                zi = pos[i, D - 1] if D == 3 else 0.0
                base = i * (cap + 1)
                k = 0
                for zz in range(max(cz - SUB, 0), min(cz + SUB, nz - 1) + 1):
                    gz = 0.0
                    if D == 3:
                        gz = max(lo[2] + zz * cell - zi, zi - (lo[2] + (zz + 1) * cell), 0.0)
                        gz = max(gz - SLACK, 0.0)
                    for yy in range(max(cy - SUB, 0), min(cy + SUB, ny - 1) + 1):
                        gy = max(lo[1] + yy * cell - yi, yi - (lo[1] + (yy + 1) * cell), 0.0)
                        gy = max(gy - SLACK, 0.0)
                        d2 = gy * gy + gz * gz
                        if d2 >= r2max:
                            continue
                        xa, xb = x0, x1
                        if D == 3:  # in 2-D the stencil's runs are 5 cells long and the cut does not pay
                            half = np.sqrt(r2max - d2) + SLACK
                            xa = max(x0, min(max(int((xi - half - lo[0]) / cell), 0), nx - 1))
                            xb = min(x1, min(max(int((xi + half - lo[0]) / cell), 0), nx - 1))
                        row = (zz * ny + yy) * nx
                        for s in range(cell_start[row + xa], cell_start[row + xb + 1]):
                            j = order[s]
                            # from the particle's coordinates held in registers: read again from pos after each
                            # write to buf (which numba cannot prove apart), they cost 2-D 20 % of the pass
                            rx = spos[s, 0] - xi
                            ry = spos[s, 1] - yi
                            r2 = rx * rx + ry * ry
                            if D == 3:
                                rz = spos[s, 2] - zi
                                r2 += rz * rz
                            buf[base + min(k, cap)] = j
                            k += (r2 < r2max) & (j != i)
                counts[i] = k
    return kernel


@pjit
def compact_rows(buf, cap, start, nbr):
    """nbr[start[i]:start[i + 1]] = the first entries of particle i's slot of ``buf``."""
    n = start.shape[0] - 1
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(n, s_)
        for i in range(i0_, i1_):
            base = i * (cap + 1)
            k0 = start[i]
            for t in range(start[i + 1] - k0):
                nbr[k0 + t] = buf[base + t]


def grown(work: dict, key: str, size: int, dtype):
    """The first ``size`` entries of the array ``work[key]`` (storage kept between builds or steps), replaced by
    one an eighth larger when too short. The dict's reference to the old array is dropped before the new one is
    made; the caller drops its own views (the old array is freed when the last goes)."""
    a = work.get(key)
    if a is None or a.shape[0] < size:
        work[key] = None
        a = work[key] = np.empty(size + size // 8, dtype)
    return a[:size]


def build(pos: np.ndarray, active: np.ndarray, radius: float, owner: np.ndarray | None = None
          ) -> tuple[np.ndarray, np.ndarray]:
    """Neighbour list of the active particles within ``radius`` (m); ``pos`` (N, 2) or (N, 3).

    ``owner`` (default: ``active``) says which active particles get a row of their own; the others (dummy
    particles, which only ever appear as neighbours) get an empty row but are still found as neighbours.

    Returns ``(start, nbr)``: the neighbours of i are ``nbr[start[i]:start[i + 1]]`` (start int64; nbr uint32,
    so that kernels index with it without numba's negative-index wrap-around, and the list is half the bytes).
    """
    return build_sized(pos, active, radius, owner)[:2]


def build_sized(pos, active, radius, owner=None, cap: int = 64, work=None):
    """:func:`build` with a first guess ``cap`` of the most neighbours of a particle; returns (start, nbr, most),
    ``most`` the most found (a good guess for the next build). ``work``, a dict kept by the caller, holds the
    strided buffer and the list's storage between calls (grown, never shrunk), so that a run does not fault in
    fresh ones, a hundred megabytes and more each in a large 3-D scene, at every build: ``nbr`` is then a view of
    that storage, overwritten by the next call with the same ``work``."""
    n, dim = pos.shape
    start = np.zeros(n + 1, np.int64)
    lo, hi = active_bounds(pos, active)
    if not lo[0] <= hi[0]:  # no active particle
        return start, np.zeros(0, NBR_DTYPE), 0
    cell = radius / SUB
    nc = np.ones(3, np.int64)
    for a in range(dim):
        lo[a] -= 1e-9
        nc[a] = max(int((hi[a] + 1e-9 - lo[a]) / cell) + 1, 1)
    cell_of = np.empty(n, np.int64)
    order = np.empty(n, np.int64)
    cell_start = np.empty(int(nc.prod()) + 1, np.int64)
    bin_particles(pos, active, cell, lo, nc, cell_of, order, cell_start)
    if owner is None:
        owner = active
    counts = np.empty(n, np.int64)
    spos = pos[order[: cell_start[-1]]]
    r2 = radius * radius
    cap = max(int(cap), 8)
    work = {} if work is None else work
    while True:  # one pass into fixed-width slots; wider and again in the rare case that one overflowed
        buf = grown(work, "buf", n * (cap + 1), NBR_DTYPE)
        fill_strided(pos, spos, cell_of, order, cell_start, lo, cell, nc, r2, owner, cap, buf, counts)
        most = int(counts.max())
        if most <= cap:
            break
        cap = int(most * 1.25) + 1
    np.cumsum(counts, out=start[1:])
    nbr = grown(work, "nbr", int(start[-1]), NBR_DTYPE)
    compact_rows(buf, cap, start, nbr)
    return start, nbr, most


@jit
def _shifted2(pos, ref, i, c, D):
    """|pos_i - ref_i - c|^2 over the first D axes (c (3,): 0 for the displacement itself)."""
    s = 0.0
    for a in range(D):
        e = pos[i, a] - ref[i, a] - c[a]
        s += e * e
    return s


@by_dim
def pair_closing_bound(D):
    """A bound on how much any two active particles can have closed on each other since the build (m): the
    particles that have not moved (walls, dummies: displacement exactly 0) close on nothing among themselves and
    on a moving one by its own displacement, at most ``max |d_i|``; two moving ones by |d_i - d_j| <= |d_i - c| +
    |d_j - c| for any c, taken as the centre of the moving particles' displacements' box, so at most ``2 max |d_i -
    c|``. Returns the larger of the two. A stream that moves as one (a channel, a sloshing tank) closes on itself
    by the spread of its displacements, not by their size: against the plain bound 2 max |d_i| this one is at
    most as large, and about half as large where the walls are the nearest thing the water closes on."""
    @jit
    def kernel(pos, ref, active):
        zero = np.zeros(3)
        lo = np.full(3, np.inf)
        hi = np.full(3, -np.inf)
        dmax = 0.0
        for i in range(pos.shape[0]):  # the largest displacement, and the box of the moving particles'
            if active[i]:
                d = _shifted2(pos, ref, i, zero, D)
                if d > 0.0:
                    dmax = max(dmax, d)
                    for a in range(D):
                        lo[a] = min(lo[a], pos[i, a] - ref[i, a])
                        hi[a] = max(hi[a], pos[i, a] - ref[i, a])
        if dmax == 0.0:
            return 0.0
        c = np.zeros(3)  # (axes past D stay 0: their box is empty)
        for a in range(D):
            c[a] = 0.5 * (lo[a] + hi[a])
        spread = 0.0
        for i in range(pos.shape[0]):  # their largest distance from its centre
            if active[i] and _shifted2(pos, ref, i, zero, D) > 0.0:
                spread = max(spread, _shifted2(pos, ref, i, c, D))
        return max(np.sqrt(dmax), 2.0 * np.sqrt(spread))
    return kernel


class VerletList:
    """A neighbour list with a skin, rebuilt only when needed, in either dimension.

    Built with radius ``rmax + skin``: a pair left out was at least that far apart, so the list stays valid while
    no two active particles can have closed on each other by the skin since the build
    (:func:`pair_closing_bound`: a moving particle on a still wall by its own displacement, two moving ones by
    the spread of their displacements; before December 25, 2026 the plainer bound of every particle within
    ``skin / 2`` of where it was, which rebuilt a list about 1.5 times as often in a stream: docs/performance.md).
    The caller checks ``valid`` before each use at new positions and calls ``build`` when it is not; the active
    set is the caller's and may only change at a build. The strided buffer and the list's storage are kept between
    builds (``nbr`` is overwritten by the next build).
    """

    def __init__(self, rmax: float, skin: float, cap: int = 64):
        self.rmax = rmax
        self.skin = skin
        self.start = None
        self.nbr = None
        self._ref = None
        self._active = None
        self.builds = 0
        self._cap = cap  # first guess of the most neighbours of a particle (the last build's most, plus a margin)
        self._work = {}

    def valid(self, pos) -> bool:
        """No two active particles can have closed on each other by the skin since the build."""
        return self.start is not None and pair_closing_bound(pos, self._ref, self._active) < self.skin

    def invalidate(self) -> None:
        self.start = None

    def build(self, pos, active, owner=None):
        self.nbr = None  # its storage may be replaced by a larger one
        self.start, self.nbr, most = build_sized(pos, active, self.rmax + self.skin, owner, self._cap, self._work)
        self._cap = most + most // 8 + 2
        if self._ref is None or self._ref.shape != pos.shape:
            self._ref = pos.copy()
        else:
            self._ref[:] = pos
        self._active = active
        self.builds += 1
        return self.start, self.nbr
