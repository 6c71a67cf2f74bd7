"""Outcomes of a 3-D channel run (``scene.type = "channel"``, ``scene.dimension = 3``): where each timber ends
(upstream, passed under the deck, over the deck, held at the bridge: at the deck or its piers) and whether a jam
formed, by the 2-D detector (:func:`mpsflood.events.timber_outcomes`) on the timbers' x-y motion.

A 3-D timber enters it as the rectangle of its extents along x and y at the start (its particles' extent under
its initial orientation: a log across the flow is its diameter long in x), moving with its centroid; "at the
bridge" is within ``events.jam_distance`` of the deck's x-y rectangle (which the piers stand under) or of a
timber already there, "held" is there and slower than ``events.jam_velocity_fraction`` of the approach velocity
for ``events.jam_duration``. The discharge-based outcomes of 2-D (blocked, overtopped) and the peak backwater are
not detected in 3-D yet: gauges (``[[output.probes]]``) record the water levels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .events import FATES, Deck, Thresholds, timber_outcomes


@dataclass
class Outcomes3D:
    fate: np.ndarray  # (n_timber,) int8, codes of mpsflood.events.FATES
    deck_time: np.ndarray  # (n_timber,) s: the timber's downstream extent first at the deck's upstream face
    hold_time: np.ndarray  # (n_timber,) s: the longest time held at the bridge
    jam: bool
    jam_time: float
    n_records: int
    t_end: float

    def summary(self) -> str:
        fates = ", ".join(f"{k + 1} {FATES[f]}" for k, f in enumerate(self.fate))
        jam = f"yes (from {self.jam_time:.2f} s)" if self.jam else "no"
        return (f"jam {jam}" + (f"; timbers: {fates}" if fates else "")
                + " (3-D: blocked, overtopped and backwater not detected; see the gauges)")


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


def detect3d(t, x, y, u, cfg) -> Outcomes3D | None:
    """The outcomes from the records' time (n_time,) and the timbers' centroid x, y and downstream velocity u
    (n_time, n_timber)."""
    st = settings3d(cfg)
    if st is None or len(t) == 0:
        return None
    deck, th, h = st
    nb = h.shape[0]
    if nb == 0:
        return Outcomes3D(np.zeros(0, np.int8), np.zeros(0), np.zeros(0), False, math.nan, len(t), float(t[-1]))
    angle = np.zeros_like(np.asarray(x, float))
    fate, deck_time, hold_time, held = timber_outcomes(t, x, y, angle, u, 2 * h[:, 0], 2 * h[:, 1], deck,
                                                       cfg.scene.channel.velocity, th)
    jam = bool(held.any())
    jam_time = math.nan
    if jam:  # as 2-D: the first record at which some timber is held (its hold then lasts jam_duration)
        jam_time = float(t[int(np.flatnonzero(held.any(axis=1))[0])])
    return Outcomes3D(fate, deck_time, hold_time, jam, jam_time, len(t), float(t[-1]))
