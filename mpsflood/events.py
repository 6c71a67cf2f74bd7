"""Outcomes of one run, detected from its records: timber fates, jam, blocking, overtopping, peaks.

Pure functions of record arrays (times, timber series, discharge series, depth profiles, bridge force); no I/O,
no config. :func:`settings_from_config` turns a config into the few numbers :func:`detect` needs, and
``mpsflood.output.netcdf`` reads the records back from a run file and writes the outcomes into it.

Definitions (every threshold is an ``[events]`` key of the config, with its unit, default and range):

- **at the bridge**: a timber whose bounding box lies within ``jam_distance`` of a part of the bridge (the deck,
  a pier, a drawn bridge part), or of another timber at the bridge (a jam grows upstream from the bridge);
- **held**: at the bridge and moving downstream slower than ``jam_velocity_fraction`` times the approach velocity
  U (``scene.channel.velocity``) at every record over at least ``jam_duration``; **jam**: some timber held; the
  jam is **held by** the parts within ``jam_distance`` of a held timber; it has **cleared** when no timber is held
  at the last record, at the first record after the last one with a timber held;
- **blocked**: the discharge under the deck below ``blocked_fraction`` of the inflow discharge at every record
  over at least ``blocked_duration`` (both averaged over ``average_window``);
- **overtopped**: the discharge over the deck, averaged over ``average_window``, above ``overtop_discharge``;
- **peak_backwater**: the highest mean depth over the ``backwater_reach`` upstream of the deck's face (m);
- **the bridge's parts** (:func:`bridge_parts`): ``scene.bridge``'s deck, its piers (3-D) and every
  ``[[scene.solids]]`` with ``bridge_part``, each as its bounding box; **the deck** in the definitions below is
  the box around them all (:func:`bridge_deck`); its force is the sum over the parts;
- **peak_bridge_force**: the largest magnitude of the bridge force per metre of width after a trailing moving
  average over ``average_window`` (N/m); **peak_bridge_force_mean**: the same from the force's mean over each
  record's interval (``bridge_force_mean``), which a one-step pressure spike at a record's step does not set;
- **peak_part_force_pressure**, **_contact**, **_total** (a 3-D channel): per bridge part (deck, pier_1, ...), the
  largest magnitude of the water's pressure force on it, of the timbers' contact force on it and of their sum
  (the series ``bridge_part_force``, ``bridge_part_contact``, ``bridge_part_total``), each after a trailing moving
  average of its three components over ``average_window`` (N), with its time; **peak_part_force_pressure_mean**
  and **_total_mean**: the same from the pressure force's mean over each record's interval
  (``bridge_part_force_mean``, as the contact already is), so that a one-step pressure spike at a record's step
  does not set the peak (a run from before that series has none of them);
- **timber fate**, its state at the end of the record: ``over_deck`` if its centroid was ever above the deck's
  top within the deck's length; else ``held_at_bridge`` if it is held at the last record, or was held earlier and
  is still at the bridge; else ``passed_under`` if its centroid is past the deck's upstream face; else
  ``upstream``;
- **deck time**: when the timber's downstream end first reaches the plane of the deck's upstream face (linear
  interpolation between records; NaN if never).

One detector for both dimensions: a 2-D run is the 3-D one on a channel of one column (the timbers' boxes and
the parts' have no extent across, so the distances are those in the x-y plane); a 3-D timber's box is that of
its particle extent turned by its orientation at each record (``timber_q``), a 2-D timber's turned by its angle.

"An event over at least T" means: true at every record of a run of consecutive records whose first and last
times are at least T apart; its time is the first record of the first such run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

UPSTREAM, PASSED_UNDER, OVER_DECK, HELD_AT_BRIDGE = 0, 1, 2, 3
FATES = ("upstream", "passed_under", "over_deck", "held_at_bridge")


@dataclass(frozen=True)
class Deck:
    """The bridge deck in the bed-aligned frame (m): upstream face x0, downstream end x1, underside, top."""

    x0: float
    x1: float
    y_under: float
    y_top: float


@dataclass(frozen=True)
class Thresholds:
    """The ``[events]`` keys (see ``mpsflood.config.SCHEMA``); defaults as there."""

    jam_velocity_fraction: float = 0.25
    jam_duration: float = 1.0
    jam_distance: float = 0.5
    blocked_fraction: float = 0.5
    blocked_duration: float = 0.3
    overtop_discharge: float = 0.1
    backwater_reach: float = 6.0
    average_window: float = 0.3


@dataclass(frozen=True)
class Part:
    """A part of the bridge as its bounding box (m): centre and half extents along x, y, z (an infinite half extent
    along z in 2-D: a part of the whole width)."""

    name: str
    centre: tuple
    half: tuple

    @classmethod
    def from_bounds(cls, name, x0, x1, y0, y1, z0=-math.inf, z1=math.inf) -> Part:
        zc, zh = (0.0, math.inf) if math.isinf(z0) or math.isinf(z1) else (0.5 * (z0 + z1), 0.5 * (z1 - z0))
        return cls(name, (0.5 * (x0 + x1), 0.5 * (y0 + y1), zc), (0.5 * (x1 - x0), 0.5 * (y1 - y0), zh))


@dataclass
class Settings:
    """Everything :func:`detect` needs besides the records."""

    deck: Deck
    timber_length: np.ndarray  # (n_timber,) m, along the body x axis
    timber_thickness: np.ndarray  # (n_timber,) m, along the body y axis
    approach_velocity: float  # m/s
    inflow_discharge: float  # m^2/s, nominal: used when the records hold no measured inflow
    thresholds: Thresholds = field(default_factory=Thresholds)
    timber_width: np.ndarray | None = None  # (n_timber,) m, along the body z axis (3-D; None: 2-D, no extent)
    parts: tuple = ()  # Part, ...; empty: the deck is the one part

    def part_list(self) -> tuple:
        d = self.deck
        return self.parts or (Part.from_bounds("deck", d.x0, d.x1, d.y_under, d.y_top),)

    def half_sizes(self) -> np.ndarray:
        """(n_timber, 3) body-frame half sizes."""
        n = len(self.timber_length)
        w = np.zeros(n) if self.timber_width is None else np.asarray(self.timber_width, float)
        return 0.5 * np.column_stack([np.asarray(self.timber_length, float),
                                      np.asarray(self.timber_thickness, float), w])


@dataclass
class Outcomes:
    fate: np.ndarray  # (n_timber,) int8, codes of FATES
    deck_time: np.ndarray  # (n_timber,) s, NaN: never
    hold_time: np.ndarray  # (n_timber,) s, the longest time held at the bridge (0: never)
    jam: bool
    jam_time: float
    blocked: bool
    blocked_time: float
    overtopped: bool
    overtopped_time: float
    peak_backwater: float
    peak_backwater_time: float
    peak_bridge_force: float
    peak_bridge_force_time: float
    n_records: int
    t_end: float
    jam_parts: tuple = ()  # names of the bridge parts that hold the jam
    jam_cleared: bool = False  # a jam that formed and no timber held at the last record
    jam_clear_time: float = math.nan  # s, the first record after the last one with a timber held
    width_mean: bool = False  # 3-D: the depths and discharges are means over the channel's width
    # a 3-D channel, per bridge part (n_part,): {"pressure" | "contact" | "total": (peak N, time s)}, the kinds
    # whose series the records have
    peak_part_force: dict = field(default_factory=dict)
    part_names: tuple = ()  # the bridge parts' names, in the order of peak_part_force's arrays
    # a 2-D channel: peak_bridge_force from the force's mean over each record's interval (bridge_force_mean)
    peak_bridge_force_mean: float = math.nan
    peak_bridge_force_mean_time: float = math.nan

    def summary(self) -> str:
        """One line for the terminal."""
        def ev(flag, t):
            return f"yes (from {t:.2f} s)" if flag else "no"

        jam = ev(self.jam, self.jam_time)
        if self.jam:
            jam = jam[:-1] + (f", held by {' and '.join(self.jam_parts)}" if self.jam_parts else "")
            jam += f"; cleared at {self.jam_clear_time:.2f} s)" if self.jam_cleared else "; to the end)"
        fates = ", ".join(f"{k + 1} {FATES[f]}" for k, f in enumerate(self.fate))
        force = (f", peak bridge force {self.peak_bridge_force / 1e3:.3g} kN/m"
                 if np.isfinite(self.peak_bridge_force) else "")
        total = self.peak_part_force.get("total", (np.zeros(0),))[0]
        if np.isfinite(total).any():
            k = int(np.nanargmax(total))
            name = f" ({self.part_names[k]})" if len(self.part_names) == len(total) else ""
            force += f", peak force on a bridge part {total[k] / 1e3:.3g} kN{name} (pressure + contact)"
        return (f"jam {jam}, blocked {ev(self.blocked, self.blocked_time)}, overtopped "
                f"{ev(self.overtopped, self.overtopped_time)}; peak backwater {self.peak_backwater:.3f} m"
                + (" (width mean)" if self.width_mean else "") + force + (f"; timbers: {fates}" if fates else ""))


# --- building blocks ----------------------------------------------------------------------------------------------
def _runs(cond):
    """(first, last) record index of each run of consecutive true records."""
    k, n = 0, len(cond)
    while k < n:
        if not cond[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and cond[j + 1]:
            j += 1
        yield k, j
        k = j + 1


def sustained(t, cond, duration):
    """Records that belong to a run of consecutive true records spanning at least ``duration`` (s).

    Returns (mask, start): ``mask[k]`` true for every record of such a run; ``start`` the time of the first
    record of the first such run (NaN if none)."""
    t = np.asarray(t, float)
    cond = np.asarray(cond, bool)
    mask = np.zeros(len(cond), bool)
    start = math.nan
    tol = 1e-9 * max(1.0, abs(duration))
    for k, j in _runs(cond):
        if t[j] - t[k] >= duration - tol:
            mask[k:j + 1] = True
            if math.isnan(start):
                start = float(t[k])
    return mask, start


def longest_run(t, cond) -> float:
    """The longest span (s) of consecutive true records (first to last time; 0 for a single record or none)."""
    t = np.asarray(t, float)
    return max((float(t[j] - t[k]) for k, j in _runs(cond)), default=0.0)


def moving_average(t, values, window):
    """Trailing moving average over the records with time in (t_k - window, t_k]; NaNs are skipped.

    ``values`` may be (n_time,) or (n_time, m). A window shorter than the record spacing returns the values."""
    t = np.asarray(t, float)
    v = np.asarray(values, float)
    if window <= 0 or len(t) == 0:
        return v.copy()
    lo = np.searchsorted(t, t - window + 1e-9 * max(window, 1.0), side="left")
    ok = np.isfinite(v)
    vz = np.where(ok, v, 0.0)
    zero = np.zeros((1,) + v.shape[1:])
    cs = np.concatenate([zero, np.cumsum(vz, axis=0)])
    cn = np.concatenate([zero, np.cumsum(ok, axis=0)])
    idx = np.arange(len(t))
    s = cs[idx + 1] - cs[lo]
    c = cn[idx + 1] - cn[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c > 0, s / np.maximum(c, 1), np.nan)


def half_extents(length, thickness, angle):
    """Half extents (hx, hy) of the bounding box of a timber (length x thickness) turned by ``angle`` (rad)."""
    c, s = np.abs(np.cos(angle)), np.abs(np.sin(angle))
    return 0.5 * (c * length + s * thickness), 0.5 * (s * length + c * thickness)


def extents_2d(angle, half):
    """(n_time, n_timber, 3) half extents of the timbers' boxes (body half sizes ``half`` (n_timber, 3)) turned
    about z by ``angle`` (n_time, n_timber)."""
    hx, hy = half_extents(2 * half[None, :, 0], 2 * half[None, :, 1], np.asarray(angle, float))
    return np.stack([hx, hy, np.broadcast_to(half[None, :, 2], hx.shape)], axis=-1)


def extents_quat(q, half):
    """(n_time, n_timber, 3) half extents of the timbers' boxes (body half sizes ``half`` (n_timber, 3)) turned by
    the unit quaternions ``q`` (n_time, n_timber, 4: w, x, y, z): |R| h."""
    q = np.asarray(q, float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    r = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                  np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                  np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)
    return np.einsum("...ij,...j->...i", np.abs(r), np.broadcast_to(half, q.shape[:-1] + (3,)))


def box_gap(ca, ha, cb, hb):
    """Distance (m) between axis-aligned boxes given by centres and half extents (..., 3), 0 where they overlap;
    an infinite half extent (a 2-D part across the whole width) adds no gap along its axis."""
    with np.errstate(invalid="ignore"):
        d = np.maximum(np.abs(np.asarray(ca) - np.asarray(cb)) - np.asarray(ha) - np.asarray(hb), 0.0)
    return np.sqrt(np.sum(np.where(np.isnan(d), 0.0, d) ** 2, axis=-1))


def deck_gap(x, y, hx, hy, deck: Deck):
    """Distance (m) between a timber's bounding box and the deck, in the x-y plane."""
    p = Part.from_bounds("deck", deck.x0, deck.x1, deck.y_under, deck.y_top)
    return box_gap(np.stack([x, y, np.zeros_like(np.asarray(x, float))], -1),
                   np.stack([hx, hy, np.zeros_like(np.asarray(hx, float))], -1), p.centre, p.half)


def part_gaps(c, h, parts) -> np.ndarray:
    """(n_timber, n_part) distances between the timbers' boxes (centres ``c``, half extents ``h``, (n_timber, 3))
    and the bridge's parts."""
    pc = np.array([p.centre for p in parts], float).reshape(-1, 3)
    ph = np.array([p.half for p in parts], float).reshape(-1, 3)
    return box_gap(c[:, None, :], h[:, None, :], pc[None], ph[None])


def at_bridge(c, h, parts, distance):
    """Which timbers of one record are at the bridge: within ``distance`` of a part, or of a timber already at
    the bridge (grown to a fixed point). Centres ``c`` and half extents ``h`` (n_timber, 3)."""
    near = (part_gaps(c, h, parts) <= distance).any(axis=1)
    while True:
        if not near.any():
            return near
        g = box_gap(c[:, None, :], h[:, None, :], c[None, near], h[None, near])
        grown = near | (g <= distance).any(axis=1)
        if (grown == near).all():
            return near
        near = grown


def crossing_time(t, f, level) -> float:
    """The first time the series ``f`` reaches ``level`` from below, linearly interpolated (NaN if never)."""
    t = np.asarray(t, float)
    f = np.asarray(f, float)
    hit = np.flatnonzero(f >= level)
    if hit.size == 0:
        return math.nan
    k = int(hit[0])
    if k == 0 or not np.isfinite(f[k - 1]):
        return float(t[k])
    return float(t[k - 1] + (level - f[k - 1]) / (f[k] - f[k - 1]) * (t[k] - t[k - 1]))


# --- the detectors ------------------------------------------------------------------------------------------------
def timber_outcomes(t, c, h, u, parts, deck: Deck, approach_velocity, th: Thresholds):
    """Per timber: fate codes, deck time, longest hold (s); the held mask (n_time, n_timber); and which parts
    hold the jam (n_part,) bool.

    ``c, h``: (n_time, n_timber, 3) centroids and half extents of the timbers' boxes (:func:`extents_2d`,
    :func:`extents_quat`); ``u`` (n_time, n_timber) downstream velocity; ``parts``: the bridge's (:class:`Part`)."""
    t = np.asarray(t, float)
    c, h, u = (np.asarray(a, float) for a in (c, h, u))
    nt, nb = u.shape
    x, y, hx = c[..., 0], c[..., 1], h[..., 0]
    slow = u < th.jam_velocity_fraction * approach_velocity
    near = np.zeros((nt, nb), bool)
    for k in range(nt):
        near[k] = at_bridge(c[k], h[k], parts, th.jam_distance)
    bridge = near & slow  # at the bridge and slow
    held = np.zeros((nt, nb), bool)
    hold_time = np.zeros(nb)
    deck_time = np.full(nb, math.nan)
    fate = np.full(nb, UPSTREAM, np.int8)
    ever_over = ((x >= deck.x0) & (x <= deck.x1) & (y > deck.y_top)).any(axis=0)
    for i in range(nb):
        held[:, i], _ = sustained(t, bridge[:, i], th.jam_duration)
        hold_time[i] = longest_run(t, bridge[:, i])
        deck_time[i] = crossing_time(t, x[:, i] + hx[:, i], deck.x0)
        if ever_over[i]:
            fate[i] = OVER_DECK
        elif held[-1, i] or (held[:, i].any() and near[-1, i]):
            fate[i] = HELD_AT_BRIDGE
        elif x[-1, i] > deck.x0:
            fate[i] = PASSED_UNDER
    holding = np.zeros(len(parts), bool)
    for k in np.flatnonzero(held.any(axis=1)):
        holding |= (part_gaps(c[k, held[k]], h[k, held[k]], parts) <= th.jam_distance).any(axis=0)
    return fate, deck_time, hold_time, held, holding


def blocked(t, q_under, q_in, th: Thresholds):
    """(event, start time): averaged q_under below blocked_fraction of the averaged q_in over blocked_duration."""
    qu = moving_average(t, q_under, th.average_window)
    qi = moving_average(t, q_in, th.average_window)
    with np.errstate(invalid="ignore"):
        cond = qu < th.blocked_fraction * qi
    mask, start = sustained(t, cond, th.blocked_duration)
    return bool(mask.any()), start


def overtopped(t, q_over, th: Thresholds):
    """(event, first time): the averaged discharge over the deck above overtop_discharge."""
    q = moving_average(t, q_over, th.average_window)
    with np.errstate(invalid="ignore"):
        hit = np.flatnonzero(q > th.overtop_discharge)
    return (True, float(np.asarray(t)[hit[0]])) if hit.size else (False, math.nan)


def peak_backwater(t, stations, depth, deck: Deck, reach):
    """(peak, time): the highest over the records of the mean depth over stations in [x0 - reach, x0) (m)."""
    stations = np.asarray(stations, float)
    sel = (stations >= deck.x0 - reach - 1e-9) & (stations < deck.x0)
    if not sel.any():
        return math.nan, math.nan
    h = np.asarray(depth, float)[:, sel].mean(axis=1)
    return _peak(t, h)


def peak_force(t, fx, fy, window):
    """(peak, time): the largest |F| of the force (N/m) after a trailing moving average of both components."""
    f = moving_average(t, np.column_stack([fx, fy]), window)
    return _peak(t, np.hypot(f[:, 0], f[:, 1]))


# the kinds of peak per bridge part and the series each reads; the _mean kinds read the pressure force's mean over
# each record's interval (bridge_part_force_mean, as the contact already is), which a one-step MPS pressure spike at
# a record's step does not set; bridge_part_total_mean (that mean plus the contact) is formed by detect()
PART_FORCES = {"pressure": "bridge_part_force", "contact": "bridge_part_contact", "total": "bridge_part_total",
               "pressure_mean": "bridge_part_force_mean", "total_mean": "bridge_part_total_mean"}


def peak_part_forces(t, fx, fy, fz, window):
    """(peak (n_part,), time (n_part,)): per part, the largest |F| of the force (N) after a trailing moving
    average of its three components ``fx, fy, fz`` (n_time, n_part)."""
    f = np.stack([np.asarray(a, float) for a in (fx, fy, fz)], axis=-1)
    nt, npart = f.shape[:2]
    m = moving_average(t, f.reshape(nt, -1), window).reshape(nt, npart, 3)
    mag = np.sqrt(np.sum(m * m, axis=-1))
    out = [_peak(t, mag[:, k]) for k in range(npart)]
    return np.array([p for p, _ in out], float), np.array([tk for _, tk in out], float)


def _peak(t, v):
    ok = np.isfinite(v)
    if not ok.any():
        return math.nan, math.nan
    k = int(np.flatnonzero(ok)[np.argmax(v[ok])])
    return float(v[k]), float(np.asarray(t)[k])


def timber_boxes(rec: dict, s: Settings):
    """(centres, half extents), each (n_time, n_timber, 3), of the timbers' boxes in the records: turned by
    ``timber_q`` (3-D) or ``timber_angle`` (2-D, at z = 0)."""
    half = s.half_sizes()
    x = np.asarray(rec["timber_x"], float)
    z = np.asarray(rec["timber_z"], float) if "timber_z" in rec else np.zeros_like(x)
    c = np.stack([x, np.asarray(rec["timber_y"], float), z], axis=-1)
    if "timber_q" in rec:
        return c, extents_quat(rec["timber_q"], half)
    return c, extents_2d(rec.get("timber_angle", np.zeros_like(x)), half)


def detect(rec: dict, s: Settings) -> Outcomes:
    """All outcomes of one run from its records, in two or three dimensions.

    ``rec`` maps names of the output file to arrays over its records: ``time``; ``timber_x``, ``timber_y``,
    ``timber_u`` (n_time, n_timber) with ``timber_angle`` (2-D) or ``timber_z`` and ``timber_q`` (n_time,
    n_timber, 4) (3-D); ``discharge_in``, ``discharge_under``, ``discharge_over``, ``bridge_force_x``,
    ``bridge_force_y``, ``bridge_force_mean_x``, ``bridge_force_mean_y`` (n_time,); ``depth`` (n_time, n_station)
    with ``x_station``; a 3-D channel's ``bridge_part_force_x`` ... ``bridge_part_total_z`` and
    ``bridge_part_force_mean_x/y/z`` (n_time, n_part). Missing series give no event
    (timbers, discharges) or NaN (peaks); a missing ``discharge_in`` is taken as the nominal
    ``Settings.inflow_discharge``."""
    th = s.thresholds
    t = np.asarray(rec["time"], float)
    n = len(t)
    parts = s.part_list()
    jam_parts, cleared, clear_time = (), False, math.nan
    if "timber_x" in rec and np.ndim(rec["timber_x"]) == 2 and np.shape(rec["timber_x"])[1] > 0 and n:
        c, h = timber_boxes(rec, s)
        fate, deck_time, hold_time, held, holding = timber_outcomes(t, c, h, rec["timber_u"], parts, s.deck,
                                                                    s.approach_velocity, th)
        rows = np.flatnonzero(held.any(axis=1))
        jam, jam_time = (True, float(t[rows[0]])) if rows.size else (False, math.nan)
        if jam:
            jam_parts = tuple(p.name for p, on in zip(parts, holding, strict=True) if on)
            cleared = bool(rows[-1] < n - 1)
            clear_time = float(t[rows[-1] + 1]) if cleared else math.nan
    else:
        fate, deck_time, hold_time = np.zeros(0, np.int8), np.zeros(0), np.zeros(0)
        jam, jam_time = False, math.nan
    blk, blk_time = False, math.nan
    if "discharge_under" in rec and n:
        q_in = rec["discharge_in"] if "discharge_in" in rec else np.full(n, s.inflow_discharge)
        blk, blk_time = blocked(t, rec["discharge_under"], q_in, th)
    over, over_time = overtopped(t, rec["discharge_over"], th) if "discharge_over" in rec and n else (False,
                                                                                                       math.nan)
    pb = (peak_backwater(t, rec["x_station"], rec["depth"], s.deck, th.backwater_reach)
          if "depth" in rec and "x_station" in rec and n else (math.nan, math.nan))
    pf, pfm = ((peak_force(t, rec[f"{name}_x"], rec[f"{name}_y"], th.average_window)
                if f"{name}_x" in rec and n else (math.nan, math.nan))
               for name in ("bridge_force", "bridge_force_mean"))
    series = dict(rec)
    if all(f"bridge_part_{k}_x" in rec for k in ("force_mean", "contact")):
        for ax in "xyz":
            series[f"bridge_part_total_mean_{ax}"] = (np.asarray(rec[f"bridge_part_force_mean_{ax}"], float)
                                                     + np.asarray(rec[f"bridge_part_contact_{ax}"], float))
    parts_peak = {kind: peak_part_forces(t, *(series[f"{name}_{ax}"] for ax in "xyz"), th.average_window)
                  for kind, name in PART_FORCES.items() if f"{name}_x" in series and np.ndim(series[f"{name}_x"]) == 2
                  and n}
    return Outcomes(fate=fate, deck_time=deck_time, hold_time=hold_time, jam=jam, jam_time=jam_time, blocked=blk,
                    blocked_time=blk_time, overtopped=over, overtopped_time=over_time, peak_backwater=pb[0],
                    peak_backwater_time=pb[1], peak_bridge_force=pf[0], peak_bridge_force_time=pf[1],
                    n_records=n, t_end=float(t[-1]) if n else math.nan, jam_parts=jam_parts, jam_cleared=cleared,
                    jam_clear_time=clear_time, width_mean=s.timber_width is not None,
                    peak_part_force=parts_peak, part_names=tuple(p.name for p in parts),
                    peak_bridge_force_mean=pfm[0], peak_bridge_force_mean_time=pfm[1])


def _size(tb) -> tuple[float, float]:
    """(length, thickness) of a timber's bounding box at angle 0: a supplied round one is its diameter square."""
    if getattr(tb, "time", None) is not None and tb.shape == "round":
        return tb.diameter, tb.diameter
    return tb.length, tb.thickness


def bridge_parts(cfg) -> list:
    """The parts of the channel's bridge as (name, (x0, x1, y0, y1) bounding box, m): ``deck`` for
    ``scene.bridge`` when enabled, then each ``[[scene.solids]]`` with ``bridge_part = true`` (its polygon's
    box). Empty for a tank or a channel without a bridge."""
    s = cfg.scene
    if s.type != "channel":
        return []
    out = []
    b = s.bridge
    if b.enabled:
        out.append(("deck", (b.x, b.x + b.length, b.clearance, b.clearance + b.thickness)))
    for sd in s.solids:
        if sd.bridge_part and sd.polygon is not None:
            v = np.asarray(sd.polygon, float)
            out.append((sd.name, (float(v[:, 0].min()), float(v[:, 0].max()), float(v[:, 1].min()),
                                  float(v[:, 1].max()))))
    return out


def bridge_deck(cfg) -> Deck | None:
    """The bridge the outcomes are taken at: the box around all its parts (``bridge_parts``): upstream face,
    downstream end, lowest soffit, highest top. None without a bridge."""
    parts = bridge_parts(cfg)
    if not parts:
        return None
    r = np.array([p[1] for p in parts], float)
    return Deck(float(r[:, 0].min()), float(r[:, 1].max()), float(r[:, 2].min()), float(r[:, 3].max()))


def part_boxes(cfg) -> tuple:
    """The bridge's parts as :class:`Part` boxes: in 2-D those of :func:`bridge_parts` across the whole width; in
    3-D the deck over the channel's width, each pier (``pier_1``, ...: ``scene.bridge.piers[1]``, ...; a round
    pier's square around its circle) from the bed to the soffit, and each drawn solid with ``bridge_part`` (its
    prism's bounding box)."""
    if cfg.scene.dimension != 3:
        return tuple(Part.from_bounds(name, *box) for name, box in bridge_parts(cfg))
    from .scene.common3d import pier_boxes, prisms, width

    b = cfg.scene.bridge
    if cfg.scene.type != "channel" or not b.enabled:
        return ()
    out = [Part.from_bounds("deck", b.x, b.x + b.length, b.clearance, b.clearance + b.thickness, 0.0, width(cfg))]
    out += [Part.from_bounds(f"pier_{i}", *px, *py, *pz) for i, (px, py, pz) in enumerate(pier_boxes(cfg), 1)]
    for pr in prisms(cfg):  # a drawn part of the bridge: its bounding box
        if pr.bridge_part:
            out.append(Part.from_bounds(pr.name, *(v for ax in pr.box for v in ax)))
    return tuple(out)


def settings_from_config(cfg) -> Settings | None:
    """The settings of a channel run with a bridge (``scene.bridge`` or solids with ``bridge_part``) and
    ``events.enabled``, in two or three dimensions; None for any other run."""
    s = cfg.scene
    deck = bridge_deck(cfg)
    if deck is None or not cfg.events.enabled:
        return None
    ev = cfg.events
    th = Thresholds(**{k: getattr(ev, k) for k in Thresholds.__dataclass_fields__})
    from .scene.supply import timber_shapes  # the [[scene.timbers]], then the supplied ones

    shapes = timber_shapes(cfg)
    if s.dimension == 3:
        from .scene.timbers import half_sizes

        h = np.array([half_sizes(tb, cfg.particles.l0) for tb in shapes], float).reshape(-1, 3)
        size = 2 * h.T
    else:
        size = np.array([[_size(tb)[0] for tb in shapes], [_size(tb)[1] for tb in shapes]], float).reshape(2, -1)
    return Settings(
        deck=deck,
        timber_length=size[0],
        timber_thickness=size[1],
        timber_width=size[2] if s.dimension == 3 else None,
        approach_velocity=s.channel.velocity,
        inflow_discharge=s.channel.velocity * s.channel.depth,
        thresholds=th,
        parts=part_boxes(cfg),
    )
