"""Wall guards of the 3-D scenes: fluid that tunnelled into a tank's wall, a box (the channel's bed, side walls,
weir, deck and piers are boxes) or a round pier is put back at a small depth past the face; spray gone over the
walls is found. (The 2-D scenes' guards are :class:`mpsflood.physics.boundaries.WallGuard` and
``PolygonGuard``.) Conventions as in :mod:`.mps`."""

from __future__ import annotations

import math

from ..kinds import FLUID
from .jit import jit


@jit
def over_walls(pos, kind, x0, x1, top, z0, z1, out):
    """Fluid particles above ``top`` and outside x0 < x < x1, z0 < z < z1 (gone over a wall) into ``out``;
    returns their count."""
    m = 0
    for i in range(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        x = pos[i, 0]
        z = pos[i, 2]
        if pos[i, 1] > top and (x < x0 or x > x1 or z < z0 or z > z1):
            out[m] = i
            m += 1
    return m


@jit
def _guard_boxes(pos, vel, i, e, boxes):
    """Particle i more than ``e`` inside a box (x0, x1, y0, y1, z0, z1) of ``boxes`` is put back at ``e`` past its
    nearest face (not the bottom of a box standing at y = 0 or below) and loses its velocity into the box. Returns
    whether it was moved."""
    hit = False
    for b in range(boxes.shape[0]):
        bx0 = boxes[b, 0] + e
        bx1 = boxes[b, 1] - e
        by0 = boxes[b, 2] + e
        by1 = boxes[b, 3] - e
        bz0 = boxes[b, 4] + e
        bz1 = boxes[b, 5] - e
        x = pos[i, 0]
        y = pos[i, 1]
        z = pos[i, 2]
        if x > bx0 and x < bx1 and y > by0 and y < by1 and z > bz0 and z < bz1:
            # distances to the six faces (the bottom face only when the box does not stand on the floor)
            best = x - bx0
            face = 0
            if bx1 - x < best:
                best = bx1 - x
                face = 1
            if boxes[b, 2] > 0.0 and y - by0 < best:
                best = y - by0
                face = 2
            if by1 - y < best:
                best = by1 - y
                face = 3
            if z - bz0 < best:
                best = z - bz0
                face = 4
            if bz1 - z < best:
                face = 5
            if face == 0:
                pos[i, 0] = bx0
                vel[i, 0] = min(vel[i, 0], 0.0)
            elif face == 1:
                pos[i, 0] = bx1
                vel[i, 0] = max(vel[i, 0], 0.0)
            elif face == 2:
                pos[i, 1] = by0
                vel[i, 1] = min(vel[i, 1], 0.0)
            elif face == 3:
                pos[i, 1] = by1
                vel[i, 1] = max(vel[i, 1], 0.0)
            elif face == 4:
                pos[i, 2] = bz0
                vel[i, 2] = min(vel[i, 2], 0.0)
            else:
                pos[i, 2] = bz1
                vel[i, 2] = max(vel[i, 2], 0.0)
            hit = True
    return hit


@jit
def guard_tank(pos, vel, kind, x1, y1, z1, lid, e, boxes):
    """Keeps fluid out of the tank's walls and boxes (the 3-D WallGuard of :mod:`mpsflood.physics.boundaries`): a
    fluid particle more than ``e`` past an inner face (the floor y = 0, the walls x = 0, x1, z = 0, z1, a lid at
    y1 when ``lid``; the faces of each box (x0, x1, y0, y1, z0, z1) of ``boxes``) is put back at ``e`` past it and
    loses its velocity into the solid. A box is left through its nearest face that is not on the floor. Returns
    the count of particles put back."""
    n = 0
    for i in range(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        hit = False
        if pos[i, 0] < -e:
            pos[i, 0] = -e
            vel[i, 0] = max(vel[i, 0], 0.0)
            hit = True
        elif pos[i, 0] > x1 + e:
            pos[i, 0] = x1 + e
            vel[i, 0] = min(vel[i, 0], 0.0)
            hit = True
        if pos[i, 2] < -e:
            pos[i, 2] = -e
            vel[i, 2] = max(vel[i, 2], 0.0)
            hit = True
        elif pos[i, 2] > z1 + e:
            pos[i, 2] = z1 + e
            vel[i, 2] = min(vel[i, 2], 0.0)
            hit = True
        if pos[i, 1] < -e:
            pos[i, 1] = -e
            vel[i, 1] = max(vel[i, 1], 0.0)
            hit = True
        elif lid and pos[i, 1] > y1 + e:
            pos[i, 1] = y1 + e
            vel[i, 1] = min(vel[i, 1], 0.0)
            hit = True
        hit |= _guard_boxes(pos, vel, i, e, boxes)
        n += hit
    return n


@jit
def guard_boxes(pos, vel, kind, e, boxes):
    """The channel's wall guard: as :func:`guard_tank` with only the boxes (the bed, the side walls, the weir, the
    deck and the piers of a 3-D channel are boxes). Returns the count of fluid particles put back."""
    n = 0
    for i in range(pos.shape[0]):
        if kind[i] == FLUID:
            n += _guard_boxes(pos, vel, i, e, boxes)
    return n


@jit
def guard_cylinders(pos, vel, kind, e, cyls):
    """The round piers' wall guard: a fluid particle more than ``e`` inside a vertical cylinder (x_c, z_c, r, y0, y1)
    of ``cyls`` (between y0 and y1, within r - e of its axis) is put back radially at r - e and loses its velocity
    into the cylinder (the inward radial part). On the axis itself it leaves upstream (-x). Returns the count of
    fluid particles put back."""
    n = 0
    for i in range(pos.shape[0]):
        if kind[i] != FLUID:
            continue
        for c in range(cyls.shape[0]):
            y = pos[i, 1]
            if y <= cyls[c, 3] or y >= cyls[c, 4]:
                continue
            re_ = cyls[c, 2] - e
            dx = pos[i, 0] - cyls[c, 0]
            dz = pos[i, 2] - cyls[c, 1]
            d2 = dx * dx + dz * dz
            if d2 >= re_ * re_:
                continue
            d = math.sqrt(d2)
            if d > 0.0:
                nx = dx / d
                nz = dz / d
            else:
                nx = -1.0
                nz = 0.0
            pos[i, 0] = cyls[c, 0] + re_ * nx
            pos[i, 2] = cyls[c, 1] + re_ * nz
            vn = vel[i, 0] * nx + vel[i, 2] * nz
            if vn < 0.0:
                vel[i, 0] -= vn * nx
                vel[i, 2] -= vn * nz
            n += 1
    return n
