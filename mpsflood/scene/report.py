"""What ``mpsflood check`` and ``mpsflood run`` say about a built scene beyond the particle counts: faces built
elsewhere than the config puts them (``Scene.info["notes"]``), where each placed timber starts, and whether the
run lasts long enough for the outcome detectors to judge the last timber (:func:`run_length`)."""

from __future__ import annotations

import math


def run_length(cfg):
    """(time needed s, timber number 1-based, its arrival s) for a channel run whose outcomes are detected
    (mpsflood.events): the last timber to reach the bridge, drifting from its start (its release, for a supplied
    one) at the approach velocity scene.channel.velocity until its downstream end meets the bridge's upstream
    face, and then held there for events.jam_duration (the jam rule's hold). None without a bridge, events or
    timbers."""
    from ..events import bridge_deck
    from . import supply

    s = cfg.scene
    if s.type != "channel" or not cfg.events.enabled or s.channel.velocity <= 0:
        return None
    deck = bridge_deck(cfg)
    if deck is None:
        return None
    l0 = cfg.particles.l0
    U = s.channel.velocity
    starts = []
    for tb in s.timbers:
        hx = supply.half_extents(tb.shape, tb.length, tb.thickness, tb.diameter, tb.angle, l0)[0]
        starts.append((0.0, tb.x + hx))
    if supply.given(s.timber_supply):
        for d in supply.draws(cfg):
            hx = supply.half_extents(d.shape, d.length, d.thickness, d.diameter, d.angle, l0)[0]
            starts.append((d.time, d.x + hx))
    if not starts:
        return None
    arrive = [t0 + max(deck.x0 - xe, 0.0) / U for t0, xe in starts]
    k = max(range(len(arrive)), key=lambda i: arrive[i])
    return arrive[k] + cfg.events.jam_duration, k + 1, arrive[k]


def run_length_warning(cfg) -> list[str]:
    """One line when time.end comes before :func:`run_length`, else none."""
    r = run_length(cfg)
    if r is None or cfg.time.end >= r[0] - 1e-9:
        return []
    need, k, arrive = r
    return [f"warning: time.end = {cfg.time.end:g} s ends before timber {k} can be judged: drifting at "
            f"scene.channel.velocity = {cfg.scene.channel.velocity:g} m/s it reaches the bridge at {arrive:.2f} s "
            f"and must then be held for events.jam_duration = {cfg.events.jam_duration:g} s; run to time.end >= "
            f"{math.ceil(need * 10 - 1e-9) / 10:g} s for its jam to count (slower drift needs longer)"]


def timber_starts(cfg) -> list[str]:
    """Where each placed timber starts (its y given, or afloat by default) and the supply's release point."""
    from ..config.checks import afloat_y
    from . import supply

    s = cfg.scene
    l0 = cfg.particles.l0
    out = []
    for i, tb in enumerate(s.timbers):
        y0 = afloat_y(s, tb, l0)
        how = "afloat at its Archimedes draft" if abs(tb.y - y0) < 1e-9 else f"given; afloat would be {y0:.4g} m"
        out.append(f"timber {i + 1}: starts at x = {tb.x:g} m, y = {tb.y:.4g} m ({how}), specific gravity "
                   f"{tb.specific_gravity:g}")
    if supply.given(s.timber_supply):
        ds = supply.draws(cfg)
        if ds:
            out.append(f"timber supply: {len(ds)} timbers released at x = {ds[0].x:g} m from {ds[0].time:g} to "
                       f"{ds[-1].time:g} s, each at its own y (afloat unless scene.timber_supply.y)")
            if hasattr(ds[0], "z"):  # 3-D: each drawn place across and heading
                z = [d.z for d in ds]
                yaw = [math.degrees(d.yaw) for d in ds]
                out.append(f"  drawn across: z {min(z):.3g} to {max(z):.3g} m; yaw {min(yaw):.0f} to {max(yaw):.0f} "
                           "degrees (0: along the flow)")
    return out


def lines(cfg, scene, with_timbers: bool = True) -> list[str]:
    """Everything above, one line each: built-face notes, timber starts (``with_timbers``), run-length warning."""
    out = list(scene.info.get("notes", []))
    if with_timbers:
        out += timber_starts(cfg)
    return out + run_length_warning(cfg)
