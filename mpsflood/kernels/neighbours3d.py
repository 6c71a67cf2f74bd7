"""Cell-linked neighbour search in three dimensions, producing the same CSR list as :mod:`.neighbours`.

The 2-D search is left as it is (its kernels index two coordinates); this module is its 3-D twin: cells
radius / SUB wide, numbered x fastest, then y, then z, so that a row of cells along x is one contiguous run of
cell-sorted particles and the (2 SUB + 1)^2 runs of a particle's stencil are read in order. Axes: x along, y up,
z across.
"""

from __future__ import annotations

import numpy as np

from .jit import CHUNKS, chunk_rows, jit, pjit, prange
from .neighbours import NBR_DTYPE, SUB, VerletList, compact_rows

# m: the run cuts' margin over rounding (coordinates up to 1e4 m, the soluble wall's block upstream, round at
# about 2e-12 m)
SLACK = 1e-9


@jit
def bin_particles3d(pos, active, cell, xmin, ymin, zmin, nx, ny, nz, cell_of, order, cell_start):
    """Counting sort of the active particles by cell (as :func:`.neighbours.bin_particles`, in 3-D)."""
    n = pos.shape[0]
    ncell = nx * ny * nz
    counts = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        if active[i]:
            cx = min(max(int((pos[i, 0] - xmin) / cell), 0), nx - 1)
            cy = min(max(int((pos[i, 1] - ymin) / cell), 0), ny - 1)
            cz = min(max(int((pos[i, 2] - zmin) / cell), 0), nz - 1)
            c = (cz * ny + cy) * nx + cx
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
def active_bounds3d(pos, active):
    """(xmin, ymin, zmin, xmax, ymax, zmax) over the active particles."""
    x0 = y0 = z0 = np.inf
    x1 = y1 = z1 = -np.inf
    for i in range(pos.shape[0]):
        if active[i]:
            x0 = min(x0, pos[i, 0])
            x1 = max(x1, pos[i, 0])
            y0 = min(y0, pos[i, 1])
            y1 = max(y1, pos[i, 1])
            z0 = min(z0, pos[i, 2])
            z1 = max(z1, pos[i, 2])
    return x0, y0, z0, x1, y1, z1


@pjit
def fill_strided3d(pos, spos, cell_of, order, cell_start, xmin, ymin, zmin, cell, nx, ny, nz, r2max, owner, cap,
                   buf, counts):
    """Neighbours of each row owner into its fixed-width slot of ``buf`` (as :func:`.neighbours.fill_strided`):
    candidates from the runs of cells along x around the particle's cell, (2 SUB + 1)^2 of them at most. A run
    whose cells lie wholly beyond the radius in y and z is skipped, and each run is cut to the cells along x that
    the sphere reaches in it: a third fewer candidates are read (67 % of the stencil's 125 cells on average).
    The cuts are widened by ``SLACK`` and take the binning's rounding, so that they drop only particles the
    distance test rejects: the list, and its order, are those of the full stencil."""
    n = pos.shape[0]
    for s_ in prange(CHUNKS):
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
            zi = pos[i, 2]
            base = i * (cap + 1)
            k = 0
            for zz in range(max(cz - SUB, 0), min(cz + SUB, nz - 1) + 1):
                gz = max(zmin + zz * cell - zi, zi - (zmin + (zz + 1) * cell), 0.0)
                gz = max(gz - SLACK, 0.0)
                for yy in range(max(cy - SUB, 0), min(cy + SUB, ny - 1) + 1):
                    gy = max(ymin + yy * cell - yi, yi - (ymin + (yy + 1) * cell), 0.0)
                    gy = max(gy - SLACK, 0.0)
                    d2 = gy * gy + gz * gz
                    if d2 >= r2max:
                        continue
                    half = np.sqrt(r2max - d2) + SLACK
                    xa = max(x0, min(max(int((xi - half - xmin) / cell), 0), nx - 1))
                    xb = min(x1, min(max(int((xi + half - xmin) / cell), 0), nx - 1))
                    row = (zz * ny + yy) * nx
                    for s in range(cell_start[row + xa], cell_start[row + xb + 1]):
                        j = order[s]
                        rx = spos[s, 0] - xi
                        ry = spos[s, 1] - yi
                        rz = spos[s, 2] - zi
                        buf[base + min(k, cap)] = j
                        k += (rx * rx + ry * ry + rz * rz < r2max) & (j != i)
            counts[i] = k


def build_sized3d(pos, active, radius, owner=None, cap: int = 128, work=None):
    """3-D :func:`.neighbours.build_sized`: (start, nbr, most). ``work``, a dict kept by the caller, holds the
    strided buffer and the list's storage between calls (grown, never shrunk), so that a run does not fault in
    fresh ones, a hundred megabytes and more each in a large scene, at every build: ``nbr`` is then a view of
    that storage, overwritten by the next call with the same ``work``."""
    n = pos.shape[0]
    start = np.zeros(n + 1, np.int64)
    xmin, ymin, zmin, xmax, ymax, zmax = active_bounds3d(pos, active)
    if not xmin <= xmax:
        return start, np.zeros(0, NBR_DTYPE), 0
    xmin -= 1e-9
    ymin -= 1e-9
    zmin -= 1e-9
    cell = radius / SUB
    nx = max(int((xmax + 1e-9 - xmin) / cell) + 1, 1)
    ny = max(int((ymax + 1e-9 - ymin) / cell) + 1, 1)
    nz = max(int((zmax + 1e-9 - zmin) / cell) + 1, 1)
    cell_of = np.empty(n, np.int64)
    order = np.empty(n, np.int64)
    cell_start = np.empty(nx * ny * nz + 1, np.int64)
    bin_particles3d(pos, active, cell, xmin, ymin, zmin, nx, ny, nz, cell_of, order, cell_start)
    if owner is None:
        owner = active
    counts = np.empty(n, np.int64)
    spos = pos[order[: cell_start[-1]]]
    r2 = radius * radius
    cap = max(int(cap), 8)
    work = {} if work is None else work
    while True:
        buf = grown(work, "buf", n * (cap + 1), NBR_DTYPE)
        fill_strided3d(pos, spos, cell_of, order, cell_start, xmin, ymin, zmin, cell, nx, ny, nz, r2, owner, cap,
                       buf, counts)
        most = int(counts.max())
        if most <= cap:
            break
        cap = int(most * 1.25) + 1
    np.cumsum(counts, out=start[1:])
    nbr = grown(work, "nbr", int(start[-1]), NBR_DTYPE)
    compact_rows(buf, cap, start, nbr)
    return start, nbr, most


def grown(work: dict, key: str, size: int, dtype):
    """The first ``size`` entries of the array ``work[key]`` (storage kept between builds or steps), replaced by
    one an eighth larger when too short. The dict's reference to the old array is dropped before the new one is
    made; the caller drops its own views (the old array is freed when the last goes)."""
    a = work.get(key)
    if a is None or a.shape[0] < size:
        work[key] = None
        a = work[key] = np.empty(size + size // 8, dtype)
    return a[:size]


def build3d(pos, active, radius, owner=None):
    """3-D :func:`.neighbours.build`: (start, nbr)."""
    return build_sized3d(pos, active, radius, owner)[:2]


@jit
def max_displacement3d(pos, ref, active):
    """Largest |pos_i - ref_i| over the active particles (m)."""
    m = 0.0
    for i in range(pos.shape[0]):
        d = 0.0
        if active[i]:
            dx = pos[i, 0] - ref[i, 0]
            dy = pos[i, 1] - ref[i, 1]
            dz = pos[i, 2] - ref[i, 2]
            d = dx * dx + dy * dy + dz * dz
        m = max(m, d)
    return np.sqrt(m)


class VerletList3D(VerletList):
    """:class:`.neighbours.VerletList` over the 3-D search."""

    def __init__(self, rmax: float, skin: float):
        super().__init__(rmax, skin)
        self._cap = 128
        self._work = {}

    def valid(self, pos) -> bool:
        return self.start is not None and max_displacement3d(pos, self._ref, self._active) < 0.5 * self.skin

    def build(self, pos, active, owner=None):
        self.nbr = None  # its storage may be replaced by a larger one
        self.start, self.nbr, most = build_sized3d(pos, active, self.rmax + self.skin, owner, self._cap, self._work)
        self._cap = most + most // 8 + 2
        if self._ref is None or self._ref.shape != pos.shape:
            self._ref = pos.copy()
        else:
            self._ref[:] = pos
        self._active = active
        self.builds += 1
        return self.start, self.nbr
