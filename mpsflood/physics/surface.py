"""The free-surface pressure at the surface itself (``free_surface.pressure = "extrapolated"``): a
present-or-absent part of the step; kernels and the formula in :mod:`mpsflood.kernels.surface`."""

from __future__ import annotations

import numpy as np

from ..kernels import surface as kf


class SurfacePressure:
    """Each fluid surface particle's Dirichlet value p_s (zero ``surface_offset`` l0 beyond it, from the
    previous step's pressures), put on the PPE's right-hand side and into p after the solve."""

    def __init__(self, spec, method, state):
        self.state = state
        self.re_lap = method.re_lap
        self.delta = spec.surface_offset * method.l0
        self.dmin = 0.25 * method.l0
        self.ps = np.zeros(state.n)

    def values(self, start, nbr):
        """p_s from the pressures of the last step (read only; the solve overwrites them later)."""
        s = self.state
        kf.surface_values(s.pos, s.kind, s.surface, s.p, start, nbr, self.re_lap, self.delta, self.dmin, self.ps)

    def add_rhs(self, unk, start, nbr, a, a_hl, src):
        s = self.state
        kf.dirichlet_rhs(s.pos, s.kind, unk, self.ps, start, nbr, self.re_lap, a, a_hl, src)

    def impose(self):
        """p = p_s on the fluid surface particles (the solve left them 0)."""
        sel = self.ps != 0.0
        self.state.p[sel] = self.ps[sel]
