"""Solids drawn as polygons (``[[scene.solids]]``, mpsflood/scene/geometry.py): the paper's scenes unchanged,
layers by distance from the boundary, still water around solids, buoyancy, round timbers, bad geometry."""

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.config import ConfigError
from mpsflood.scene import build, geometry
from mpsflood.simulation import Simulation

from .helpers import CONFIGS, column_top, small_tank3d

DATA = Path(__file__).parent / "data"


def _state_hash(s):
    h = hashlib.sha256()
    for a in (s.pos.astype(np.float64), s.vel.astype(np.float64), s.kind.astype(np.int8), s.body.astype(np.int32)):
        h.update(np.ascontiguousarray(a).tobytes())
    f = hashlib.sha256()
    if s.bridge_index is not None:
        f.update(s.bridge_index.astype(np.int64).tobytes())
        f.update(s.bridge_normal.astype(np.float64).tobytes())
    return len(s.pos), h.hexdigest(), f.hexdigest()


# martin_moyce's tank (0.3 m wide at l0 = 0.001905 m) is off the lattice: its right wall now stands at 0.3 m
# (test_off_lattice_tank_wall_stands_where_the_config_puts_it), not 0.04 um inside it as it did before.
ON_LATTICE = sorted(set(json.loads((DATA / "initial_state_sha256.json").read_text())) - {"martin_moyce.toml"})


@pytest.mark.parametrize("name", ON_LATTICE)
def test_paper_configs_build_exactly_the_particles_they_built_before_polygons(name):
    """The base solids (tank walls, bed, deck, weir, tank) now go through the polygon path. Every shipped config
    of the rectangle-only builder must give the same initial state bit for bit: SHA-256 of positions, velocities,
    kinds and timber numbers in particle order, and of the deck's face particles and normals. The digests were
    written by the builder before polygons (main at d91f8d3, tests/data/initial_state_sha256.json)."""
    ref = json.loads((DATA / "initial_state_sha256.json").read_text())[name]
    n, state, faces = _state_hash(build(config.load(CONFIGS / name)))
    assert n == ref["n"]
    assert state == ref["state"]
    assert faces == ref["bridge_faces"]


TANK = """
title = "tank with solids"
[particles]
l0 = {l0}
[time]
end = {end}
output_interval = 0.05
[scene]
type = "tank"
[scene.tank]
width = 2.0
height = 1.4
fluid_width = 2.0
fluid_height = {h}
"""

DIAMOND = """
[[scene.solids]]
name = "diamond"
polygon = [[0.7, 0.5], [1.0, 0.2], [1.3, 0.5], [1.0, 0.8]]
force = true
"""


def _tank(extra, l0=0.04, end=3.0, h=1.0):
    return config.loads(TANK.format(l0=l0, end=end, h=h) + extra)


def test_layers_follow_the_distance_from_the_boundary_and_the_water_fills_around():
    """A triangle (corners of 49, 49 and 82 degrees; its base on a lattice line, so its lattice is the water's):
    every solid lattice point within (wall + dummy layers) l0
    of the water
    (Euclidean: all a particle can see) is kept; wall particles are those within wall_layers chessboard steps
    of the water; no fluid particle lies inside the solid, none is closer than l0 to a solid particle, and the
    water fills every other lattice point of the tank (fluid count = lattice points of the water minus those in
    the triangle)."""
    tri = '[[scene.solids]]\nname = "wedge"\npolygon = [[0.48, 0.32], [1.52, 0.32], [1.0, 0.92]]\n'
    cfg = _tank(tri)
    s = build(cfg)
    l0 = cfg.particles.l0
    v = s.polygons[0].vertices
    X, Y = np.meshgrid(*geometry.lattice(0.0, 2.0, 0.0, 1.0, l0), indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel()])
    ins = geometry.inside(v, pts)
    fl = s.pos[s.kind == K.FLUID]
    assert np.count_nonzero(s.kind == K.FLUID) == len(pts) - np.count_nonzero(ins)
    assert not geometry.inside(v, fl).any()
    sol = s.pos[(s.kind == K.WALL) | (s.kind == K.DUMMY)]
    d = np.hypot(*(fl[:, None, :] - sol[None, :, :]).transpose(2, 0, 1)).min()
    assert d > l0 * (1 - 1e-9)
    need = pts[ins]
    water = pts[~ins]
    dist = np.hypot(*(need[:, None, :] - water[None, :, :]).transpose(2, 0, 1)).min(axis=1)
    seen = need[dist <= 4 * l0 + 1e-9]  # wall_layers + dummy_layers = 4
    have = {tuple(np.round(p / l0 - 0.5).astype(int)) for p in sol}
    assert all(tuple(np.round(p / l0 - 0.5).astype(int)) in have for p in seen)
    cheb = np.abs(need[:, None, :] - water[None, :, :]).max(axis=2).min(axis=1)
    wall = {tuple(np.round(p / l0 - 0.5).astype(int)) for p in s.pos[s.kind == K.WALL]}
    for p, c in zip(need, cheb, strict=True):
        assert (tuple(np.round(p / l0 - 0.5).astype(int)) in wall) == (c < 2.5 * l0)


def _still_run(cfg, x_far, probe=None):
    """Records from 1 s on: (Fx, Fy, mean bottom-row pressure for x < x_far, median surface, mean pressure of
    the particles ``probe``)."""
    sim = Simulation(cfg)
    out = []
    name = sim.scene.polygons[0].name if sim.scene.polygons and sim.scene.polygons[0].force else None

    def rec(s):
        m = s.model
        if m.t < 1.0 - 1e-9:
            return
        r = s.record()
        f = (r[f"{name}_force_x"], r[f"{name}_force_y"]) if name else (0.0, 0.0)
        bot = (m.kind == K.WALL) & (np.abs(m.pos[:, 1] + 0.5 * m.l0) < 1e-9) & (m.pos[:, 0] < x_far)
        out.append((*f, m.p[bot].mean(), column_top(m.pos, m.kind, m.l0), m.p[probe].mean() if probe else 0.0))

    sim.run(None, on_record=rec)
    return sim, np.array(out)


def test_submerged_polygon_feels_its_buoyancy_and_the_water_stays_still():
    """A fixed diamond (a square turned 45 degrees, 0.18 m^2) under 0.2 m of still water, l0 = 0.04 m: over
    1-3 s the mean vertical pressure force is its buoyancy rho g A = 1766 N/m within 7 % (measured -3.7 to -5.5 %:
    the mean over 2 s of the still tank's noisy pressure (issue 15) moves by 2 % with round-off-level changes of
    the solve alone: PPE tolerance 1e-6 or 1e-8, either AMG setting, checkpoints every record or every 10), the
    horizontal one
    within 2 % of that (zero by symmetry); the surface stays within 0.5 l0 of its start and the bottom pressure
    away from the solid (x < 0.4 m) within 5 % of rho g h (the wall row under a column of height h: rho g h,
    as in the hydrostatic test)."""
    cfg = _tank(DIAMOND)
    sim, a = _still_run(cfg, 0.4)
    fx, fy, pb, top, _ = a.T
    buoy = 1000.0 * 9.81 * 0.18
    assert abs(fy.mean() / buoy - 1) < 0.07, fy.mean()
    assert abs(fx.mean()) < 0.02 * buoy, fx.mean()
    l0 = cfg.particles.l0
    assert np.abs(top - (1.0 - 0.5 * l0)).max() < 0.5 * l0
    assert abs(pb.mean() / (1000.0 * 9.81 * 1.0) - 1) < 0.05


def test_still_water_over_a_bed_step_stays_still():
    """A bed step 0.24 m high from x = 1.2 to 2.0 m (the right wall) under 0.8 m of water: over 1-3 s the surface
    stays within 0.5 l0 of its start and the bottom pressure upstream (x < 0.8 m) is rho g h within 5 % (the
    issue's criteria). The mean pressure of the step's top wall row is rho g (h - 0.24 m) within 10 % (measured
    7.0 % off at l0 = 0.04 m, against 0.7 % for the bed row: the step's top is only 14 l0 under the surface)."""
    step = '[[scene.solids]]\nname = "step"\npolygon = [[1.2, 0.0], [2.0, 0.0], [2.0, 0.24], [1.2, 0.24]]\n'
    cfg = _tank(step, h=0.8)
    l0 = cfg.particles.l0
    s = build(cfg)
    row = np.flatnonzero((s.kind == K.WALL) & (np.abs(s.pos[:, 1] - (0.24 - 0.5 * l0)) < 1e-9)
                         & (s.pos[:, 0] > 1.4) & (s.pos[:, 0] < 1.8))
    sim, a = _still_run(cfg, 0.8, probe=list(row))
    _, _, pb, top, pstep = a.T
    assert np.abs(top - (0.8 - 0.5 * l0)).max() < 0.5 * l0
    assert abs(pb.mean() / (1000.0 * 9.81 * 0.8) - 1) < 0.05
    assert abs(pstep.mean() / (1000.0 * 9.81 * (0.8 - 0.24)) - 1) < 0.10


def _segment_draft(area, r):
    """Depth d of the circular segment of the given area in a circle of radius r."""
    def seg(d):
        return r * r * math.acos((r - d) / r) - (r - d) * math.sqrt(max(2 * r * d - d * d, 0.0))
    return brentq(lambda d: seg(d) - area, 0.0, 2 * r)


def test_round_timber_floats_at_its_archimedes_draft():
    """A round timber (sg 0.7, diameter 0.4 m, 80 particles at l0 = 0.04 m) released in still water: over 1.5-4 s
    its mean draft (surface minus the disk's bottom) is the Archimedes draft of a disk within 5 %: the depth d
    of the circular segment of area 0.7 pi R^2 (0.2 x 1.258 = 0.2516 m for R = 0.2 m)."""
    tb = ('[[scene.timbers]]\nshape = "round"\ndiameter = 0.4\nx = 1.0\ny = 0.9\nspecific_gravity = 0.7\n'
          'u = 0.0\n')
    cfg = _tank(tb, end=4.0, h=0.8)
    sim = Simulation(cfg)
    R = 0.2
    target = _segment_draft(0.7 * math.pi * R * R, R)
    out = []

    def rec(s):
        m = s.model
        if m.t >= 1.5 - 1e-9:
            surf = column_top(m.pos, m.kind, m.l0, 0.0, 0.5) + 0.5 * m.l0
            out.append(surf - (m.timbers.bodies[0].centre[1] - R))

    sim.run(None, on_record=rec)
    assert len(sim.model.timbers.bodies[0].index) == 80
    assert abs(np.mean(out) / target - 1) < 0.05, (np.mean(out), target)


SQUARE = "[[0.8, 0.4], [1.2, 0.4], [1.2, 0.8], [0.8, 0.8]]"
BAD = [
    ("two-points", "polygon = [[0.5, 0.5], [1.0, 0.5]]", "scene.solids[1].polygon", "3 to 200 points"),
    ("collinear", "polygon = [[0.5, 0.5], [1.0, 0.5], [1.5, 0.5]]", "scene.solids[1].polygon", "span an area"),
    ("bowtie", "polygon = [[0.5, 0.4], [1.5, 0.8], [1.5, 0.4], [0.5, 0.8]]", "scene.solids[1].polygon", "cross"),
    ("outside", "polygon = [[1.8, 0.4], [2.4, 0.4], [2.4, 0.8], [1.8, 0.8]]", "scene.solids[1].polygon",
     "inside the tank"),
    ("not-a-point", "polygon = [[0.5, 0.5], [1.0], [1.5, 0.9]]", "scene.solids[1].polygon", "two finite"),
    ("thin-plate", "polygon = [[0.5, 0.4], [1.5, 0.4], [1.5, 0.48], [0.5, 0.48]]", "scene.solids[1].polygon",
     "at least (particles.wall_layers + particles.dummy_layers) l0 = 0.16 m thick"),
    ("narrow-gap-to-bed", "polygon = [[0.5, 0.02], [1.5, 0.02], [1.5, 0.4], [0.5, 0.4]]", "scene.solids[1].polygon",
     "gap of 0.02 m"),
    ("no-name", "", "scene.solids[1].name", "missing"),
    ("bad-name", 'name = "my solid"', "scene.solids[1].name", "letter"),
]


@pytest.mark.parametrize("case_id, line, key, needle", BAD, ids=[b[0] for b in BAD])
def test_broken_geometry_is_refused_with_the_key(case_id, line, key, needle):
    body = line if case_id in ("no-name", "bad-name") else f'name = "s"\n{line}'
    if case_id in ("no-name", "bad-name"):
        body += f"\npolygon = {SQUARE}"
    text = TANK.format(l0=0.04, end=1.0, h=1.0) + "[[scene.solids]]\n" + body + "\n"
    with pytest.raises(ConfigError) as e:
        config.loads(text)
    msg = str(e.value)
    assert e.value.key == key and "\n" not in msg and "allowed" in msg, msg
    assert needle in msg, msg


TWO = [
    ("narrow-gap", "[[1.22, 0.4], [1.6, 0.4], [1.6, 0.8], [1.22, 0.8]]", "scene.solids[2].polygon", "gap of 0.02"),
]


@pytest.mark.parametrize("case_id, poly, key, needle", TWO, ids=[t[0] for t in TWO])
def test_two_solids_must_be_apart(case_id, poly, key, needle):
    text = (TANK.format(l0=0.04, end=1.0, h=1.0) + f'[[scene.solids]]\nname = "a"\npolygon = {SQUARE}\n'
            f'[[scene.solids]]\nname = "b"\npolygon = {poly}\n')
    with pytest.raises(ConfigError) as e:
        config.loads(text)
    assert e.value.key == key and needle in str(e.value), str(e.value)


def test_solid_over_a_timber_and_duplicate_names_are_refused():
    base = TANK.format(l0=0.04, end=1.0, h=1.0)
    tb = "[[scene.timbers]]\nx = 1.0\ny = 0.6\nlength = 0.8\nthickness = 0.2\n"
    with pytest.raises(ConfigError) as e:
        config.loads(base + tb + f'[[scene.solids]]\nname = "a"\npolygon = {SQUARE}\n')
    assert e.value.key == "scene.solids[1].polygon" and "scene.timbers[1]" in str(e.value)
    two = (f'[[scene.solids]]\nname = "a"\npolygon = {SQUARE}\n[[scene.solids]]\nname = "a"\n'
           'polygon = [[0.1, 0.4], [0.5, 0.4], [0.5, 0.8], [0.1, 0.8]]\n')
    with pytest.raises(ConfigError) as e:
        config.loads(base + two)
    assert e.value.key == "scene.solids[2].name"
    rnd = base + '[[scene.timbers]]\nshape = "round"\nx = 1.0\ny = 0.6\n'
    with pytest.raises(ConfigError) as e:
        config.loads(rnd)
    assert e.value.key == "scene.timbers[1].diameter"


def test_cli_check_answers_broken_geometry_with_exit_2(tmp_path):
    from .test_config import cli

    path = tmp_path / "bowtie.toml"
    path.write_text(TANK.format(l0=0.04, end=1.0, h=1.0) + '[[scene.solids]]\nname = "s"\n'
                    "polygon = [[0.5, 0.4], [1.5, 0.8], [1.5, 0.4], [0.5, 0.8]]\n")
    r = cli("check", path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "scene.solids[1].polygon" in lines[0]


def test_force_series_are_written_to_the_netcdf(tmp_path):
    """A solid with force = true gets <name>_force_x/_y (N m-1) in the file; t = 0 holds zero pressure."""
    netCDF4 = pytest.importorskip("netCDF4")
    from mpsflood.output.netcdf import Writer

    cfg = _tank(DIAMOND, end=0.05)
    sim = Simulation(cfg)
    w = Writer(tmp_path / "d.nc", cfg, sim.scene, 0)
    sim.run(w)
    w.close()
    with netCDF4.Dataset(tmp_path / "d.nc") as ds:
        assert ds["diamond_force_y"].units == "N m-1"
        assert len(ds["diamond_force_y"][:]) == 2 and ds["diamond_force_y"][1] > 0


BLOCK3D = small_tank3d("""[[scene.solids]]
name = "block"
polygon = [[0.24, 0.16], [0.56, 0.16], [0.56, 0.32], [0.24, 0.32]]
z = [0.2, 0.4]
force = true
""", end=2.0, height=0.7, fluid_height=0.52, span=0.6, title="3-D submerged block")


@pytest.mark.long
def test_a_3d_solid_is_its_polygon_extruded_and_feels_its_buoyancy():
    """[[scene.solids]] in 3-D: a rectangle in x-y (0.32 x 0.16 m) extruded over z 0.2-0.4 m, fixed under 0.2 m of
    still water in a 3-D tank (l0 = 0.04 m): no water inside it; over 1-2 s the mean vertical pressure force on it
    (its face particles' pressure carried to the faces, as a 2-D drawn solid's) is its buoyancy rho g V = 100.5 N
    within 10 % (the 2-D diamond's 7 %, widened for the coarser 3-D lattice: the block is four particles high),
    and the horizontal components within 2 % of it (zero by symmetry); the series is the file's bridge_part
    'block'."""
    from mpsflood.scene.common3d import prisms

    cfg = config.loads(BLOCK3D)
    sim = Simulation(cfg)
    m = sim.model
    pr = prisms(cfg)[0]
    assert not pr.contains(m.pos[m.kind == K.FLUID]).any()
    assert [name for name, _, _ in sim.scene.info["force_parts"]] == ["block"]
    out = []

    def rec(s):
        if s.model.t >= 1.0 - 1e-9:
            r = s.record()
            out.append([r[f"bridge_part_force_{ax}"][0] for ax in "xyz"])

    sim.run(None, on_record=rec)
    f = np.array(out).mean(axis=0)
    buoy = 1000.0 * 9.81 * 0.32 * 0.16 * 0.2
    assert abs(f[1] / buoy - 1) < 0.10, f
    assert abs(f[0]) < 0.02 * buoy and abs(f[2]) < 0.02 * buoy, f
