"""Particle shifting and dynamic stabilization: present-or-absent parts of the step (``Model.step`` calls them only
when the config enables them). Kernels in :mod:`mpsflood.kernels.stabilize`."""

from __future__ import annotations

import numpy as np

from ..kernels import mps as km
from ..kernels import stabilize as ks

_R_ANTI = 0.2  # Lind et al. (2012)'s anti-clumping term R (w_ij / w(l0))^4


class Shifting:
    """``[shifting]``: after the pressure correction, move each fluid particle by -D <grad C>_i, D = A l0 |u_i| dt,
    the normal part removed at the free surface (``lind``: surface particles; ``ops``: surface particles and
    their neighbours), at most ``max_shift`` l0; the velocity follows by a Taylor step when ``velocity_update``."""

    def __init__(self, spec, model):
        self.model = model
        self.ops = spec.scheme == "ops"
        self.amp = spec.coefficient
        self.max_shift = spec.max_shift * model.l0
        self.taylor = spec.velocity_update
        self.min_count = max(1, int(round(0.5 * model.count0)))
        self.re = model.re_n
        self.coef = model.dim / model.n0
        self.w0 = model.re_n / model.l0 - 1.0
        n = model.n
        self.dr = np.zeros((n, 2))
        self._vel = np.zeros((n, 2))

    def apply(self, start, nbr, dt):
        m = self.model
        ks.shift_vectors(m.pos, m.vel, m.kind, m.surface, start, nbr, self.re, self.coef, self.w0, _R_ANTI,
                         self.amp, m.l0, dt, self.max_shift, self.ops, self.min_count, self.dr)
        if self.taylor:
            ks.shift_apply(m.pos, m.vel, m.kind, start, nbr, m.re_grad, m.dim / m.n0_grad, True, self.dr, self._vel)
            m.vel[:] = self._vel
        km.advance_mobile(m.pos, self.dr, m.kind, 1.0)  # dr is zero but for fluid


class DynamicStabilization:
    """``[stabilization] ds``: for pairs closer than l_DS, the relative normal velocity that stops the approach and
    restores ``ds_restoration`` of the distance deficit within the step, added to the pressure correction."""

    def __init__(self, spec, model):
        self.model = model
        self.dist = spec.ds_distance * model.l0
        self.restore = spec.ds_restoration
        self._ds = np.zeros((model.n, 2))

    def apply(self, vstar, du, start, nbr, dt):
        m = self.model
        ks.dynamic_stabilization(m.pos, vstar, m.kind, m.rho_i, start, nbr, self.dist, dt, self.restore, du,
                                 self._ds)
        du += self._ds
