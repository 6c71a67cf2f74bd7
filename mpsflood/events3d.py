"""Outcomes of a 3-D channel run (``scene.type = "channel"``, ``scene.dimension = 3``): where each timber ends
(upstream, passed under the deck, over the deck, held at the bridge: at the deck or its piers) and whether a jam
formed, by the 2-D detector (:func:`mpsflood.events.timber_outcomes`) on the timbers' x-y motion.

A 3-D timber enters it as the rectangle of its extents along x and y at the start (its particles' extent under
its initial orientation: a log across the flow is its diameter long in x), moving with its centroid; "at the
bridge" is within ``events.jam_distance`` of the deck's x-y rectangle (which the piers stand under) or of a
timber already there, "held" is there and slower than ``events.jam_velocity_fraction`` of the approach velocity
for ``events.jam_duration``.

The flow's outcomes are the 2-D definitions (:mod:`mpsflood.events`) on the records' width-averaged series
(:func:`mpsflood.simulation3d.channel_series`): **blocked**, the discharge under the deck (over the channel's
width, m^2/s) below ``events.blocked_fraction`` of the inflow's for ``events.blocked_duration``; **overtopped**,
the discharge over the deck above ``events.overtop_discharge``; **peak_backwater**, the highest width-mean depth
over ``events.backwater_reach`` upstream of the deck's face.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .events import FATES, Deck, Thresholds, blocked, overtopped, peak_backwater, timber_outcomes


@dataclass
class Outcomes3D:
    fate: np.ndarray  # (n_timber,) int8, codes of mpsflood.events.FATES
    deck_time: np.ndarray  # (n_timber,) s: the timber's downstream extent first at the deck's upstream face
    hold_time: np.ndarray  # (n_timber,) s: the longest time held at the bridge
    jam: bool
    jam_time: float
    n_records: int
    t_end: float
    blocked: bool = False
    blocked_time: float = math.nan
    overtopped: bool = False
    overtopped_time: float = math.nan
    peak_backwater: float = math.nan  # m, width-mean depth
    peak_backwater_time: float = math.nan

    def summary(self) -> str:
        def ev(flag, t):
            return f"yes (from {t:.2f} s)" if flag else "no"

        fates = ", ".join(f"{k + 1} {FATES[f]}" for k, f in enumerate(self.fate))
        return (f"jam {ev(self.jam, self.jam_time)}, blocked {ev(self.blocked, self.blocked_time)}, overtopped "
                f"{ev(self.overtopped, self.overtopped_time)}; peak backwater {self.peak_backwater:.3f} m (width "
                f"mean) at {self.peak_backwater_time:.2f} s" + (f"; timbers: {fates}" if fates else ""))


def settings3d(cfg):
    """(deck, thresholds, half extents (n, 2) along x and y) of a 3-D channel with a bridge and events.enabled;
    None otherwise."""
    from .scene.timbers3d import half_sizes, orientation

    s = cfg.scene
    if s.type != "channel" or not s.bridge.enabled or not cfg.events.enabled:
        return None
    b = s.bridge
    deck = Deck(b.x, b.x + b.length, b.clearance, b.clearance + b.thickness)
    ev = cfg.events
    th = Thresholds(**{k: getattr(ev, k) for k in Thresholds.__dataclass_fields__})
    l0 = cfg.particles.l0
    h = np.array([(np.abs(orientation(tb)) @ half_sizes(tb, l0))[:2] for tb in s.timbers], float).reshape(-1, 2)
    return deck, th, h


def detect3d(t, x, y, u, cfg, flow: dict | None = None) -> Outcomes3D | None:
    """The outcomes from the records' time (n_time,) and the timbers' centroid x, y and downstream velocity u
    (n_time, n_timber; None for no timbers); ``flow``: the records' ``discharge_in``, ``discharge_under``,
    ``discharge_over`` (n_time,), ``depth`` (n_time, n_station) and ``x_station``, those there are."""
    st = settings3d(cfg)
    if st is None or len(t) == 0:
        return None
    deck, th, h = st
    t = np.asarray(t, float)
    nb = h.shape[0]
    fate, deck_time, hold_time = np.zeros(0, np.int8), np.zeros(0), np.zeros(0)
    jam, jam_time = False, math.nan
    if nb and x is not None:
        angle = np.zeros_like(np.asarray(x, float))
        fate, deck_time, hold_time, held = timber_outcomes(t, x, y, angle, u, 2 * h[:, 0], 2 * h[:, 1], deck,
                                                           cfg.scene.channel.velocity, th)
        jam = bool(held.any())
        if jam:  # as 2-D: the first record at which some timber is held (its hold then lasts jam_duration)
            jam_time = float(t[int(np.flatnonzero(held.any(axis=1))[0])])
    out = Outcomes3D(fate, deck_time, hold_time, jam, jam_time, len(t), float(t[-1]))
    flow = flow or {}
    if "discharge_under" in flow:
        q_in = flow.get("discharge_in")
        if q_in is None:  # no soluble wall: the nominal U h
            q_in = np.full(len(t), cfg.scene.channel.velocity * cfg.scene.channel.depth)
        out.blocked, out.blocked_time = blocked(t, flow["discharge_under"], q_in, th)
    if "discharge_over" in flow:
        out.overtopped, out.overtopped_time = overtopped(t, flow["discharge_over"], th)
    if "depth" in flow and "x_station" in flow:
        out.peak_backwater, out.peak_backwater_time = peak_backwater(t, flow["x_station"], flow["depth"], deck,
                                                                     th.backwater_reach)
    return out
