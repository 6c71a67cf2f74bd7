"""Cell-linked neighbour search producing a compressed (CSR) neighbour list.

The list holds, for every active particle i, the active particles j != i with |r_j - r_i| < radius at the
positions given. Kernels that use it clamp their weight to zero beyond their own radius, so a list built with a
skin stays valid while particles move less than half the skin.
"""

from __future__ import annotations

import numpy as np

from .jit import jit, pjit, prange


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


@pjit
def count_neighbours(pos, cell_of, order, cell_start, nx, ny, r2max, counts):
    n = pos.shape[0]
    for i in prange(n):
        c = cell_of[i]
        if c < 0:
            counts[i] = 0
            continue
        cx = c % nx
        cy = c // nx
        k = 0
        for dy in range(-1, 2):
            yy = cy + dy
            if yy < 0 or yy >= ny:
                continue
            for dx in range(-1, 2):
                xx = cx + dx
                if xx < 0 or xx >= nx:
                    continue
                cc = yy * nx + xx
                for s in range(cell_start[cc], cell_start[cc + 1]):
                    j = order[s]
                    if j == i:
                        continue
                    rx = pos[j, 0] - pos[i, 0]
                    ry = pos[j, 1] - pos[i, 1]
                    if rx * rx + ry * ry < r2max:
                        k += 1
        counts[i] = k


@pjit
def fill_neighbours(pos, cell_of, order, cell_start, nx, ny, r2max, start, nbr):
    n = pos.shape[0]
    for i in prange(n):
        c = cell_of[i]
        if c < 0:
            continue
        cx = c % nx
        cy = c // nx
        k = start[i]
        for dy in range(-1, 2):
            yy = cy + dy
            if yy < 0 or yy >= ny:
                continue
            for dx in range(-1, 2):
                xx = cx + dx
                if xx < 0 or xx >= nx:
                    continue
                cc = yy * nx + xx
                for s in range(cell_start[cc], cell_start[cc + 1]):
                    j = order[s]
                    if j == i:
                        continue
                    rx = pos[j, 0] - pos[i, 0]
                    ry = pos[j, 1] - pos[i, 1]
                    if rx * rx + ry * ry < r2max:
                        nbr[k] = j
                        k += 1


def build(pos: np.ndarray, active: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Neighbour list of the active particles within ``radius`` (m).

    Returns ``(start, nbr)``: the neighbours of i are ``nbr[start[i]:start[i + 1]]`` (int64).
    """
    n = pos.shape[0]
    idx = np.flatnonzero(active)
    start = np.zeros(n + 1, np.int64)
    if idx.size == 0:
        return start, np.zeros(0, np.int64)
    p = pos[idx]
    xmin, ymin = p.min(axis=0) - 1e-9
    xmax, ymax = p.max(axis=0) + 1e-9
    cell = radius
    nx = max(int((xmax - xmin) / cell) + 1, 1)
    ny = max(int((ymax - ymin) / cell) + 1, 1)
    cell_of = np.empty(n, np.int64)
    order = np.empty(n, np.int64)
    cell_start = np.empty(nx * ny + 1, np.int64)
    bin_particles(pos, active, cell, xmin, ymin, nx, ny, cell_of, order, cell_start)
    counts = np.empty(n, np.int64)
    r2 = radius * radius
    count_neighbours(pos, cell_of, order, cell_start, nx, ny, r2, counts)
    np.cumsum(counts, out=start[1:])
    nbr = np.empty(start[-1], np.int64)
    fill_neighbours(pos, cell_of, order, cell_start, nx, ny, r2, start, nbr)
    return start, nbr
