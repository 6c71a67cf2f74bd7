"""Open-channel boundaries: soluble moving wall inflow, outflow removal and Manning bed resistance."""

from __future__ import annotations

import numpy as np

from .. import kinds as K


class Inflow:
    """Soluble moving wall (Gotoh, Shibahara & Sakai 2000, as the seed paper describes it).

    A block of wall particles, the inflow depth high, moves downstream at the inflow speed; each particle that
    crosses the inflow line x = x_in becomes fluid and keeps its velocity. Block particles farther upstream
    than the interaction reach are left out of the neighbour search (they cannot touch any fluid).
    """

    def __init__(self, spec, model):
        self.model = model
        self.x = spec["x"]
        self.u = spec["u"]
        self.h = spec["h"]
        self.reach = spec["reach"]
        self.block = np.flatnonzero(model.kind == K.INFLOW)
        self.converted = 0  # particles turned into fluid since the start

    def active_mask(self) -> np.ndarray:
        m = self.model
        a = np.ones(m.n, bool)
        blk = self.block
        a[blk] = m.pos[blk, 0] > self.x - self.reach
        return a

    def advance(self, dt: float) -> None:
        m = self.model
        blk = self.block
        if blk.size == 0:
            return
        m.pos[blk, 0] += self.u * dt
        m.vel[blk, 0] = self.u
        m.vel[blk, 1] = 0.0
        cross = m.pos[blk, 0] >= self.x
        if cross.any():
            new = blk[cross]
            m.kind[new] = K.FLUID
            self.converted += int(new.size)
            self.block = blk[~cross]


class Outflow:
    """Particles that leave the domain box are marked REMOVED (never dropped) and leave every kernel."""

    def __init__(self, bounds, model):
        self.model = model
        self.bounds = bounds
        self.removed = 0

    def remove(self) -> None:
        m = self.model
        x0, x1, y0, y1 = self.bounds
        p = m.pos
        out = ((p[:, 0] < x0) | (p[:, 0] > x1) | (p[:, 1] < y0) | (p[:, 1] > y1)) & (m.kind != K.REMOVED)
        out &= m.kind != K.INFLOW
        if out.any():
            ids = np.flatnonzero(out)
            m.kind[ids] = K.REMOVED
            m.vel[ids] = 0.0
            m.p[ids] = 0.0
            self.removed += int(ids.size)


class BedResistance:
    """Manning bed resistance spread over the depth as a body force (Chow 1959, Open-Channel Hydraulics).

    Each fluid particle in the channel reach feels a_x = -g n^2 |u| u / h^(4/3), the bed shear
    tau_b = rho g n^2 |u| u / h^(1/3) of Manning's formula divided over the local depth h, as in depth-averaged
    shallow-water models. Uniform flow then holds where g sin(theta) = g n^2 U^2 / h^(4/3), i.e. at Manning's
    U = h^(2/3) S^(1/2) / n (3.6 m/s at h = 1 m, S = 1/30, n = 0.051). The local depth is the fluid area per
    column of width ``bin`` divided by the bin width. Applied semi-implicitly (unconditionally stable).
    A laminar MPS flow cannot carry a near-bed shear up through the depth, so the stress is spread directly.
    """

    def __init__(self, spec, model):
        self.model = model
        self.x0, self.x1 = spec["x0"], spec["x1"]
        self.n = spec["n"]
        self.bin = spec["bin"]
        self.min_depth = spec["min_depth"]
        self.nbins = max(int(np.ceil((self.x1 - self.x0) / self.bin)), 1)
        self.g = float(np.hypot(*model.g))

    def depth(self) -> tuple[np.ndarray, np.ndarray]:
        m = self.model
        fl = np.flatnonzero((m.kind == K.FLUID) & (m.pos[:, 0] >= self.x0) & (m.pos[:, 0] < self.x1))
        b = ((m.pos[fl, 0] - self.x0) / self.bin).astype(np.int64)
        cnt = np.bincount(b, minlength=self.nbins)[: self.nbins]
        return fl, b, cnt * m.l0 ** 2 / self.bin

    def apply(self, vstar: np.ndarray, dt: float) -> None:
        fl, b, h = self.depth()
        if fl.size == 0:
            return
        hh = np.maximum(h[b], self.min_depth)
        u = vstar[fl]
        speed = np.sqrt(u[:, 0] ** 2 + u[:, 1] ** 2)
        k = self.g * self.n ** 2 * speed / hh ** (4.0 / 3.0)
        vstar[fl] = u / (1.0 + dt * k)[:, None]
