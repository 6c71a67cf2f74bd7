"""The free-surface pressure at the surface itself (``free_surface.pressure = "extrapolated"``): a
present-or-absent part of the step; kernels and the formula in :mod:`mpsflood.kernels.surface`."""

from __future__ import annotations

import numpy as np

from ..kernels import surface as kf


class SurfacePressure:
    """Each fluid surface particle's Dirichlet value p_s (zero ``surface_offset`` l0 beyond it, from the
    previous step's pressures), put on the PPE's right-hand side and into p after the solve."""

    def __init__(self, spec, model):
        self.model = model
        self.delta = spec.surface_offset * model.l0
        self.dmin = 0.25 * model.l0
        self.ps = np.zeros(model.n)

    def values(self, start, nbr):
        """p_s from the pressures of the last step (read only; the solve overwrites them later)."""
        m = self.model
        kf.surface_values(m.pos, m.kind, m.surface, m.p, start, nbr, m.re_lap, self.delta, self.dmin, self.ps)

    def add_rhs(self, unk, start, nbr, a, a_hl, src):
        m = self.model
        kf.dirichlet_rhs(m.pos, m.kind, unk, self.ps, start, nbr, m.re_lap, a, a_hl, src)

    def impose(self):
        """p = p_s on the fluid surface particles (the solve left them 0)."""
        m = self.model
        sel = self.ps != 0.0
        m.p[sel] = self.ps[sel]
