"""Cell-linked neighbour search producing a compressed (CSR) neighbour list.

The list holds, for every active particle i, the active particles j != i with |r_j - r_i| < radius at the
positions given. Kernels that use it clamp their weight to zero beyond their own radius, so a list built with a
skin stays valid while particles move less than half the skin.
"""

from __future__ import annotations

import numpy as np

from .jit import CHUNKS, chunk_rows, jit, pjit, prange

NBR_DTYPE = np.uint32  # neighbour indices: unsigned, so kernels gather without numba's wrap-around test
SUB = 2  # cells are radius / SUB wide and the search spans SUB cells each way: (2 SUB + 1)^2 / SUB^2 radius^2 of
#          candidates (6.25 at 2, against 9 with cells one radius wide)


@jit
def bin_particles(pos, active, cell, xmin, ymin, nx, ny, cell_of, order, cell_start):
    """Counting sort of the active particles by cell.

    Out: ``cell_of[i]`` (-1 when inactive), ``order`` (particle indices sorted by cell; the active ones first),
    ``cell_start`` (nx*ny + 1 offsets into ``order``).
    """
    n = pos.shape[0]
    ncell = nx * ny
    counts = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        if active[i]:
            cx = int((pos[i, 0] - xmin) / cell)
            cy = int((pos[i, 1] - ymin) / cell)
            cx = min(max(cx, 0), nx - 1)
            cy = min(max(cy, 0), ny - 1)
            c = cy * nx + cx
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


@jit
def _stencil(c, nx, ny):
    """The cells searched around cell c: columns x0..x1 and rows y0..y1 (SUB cells each way, clipped)."""
    cx = c % nx
    cy = c // nx
    return max(cx - SUB, 0), min(cx + SUB, nx - 1), max(cy - SUB, 0), min(cy + SUB, ny - 1)


@jit
def active_bounds(pos, active):
    """(xmin, ymin, xmax, ymax) over the active particles."""
    x0 = y0 = np.inf
    x1 = y1 = -np.inf
    for i in range(pos.shape[0]):
        if active[i]:
            x0 = min(x0, pos[i, 0])
            x1 = max(x1, pos[i, 0])
            y0 = min(y0, pos[i, 1])
            y1 = max(y1, pos[i, 1])
    return x0, y0, x1, y1


@pjit
def fill_strided(pos, spos, cell_of, order, cell_start, nx, ny, r2max, owner, cap, buf, counts):
    """Neighbours of each particle that owns a row (``owner``) into its fixed-width slot of ``buf`` (``cap`` + 1
    entries from i (cap + 1)), in one pass; ``counts[i]`` gets their number, which may exceed ``cap`` (the caller
    then retries wider). Candidates come from 2 SUB + 1 contiguous runs of cell-sorted particles (one per row of
    cells). Branch-free: every candidate is written at the next free slot, clamped to the slot's last entry, and
    the slot is kept only if it is a neighbour."""
    n = pos.shape[0]
    for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
        i0_, i1_ = chunk_rows(n, s_)
        for i in range(i0_, i1_):
            c = cell_of[i]
            if c < 0 or not owner[i]:
                counts[i] = 0
                continue
            x0, x1, y0, y1 = _stencil(c, nx, ny)
            xi = pos[i, 0]
            yi = pos[i, 1]
            base = i * (cap + 1)
            k = 0
            for yy in range(y0, y1 + 1):
                for s in range(cell_start[yy * nx + x0], cell_start[yy * nx + x1 + 1]):
                    j = order[s]
                    rx = spos[s, 0] - xi
                    ry = spos[s, 1] - yi
                    buf[base + min(k, cap)] = j
                    k += (rx * rx + ry * ry < r2max) & (j != i)
            counts[i] = k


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


def build(pos: np.ndarray, active: np.ndarray, radius: float, owner: np.ndarray | None = None
          ) -> tuple[np.ndarray, np.ndarray]:
    """Neighbour list of the active particles within ``radius`` (m).

    ``owner`` (default: ``active``) says which active particles get a row of their own; the others (dummy
    particles, which only ever appear as neighbours) get an empty row but are still found as neighbours.

    Returns ``(start, nbr)``: the neighbours of i are ``nbr[start[i]:start[i + 1]]`` (start int64; nbr uint32,
    so that kernels index with it without numba's negative-index wrap-around, and the list is half the bytes).
    """
    return build_sized(pos, active, radius, owner)[:2]


def build_sized(pos, active, radius, owner=None, cap: int = 64):
    """:func:`build` with a first guess ``cap`` of the most neighbours of a particle; returns (start, nbr, most),
    ``most`` the most found (a good guess for the next build)."""
    n = pos.shape[0]
    start = np.zeros(n + 1, np.int64)
    xmin, ymin, xmax, ymax = active_bounds(pos, active)
    if not xmin <= xmax:  # no active particle
        return start, np.zeros(0, np.uint32), 0
    xmin -= 1e-9
    ymin -= 1e-9
    cell = radius / SUB
    nx = max(int((xmax + 1e-9 - xmin) / cell) + 1, 1)
    ny = max(int((ymax + 1e-9 - ymin) / cell) + 1, 1)
    cell_of = np.empty(n, np.int64)
    order = np.empty(n, np.int64)
    cell_start = np.empty(nx * ny + 1, np.int64)
    bin_particles(pos, active, cell, xmin, ymin, nx, ny, cell_of, order, cell_start)
    if owner is None:
        owner = active
    counts = np.empty(n, np.int64)
    spos = pos[order[: cell_start[-1]]]
    r2 = radius * radius
    cap = max(int(cap), 8)
    while True:  # one pass into fixed-width slots; wider and again in the rare case that one overflowed
        buf = np.empty(n * (cap + 1), NBR_DTYPE)
        fill_strided(pos, spos, cell_of, order, cell_start, nx, ny, r2, owner, cap, buf, counts)
        most = int(counts.max())
        if most <= cap:
            break
        cap = int(most * 1.25) + 1
    np.cumsum(counts, out=start[1:])
    nbr = np.empty(start[-1], NBR_DTYPE)
    compact_rows(buf, cap, start, nbr)
    return start, nbr, most


@jit
def max_displacement(pos, ref, active):
    """Largest |pos_i - ref_i| over the active particles (m)."""
    m = 0.0
    for i in range(pos.shape[0]):
        d = 0.0
        if active[i]:
            dx = pos[i, 0] - ref[i, 0]
            dy = pos[i, 1] - ref[i, 1]
            d = dx * dx + dy * dy
        m = max(m, d)
    return np.sqrt(m)


class VerletList:
    """A neighbour list with a skin, rebuilt only when needed.

    Built with radius ``rmax + skin``; valid while every particle stays within ``skin / 2`` of where it was at
    the build (two particles then cannot have closed the skin between them). The caller checks ``valid``
    before each use at new positions and calls ``build`` when it is not; the active set is the caller's and
    may only change at a build.
    """

    def __init__(self, rmax: float, skin: float):
        self.rmax = rmax
        self.skin = skin
        self.start = None
        self.nbr = None
        self._ref = None
        self._active = None
        self.builds = 0
        self._cap = 64  # first guess of the most neighbours of a particle (the last build's most, plus a margin)

    def valid(self, pos) -> bool:
        """No active particle has moved half the skin since the build."""
        return self.start is not None and max_displacement(pos, self._ref, self._active) < 0.5 * self.skin

    def invalidate(self) -> None:
        self.start = None

    def build(self, pos, active, owner=None):
        self.start, self.nbr, most = build_sized(pos, active, self.rmax + self.skin, owner, self._cap)
        self._cap = most + most // 8 + 2
        if self._ref is None or self._ref.shape != pos.shape:
            self._ref = pos.copy()
        else:
            self._ref[:] = pos
        self._active = active
        self.builds += 1
        return self.start, self.nbr
