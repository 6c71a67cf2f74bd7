"""Releases of a drift supply (``[scene.timber_supply]``, mpsflood/scene/supply.py) during the run.

A supplied timber's particles exist from the start as DORMANT particles (out of the neighbour lists, the solve
and every kernel) at the release point; its body is ``held`` (no motion, NaN in the ``timber_*`` series). At the
end of the first step whose new time reaches its release time, the timber is released:

- if a particle of another timber lies within l0 of its footprint, the release waits (checked after every step;
  later timbers queue behind it, in order);
- the fluid particles inside its footprint, or closer than 0.8 l0 to one of its particles, are removed (kind
  REMOVED, as at the outflow; counted in ``displaced``, not in ``n_removed``): the timber takes the place of the
  water it displaces, as a timber placed in the initial scene does;
- its particles turn TIMBER with the body's velocity (the config's u, v; default the channel's velocity) and zero
  pressure, and the neighbour list is rebuilt at the next step.

Timbers due at t = 0 are released when the model is built, so the first record holds them.
"""

from __future__ import annotations

import numpy as np

from .. import kinds as K
from .bodies import rotation, spin

CLEAR = 0.8  # l0: fluid closer than this to a released timber's particle is displaced


class Supply:
    def __init__(self, schedule, state, l0: float, shapes, on_release=None):
        """``schedule``: [(time, body number)] in release order, numbers into ``state.bodies``; ``shapes``: the
        Drawn of each, same order; ``on_release``: called after a step that released a timber (the model's
        neighbour list is invalid then)."""
        self.particles = state
        self.l0 = l0
        self.on_release = on_release
        self.times = np.array([t for t, _ in schedule], float)
        self.numbers = [k for _, k in schedule]
        self.shapes = list(shapes)
        self.next = 0  # index into the schedule of the next timber to release
        self.displaced = 0  # fluid particles removed from release footprints

    def advance(self, t: float) -> None:
        """Release every timber due by time ``t`` (s) whose footprint is free of other timbers."""
        released = False
        while self.next < len(self.times) and self.times[self.next] <= t + 1e-9:
            j = self.next
            b = self.particles.bodies[self.numbers[j]]
            if self._blocked(b, self.shapes[j]):
                break
            self._release(b, self.shapes[j])
            self.next += 1
            released = True
        if released and self.on_release is not None:
            self.on_release()

    def _near(self, b, d, kinds, grow):
        m = self.particles
        cand = np.flatnonzero(np.isin(m.kind, kinds))
        if cand.size == 0:
            return cand
        return cand[_footprint(m.pos[cand], d, b, grow)]

    def _blocked(self, b, d) -> bool:
        return self._near(b, d, [K.TIMBER], self.l0).size > 0

    def _release(self, b, d) -> None:
        m = self.particles
        l0 = self.l0
        idx = b.index
        q = b.q0 @ rotation(b).T  # the body-frame offsets turned to the world
        tp = b.centre + q
        # the fluid in the footprint, and any closer than CLEAR l0 to a timber particle
        cand = self._near(b, d, [K.FLUID], 2 * l0)
        if cand.size:
            inside = _footprint(m.pos[cand], d, b)
            from scipy.spatial import cKDTree

            dmin, _ = cKDTree(tp).query(m.pos[cand], distance_upper_bound=CLEAR * l0)
            gone = cand[inside | (dmin < CLEAR * l0)]
            m.kind[gone] = K.REMOVED
            m.vel[gone] = 0.0
            m.p[gone] = 0.0
            self.displaced += int(gone.size)
        m.pos[idx] = tp
        m.kind[idx] = K.TIMBER
        m.vel[idx] = b.vel + spin(b, q)
        m.p[idx] = 0.0
        b.held = False

    def restore(self, state) -> None:
        """Set the supply's state after a checkpoint has restored the particle kinds: the timbers released are
        those no longer DORMANT (releases go in order); ``state`` = (displaced, released)."""
        m = self.particles
        held = [bool(m.kind[m.bodies[k].index[0]] == K.DORMANT) for k in self.numbers]
        for k, h in zip(self.numbers, held, strict=True):
            m.bodies[k].held = h
        self.next = held.index(True) if True in held else len(held)
        self.displaced = int(state[0])

    def state(self) -> list[float]:
        return [float(self.displaced), float(self.next)]


def _footprint(pts, d, b, grow: float = 0.0):
    """Which points lie inside the timber ``d`` (its nominal shape grown by ``grow``, m) where body ``b`` is."""
    if pts.shape[1] == 3:
        from ..scene.timbers import inside

        return inside(d, None, b.centre, rotation(b), pts, grow=grow)
    from ..scene.supply import footprint

    return footprint(pts, d, b.centre, b.angle, grow)
