"""The config schema: every key of a run with its type, default, unit, allowed range and doc (``SCHEMA``).

Knows nothing of parsing or of scenes: :mod:`mpsflood.config.parse` validates a TOML table against it,
``mpsflood keys`` and docs/reference/config.md are generated from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Field:
    default: Any
    kind: type | tuple  # float, int, str, bool, "vec2", "floatlist"
    units: str = ""
    lo: float | None = None
    hi: float | None = None
    choices: tuple = ()
    doc: str = ""
    lo_open: bool = False  # lo excluded

    def allowed(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        units = f" {self.units}" if self.units else ""
        tname = self._tname()
        a = "an" if tname[:1] in "aeiou" else "a"
        if self.lo is not None and self.hi is not None:
            lb = "(" if self.lo_open else "["
            return f"{a} {tname} in {lb}{self.lo:g}, {self.hi:g}]{units}"
        if self.lo is not None:
            op = ">" if self.lo_open else ">="
            return f"{a} {tname} {op} {self.lo:g}{units}"
        return f"{a} {tname}{units}"

    def _tname(self) -> str:
        return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(self.kind, str(self.kind))


def F(default, lo=None, hi=None, units="", doc="", lo_open=False):
    return Field(default, float, units, lo, hi, doc=doc, lo_open=lo_open)


def I(default, lo=None, hi=None, units="", doc=""):  # noqa: E743
    return Field(default, int, units, lo, hi, doc=doc)


def S(default, choices=(), doc=""):
    return Field(default, str, choices=tuple(choices), doc=doc)


def B(default, doc=""):
    return Field(default, bool, doc=doc)


VEC = "vec2"
FLIST = "floatlist"
SLIST = "strlist"
VLIST = "valuelist"
POLY = "polygon"
RANGE = "range"  # [lo, hi], each within the field's lo / hi
SHAPES = "shapelist"  # a non-empty list of the field's choices

TIMBER_SCHEMA = {
    "x": F(None, -1e5, 1e5, "m", "centroid x"),
    "y": F(None, -1e5, 1e5, "m", "centroid y (bed-aligned frame; default: afloat at its Archimedes draft in the "
           "undisturbed surface, scene.channel.depth or scene.tank.fluid_height; specific gravity >= 1: on the bed)"),
    "length": F(2.0, 0.0, 100.0, "m", "timber length", lo_open=True),
    "thickness": F(0.4, 0.0, 10.0, "m", "timber thickness", lo_open=True),
    "angle": F(0.0, -math.pi, math.pi, "rad", "initial angle, counter-clockwise from the bed direction (3-D: the "
               "pitch, about z)"),
    "specific_gravity": F(0.7, 0.05, 2.0, "", "sigma / rho"),
    "shape": S("rectangle", ("rectangle", "round"), "'rectangle' (length x thickness) or 'round' (a log lying "
               "across the flow: a disk of the given diameter in the vertical plane; length and thickness unused)"),
    "diameter": F(None, 0.0, 10.0, "m", "diameter of a round timber", lo_open=True),
    "u": F(None, -50.0, 50.0, "m/s", "initial x velocity (default: the channel's initial velocity)"),
    "v": F(0.0, -50.0, 50.0, "m/s", "initial y velocity"),
    # 3-D scenes only (scene.dimension = 3; docs/three_d.md, 3-D timbers)
    "z": F(None, -1e5, 1e5, "m", "3-D: centroid z, across (default: the middle of scene.tank3d.span or "
           "of scene.channel.width)"),
    "width": F(None, 0.0, 10.0, "m", "3-D: extent across (body z) of a rectangular timber, a box of length (body "
               "x) x thickness (body y) x width (default: the thickness)", lo_open=True),
    "axis": S(None, ("z", "x"), "3-D: the axis of a round log (a cylinder of the given diameter and length) before "
              "the rotations: 'z' (the default: across the flow, the 2-D disk drawn out) or 'x' (along the flow)"),
    "yaw": F(None, -math.pi, math.pi, "rad", "3-D: initial rotation about y (up), applied after roll and angle "
             "(default 0)"),
    "roll": F(None, -math.pi, math.pi, "rad", "3-D: initial rotation about x, applied first (default 0)"),
}

TIMBER_3D_KEYS = ("z", "width", "axis", "yaw", "roll")  # TIMBER_SCHEMA keys (default None) a 2-D scene refuses

TRAP_SCHEMA = {
    "timbers": Field(None, SLIST, doc="1-based timber numbers fixed by this rule"),
    "time": F(None, 0.0, 1e6, "s", "time from which the timbers are held fixed"),
}

VARY_SCHEMA = {  # one [[ensemble.vary]] entry (mpsflood.ensemble.spec checks how the keys combine)
    "key": S(None, doc="config key to vary, e.g. scene.bridge.clearance; scene.timbers.*.x varies every timber's x "
             "(each drawn apart)"),
    "perturb": S("none", ("none", "uniform", "normal"), "random draw per member: uniform in [low, high] or normal "
                 "(mean, sigma); 'none' with values = [...] for a sweep"),
    "mode": S("add", ("add", "set"), "a drawn number is added to the config's value ('add') or replaces it ('set')"),
    "low": F(None, -1e12, 1e12, doc="lower end of a uniform draw (in the key's unit)"),
    "high": F(None, -1e12, 1e12, doc="upper end of a uniform draw (in the key's unit)"),
    "mean": F(0.0, -1e12, 1e12, doc="mean of a normal draw (in the key's unit)"),
    "sigma": F(None, 0.0, 1e12, doc="standard deviation of a normal draw (in the key's unit)", lo_open=True),
    "values": Field(None, VLIST, doc="values to sweep: every member count runs at each (several sweeps: a grid)"),
}

SUPPLY_SCHEMA = {  # [scene.timber_supply]: timbers released near the inflow during the run (scene/supply.py)
    "rate": F(None, 0.0, 100.0, "1/s", "timbers released per second, from start on (give rate or times, not both)",
              lo_open=True),
    "times": Field(None, FLIST, "s", doc="release times, s, ascending, 1 to 1000 of them (instead of rate)"),
    "start": F(0.0, 0.0, 1e6, "s", "time of the first release with rate"),
    "until": F(None, 0.0, 1e6, "s", "no release after this time (rate needs until or count)"),
    "count": I(None, 1, 1000, "1", "at most this many timbers"),
    "x": F(None, -1e5, 1e5, "m", "release point x, the timber's centroid (default: channel: 1 m plus half the "
           "longest drawn timber downstream of the inflow line; tank: the middle of the water column)"),
    "y": F(None, -1e5, 1e5, "m", "release point y, the centroid (default: each timber floating at its Archimedes "
           "draft in the undisturbed surface: scene.channel.depth or scene.tank.fluid_height)"),
    "shapes": Field(["rectangle"], SHAPES, choices=("rectangle", "round"),
                    doc="shapes drawn from, each equally likely: 'rectangle' (length x thickness), 'round' (diameter)"),
    "length": Field([2.0, 2.0], RANGE, "m", 0.0, 100.0, doc="[lo, hi] of the drawn length (uniform)", lo_open=True),
    "thickness": Field([0.4, 0.4], RANGE, "m", 0.0, 10.0, doc="[lo, hi] of the drawn thickness (uniform)",
                       lo_open=True),
    "diameter": Field([0.4, 0.4], RANGE, "m", 0.0, 10.0, doc="[lo, hi] of the drawn diameter of a round timber "
                      "(uniform)", lo_open=True),
    "specific_gravity": Field([0.7, 0.7], RANGE, "", 0.05, 1.0, doc="[lo, hi] of the drawn sigma / rho (uniform); "
                              "below 1: a supplied timber floats"),
    "angle": Field([0.0, 0.0], RANGE, "rad", -math.pi, math.pi, doc="[lo, hi] of the drawn initial angle (uniform; "
                   "in 3-D the pitch about z)"),
    "width": Field(None, RANGE, "m", 0.0, 10.0, doc="[lo, hi] of the drawn width across of a rectangular timber "
                   "(3-D; uniform; default: its drawn thickness)", lo_open=True),
    "yaw": Field([-0.5 * math.pi, 0.5 * math.pi], RANGE, "rad", -math.pi, math.pi,
                 doc="[lo, hi] of the drawn yaw about the vertical, 0 along the flow (3-D; uniform; default: half a "
                 "turn, any heading; a round log's axis is along its length)"),
    "z": Field(None, RANGE, "m", -1e5, 1e5, doc="[lo, hi] of the drawn release z across, the centroid's (3-D; "
               "uniform; default: anywhere across the channel or tank that the drawn timber fits, clear of the side "
               "walls by l0 / 2)"),
    "u": F(None, -50.0, 50.0, "m/s", "x velocity at release (default: scene.channel.velocity; 0 in a tank)"),
    "v": F(0.0, -50.0, 50.0, "m/s", "y velocity at release"),
    "seed": I(0, 0, 2**63 - 1, "1", "seed of the draws: timber k's draws depend on (seed, k) alone"),
}

SOLID_SCHEMA = {
    "name": S(None, doc="name of the solid (letters, digits, _; unique); names the force series <name>_force_x/_y"),
    "polygon": Field(None, POLY, "m", doc="vertices [[x, y], ...] in the scene frame (closed automatically): 3 to "
                     "200 points, not self-intersecting, inside the domain"),
    "z": Field(None, RANGE, "m", -1e4, 1e4, doc="[z0, z1] of a 3-D solid across: the polygon (in x-y) extruded over "
               "it (3-D; default: the channel's width, or the tank's span)"),
    "mesh": S(None, doc="3-D: the solid from a mesh file (STL, OBJ or PLY; watertight), path relative to the config "
              "file, instead of polygon; read with trimesh (pip install 'mpsflood[mesh]')"),
    "scale": F(1.0, 1e-6, 1e6, "m per unit", "3-D mesh: the file's unit in metres (0.001 for a drawing in mm)",
               lo_open=True),
    "up": S("z", ("y", "z"), "3-D mesh: the file's vertical axis: 'z' (most CAD drawings: the file's x stays x, down "
            "the channel, its z becomes y, up, and its y becomes -z, across, so the axes stay right-handed) or 'y' "
            "(the file's axes are the scene's)"),
    "rotate": Field(None, VEC, "rad", doc="3-D mesh: [yaw, pitch, roll] of R = R_y(yaw) R_z(pitch) R_x(roll), turned "
                    "after the scale and the up axis, about the file's origin (default: none)"),
    "offset": Field(None, VEC, "m", doc="3-D mesh: [x, y, z] where the file's origin goes, after the rotation "
                    "(default: [0, 0, 0])"),
    "plan": B(False, "3-D: the polygon is the solid's plan, [[x, z], ...] seen from above, extruded upwards over "
              "scene.solids.y (a pier with a nose, a skewed pier, an abutment); false: its elevation [[x, y], ...] "
              "extruded across over z"),
    "y": Field(None, RANGE, "m", -1e4, 1e4, doc="[y0, y1] of a plan solid (plan = true): its extent upwards (3-D; "
               "default: from below the bed up to the deck's top in a channel with a bridge, else to the wall "
               "height or the tank's height)"),
    "force": B(False, "write the pressure force on the solid per metre of width, <name>_force_x/_y (N/m); 3-D: the "
               "force on it (N) in the bridge_part series under its name"),
    "bridge_part": B(False, "a part of the bridge (a girder, a drawn deck, a parapet): its force (written as "
                     "<name>_force_x/_y, as with force = true) is summed into bridge_force_x/_y, and the outcomes "
                     "(jam, blocked, overtopped, backwater, discharge under and over) are taken at the bridge made "
                     "of the parts and scene.bridge's deck (when enabled)"),
}

BOX_SCHEMA = {  # one [[scene.boxes]] entry: an axis-aligned solid box of a 3-D scene (scene/tank3d.py)
    "name": S("", doc="name of the box (free text)"),
    "x": Field(None, RANGE, "m", -1e4, 1e4, doc="[x0, x1] of the box, along the tank"),
    "y": Field(None, RANGE, "m", -1e4, 1e4, doc="[y0, y1] of the box, height (the tank floor at y = 0)"),
    "z": Field(None, RANGE, "m", -1e4, 1e4, doc="[z0, z1] of the box, across the tank"),
}

PIER_SCHEMA = {  # one [[scene.bridge.piers]] entry: a pier under the deck of a 3-D channel (scene/channel3d.py)
    "z": F(None, -1e4, 1e4, "m", "centre of the pier across the channel (z = 0 at one side wall)"),
    "width": F(0.2, 0.0, 100.0, "m", "extent of the pier across (z)", lo_open=True),
    "length": F(None, 0.0, 100.0, "m", "extent of the pier along the stream (x; default: the deck's length)",
                lo_open=True),
    "shape": S("rectangle", ("rectangle", "round"), "cross-section of the pier in plan: 'rectangle' (a box from "
               "the bed up to the deck's soffit, width across and length along the stream) or 'round' (a vertical "
               "cylinder of diameter width, centred under the deck's middle; length not given)"),
}

PROBE_SCHEMA = {  # one [[output.probes]] entry (2-D or 3-D): a time series written at output.probe_interval
    "name": S(None, doc="name of the probe (letters, digits, _; unique): the series probe_<name> of the output"),
    "type": S("pressure", ("pressure", "gauge"), "'pressure': the pressure at the point (x, y, z) (Pa; (x, y) in "
              "2-D); 'gauge': the water height above the floor on the vertical line through (x, z) (m; through x in "
              "2-D)"),
    "x": F(None, units="m", doc="x of the point or of the gauge's line"),
    "y": F(None, units="m", doc="y (height) of a pressure probe's point"),
    "z": F(None, units="m", doc="z (across) of the point or of the gauge's line (3-D only)"),
    "radius": F(None, 0.0, 100.0, "l0", "pressure: the w-weighted mean over the fluid and wall particles within "
                "this radius of the point (default kernel.re_n); gauge: the fluid particles within this horizontal "
                "distance of the line (default 1.5)", lo_open=True),
    "method": S("column", ("column", "top", "volume", "fraction"), "gauge: 'column': the top of the water "
                "standing on the floor (the highest fluid particle reached from the floor with no vertical gap "
                "wider than gap between successive particles, its centre + l0 / 2: drops flying over do not count, "
                "as they do not wet a wave gauge); 'top': the highest fluid particle's centre + l0 / 2; 'volume': "
                "the fluid volume within radius over the disk's area (2-D: its area over the segment's length); "
                "'fraction': where the water fraction along "
                "the line (a smooth kernel of radius 'radius', default 2 l0, over the fluid particles) first falls "
                "below one half, going up from the floor: spray and aerated sheets do not count"),
    "gap": F(None, 0.5, 100.0, "l0", "gauge, method 'column': the widest vertical gap within the column "
             "(default 2)"),
}

SCHEMA: dict[str, Any] = {
    "title": S("mpsflood run", doc="free text"),
    "particles": {
        "l0": F(0.01, 1e-5, 10.0, "m", "initial particle spacing", lo_open=True),
        "wall_layers": I(2, 1, 3, "", "wall particle layers that enter the pressure solve"),
        "dummy_layers": I(2, 1, 8, "", "dummy layers behind the wall (number density only)"),
    },
    "physics": {
        "rho": F(1000.0, 1.0, 1e5, "kg/m^3", "fluid density"),
        "nu": F(1.0e-6, 0.0, 10.0, "m^2/s", "kinematic viscosity"),
        "g": F(9.81, 0.0, 100.0, "m/s^2", "magnitude of gravity"),
        "slope": F(0.0, 0.0, 0.5, "", "bed slope tan(theta); gravity is tilted into the bed-aligned frame"),
        "gravity": Field(None, VEC, "m/s^2",
                         doc="gravity vector in the scene frame, [g_x, g_y] in 2-D or [g_x, g_y, g_z] in 3-D (z "
                             "across); when given, g and slope are ignored"),
    },
    "kernel": {
        "re_n": F(3.1, 1.5, 5.0, "l0", "number density radius"),
        "re_grad": F(3.1, 1.5, 5.0, "l0", "pressure gradient radius"),
        "re_lap": F(3.1, 1.5, 5.0, "l0", "Laplacian radius (viscosity and pressure Poisson)"),
        "skin": F(0.6, 0.05, 3.0, "l0", "neighbour-list skin: the list is rebuilt when two particles may have closed "
                  "on each other by the skin (a moving one on a still wall by its displacement, two moving ones by "
                  "their displacements' spread)"),
    },
    "free_surface": {
        "beta": F(0.97, 0.5, 0.999, "", "surface when n* < beta n0 (Gotoh et al. (2002) eq. 9)"),
        "criterion": S("number_density", ("number_density", "neighbour_count", "centroid"),
                       "number-density test alone, or also a neighbour-count test (N_i < count_ratio N0) or a "
                       "centroid test (|sum w r_ij| / sum w > centroid_offset)"),
        "count_ratio": F(0.85, 0.3, 1.0, "", "neighbour-count test: surface when N_i < ratio N0"),
        "centroid_offset": F(0.2, 0.01, 2.0, "l0", "centroid test: surface when the neighbourhood centroid lies "
                             "farther than this from the particle"),
        "pressure": S("zero", ("zero", "extrapolated"),
                      "Dirichlet value of a fluid surface particle: 'zero' at its centre (Gotoh et al. (2002) eq. "
                      "9), or 'extrapolated': the linear profile through its interior neighbours' mean pressure "
                      "that is zero surface_offset beyond it along its outward normal (the previous step's pressures)"),
        "surface_offset": F(0.5, 0.0, 1.0, "l0", "free_surface.pressure = 'extrapolated': distance from a surface "
                            "particle's centre to the surface, where p = 0"),
    },
    "collision": {
        "enabled": B(True, "pairwise collision model"),
        "distance": F(0.5, 0.1, 1.0, "l0", "collision distance"),
        "restitution": F(0.2, 0.0, 1.0, "", "restitution coefficient"),
        "separate": B(True, "move overlapping pairs apart to the collision distance (hard starts, impacts)"),
        "wetted_contacts": B(True, "treat a gap between two solids (timber-timber, timber-wall) as wetted: near "
                             "it a particle is free surface only if its neighbourhood is one-sided, and the gap "
                             "exerts no suction, since water would seep into a gap that particles cannot enter"),
        "contact_distance": F(2.5, 1.0, 3.0, "l0", "a timber particle and a particle of another solid closer than "
                              "this are in contact (no water particle fits between them)"),
        "contact_offset": F(0.5, 0.05, 2.0, "l0", "a particle near a contact is free surface only if it is also "
                            "one-sided: its neighbourhood centroid lies farther than this (a dry face: 0.69 l0)"),
    },
    "pressure": {
        "source": S("standard", ("standard", "mixed", "hs", "hs_ecs"),
                    "PPE source: 'standard' (Gotoh et al. (2002) eq. 8, Koshizuka & Oka 1996), 'mixed' (Tanaka & "
                    "Masunaga 2010), 'hs' (Khayyer & Gotoh 2009), 'hs_ecs' (with error compensation, Khayyer & "
                    "Gotoh 2011)"),
        "gradient": S("standard", ("standard", "cmps", "corrected", "surface_corrected"),
                      "pressure gradient: 'standard' (Gotoh et al. (2002) eq. 3, with the neighbourhood minimum), "
                      "'cmps' (momentum conserving, Khayyer & Gotoh 2008) or 'corrected' (Gotoh et al. (2002) eq. 3 "
                      "with the gradient correction matrix of Khayyer & Gotoh 2011: a linear field exact on any "
                      "arrangement) or 'surface_corrected' (the standard one, with the correction matrix on the "
                      "free-surface particles only)"),
        "correction_det": F(0.3, 0.0, 1.0, "", "gradient = 'corrected' or 'surface_corrected': a particle whose "
                            "moment matrix has a determinant below this fraction of the lattice value (a "
                            "truncated neighbourhood) keeps the standard operator"),
        "min_radius": F(0.0, 0.0, 5.0, "l0", "gradient = 'corrected' or 'surface_corrected' (its surface rows): "
                        "radius of the neighbourhood minimum p^_i "
                        "of the repulsion (p_i - p^_i) (0: the gradient radius re_grad, as Gotoh et al. (2002) "
                        "eq. 3; 1.2: the four nearest lattice neighbours, a repulsion of rho g l0 instead of about 3 "
                        "rho g l0 in still water)"),
        "laplacian": S("standard", ("standard", "hl"),
                       "PPE Laplacian: 'standard' (Gotoh et al. (2002) eqs. 4-5) or 'hl' (higher order, Khayyer & "
                       "Gotoh 2010)"),
        "mixed_gamma": F(0.01, 0.0, 1.0, "", "density-deviation weight of the mixed source"),
        "relaxation": F(0.2, 0.01, 1.0, "", "relaxation gamma on the PPE source"),
        "compressibility": F(0.45e-9, 0.0, 1e-5, "1/Pa", "quasi-compressibility on the PPE diagonal"),
        "sound_speed": F(0.0, 0.0, 1e4, "m/s", "artificial sound speed c of a weakly compressible PPE (0: see "
                         "sound_speed_factor): the diagonal gets w / (rho c^2 dt^2), w the source's number-density "
                         "weight (relaxation, or mixed_gamma), so that at rest the fluid is compressed by "
                         "p / (rho c^2); damps the pressure oscillation of impacts (docs/model.md); standard or "
                         "mixed source only"),
        "sound_speed_factor": F(0.0, 0.0, 100.0, "", "where sound_speed is 0: c = this factor x sqrt(2 g H), H the "
                                "scene's water depth (scene.tank.fluid_height, scene.channel.depth); 0: off, "
                                "incompressible as Gotoh et al. (2002) eq. 8. About 4 halves the dam-break impact "
                                "noise, compressing the bottom of a still column by 1 / (2 factor^2) = 3 %"),
        "compression_reference": S("surface", ("surface", "mean"),
                                   "weakly compressible PPE: the pressure at which the fluid has its lattice "
                                   "density. 'surface': p = 0, so the fluid is compressed by p / (rho c^2) and a "
                                   "still column's surface drops by H / (4 factor^2); 'mean': the scene's mean "
                                   "hydrostatic pressure rho g H / 2, compressed by (p - rho g H / 2) / (rho c^2), "
                                   "so that a column keeps its volume and its surface height (docs/performance.md, "
                                   "'Pressure settings and the paper's cases')"),
        "solver": S("rs_cg", ("rs_cg", "sa_cg", "rs_cg_pyamg", "direct"),
                    "Ruge-Stuben or smoothed-aggregation AMG-CG (PyAMG hierarchy, compiled cycle and CG), "
                    "PyAMG's own Ruge-Stuben cycle and CG, or SuperLU"),
        "tol": F(1e-6, 1e-14, 1e-2, "", "relative residual tolerance", lo_open=True),
        "maxiter": I(200, 1, 10000, "", "Krylov iteration limit"),
        "amg_theta": F(0.15, 0.0, 0.99, "", "strength-of-connection threshold of the Ruge-Stuben coarsening"),
        "amg_interpolation": S("direct", ("classical", "direct"),
                               "Ruge-Stuben interpolation: 'classical' (PyAMG's default) or 'direct' (cheaper to "
                               "build)"),
        "amg_smoother": S("jacobi", ("jacobi", "gauss_seidel"),
                          "smoother of the finest AMG level (the coarser ones: block Gauss-Seidel): 'jacobi' "
                          "(damped, one pass before and after the coarse correction; every row independent, so it "
                          "runs at the speed of a product on any thread count) or 'gauss_seidel' (block "
                          "Gauss-Seidel, forward then backward)"),
        "amg_jacobi_omega": F(0.9, 0.0, 0.99, "", "damping of amg_smoother = 'jacobi' (below 1 keeps the "
                              "preconditioner positive definite)", lo_open=True),
        "amg_reuse": I(16, 1, 1000, "steps", "rebuild the AMG hierarchy at most every this many steps (1: every step)"),
        "clamp_negative": B(True, "clamp negative pressure to zero after the solve"),
    },
    "shifting": {
        "scheme": S("none", ("none", "lind", "ops"),
                    "particle shifting after the pressure correction: 'lind' (Lind et al. 2012: -D grad C, the "
                    "normal part removed on free-surface particles) or 'ops' (the optimized shifting of Khayyer, "
                    "Gotoh & Shimizu 2017: the normal part removed on surface particles and their neighbours)"),
        "coefficient": F(2.0, 0.0, 20.0, "", "A in the shifting diffusivity D = A l0 |u_i| dt (Lind et al.: 1-6)"),
        "max_shift": F(0.1, 0.0, 0.5, "l0", "largest shift of a particle in one step", lo_open=True),
        "velocity_update": B(False, "correct the velocity to the shifted position by a first-order Taylor step "
                             "u += dr . grad u (off by default: at the dam-break impact the one-sided velocity "
                             "gradient of splash particles launches them over the 1 m walls)"),
    },
    "stabilization": {
        "ds": B(False, "dynamic stabilization (after Tsuruta, Khayyer & Gotoh 2013): pairs closer than "
                "ds_distance lose their approach velocity and regain ds_restoration of the distance"),
        "ds_distance": F(0.8, 0.3, 1.0, "l0", "dynamic stabilization: pair distance below which it acts"),
        "ds_restoration": F(0.0, 0.0, 1.0, "", "dynamic stabilization: fraction of a pair's distance deficit "
                            "(ds_distance - r) restored within the step on top of stopping its approach (1: all of "
                            "it, as Tsuruta et al.; that launches particles in the dam-break impact here)"),
    },
    "turbulence": {
        "model": S("none", ("none", "smagorinsky"),
                   "sub-particle-scale (SPS) turbulence: 'none' (the laminar viscosity physics.nu alone, the "
                   "paper's model) or 'smagorinsky' (Gotoh, Shibahara & Sakai 2001: an eddy viscosity "
                   "nu_t = (cs l0)^2 |S| from the MPS gradient of the velocity, added to nu in the explicit "
                   "stage's Laplacian; docs/model.md, 'Sub-particle-scale turbulence')"),
        "cs": F(0.15, 0.0, 0.5, "", "Smagorinsky constant C_s of turbulence.model = 'smagorinsky' (0.1-0.2 in "
                "the literature); the filter width is l0", lo_open=True),
    },
    "initial": {
        "relax_time": F(0.0, 0.0, 100.0, "s", "before t = 0, run the scene this long with the fluid velocities "
                        "damped by relax_damping every step, then start from the relaxed arrangement at rest (the "
                        "pressure kept); 0: start from the lattice. Closed scenes only (no inflow, drift supply, "
                        "timbers or trap rules)"),
        "relax_damping": F(0.01, 0.0, 1.0, "", "initial relaxation: fraction of the fluid velocity removed after "
                           "every step", lo_open=True),
    },
    "time": {
        "end": F(1.0, 0.0, 1e6, "s", "end time", lo_open=True),
        "cfl": F(0.2, 0.01, 0.5, "", "Courant number u_max dt / l0"),
        "dt_max": F(1e-3, 1e-9, 1.0, "s", "largest time step", lo_open=True),
        "dt_min": F(1e-7, 1e-12, 1.0, "s", "smallest time step; a run driven below it stops", lo_open=True),
        "gravity_number": F(0.1, 0.001, 1.0, "", "dt <= gravity_number * sqrt(l0 / g)"),
        "output_interval": F(0.05, 0.0, 1e6, "s", "simulated time between output records", lo_open=True),
    },
    "escapes": {
        "action": S("remove", ("remove", "fail"),
                    "a fluid particle that leaves the domain other than through the outflow, over a wall top of a "
                    "tank or above the domain's top (a splash): 'remove' marks it removed (as the outflow does) and "
                    "counts it in n_escaped, and the run goes on; 'fail' stops the run with the diagnosis "
                    "(overtop, domain). A particle through a wall or the bed, or a timber leaving, always stops it"),
        "max_fraction": F(0.05, 0.0, 1.0, "", "with action = 'remove': the run stops with the diagnosis once the "
                          "escaped particles exceed this fraction of the fluid (the fluid now plus every particle "
                          "removed or escaped so far)"),
    },
    "ensemble": {
        "members": I(8, 1, 100000, "1", "members per grid point (mpsflood ensemble; --members overrides)"),
        "seed": I(0, 0, 2**63 - 1, "1", "seed of the draws: slot j of every grid point draws from (seed, j) alone"),
        "vary": [VARY_SCHEMA],
    },
    "output": {
        "station_dx": F(0.5, 0.0, 1e3, "m", "spacing of depth stations along the channel", lo_open=True),
        "particles": B(True, "write per-particle fields"),
        "compress": B(True, "zlib-compress the per-particle fields (lossless): on sg07 a third of the size for "
                      "2 ms more per record (0.3 % of the run); false writes them raw"),
        "complevel": I(1, 1, 9, "1", "zlib level of output.compress (1 fastest; 9 is 4x slower and 3 % smaller)"),
        "probes": [PROBE_SCHEMA],
        "probe_interval": F(0.0, 0.0, 1e6, "s", "simulated time between probe samples (0: every step; impacts "
                            "last milliseconds)"),
        "checkpoint_every": I(10, 1, 1000000, "records", "write the checkpoint a resume starts from at every this "
                              "many output records (record 0 included); the neighbour list, AMG hierarchy and warm "
                              "start are rebuilt there, so a resumed run continues bit for bit. 1: at every record "
                              "(the hierarchy then rebuilt at every record: 4-5 % slower on the peer dam break)"),
    },
    "events": {
        "enabled": B(True, "detect the outcomes of a channel run with a bridge (timber fates, jam, blocked, "
                     "overtopped, peaks) from its records and write them into the output file at the end"),
        "jam_velocity_fraction": F(0.25, 0.0, 1.0, "", "a timber is held when it moves downstream slower than this "
                                   "fraction of the approach velocity (scene.channel.velocity)", lo_open=True),
        "jam_duration": F(1.0, 0.0, 1e6, "s", "a timber is held when it is slow (jam_velocity_fraction) and at the "
                          "bridge (jam_distance) at every record over at least this time"),
        "jam_distance": F(0.5, 0.0, 100.0, "m", "a slow timber is at the bridge when within this distance of a part of "
                          "the bridge (the deck, a pier, a solid with bridge_part), or of another slow timber at the "
                          "bridge (a jam grows upstream from the bridge); gaps between bounding boxes"),
        "blocked_fraction": F(0.5, 0.0, 1.0, "", "the section under the deck is blocked when the discharge under "
                              "the deck falls below this fraction of the inflow discharge for blocked_duration",
                              lo_open=True),
        "blocked_duration": F(0.3, 0.0, 1e6, "s", "blocked: the discharge under the deck below blocked_fraction of "
                              "the inflow at every record over at least this time"),
        "overtop_discharge": F(0.1, 0.0, 100.0, "m^2/s", "the deck is overtopped when the discharge over it "
                               "(averaged over events.average_window) exceeds this", lo_open=True),
        "backwater_reach": F(6.0, 0.0, 1e4, "m", "peak_backwater: the highest mean depth over this reach upstream "
                             "of the deck's upstream face", lo_open=True),
        "average_window": F(0.3, 0.0, 100.0, "s", "trailing moving average of the records over this time for the "
                            "bridge force, the discharges under and over the deck and the inflow (0: none)"),
    },
    "scene": {
        "type": S("tank", ("tank", "channel"), "scene builder"),
        "dimension": I(2, 2, 3, "", "space dimensions: 2 (the x-y plane) or 3 (x along, y up, z across; a tank "
                       "scene with [scene.tank3d] and [[scene.boxes]], or a channel with scene.channel.width and "
                       "[[scene.bridge.piers]])"),
        "tank": {
            "width": F(0.584, 0.0, 1e4, "m", "inner tank width", lo_open=True),
            "height": F(0.584, 0.0, 1e4, "m", "inner tank height", lo_open=True),
            "fluid_width": F(0.146, 0.0, 1e4, "m", "fluid column width (from the left wall)", lo_open=True),
            "fluid_height": F(0.292, 0.0, 1e4, "m", "fluid column height", lo_open=True),
        },
        "tank3d": {  # scene.dimension = 3: the tank's third extent and the water column's place
            "span": F(1.0, 0.0, 1e4, "m", "inner tank extent across (z)", lo_open=True),
            "fluid_x": F(0.0, 0.0, 1e4, "m", "x of the water column's near end (it runs to fluid_x + "
                         "scene.tank.fluid_width)"),
            "fluid_span": F(None, 0.0, 1e4, "m", "extent of the water column across, from z = 0 (default: the "
                            "whole span)", lo_open=True),
            "open_top": B(True, "no lid: particles that leave over the top of the walls (scene.tank.height) are "
                          "removed and counted (n_removed); false: a lid at scene.tank.height"),
        },
        "boxes": [BOX_SCHEMA],
        "channel": {
            "length": F(60.0, 1.0, 1e4, "m", "channel length from the inflow line to the weir"),
            "depth": F(1.0, 0.05, 100.0, "m", "initial and inflow depth"),
            "velocity": F(3.6, 0.0, 50.0, "m/s", "initial and inflow velocity"),
            "wall_height": F(3.0, 0.1, 100.0, "m", "height of the inflow end wall above the bed (3-D: of the side "
                             "walls)"),
            "width": F(None, 0.0, 1e4, "m", "3-D: the channel's width across (z) between its side walls (default "
                       "2.0 m; refused in 2-D)", lo_open=True),
        },
        "inflow": {
            "enabled": B(True, "soluble moving wall inflow at x = 0"),
            "block_length": F(40.0, 0.0, 1e4, "m", "initial length of the soluble wall block", lo_open=True),
            "lateral_profile": S("uniform", ("uniform", "side_walls"),
                                 "3-D channel: the stream velocity across the width that the soluble wall feeds in "
                                 "and the water starts from: 'uniform' (scene.channel.velocity everywhere) or "
                                 "'side_walls' (the developed profile of scene.friction.side_walls, slower beside "
                                 "the walls, scene.channel.velocity far from them: the flow enters as it would "
                                 "leave a long channel; physics.lateral)"),
        },
        "bridge": {
            "enabled": B(True, "bridge deck"),
            "x": F(40.0, 0.0, 1e4, "m", "upstream edge of the deck"),
            "clearance": F(1.1, 0.0, 100.0, "m", "underside of the deck above the bed", lo_open=True),
            "length": F(2.0, 0.0, 100.0, "m", "deck length along the stream", lo_open=True),
            "thickness": F(0.4, 0.0, 10.0, "m", "deck thickness", lo_open=True),
            "piers": [PIER_SCHEMA],
        },
        "outflow": {
            "enabled": B(True, "weir and tank at the downstream end"),
            "weir_height": F(0.2, 0.0, 10.0, "m", "weir height above the channel bed"),
            "tank_length": F(30.0, 1.0, 1e4, "m", "tank length"),
            "tank_depth": F(2.0, 0.2, 100.0, "m", "tank floor below the channel bed"),
            "removal": S("tank_end", ("tank_end", "past_weir"),
                         "where particles leave: 'tank_end' (through the tank's far end: the full tank) or "
                         "'past_weir' (once they are scene.outflow.removal_distance past the weir's downstream "
                         "face, falling into the tank: the jet then neither sets the time step nor costs "
                         "anything; the flow over the weir is supercritical, so nothing there reaches upstream). "
                         "A 3-D channel has no tank past the weir: 'past_weir' is its default and its only value"),
            "removal_distance": F(1.0, 0.0, 100.0, "m", "with removal = 'past_weir': distance downstream of the "
                                  "weir's downstream face at which particles are removed"),
            "tank_fill": F(0.0, 0.0, 100.0, "m", "still water in the tank at the start, above its floor (0: empty); "
                           "must stay at least 2 l0 below the channel bed; 2-D only (a 3-D channel has no tank)"),
        },
        "friction": {
            "enabled": B(True, "Manning bed resistance as a depth-distributed body force"),
            "manning_n": F(0.051, 0.0, 0.5, "s/m^(1/3)", "Manning coefficient"),
            "solve": S("none", ("none", "manning_n", "slope"),
                       "the stream you have, kept uniform: 'manning_n' sets manning_n, 'slope' sets physics.slope, "
                       "so that Manning's law holds scene.channel.velocity at scene.channel.depth (mpsflood check "
                       "prints the result with the Froude number); 'none': both as given"),
            "bin": F(0.5, 0.0, 100.0, "m", "width of the columns used for the local depth", lo_open=True),
            "min_depth": F(0.1, 0.0, 100.0, "m", "floor on the local depth", lo_open=True),
            "side_walls": B(False, "3-D channel: Manning's law on the side walls as well (their shear on the water "
                            "next to them) and a lateral eddy viscosity that carries it across the width"),
            "eddy_coefficient": F(0.067, 0.0, 5.0, "", "with side_walls: lambda of the eddy viscosity nu_t = lambda "
                                  "u* h among the water (u* = sqrt(g) n U / h^(1/6) of scene.channel's depth and "
                                  "velocity; 0.067 = kappa / 6, the depth-averaged parabolic profile)"),
        },
        "timbers": [TIMBER_SCHEMA],
        "trap": [TRAP_SCHEMA],
        "solids": [SOLID_SCHEMA],
        "timber_supply": SUPPLY_SCHEMA,
    },
}
