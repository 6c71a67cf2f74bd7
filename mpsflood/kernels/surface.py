"""Free-surface pressure placed at the surface itself rather than at the surface particles' centres.

Seed eq. 9 gives a surface particle p = 0 at its centre, but the water it stands for reaches about l0 / 2
beyond it (a particle is the volume l0^2 around its centre), so the whole pressure field is shifted by
rho g l0 / 2 (a still tank of 40 rows reads 1.3 % low at the bottom). With ``free_surface.pressure =
"extrapolated"`` each fluid surface particle i instead gets the Dirichlet value of the linear profile that is
zero a distance delta (``free_surface.surface_offset``, 0.5 l0) beyond it along its outward normal and passes
through its interior neighbours' kernel-weighted mean pressure pbar_i at their mean depth dbar_i below it:

    p_s,i = pbar_i delta / (delta + dbar_i),

n_i = -sum_j w r_ij / |sum_j w r_ij| (the side away from the neighbourhood centroid), dbar_i = -sum_j w r_ij . n_i
/ sum_j w, both over the non-surface, non-dummy neighbours, with the pressures of the previous step (lagged by
one step, so the matrix stays symmetric). A particle with no such neighbour, or with dbar_i < 0.25 l0 (a
splash, a sideways neighbourhood), keeps p = 0; p_s,i is never above pbar_i. The known values enter the
unknowns' rows as sum_j c_ij p_s,j on the right-hand side (:func:`dirichlet_rhs`).

Conventions as in :mod:`mpsflood.kernels.mps`.
"""

from __future__ import annotations

# the @by_dim kernels here compile under a name of their own per dimension (jit.distinct_symbol, December 25,
# 2026); the edit of this module at that change also dropped its numba cache, compiled under the old names
import numpy as np

from ..kinds import DUMMY, FLUID, INFLOW, REMOVED, TIMBER, WALL
from .jit import CHUNKS, by_dim, chunk_rows, pjit, prange
from .mps import dist2, lap_coef, weight

_TINY = 1e-24


@by_dim
def surface_values(D):
    """p_s of every fluid surface particle into ``ps_out`` (0 for the rest), from the previous pressures
    ``p_prev``; ``re`` the kernel radius, ``delta`` and ``dmin`` in m."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, kind, surface, p_prev, start, nbr, re, delta, dmin, ps_out):
        npart = pos.shape[0]
        re2 = re * re
        for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
            i0_, i1_ = chunk_rows(npart, s_)
            c = np.empty(D)
            for i in range(i0_, i1_):
                ps_out[i] = 0.0
                if kind[i] != FLUID or not surface[i]:
                    continue
                for a in range(D):
                    c[a] = 0.0
                sw = 0.0
                sp = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    kj = kind[j]
                    if kj == DUMMY or kj == REMOVED or surface[j]:
                        continue
                    if kj != FLUID and kj != TIMBER and kj != WALL and kj != INFLOW:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    if r2 >= re2:
                        continue
                    w = weight(re, np.sqrt(r2))
                    for a in range(D):
                        c[a] += w * (pos[j, a] - pos[i, a])
                    sw += w
                    sp += w * p_prev[j]
                cn = 0.0
                for a in range(D):
                    cn += c[a] * c[a]
                cn = np.sqrt(cn)
                if sw <= 0.0 or cn <= 0.0:
                    continue
                dbar = cn / sw  # -sum w r_ij . n / sum w with n = -c / |c|
                pbar = sp / sw
                if dbar < dmin or pbar <= 0.0:
                    continue
                ps_out[i] = pbar * delta / (delta + dbar)
    return kernel


@by_dim
def dirichlet_rhs(D):
    """src_i += sum_j c_ij ps_j for every unknown i over its non-unknown neighbours j with a known value ps_j
    (c_ij: :func:`mpsflood.kernels.mps.lap_coef`, the pair coefficient of the PPE rows)."""
    d2 = dist2[D]

    @pjit
    def kernel(pos, kind, unk, ps, start, nbr, re_lap, a, a_hl, src):
        npart = pos.shape[0]
        re2 = re_lap * re_lap
        hl = a_hl != 0.0
        for s_ in prange(CHUNKS):  # the rows in chunks (jit.chunk_rows)
            i0_, i1_ = chunk_rows(npart, s_)
            for i in range(i0_, i1_):
                if not unk[i]:
                    continue
                acc = 0.0
                for k in range(start[i], start[i + 1]):
                    j = nbr[k]
                    if unk[j] or ps[j] == 0.0:
                        continue
                    kj = kind[j]
                    if kj == DUMMY or kj == REMOVED:
                        continue
                    r2 = max(d2(pos, i, j), _TINY)
                    if r2 >= re2:
                        continue
                    r = np.sqrt(r2)
                    acc += lap_coef(a, a_hl, hl, re_lap, r, r2) * ps[j]
                src[i] += acc
    return kernel
