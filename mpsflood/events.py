"""Outcomes of one run, detected from its records: timber fates, jam, blocking, overtopping, peaks.

Pure functions of record arrays (times, timber series, discharge series, depth profiles, bridge force); no I/O,
no config. :func:`settings_from_config` turns a config into the few numbers :func:`detect` needs, and
``mpsflood.output.netcdf`` reads the records back from a run file and writes the outcomes into it.

Definitions (every threshold is an ``[events]`` key of the config, with its unit, default and range):

- **at the bridge**: a timber whose bounding box lies within ``jam_distance`` of the deck, or of another timber at
  the bridge (a jam grows upstream from the deck);
- **held**: at the bridge and moving downstream slower than ``jam_velocity_fraction`` times the approach velocity
  U (``scene.channel.velocity``) at every record over at least ``jam_duration``; **jam**: some timber held;
- **blocked**: the discharge under the deck below ``blocked_fraction`` of the inflow discharge at every record
  over at least ``blocked_duration`` (both averaged over ``average_window``);
- **overtopped**: the discharge over the deck, averaged over ``average_window``, above ``overtop_discharge``;
- **peak_backwater**: the highest mean depth over the ``backwater_reach`` upstream of the deck's face (m);
- **the bridge** (the deck above): ``scene.bridge``'s deck and every ``[[scene.solids]]`` with ``bridge_part``,
  taken as the box around them all (:func:`bridge_deck`); its force is the sum over the parts;
- **peak_bridge_force**: the largest magnitude of the bridge force per metre of width after a trailing moving
  average over ``average_window`` (N/m);
- **timber fate** at the end of the record: ``over_deck`` if its centroid was ever above the deck's top within the
  deck's length; else ``held_at_bridge`` if it is held at the last record; else ``passed_under`` if its centroid is
  past the deck's upstream face; else ``held_at_bridge`` if it was held earlier and is still at the bridge; else
  ``upstream``;
- **deck time**: when the timber's downstream end first reaches the plane of the deck's upstream face (linear
  interpolation between records; NaN if never).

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


@dataclass
class Settings:
    """Everything :func:`detect` needs besides the records."""

    deck: Deck
    timber_length: np.ndarray  # (n_timber,) m
    timber_thickness: np.ndarray  # (n_timber,) m
    approach_velocity: float  # m/s
    inflow_discharge: float  # m^2/s, nominal: used when the records hold no measured inflow
    thresholds: Thresholds = field(default_factory=Thresholds)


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

    def summary(self) -> str:
        """One line for the terminal."""
        def ev(flag, t):
            return f"yes (from {t:.2f} s)" if flag else "no"

        fates = ", ".join(f"{k + 1} {FATES[f]}" for k, f in enumerate(self.fate))
        return (f"jam {ev(self.jam, self.jam_time)}, blocked {ev(self.blocked, self.blocked_time)}, overtopped "
                f"{ev(self.overtopped, self.overtopped_time)}; peak backwater {self.peak_backwater:.3f} m, peak "
                f"bridge force {self.peak_bridge_force / 1e3:.3g} kN/m" + (f"; timbers: {fates}" if fates else ""))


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


def box_gap(xa, ya, hxa, hya, xb, yb, hxb, hyb):
    """Distance (m) between two axis-aligned boxes given by centres and half extents (0 where they overlap)."""
    dx = np.maximum(np.abs(xa - xb) - hxa - hxb, 0.0)
    dy = np.maximum(np.abs(ya - yb) - hya - hyb, 0.0)
    return np.hypot(dx, dy)


def deck_gap(x, y, hx, hy, deck: Deck):
    """Distance (m) between a timber's bounding box and the deck."""
    return box_gap(x, y, hx, hy, 0.5 * (deck.x0 + deck.x1), 0.5 * (deck.y_under + deck.y_top),
                   0.5 * (deck.x1 - deck.x0), 0.5 * (deck.y_top - deck.y_under))


def at_bridge(x, y, hx, hy, deck: Deck, distance):
    """Which timbers of one record are at the bridge: within ``distance`` of the deck, or of a timber already at
    the bridge (grown to a fixed point). Arrays (n_timber,) of centroids and bounding-box half extents."""
    near = deck_gap(x, y, hx, hy, deck) <= distance
    while True:
        if not near.any():
            return near
        g = box_gap(x[:, None], y[:, None], hx[:, None], hy[:, None], x[None, near], y[None, near],
                    hx[None, near], hy[None, near])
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
def timber_outcomes(t, x, y, angle, u, length, thickness, deck: Deck, approach_velocity, th: Thresholds):
    """Per timber: fate codes, deck time, longest hold (s); and the held mask (n_time, n_timber).

    ``x, y, angle, u``: (n_time, n_timber) centroid, angle (rad) and downstream velocity."""
    t = np.asarray(t, float)
    x, y, angle, u = (np.asarray(a, float) for a in (x, y, angle, u))
    nt, nb = x.shape
    length = np.broadcast_to(np.asarray(length, float), (nb,))
    thickness = np.broadcast_to(np.asarray(thickness, float), (nb,))
    hx, hy = half_extents(length[None, :], thickness[None, :], angle)
    slow = u < th.jam_velocity_fraction * approach_velocity
    bridge = np.zeros((nt, nb), bool)  # at the bridge and slow
    for k in range(nt):
        bridge[k] = at_bridge(x[k], y[k], hx[k], hy[k], deck, th.jam_distance) & slow[k]
    held = np.zeros((nt, nb), bool)
    hold_time = np.zeros(nb)
    deck_time = np.full(nb, math.nan)
    fate = np.full(nb, UPSTREAM, np.int8)
    ever_over = ((x >= deck.x0) & (x <= deck.x1) & (y > deck.y_top)).any(axis=0)
    near_end = at_bridge(x[-1], y[-1], hx[-1], hy[-1], deck, th.jam_distance)
    for i in range(nb):
        held[:, i], _ = sustained(t, bridge[:, i], th.jam_duration)
        hold_time[i] = longest_run(t, bridge[:, i])
        deck_time[i] = crossing_time(t, x[:, i] + hx[:, i], deck.x0)
        if ever_over[i]:
            fate[i] = OVER_DECK
        elif held[-1, i]:
            fate[i] = HELD_AT_BRIDGE
        elif x[-1, i] > deck.x0:
            fate[i] = PASSED_UNDER
        elif held[:, i].any() and near_end[i]:
            fate[i] = HELD_AT_BRIDGE
    return fate, deck_time, hold_time, held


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


def _peak(t, v):
    ok = np.isfinite(v)
    if not ok.any():
        return math.nan, math.nan
    k = int(np.flatnonzero(ok)[np.argmax(v[ok])])
    return float(v[k]), float(np.asarray(t)[k])


def detect(rec: dict, s: Settings) -> Outcomes:
    """All outcomes of one run from its records.

    ``rec`` maps names of the output file to arrays over its records: ``time``; ``timber_x``, ``timber_y``,
    ``timber_angle``, ``timber_u`` (n_time, n_timber); ``discharge_in``, ``discharge_under``, ``discharge_over``,
    ``bridge_force_x``, ``bridge_force_y`` (n_time,); ``depth`` (n_time, n_station) with ``x_station``. Missing
    series give no event (timbers, discharges) or NaN (peaks); a missing ``discharge_in`` is taken as the nominal
    ``Settings.inflow_discharge``."""
    th = s.thresholds
    t = np.asarray(rec["time"], float)
    n = len(t)
    if "timber_x" in rec and np.ndim(rec["timber_x"]) == 2 and np.shape(rec["timber_x"])[1] > 0 and n:
        fate, deck_time, hold_time, held = timber_outcomes(
            t, rec["timber_x"], rec["timber_y"], rec["timber_angle"], rec["timber_u"], s.timber_length,
            s.timber_thickness, s.deck, s.approach_velocity, th)
        rows = np.flatnonzero(held.any(axis=1))
        jam, jam_time = (True, float(t[rows[0]])) if rows.size else (False, math.nan)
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
          if "depth" in rec and n else (math.nan, math.nan))
    pf = (peak_force(t, rec["bridge_force_x"], rec["bridge_force_y"], th.average_window)
          if "bridge_force_x" in rec and n else (math.nan, math.nan))
    return Outcomes(fate=fate, deck_time=deck_time, hold_time=hold_time, jam=jam, jam_time=jam_time, blocked=blk,
                    blocked_time=blk_time, overtopped=over, overtopped_time=over_time, peak_backwater=pb[0],
                    peak_backwater_time=pb[1], peak_bridge_force=pf[0], peak_bridge_force_time=pf[1],
                    n_records=n, t_end=float(t[-1]) if n else math.nan)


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


def settings_from_config(cfg) -> Settings | None:
    """The settings of a channel run with a bridge (``scene.bridge`` or solids with ``bridge_part``) and
    ``events.enabled``; None for any other run."""
    from .scene.supply import timber_shapes

    s = cfg.scene
    deck = bridge_deck(cfg)
    if deck is None or not cfg.events.enabled:
        return None
    ev = cfg.events
    th = Thresholds(**{k: getattr(ev, k) for k in Thresholds.__dataclass_fields__})
    return Settings(
        deck=deck,
        timber_length=np.array([_size(tb)[0] for tb in timber_shapes(cfg)], float),
        timber_thickness=np.array([_size(tb)[1] for tb in timber_shapes(cfg)], float),
        approach_velocity=s.channel.velocity,
        inflow_discharge=s.channel.velocity * s.channel.depth,
        thresholds=th,
    )
