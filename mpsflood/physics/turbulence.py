"""Sub-particle-scale (SPS) turbulence: the Smagorinsky closure of Gotoh, Shibahara & Sakai (2001) in MPS.

The SPS stress is modelled by an eddy viscosity nu_t = (C_s l0)^2 |S|, |S| = sqrt(2 S_ij S_ij) of the strain
rate S from the MPS gradient of the velocity, and enters the explicit stage as a pair viscosity in the MPS
Laplacian (:func:`mpsflood.kernels.mps.viscosity_gravity_sps`). An object of the model only when
``turbulence.model = "smagorinsky"``: the default step calls the laminar kernel and pays nothing for it.
"""

from __future__ import annotations

import numpy as np

from ..kernels import mps as km


class Smagorinsky:
    """The eddy viscosity of every particle (``nu_t``, m^2/s, 0 off the fluid) and the explicit stage with it.

    ``nu_t`` is evaluated at the start of each step from the velocities of that step, and capped at
    0.2 l0^2 / dt - nu, the diffusion limit the time step respects for nu alone (``Model.stable_dt``), so the
    explicit stage stays stable without a time-step limit that would depend on the previous step (a resumed run
    continues bit for bit). ``capped`` counts the particle steps at the cap; ``max_nu_t`` is the last step's
    largest value.
    """

    def __init__(self, cfg, method, n: int):
        """``cfg``: the ``[turbulence]`` table; ``method``: the run's :class:`~mpsflood.physics.method.Method`;
        ``n``: the number of particles."""
        self.cs = cfg.cs
        self.l0 = method.l0
        self.nu = method.nu
        self.dim = method.dim
        self.c2 = (cfg.cs * method.l0) ** 2
        self.nu_t = np.zeros(n)
        self._grad_coef = method.dim / method.n0_grad
        self._lap_coef = 2 * method.dim / (method.lam * method.n0_lap)
        self._re_grad = method.re_grad
        self._re_lap = method.re_lap
        self.max_nu_t = 0.0
        self.capped = 0
        self._eddy, self._explicit = km.sps_eddy_viscosity[method.dim], km.viscosity_gravity_sps[method.dim]

    def cap(self, dt: float) -> float:
        return max(0.2 * self.l0 ** 2 / dt - self.nu, 0.0)

    def eddy_viscosity(self, pos, vel, kind, start, nbr, dt) -> np.ndarray:
        """nu_t of every particle from the velocities ``vel`` (into and returning ``self.nu_t``)."""
        cap = self.cap(dt)
        self._eddy(pos, vel, kind, start, nbr, self._re_grad, self._grad_coef, self.c2, cap, self.nu_t)
        self.max_nu_t = float(self.nu_t.max()) if self.nu_t.size else 0.0
        if self.max_nu_t >= cap:
            self.capped += int(np.count_nonzero(self.nu_t >= cap))
        return self.nu_t

    def explicit(self, pos, vel, kind, start, nbr, g, dt, vel_out) -> None:
        """u* = u + dt ((2 d / (lambda n0)) sum_j (nu + nu_t,ij) (u_j - u_i) w + g) (the kernel's docstring)."""
        self.eddy_viscosity(pos, vel, kind, start, nbr, dt)
        self._explicit(pos, vel, kind, self.nu_t, start, nbr, self._re_lap, self._lap_coef, self.nu,
                       np.asarray(g, float), dt, vel_out)
