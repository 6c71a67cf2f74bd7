"""The base solids of a scene as rectangles (x0, x1, y0, y1), m: the tank's walls, or the channel's bed, end
walls, weir, tank and deck (pure Python: the builders and the checks both read them)."""

from __future__ import annotations


def tank_rects(cfg) -> list:
    """The tank's walls and floor as rectangles (x0, x1, y0, y1), m."""
    t = cfg.scene.tank
    th = (cfg.particles.wall_layers + cfg.particles.dummy_layers + 1) * cfg.particles.l0
    return [(-th, 0.0, -th, t.height), (t.width, t.width + th, -th, t.height), (-th, t.width + th, -th, 0.0)]


def tank_faces(cfg) -> list:
    """The faces (x, y) the tank's walls and floor are laid from: the inside faces (x = 0, width; y = 0)."""
    return [(0.0, 0.0), (cfg.scene.tank.width, 0.0), (0.0, 0.0)]


def channel_layout(cfg) -> dict:
    """The channel's base solids as rectangles (x0, x1, y0, y1), m, and the extents the builder needs."""
    l0 = cfg.particles.l0
    nl = cfg.particles.wall_layers + cfg.particles.dummy_layers
    s = cfg.scene
    ch = s.channel
    L = ch.length
    th = (nl + 1) * l0
    k = cfg.kernel
    # the soluble wall's particles in the kernels: every one that can be an unknown of the solve (within re_lap of
    # the water) with its whole neighbourhood (re_n), however far the block moves between two rebuilds of the list
    # (at most the skin), and a spacing over. Until December 25, 2026 it was the largest radius + 2 l0, short of the
    # farthest unknowns' number density by up to 1.4 l0 of the block, so that which of them were free surface
    # (p = 0) depended on the steps the list was rebuilt at. The bed under the block keeps its extent (the largest
    # radius + 4 l0 upstream of the line: past every neighbourhood of an unknown)
    reach = (k.re_n + k.re_lap + k.skin + 1.0) * l0
    x_up = -(max(k.re_n, k.re_lap, k.re_grad) + 4.0) * l0 if s.inflow.enabled else 0.0
    rects, faces = [], []  # faces: the (x, y) each rectangle's lattice is laid from (geometry.solid_layout)
    if not s.inflow.enabled:  # a closed upstream end wall instead of the soluble wall
        rects.append((-th, 0.0, -th, ch.wall_height))
        faces.append((0.0, 0.0))
        x_up = -th
    o = s.outflow
    weir_len = max(5 * l0, 0.5)
    x_tank0 = x_tank1 = None
    if o.enabled:
        x_tank0 = L + weir_len
        x_tank1 = x_tank0 + o.tank_length
        rects += [
            (x_up, L, -th, 0.0),  # channel bed
            (L, x_tank0, -o.tank_depth - th, o.weir_height),  # weir and the tank's upstream wall
            (x_tank0, x_tank1, -o.tank_depth - th, -o.tank_depth),  # tank floor
            (x_tank1, x_tank1 + th, -o.tank_depth - th, o.weir_height + 1.0),  # tank end wall
        ]
        faces += [(0.0, 0.0), (L, o.weir_height), (x_tank0, -o.tank_depth), (x_tank1, -o.tank_depth)]
        x_end = x_tank1 + th
        ymin = -o.tank_depth - th
    else:
        rects += [(x_up, L, -th, 0.0), (L, L + th, -th, ch.wall_height)]
        faces += [(0.0, 0.0), (L, 0.0)]
        x_end = L + th
        ymin = -th
    bridge_rect = None
    if s.bridge.enabled:
        b = s.bridge
        bridge_rect = (b.x, b.x + b.length, b.clearance, b.clearance + b.thickness)
        rects.append(bridge_rect)
        faces.append((b.x, b.clearance))  # the deck's upstream face and soffit where the config puts them
    return {"rects": rects, "faces": faces, "reach": reach, "x_up": x_up, "weir_len": weir_len, "x_tank0": x_tank0,
            "x_tank1": x_tank1, "x_end": x_end, "ymin": ymin, "bridge": bridge_rect}


def base_rects(c) -> list:
    """The scene's base solids (tank or channel) as rectangles."""
    return tank_rects(c) if c.scene.type == "tank" else channel_layout(c)["rects"]
