"""Reference data and error measures for validation (surge fronts of collapsing columns)."""

from __future__ import annotations

import math

import numpy as np

from .resources import reference_data


def load_front(name: str, n2: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(T, Z) of a stored front curve; ``name`` is the CSV stem; ``n2`` selects a Martin & Moyce aspect."""
    rows = []
    for line in reference_data(f"{name}.csv").read_text(encoding="utf-8").splitlines():
        if not line or line.startswith("#") or line[0].isalpha():
            continue
        rows.append([float(v) for v in line.split(",")])
    a = np.array(rows)
    if a.shape[1] == 3:
        a = a[a[:, 0] == (n2 if n2 is not None else 2)][:, 1:]
    return a[:, 0], a[:, 1]


def front_error(t: np.ndarray, x_front: np.ndarray, L: float, g: float, ref: tuple, T_max: float = 3.0,
                time_scale: str = "2g/L", relative: bool = True) -> float:
    """Mean relative error of the simulated front Z = x/L against a reference (T, Z) up to T_max (``relative``
    False: the mean absolute error of Z, in units of L)."""
    scale = math.sqrt(2 * g / L) if time_scale == "2g/L" else math.sqrt(g / L)
    T = t * scale
    Z = x_front / L
    Tr, Zr = ref
    sel = (Tr <= T_max) & (Tr >= T.min()) & (Tr <= T.max())
    Zs = np.interp(Tr[sel], T, Z)
    err = np.abs(Zs - Zr[sel])
    return float(np.mean(err / Zr[sel] if relative else err))
