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


# --- SPHERIC test 2 (Kleefsman et al. 2005): the 3-D dam break with a box ---------------------------------------
SPHERIC2 = "kleefsman2005_H2_H4_P1_P3"
SPHERIC2_PROBES = ("H2", "H4", "P1", "P3")


def load_spheric_test2() -> dict:
    """The experiment's series: {"time": s, "P1", "P3": Pa, "H2", "H4": m} at about 1 kHz over 0-6 s."""
    text = reference_data(f"{SPHERIC2}.csv").read_text(encoding="utf-8")
    a = np.loadtxt(text.splitlines(), delimiter=",", skiprows=_header_rows(text), ndmin=2)
    return {"time": a[:, 0], "P1": a[:, 1], "P3": a[:, 2], "H2": a[:, 3], "H4": a[:, 4]}


def _header_rows(text: str) -> int:
    """Comment lines plus the column-name line at the top of a CSV's text."""
    n = 0
    for line in text.splitlines():
        if line.startswith("#") or (line and line[0].isalpha()):
            n += 1
        else:
            break
    return n


def first_above(t, x, level) -> float:
    """The first time x exceeds ``level`` (linearly interpolated between samples); NaN if never."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    k = np.flatnonzero(x > level)
    if k.size == 0:
        return math.nan
    k = int(k[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - x[k - 1]) / (x[k] - x[k - 1]) * (t[k] - t[k - 1]))


def running_mean(t, x, window) -> np.ndarray:
    """Mean of x over the trailing ``window`` seconds at each sample (irregular samples: by time)."""
    t = np.asarray(t, float)
    x = np.nan_to_num(np.asarray(x, float))
    c = np.concatenate([[0.0], np.cumsum(x)])
    lo = np.searchsorted(t, t - window, side="right")
    idx = np.arange(len(t)) + 1
    return (c[idx] - c[lo]) / np.maximum(idx - lo, 1)


def spheric_test2_scores(sim: dict, ref: dict | None = None, t_end: float = 6.0, filter_window: float = 0.01
                         ) -> dict:
    """Errors of a simulation's probe series (``sim``: {"time", "H2", "H4", "P1", "P3"}, e.g. from
    :func:`mpsflood.output.probes.read_probes`) against the experiment, over 0 to min(t_end, the run's end):

    - ``H2_mae``, ``H4_mae`` (m): mean absolute error of the heights, the simulation interpolated to the
      experiment's times; the experiment's means over the same span beside them (``H2_ref_mean`` ...);
    - ``P1_first_1kPa`` (s) and its experimental value: the first time P1 exceeds 1 kPa;
    - for P1 and P3: the peak and its time (raw samples), the peak of the ``filter_window`` running mean
      (the same filter on both), and the mean over 1 s to the end; each with ``_ref`` the experiment's."""
    ref = load_spheric_test2() if ref is None else ref
    ts = np.asarray(sim["time"], float)
    end = min(t_end, float(ts[-1]))
    sel = (ref["time"] >= 0.0) & (ref["time"] <= end)
    tr = ref["time"][sel]
    out = {"t_end": end}
    for h in ("H2", "H4"):
        if h in sim:
            out[f"{h}_mae"] = float(np.mean(np.abs(np.interp(tr, ts, sim[h]) - ref[h][sel])))
            out[f"{h}_ref_mean"] = float(np.mean(ref[h][sel]))
            out[f"{h}_mean"] = float(np.mean(np.interp(tr, ts, sim[h])))
    if "P1" in sim:
        out["P1_first_1kPa"] = first_above(ts, sim["P1"], 1000.0)
        out["P1_first_1kPa_ref"] = first_above(ref["time"], ref["P1"], 1000.0)
    for pn in ("P1", "P3"):
        if pn not in sim:
            continue
        for tag, (tt, pp) in (("", (ts, np.asarray(sim[pn], float))), ("_ref", (ref["time"], ref[pn]))):
            s = tt <= end
            tt, pp = tt[s], pp[s]
            k = int(np.nanargmax(pp))
            out[f"{pn}_peak{tag}"] = float(pp[k])
            out[f"{pn}_peak_time{tag}"] = float(tt[k])
            out[f"{pn}_peak_filtered{tag}"] = float(np.nanmax(running_mean(tt, pp, filter_window)))
            late = tt >= 1.0
            out[f"{pn}_mean_1s{tag}"] = float(np.nanmean(pp[late])) if late.any() else math.nan
    return out
