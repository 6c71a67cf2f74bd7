"""The developed lateral velocity profile of a 3-D channel with the side walls' law (``scene.friction.side_walls``),
which the soluble wall feeds in and the initial water starts from with ``scene.inflow.lateral_profile =
"side_walls"``.

Far from the inflow the model's water is uniform along x and down the depth (the bed shear is spread over the
depth, :class:`~mpsflood.physics.boundaries.BedResistance`), so its stream velocity U(z) across the width balances
the slope's drive against the bed's Manning shear, with the eddy viscosity nu_t carrying the walls' shear inward:

    nu_t U'' = c_b U^2 - G,    c_b = g n^2 / h^(4/3),  G = g sin(theta)          (0 < z < W)
    nu_t U'(0) = c_w U(0)^2,   c_w = g n^2 / h^(1/3)                            (and mirrored at z = W)

the second line being the wall's shear tau_w / rho = g n^2 U^2 / h^(1/3), which the model puts on the layer of
water within l0 of each wall. Far from the walls U tends to Manning's U_inf = sqrt(G / c_b); the deficit decays
inward over about delta = sqrt(nu_t / (2 c_b U_inf)) (0.46 m for the paper's stream). :func:`profile` solves the
finite-volume form on cells of width ``dz`` (by default l0, one cell per column of particles, the wall's shear on
the first) by Newton's method; its wall value agrees with the semi-infinite channel's first integral
(:func:`wall_speed`) when W >> delta.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded


def coefficients(g: float, g_drive: float, n: float, h: float) -> tuple[float, float, float]:
    """(c_b, c_w, G) of the module's equations: the bed's and the wall's Manning factors (1/m and 1) and the drive
    (m/s^2); ``g`` the magnitude the friction takes, ``g_drive`` the gravity component along the bed."""
    return g * n * n / h ** (4.0 / 3.0), g * n * n / h ** (1.0 / 3.0), g_drive


def profile(width: float, dz: float, nu_t: float, c_b: float, c_w: float, G: float,
            tol: float = 1e-12, maxiter: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """(z, U): the cells' centres across (m) and the developed stream velocity there (m/s)."""
    m = max(int(round(width / dz)), 1)
    d = width / m
    z = (np.arange(m) + 0.5) * d
    u_inf = np.sqrt(G / c_b)
    u = np.full(m, u_inf)
    k = nu_t / (d * d)
    for _ in range(maxiter):
        # F(u) = nu_t (laplacian) - c_b u^2 + G - (wall flux) / d in the two wall cells
        lap = np.zeros(m)
        if m > 1:
            lap[1:] += u[:-1] - u[1:]
            lap[:-1] += u[1:] - u[:-1]
        F = k * lap - c_b * u * u + G
        J = np.zeros((3, m))  # banded: upper, diagonal, lower
        J[1] = -2.0 * c_b * u
        if m > 1:
            J[0, 1:] = k
            J[2, :-1] = k
            J[1, 1:-1] -= 2.0 * k
            J[1, 0] -= k
            J[1, -1] -= k
        for w in (0, m - 1):  # (one cell across: both walls on it)
            F[w] -= c_w * u[w] * u[w] / d
            J[1, w] -= 2.0 * c_w * u[w] / d
        step = solve_banded((1, 1), J, -F)
        u = u + step
        if np.max(np.abs(step)) <= tol * u_inf:
            break
    else:
        raise RuntimeError("the lateral profile's Newton iteration did not converge")
    return z, u


def wall_speed(nu_t: float, c_b: float, c_w: float, G: float) -> float:
    """U(0) of a semi-infinite channel (W >> delta): the first integral nu_t U'^2 / 2 = c_b U^3 / 3 - G U +
    2 G U_inf / 3 (U' -> 0 as U -> U_inf) with the wall's condition nu_t U'(0) = c_w U(0)^2 gives
    c_w^2 U0^4 / (2 nu_t) = c_b U0^3 / 3 - G U0 + 2 G U_inf / 3, whose root below U_inf this returns."""
    u_inf = np.sqrt(G / c_b)

    def f(u):
        return c_w * c_w * u ** 4 / (2.0 * nu_t) - (c_b * u ** 3 / 3.0 - G * u + 2.0 * G * u_inf / 3.0)

    lo, hi = 0.0, u_inf  # f(0) < 0 < f(U_inf)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
