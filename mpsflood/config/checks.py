"""The checks of a config that need several keys at once (time steps, radii and layers, the tank or channel, the
timbers, traps and events), run by :func:`mpsflood.config.loads` once every value is valid on its own. The checks of
a scene's own geometry live with the scenes (mpsflood.scene.checks, .supply, .tank3d, .channel3d), imported here
only for the scenes that need them (they import numpy)."""

from __future__ import annotations

import math

from ..errors import ConfigError, show
from ..shapes import check_timber_shape, corners
from .parse import Section
from .schema import TIMBER_3D_KEYS


def stream_radius(c: Section) -> float:
    """The hydraulic radius (m) of the channel's stream (:func:`mpsflood.hydraulics.hydraulic_radius`)."""
    from .. import hydraulics as hy

    s = c.scene
    width = None
    if s.dimension == 3:
        from ..scene.common3d import width as channel_width

        width = channel_width(c)
    return hy.hydraulic_radius(s.channel.depth, width, s.friction.side_walls)


def stream_line(c: Section) -> str | None:
    """``mpsflood check``'s line on a channel's stream: its depth, velocity and Froude number, and the velocity
    Manning's law gives at that depth for the roughness and slope (the solved one named); None for a tank."""
    from .. import hydraulics as hy

    s = c.scene
    if s.type != "channel":
        return None
    ch, fr = s.channel, s.friction
    line = (f"stream       h = {ch.depth:g} m, U = {ch.velocity:g} m/s, Fr = "
            f"{hy.froude(ch.velocity, ch.depth, c.physics.g):.3g}")
    if fr.enabled and fr.manning_n > 0 and c.physics.slope > 0:
        R = stream_radius(c)
        u = hy.velocity(fr.manning_n, R, c.physics.slope)
        line += (f"; Manning's uniform flow at this depth: U = {u:.3g} m/s (n = {fr.manning_n:.4g} s/m^(1/3), "
                 f"slope {c.physics.slope:.4g}, R = {R:.3g} m)")
        if fr.solve != "none":
            solved = "scene.friction.manning_n" if fr.solve == "manning_n" else "physics.slope"
            line += f"; {solved} solved for it (scene.friction.solve = {fr.solve!r})"
        elif abs(u - ch.velocity) > 0.02 * abs(ch.velocity):  # (a still channel, U = 0: any u is not it)
            line += ("; not uniform: scene.friction.solve = 'manning_n' or 'slope' makes it so")
    return line


def laid_depth_line(c: Section) -> str | None:
    """``mpsflood check``'s warning where a channel's depth is no whole number of spacings: the water is laid in
    whole layers of l0 from the bed, ceil(h / l0) of them (2-D: :func:`mpsflood.scene.geometry.lattice`, 3-D:
    :func:`mpsflood.scene.common3d.lattice`), so the stream is deeper, and at the inflow's velocity carries more
    water, than ``scene.channel.depth`` says; None when h / l0 is whole (or for a tank)."""
    s = c.scene
    if s.type != "channel":
        return None
    h, l0 = s.channel.depth, c.particles.l0
    if s.dimension == 3:
        from ..scene.common3d import lattice  # the water's own layers (scene.channel3d)

        layers = len(lattice(0.0, h, l0))
    else:
        from ..scene.geometry import lattice  # the 2-D channel's fluid_block

        layers = len(lattice(0.0, l0, 0.0, h, l0)[1])
    laid = layers * l0
    if abs(laid - h) <= 1e-6 * h:
        return None
    whole = ", ".join(f"{h / k:.4g}" for k in (layers - 1, layers) if k > 0)
    return (f"warning: scene.channel.depth = {h:g} m is {h / l0:.3g} l0: the water is laid in {layers} whole "
            f"layers, {laid:.4g} m deep ({100 * (laid / h - 1):+.1f} %), and the inflow carries as much more; "
            f"particles.l0 = {whole} m lays it exactly")


def pier_contraction(c: Section):
    """(clear width, channel width, :func:`mpsflood.hydraulics.contraction` of the stream through it) of a 3-D
    channel's piers; None without piers (or a stream), in 2-D, or for a tank."""
    from .. import hydraulics as hy

    s = c.scene
    if s.type != "channel" or s.dimension != 3 or not s.bridge.enabled or not s.bridge.piers:
        return None
    if s.channel.velocity <= 0:
        return None
    from ..scene.common3d import width as channel_width

    width = channel_width(c)
    gap = width - sum(p.width for p in s.bridge.piers)
    if gap <= 0:
        return None
    return gap, width, hy.contraction(s.channel.depth, s.channel.velocity, gap / width, c.physics.g)


def contraction_line(c: Section) -> str | None:
    """``mpsflood check``'s line on a 3-D channel's piers: the clear width they leave and whether it chokes the
    approach flow (:func:`mpsflood.hydraulics.contraction`, a level, frictionless estimate). A choked stream backs
    up to a pool and, supercritical, sends a jump up the approach, so the water behind the bridge rises for as long
    as the jump takes to reach the inflow: a backwater read before then is the rise, not the settled pool. None
    without piers (or a stream), in 2-D, or for a tank."""
    pc = pier_contraction(c)
    if pc is None:
        return None
    s = c.scene
    gap, width, r = pc
    line = (f"piers        leave {gap:g} of the {width:g} m width ({gap / width:.3g}; the stream at Fr = "
            f"{r['froude']:.3g} chokes below {r['limit']:.3g}): ")
    if not r["chokes"]:
        return line + (f"the approach's energy {r['energy']:.3g} m passes the gap (it needs {r['critical']:.3g} m; "
                       "level, frictionless estimate)")
    line += (f"it chokes (the gap needs {r['critical']:.3g} m of energy, the approach has {r['energy']:.3g} m; level, "
             f"frictionless estimate): the water backs up to about {r['pool']:.3g} m")
    if r["pool"] > s.bridge.clearance:
        line += f", above the deck's soffit ({s.bridge.clearance:g} m), which backs it up further"
    if r["surge"] > 0:
        reach = s.bridge.x  # the inflow line is x = 0
        line += (f"; a jump runs up the approach at about {r['surge']:.2g} m/s and reaches the inflow about "
                 f"{reach / r['surge']:.2g} s after it forms, so until then the water behind the bridge rises "
                 f"(a backwater read before then is the rise, not the settled pool; time.end = {c.time.end:g} s)")
    return line


# issue 39's resolution study (docs/three_d.md, "The resolution ensemble"): the coarsest spacing whose P(jam),
# backwater and pier force agree with the finest's at two piers is its finest, 1/12 m in a 1 m stream
STUDY_ACROSS = {"log": 4.8, "pier": 3.6, "depth": 12.0}  # particles across the 0.4 m log, the 0.3 m pier, 1 m


def resolution_line(c: Section) -> str | None:
    """``mpsflood check``'s line on a 3-D channel with piers and timbers: particles across the thinnest timber,
    the narrowest pier and the depth, against the resolution study's answer (:data:`STUDY_ACROSS`). None without
    piers or timbers, in 2-D, or for a tank."""
    s = c.scene
    if pier_contraction(c) is None:
        return None
    sizes = [t.diameter if t.shape == "round" and t.diameter else t.thickness for t in s.timbers]
    sup = s.timber_supply
    if sup.rate is not None or sup.times is not None:
        sizes += [sup.diameter[0] if "round" in sup.shapes else sup.thickness[0]]
        if "rectangle" in sup.shapes:
            sizes.append(sup.thickness[0])
    if not sizes:
        return None
    l0 = c.particles.l0
    have = {"log": min(sizes) / l0, "pier": min(p.width for p in s.bridge.piers) / l0, "depth": s.channel.depth / l0}
    text = ", ".join(f"{have[k]:.3g} across the {w}" for k, w in (("log", "thinnest timber"),
                                                                    ("pier", "narrowest pier"), ("depth", "depth")))
    study = ", ".join(f"{v:g}" for v in STUDY_ACROSS.values())
    if all(have[k] >= v - 1e-9 for k, v in STUDY_ACROSS.items()):
        return (f"resolution   {text}: at or finer than issue 39's answer ({study}; docs/three_d.md, the resolution "
                "ensemble), the coarsest lattice that rule did not reject, itself not converged: on two draws at "
                "1/15 m the backwater fell 0.04-0.07 m, the pier force moved 0.83-1.04x (interval mean), and 1 of 4 "
                "logs' fates differed from 1/12 m's")
    return (f"resolution   {text}: coarser than issue 39's answer ({study}: l0 = 1/12 m in a 1 m stream; "
            "docs/three_d.md, the resolution ensemble). There, 0.1-0.125 m let through short logs that 1/12 m held "
            "(2 of 5 draws held against 4 of 5), read the backwater 0.015-0.08 m low and the pier force about 0.7x")


def solve_stream(c: Section) -> None:
    """``scene.friction.solve``: set the Manning n, or the slope, for which Manning's law holds the channel's
    velocity at its depth (:mod:`mpsflood.hydraulics`)."""
    from .. import hydraulics as hy

    s = c.scene
    fr = s.friction
    if fr.solve == "none":
        return
    if s.type != "channel" or not fr.enabled:
        raise ConfigError("scene.friction.solve", f"got {fr.solve!r} with scene.type = {s.type!r} and "
                          f"scene.friction.enabled = {str(fr.enabled).lower()}; allowed: 'none', or a channel "
                          "with its bed resistance")
    ch = s.channel
    if ch.velocity <= 0:
        raise ConfigError("scene.friction.solve", f"got {fr.solve!r} with scene.channel.velocity = "
                          f"{ch.velocity:g} m/s; allowed: a stream flowing downstream (velocity > 0)")
    R = stream_radius(c)
    if fr.solve == "manning_n":
        if c.physics.slope <= 0:
            raise ConfigError("scene.friction.solve", "got 'manning_n' with physics.slope = 0; allowed: a sloped "
                              "bed (physics.slope > 0), or 'slope' to solve for the slope")
        n = hy.manning_n(ch.velocity, R, c.physics.slope)
        if not n <= 0.5:
            raise ConfigError("scene.friction.solve", f"gives scene.friction.manning_n = {n:.3g}; allowed: at most "
                              "0.5 (a slower stream or a gentler slope)")
        fr.set("manning_n", n)
    else:
        if c.physics.gravity is not None:
            raise ConfigError("scene.friction.solve", "got 'slope' with physics.gravity given; allowed: 'slope' "
                              "with physics.g and physics.slope (the slope tilts gravity)")
        if fr.manning_n <= 0:
            raise ConfigError("scene.friction.solve", "got 'slope' with scene.friction.manning_n = 0; allowed: a "
                              "rough bed (manning_n > 0)")
        slope = hy.slope_for(ch.velocity, R, fr.manning_n)
        if slope is None or slope > 0.5:
            raise ConfigError("scene.friction.solve", f"gives physics.slope = {slope if slope else math.inf:.3g}; "
                              "allowed: at most 0.5 (a smoother bed, a slower or deeper stream)")
        c.physics.set("slope", slope)


def cross_check(c: Section):
    """Checks that need several keys at once."""
    solve_stream(c)
    l0 = c.particles.l0
    t = c.time
    if t.dt_min > t.dt_max:
        raise ConfigError("time.dt_min", f"got {t.dt_min:g}; allowed: <= time.dt_max = {t.dt_max:g}")
    k = c.kernel
    depth_layers = c.particles.wall_layers + c.particles.dummy_layers
    if depth_layers + 0.01 < max(k.re_n, k.re_grad, k.re_lap):
        raise ConfigError(
            "particles.dummy_layers",
            f"got {c.particles.dummy_layers}; allowed: wall_layers + dummy_layers >= the largest radius "
            f"({max(k.re_n, k.re_grad, k.re_lap):g} l0), so n0 is recovered at walls",
        )
    pr = c.pressure
    for key in ("sound_speed", "sound_speed_factor"):
        if getattr(pr, key) > 0 and pr.source not in ("standard", "mixed"):
            raise ConfigError(f"pressure.{key}", f"got {getattr(pr, key):g} with pressure.source = '{pr.source}'; "
                              "allowed: 0, or pressure.source = 'standard' or 'mixed' (the sound speed acts "
                              "through the source's number-density term, which the hs sources do not have)")
    s = c.scene
    depth = s.tank.fluid_height if s.type == "tank" else s.channel.depth
    # a weakly compressible PPE's sound speed below a dam-break front's, sqrt(2 g H), compresses the water by over
    # half (p / (rho c^2) at the bed), and a vanishing one overflows the PPE's diagonal (the fuzz found 1e-300)
    c_min = math.sqrt(2.0 * c.physics.g * depth)
    for key, v, lo in (("sound_speed", pr.sound_speed, c_min), ("sound_speed_factor", pr.sound_speed_factor, 1.0)):
        if 0.0 < v < lo:
            raise ConfigError(f"pressure.{key}", f"got {v:g}; allowed: 0 (off) or at least {lo:.4g}"
                              + (" m/s" if key == "sound_speed" else "") + " (a sound speed of at least sqrt(2 g H) = "
                              f"{c_min:.4g} m/s for the water depth H = {depth:g} m)")
    if s.type == "tank":
        tk = s.tank
        if tk.fluid_width > tk.width + 1e-12:
            raise ConfigError("scene.tank.fluid_width", f"got {tk.fluid_width:g}; allowed: <= scene.tank.width "
                              f"= {tk.width:g} m")
        if tk.fluid_height > tk.height + 1e-12:
            raise ConfigError("scene.tank.fluid_height", f"got {tk.fluid_height:g}; allowed: <= "
                              f"scene.tank.height = {tk.height:g} m")
        for key, val in (("fluid_width", tk.fluid_width), ("fluid_height", tk.fluid_height)):
            if val < l0 * 2:
                raise ConfigError(f"scene.tank.{key}", f"got {val:g}; allowed: at least 2 l0 = {2 * l0:g} m "
                                  "(no fluid at all otherwise)")
        n = round(tk.fluid_width / l0) * round(tk.fluid_height / l0) + 2 * (round(tk.width / l0) + round(
            tk.height / l0)) * depth_layers
        if n > 5_000_000:
            raise ConfigError("particles.l0", f"got {l0:g}; this scene would need {n} particles; allowed: "
                              "at most 5,000,000")
    else:
        ch = s.channel
        if ch.depth < 2 * l0:
            raise ConfigError("scene.channel.depth", f"got {ch.depth:g}; allowed: >= 2 l0 = {2 * l0:g} m")
        if ch.wall_height < ch.depth:
            raise ConfigError("scene.channel.wall_height", f"got {ch.wall_height:g}; allowed: >= "
                              f"scene.channel.depth = {ch.depth:g} m")
        b = s.bridge
        if b.enabled:
            if b.x <= 0 or b.x + b.length >= ch.length:
                raise ConfigError("scene.bridge.x", f"got {b.x:g}; allowed: the deck inside the channel, "
                                  f"0 < x and x + length < scene.channel.length = {ch.length:g} m")
            if b.thickness < 2 * l0:
                raise ConfigError("scene.bridge.thickness", f"got {b.thickness:g}; allowed: >= 2 l0 = "
                                  f"{2 * l0:g} m")
            if b.clearance < 2 * l0:
                raise ConfigError("scene.bridge.clearance", f"got {b.clearance:g}; allowed: >= 2 l0 = "
                                  f"{2 * l0:g} m (a deck on or below the bed)")
        o = s.outflow
        if o.enabled and o.tank_fill > o.tank_depth - 2 * l0 + 1e-12:
            raise ConfigError("scene.outflow.tank_fill", f"got {o.tank_fill:g}; allowed: 0 to scene.outflow.tank_depth"
                              f" - 2 l0 = {o.tank_depth - 2 * l0:g} m (the tank water stays below the channel bed)")
        if o.enabled and o.removal == "past_weir" and o.tank_fill > 0:
            raise ConfigError("scene.outflow.tank_fill", f"got {o.tank_fill:g}; allowed: 0 with scene.outflow.removal "
                              "= 'past_weir' (the tank water would be removed at once; in 2-D, use removal = "
                              "'tank_end'; a 3-D channel has no tank)")
        if o.enabled and o.removal == "past_weir" and o.removal_distance > o.tank_length - 1e-12:
            raise ConfigError("scene.outflow.removal_distance", f"got {o.removal_distance:g}; allowed: 0 to "
                              f"scene.outflow.tank_length = {o.tank_length:g} m")
        if o.enabled and o.weir_height >= ch.depth:
            raise ConfigError("scene.outflow.weir_height", f"got {o.weir_height:g}; allowed: < "
                              f"scene.channel.depth = {ch.depth:g} m")
        n_water = round(ch.length / l0) * round(ch.depth / l0)
        if n_water > 5_000_000:
            raise ConfigError("particles.l0", f"got {l0:g}; this scene would need {n_water} fluid particles; "
                              "allowed: at most 5,000,000")
    if s.type == "tank":
        x_lo, x_hi, bridge = 0.0, s.tank.width, None
    else:
        x_lo, x_hi, bridge = 0.0, s.channel.length, s.bridge
    if (s.dimension == 3 or s.boxes or c.output.probes or s.channel.width is not None or s.bridge.piers
            or s.friction.side_walls or s.inflow.lateral_profile != "uniform" or c.physics.gravity is not None):
        from ..scene.tank3d import check_3d  # 3-D scenes: their own geometry and the options they support

        check_3d(c)
    if s.dimension != 3:  # 3-D timbers: check_3d
        _check_timbers(s, l0, x_lo, x_hi, bridge)
    if s.solids:
        from ..scene.checks import check_solids  # numpy: only for scenes that draw solids

        check_solids(c)
    nt = len(s.timbers)
    if s.timber_supply.rate is not None or s.timber_supply.times is not None:
        from ..scene.supply import check_supply  # numpy: only for scenes with a supply

        nt += check_supply(c)
    for i, tr in enumerate(s.trap, 1):
        p = f"scene.trap[{i}]"
        for key, what in (("timbers", f"a list of timber numbers 1 to {nt}"), ("time", "a time in s")):
            if tr[key] is None:
                raise ConfigError(f"{p}.{key}", f"missing; allowed: {what} (a trap rule needs both 'timbers' "
                                  "and 'time')")
        for n in tr.timbers:
            if not 1 <= n <= nt:
                allowed = f"timber numbers 1 to {nt}" if nt else "none: the scene has no [[scene.timbers]]"
                raise ConfigError(f"{p}.timbers", f"got {show(n)} in {show(tr.timbers)}; allowed: {allowed}")
    _check_events(c)


def _overlap(r1, r2, gap=0.0) -> bool:
    """Whether two rectangles (corner lists) come closer than ``gap`` (separating-axis test)."""
    for r in (r1, r2):
        for k in range(2):
            ex, ey = r[k + 1][0] - r[k][0], r[k + 1][1] - r[k][1]
            norm = math.hypot(ex, ey)
            if not norm > 0.0:  # a degenerate edge (not reached: lengths and coordinates are bounded)
                continue
            ax, ay = ex / norm, ey / norm
            p1 = [x * ax + y * ay for x, y in r1]
            p2 = [x * ax + y * ay for x, y in r2]
            if min(p2) - max(p1) >= gap - 1e-9 or min(p1) - max(p2) >= gap - 1e-9:
                return False
    return True


def afloat_y(s, tb, l0) -> float:
    """The centroid y of a placed timber floating at its Archimedes draft in the undisturbed surface
    (scene.channel.depth or scene.tank.fluid_height), as the supply places its timbers: the submerged share of
    its particle extent is its specific gravity (exact for a level rectangle; a disk's circular segment). A
    timber of specific gravity 1 or more rests on the bed instead (its lowest particle l0 / 2 above it)."""
    from ..scene.supply import half_extents, segment_draft

    surface = s.channel.depth if s.type == "channel" else s.tank.fluid_height
    hy = half_extents(tb.shape, tb.length, tb.thickness, tb.diameter, tb.angle, l0)[1]
    if tb.specific_gravity >= 1.0:
        return hy + 0.5 * l0
    draft = segment_draft(tb.diameter, tb.specific_gravity) if tb.shape == "round" else tb.specific_gravity * 2 * hy
    return max(surface - draft + hy, hy + 0.5 * l0)


def _check_timbers(s, l0, x_lo, x_hi, b):
    rects = []
    for i, tb in enumerate(s.timbers, 1):
        p = f"scene.timbers[{i}]"
        for key in TIMBER_3D_KEYS:
            if tb[key] is not None:  # every 3-D key defaults to None: given, whatever its value
                raise ConfigError(f"{p}.{key}", f"got {show(tb[key])} with scene.dimension = 2; allowed: only in a "
                                  "3-D scene (scene.dimension = 3)")
        round_ = check_timber_shape(p, tb, "length and thickness")
        for key in (("diameter",) if round_ else ("thickness", "length")):
            lim = 3 * l0 if round_ else 2 * l0
            if tb[key] < lim - 1e-12:
                raise ConfigError("particles.l0", f"got {l0:g}; allowed: at most {'a third' if round_ else 'half'} "
                                  f"the {key} of {p} ({tb[key]:g} m), so the timber is at least "
                                  f"{'three' if round_ else 'two'} particles across")
        if tb["y"] is None:  # afloat at its Archimedes draft in the undisturbed surface
            tb.set("y", afloat_y(s, tb, l0))
        if round_:  # the disk's bounding square stands for it in the overlap checks
            hx = hy = 0.5 * tb.diameter
        else:
            ca, sa = abs(math.cos(tb.angle)), abs(math.sin(tb.angle))
            hx = 0.5 * (ca * tb.length + sa * tb.thickness)  # half extents of the rotated timber
            hy = 0.5 * (sa * tb.length + ca * tb.thickness)
        if tb.x - hx < x_lo - 1e-9 or tb.x + hx > x_hi + 1e-9:
            raise ConfigError(f"{p}.x", f"got {tb.x:g}; allowed: the timber inside the domain, "
                              f"{x_lo + hx:g} <= x <= {x_hi - hx:g} m")
        if tb.y - hy < 0.5 * l0 - 1e-9:
            raise ConfigError(f"{p}.y", f"got {tb.y:g}; allowed: the timber above the bed, y >= "
                              f"{hy + 0.5 * l0:g} m")
        rect = corners(tb.x, tb.y, hx, hy, 0.0) if round_ else corners(tb.x, tb.y, 0.5 * tb.length,
                                                                           0.5 * tb.thickness, tb.angle)
        if b is not None and b.enabled:
            deck = corners(b.x + 0.5 * b.length, b.clearance + 0.5 * b.thickness, 0.5 * b.length,
                            0.5 * b.thickness, 0.0)
            if _overlap(rect, deck, 0.5 * l0):
                raise ConfigError(f"{p}.y", f"got {tb.y:g} (x = {tb.x:g}); allowed: a timber clear of the "
                                  f"bridge deck (x {b.x:g} to {b.x + b.length:g} m, y {b.clearance:g} to "
                                  f"{b.clearance + b.thickness:g} m, with a gap of l0 / 2)")
        for k, other in enumerate(rects):
            if _overlap(rect, other):
                o = s.timbers[k]
                raise ConfigError(f"{p}.x", f"got {tb.x:g} (y = {tb.y:g}); allowed: a timber clear of "
                                  f"scene.timbers[{k + 1}] (x = {o.x:g}, y = {o.y:g}); the two overlap")
        rects.append(rect)


def _check_events(c: Section):
    """The reach of peak_backwater must lie in the channel upstream of the deck and hold a depth station."""
    from ..events import bridge_deck

    s, ev = c.scene, c.events
    deck = bridge_deck(c) if s.type == "channel" else None
    if deck is None or not ev.enabled:
        return
    if ev.backwater_reach > deck.x0 + 1e-9:
        raise ConfigError("events.backwater_reach", f"got {ev.backwater_reach:g}; allowed: at most the distance from "
                          "the inflow line to the bridge's upstream face, "
                          + (f"scene.bridge.x = {deck.x0:g} m" if s.bridge.enabled and deck.x0 == s.bridge.x else
                             f"x = {deck.x0:g} m (of its bridge_part solids)"))
    if ev.backwater_reach < c.output.station_dx - 1e-9:
        raise ConfigError("events.backwater_reach", f"got {ev.backwater_reach:g}; allowed: at least "
                          f"output.station_dx = {c.output.station_dx:g} m (one depth station)")
