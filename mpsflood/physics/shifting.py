"""Particle shifting and dynamic stabilization: present-or-absent parts of the step (``Model.step`` calls them only
when the config enables them). Kernels in :mod:`mpsflood.kernels.stabilize`."""

from __future__ import annotations

from ..kernels import mps as km
from ..kernels import stabilize as ks

_R_ANTI = 0.2  # Lind et al. (2012)'s anti-clumping term R (w_ij / w(l0))^4


class Shifting:
    """``[shifting]``: after the pressure correction, move each fluid particle by -D <grad C>_i, D = A l0 |u_i| dt,
    the normal part removed at the free surface (``lind``: surface particles; ``ops``: surface particles and
    their neighbours), at most ``max_shift`` l0; the velocity follows by a Taylor step when ``velocity_update``."""

    def __init__(self, spec, method, state):
        self.method = method
        self.state = state
        self.ops = spec.scheme == "ops"
        self.amp = spec.coefficient
        self.max_shift = spec.max_shift * method.l0
        self.taylor = spec.velocity_update
        self.min_count = max(1, int(round(0.5 * method.count0)))
        self.re = method.re_n
        self.coef = method.dim / method.n0
        self.w0 = method.re_n / method.l0 - 1.0
        self.dr = state.vector()
        self._vel = state.vector()

    def apply(self, start, nbr, dt):
        s, m = self.state, self.method
        ks.shift_vectors(s.pos, s.vel, s.kind, s.surface, start, nbr, self.re, self.coef, self.w0, _R_ANTI,
                         self.amp, m.l0, dt, self.max_shift, self.ops, self.min_count, self.dr)
        if self.taylor:
            ks.shift_apply(s.pos, s.vel, s.kind, start, nbr, m.re_grad, m.dim / m.n0_grad, True, self.dr, self._vel)
            s.vel[:] = self._vel
        km.advance_mobile(s.pos, self.dr, s.kind, 1.0)  # dr is zero but for fluid


class DynamicStabilization:
    """``[stabilization] ds``: for pairs closer than l_DS, the relative normal velocity that stops the approach and
    restores ``ds_restoration`` of the distance deficit within the step, added to the pressure correction."""

    def __init__(self, spec, method, state):
        self.state = state
        self.dist = spec.ds_distance * method.l0
        self.restore = spec.ds_restoration
        self._ds = state.vector()

    def apply(self, vstar, du, start, nbr, dt):
        s = self.state
        ks.dynamic_stabilization(s.pos, vstar, s.kind, s.density, start, nbr, self.dist, dt, self.restore, du,
                                 self._ds)
        du += self._ds
