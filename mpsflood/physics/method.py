"""The method's constants of one run: spacing, radii, lattice constants, fluid properties (Koshizuka & Oka 1996;
Gotoh, Sakai & Hayashi (2002) eqs. 4-9; mps_methods.md sections 1 and 7), and the weakly compressible PPE's
diagonal. Built once from the config for a dimension (2 or 3); read by the models and handed to their parts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..kernels import mps as km


@dataclass(frozen=True)
class Method:
    dim: int  # 2 or 3
    l0: float  # m, initial particle spacing
    re_n: float  # m, radius of the number density
    re_grad: float  # m, radius of the gradient
    re_lap: float  # m, radius of the Laplacian
    n0: float  # number density of the full lattice (radius re_n)
    n0_lap: float  # number density with the Laplacian's radius
    lam: float  # m^2, the Laplacian's lambda
    n0_grad: float  # number density with the gradient's radius
    count0: int  # neighbours of a particle of the full lattice (radius re_n)
    rho: float  # kg/m^3, the water's density
    nu: float  # m^2/s, kinematic viscosity
    g: tuple  # m/s^2, gravity (x along the bed, y up; z across in 3-D)

    @classmethod
    def from_config(cls, cfg, dim: int) -> Method:
        from ..scene import gravity_vector

        l0 = cfg.particles.l0
        k = cfg.kernel
        ph = cfg.physics
        n0n, n0l, lam, n0g, cnt = km.lattice_constants(k.re_n, k.re_lap, k.re_grad, dim)
        if ph.gravity is not None:  # its length is the dimension's (mpsflood.scene.tank3d.check_3d)
            g = tuple(float(x) for x in ph.gravity)
        else:  # g tilted by the slope in the x-y plane
            g = (*gravity_vector(ph.g, ph.slope), 0.0)[:dim]
        return cls(dim, l0, k.re_n * l0, k.re_grad * l0, k.re_lap * l0, n0n, n0l, lam * l0 * l0, n0g, cnt,
                   ph.rho, ph.nu, g)

    @property
    def visc_coef(self) -> float:
        """2 d nu / (lambda n0) of the explicit viscosity (Gotoh et al. (2002) eq. 6), 1/s."""
        return 2 * self.dim * self.nu / (self.lam * self.n0_lap)

    @property
    def lap_a(self) -> float:
        """2 d / (lambda n0 rho) of the PPE's Laplacian (eq. 8), m^3/kg per m^2."""
        return 2 * self.dim / (self.lam * self.n0_lap * self.rho)

    @property
    def gravity_magnitude(self) -> float:
        if self.dim == 2:
            return math.hypot(*self.g)
        return math.sqrt(sum(g * g for g in self.g))

    def stable_dt(self, time, u: float) -> float:
        """Largest dt allowed by the Courant, gravity and viscous limits and ``time.dt_max``, for the largest
        speed u (m/s)."""
        dt = time.dt_max
        if u > 0:
            dt = min(dt, time.cfl * self.l0 / u)
        gmag = self.gravity_magnitude
        if gmag > 0:
            dt = min(dt, time.gravity_number * math.sqrt(self.l0 / gmag))
        if self.nu > 0:
            dt = min(dt, 0.2 * self.l0 ** 2 / self.nu)
        return dt


def water_depth(info) -> float:
    """The scene's water depth H in m (``Scene.info``): a channel's depth, a tank's fluid height."""
    return info.get("depth", info.get("fluid_height"))


def sound_speed(cfg, info) -> float:
    """The weakly compressible PPE's sound speed in m/s: ``pressure.sound_speed``, else ``sound_speed_factor``
    times sqrt(2 g H) with H the scene's :func:`water_depth`; 0 for off."""
    pr = cfg.pressure
    if pr.sound_speed > 0 or pr.sound_speed_factor <= 0:
        return pr.sound_speed
    return pr.sound_speed_factor * math.sqrt(2.0 * cfg.physics.g * water_depth(info))


@dataclass(frozen=True)
class Compressibility:
    """The PPE's diagonal kappa / dt^2 (1/Pa): the quasi-compressibility ``pressure.compressibility``, plus
    w / (rho c^2) for a sound speed c, w the weight of the source's (n - n0) / n0 term, so that at rest
    (n - n0) / n0 = p / (rho c^2); and the source's shift w p_ref / (rho c^2) / dt^2, so that at rest
    (n - n0) / n0 = (p - p_ref) / (rho c^2): with p_ref the mean hydrostatic pressure
    (``compression_reference = "mean"``) the water keeps its volume (its surface stays where it was put)."""

    kappa: float
    sound_speed: float  # m/s, 0 for off
    p_ref: float  # Pa
    src_shift: float

    @classmethod
    def from_config(cls, cfg, info, method: Method) -> Compressibility:
        pr = cfg.pressure
        kappa = pr.compressibility
        c = sound_speed(cfg, info)
        if c > 0:
            w = pr.relaxation if pr.source == "standard" else pr.mixed_gamma
            kappa += w / (method.rho * c ** 2)
        p_ref = 0.0
        if c > 0 and pr.compression_reference == "mean":
            p_ref = 0.5 * method.rho * abs(method.g[1]) * water_depth(info)
        return cls(kappa, c, p_ref, (kappa - pr.compressibility) * p_ref)
