"""The built scene: particle arrays and what the model and the outputs need to know about the geometry."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Scene:
    pos: np.ndarray
    vel: np.ndarray
    kind: np.ndarray
    body: np.ndarray  # int32 body number per particle, -1 for none
    bodies: list
    bounds: tuple  # (xmin, xmax, ymin, ymax): particles leaving it are removed (channel) or flagged (tank)
    open_domain: bool  # True when particles may leave (outflow); False for closed tanks
    stations: np.ndarray  # x of depth stations, m
    inflow: dict | None = None  # {"x": line, "u": speed, "h": depth}
    friction: dict | None = None  # {"x0", "x1", "n", "bin", "min_depth"}
    bridge_index: np.ndarray | None = None  # wall particles on the deck faces
    bridge_normal: np.ndarray | None = None  # (nb, 2) outward face normal per deck wall particle
    info: dict = field(default_factory=dict)
    solids: list = field(default_factory=list)  # base solid rectangles (x0, x1, y0, y1), m: no fluid may enter them
    polygons: list = field(default_factory=list)  # the user's solids (geometry.Solid), in config order
    supply: list | None = None  # release schedule [(time s, body number)] of scene.timber_supply, or None
