"""Shared helpers for the physics tests: run a config with a per-record callback; a square lattice and its PPE
matrix for the operator tests."""

from pathlib import Path

import netCDF4
import numpy as np

from mpsflood import config, resources
from mpsflood import kinds as K
from mpsflood.diagnostics import column_top  # noqa: F401  (the tests' surface height)
from mpsflood.physics.pressure import PPEAssembler
from mpsflood.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = resources.configs()  # the shipped configs, as package data (the checkout's configs/ through the symlink)

# configs/hydrostatic_3d.toml cut to a 0.2 m cube of water (10 x 10 x 10 particles) with the incompressible mixed
# source: the cheap 3-D still water of tests that check something else than the tank's own accuracy (its 1-2 s
# bottom pressure mean within 0.2 % of rho g H, its RMS deviation 3.1 %)
SMALL_TANK_3D = ("scene.tank.width=0.2", "scene.tank.fluid_width=0.2", "scene.tank3d.span=0.2",
                 "pressure.sound_speed_factor=0", "output.probes.1.x=0.1", "output.probes.1.z=0.1",
                 "output.probes.2.x=0.1", "output.probes.2.z=0.1")


def run(name, *overrides, on_record=None):
    cfg = config.load(CONFIGS / name, list(overrides))
    sim = Simulation(cfg)
    summ = sim.run(None, on_record=on_record)
    return sim, summ


def still_tank3d_run(*overrides, t_first=1.0):
    """configs/hydrostatic_3d.toml to ``time.end`` (in ``overrides``) recorded every 0.02 s: (sim, the records'
    bottom-row pressure, top-layer height and column median from ``t_first`` on, arrays;
    mpsflood.diagnostics.still_tank3d)."""
    from mpsflood.diagnostics import still_tank3d

    recs = []

    def rec(sim):
        m, s = sim.model, sim.cfg.scene
        if m.t < t_first - 1e-9:
            return
        ncol = round(s.tank.width / m.l0) * round(s.tank3d.span / m.l0)
        recs.append(still_tank3d(m.pos, m.vel, m.p, m.kind, m.l0, s.tank.width, s.tank3d.span, ncol)[:3])

    sim, _ = run("hydrostatic_3d.toml", "time.output_interval=0.02", *overrides, on_record=rec)
    p, layer, median = np.array(recs).T
    return sim, p, layer, median


def ppe_matrix(pos, kind, start, nbr, re_lap, a, a_hl):
    """The PPE matrix over every particle of a lattice (all unknowns), as the step assembles it."""
    n = len(pos)
    rows = np.arange(n, dtype=np.int64)
    A, _, _ = PPEAssembler().assemble(pos, kind, rows, rows, np.ones(n, bool), start, nbr, re_lap, a, a_hl, 0.0,
                                      1.0, np.zeros(n), np.zeros(n))
    return A


def lattice(nside=21, l0=0.1):
    """A square fluid lattice of nside^2 particles: (positions, kinds, the interior beyond 5 l0 of its edge, l0)."""
    ix, iy = np.meshgrid(np.arange(nside), np.arange(nside), indexing="ij")
    pos = np.column_stack([ix.ravel(), iy.ravel()]).astype(float) * l0
    kind = np.full(len(pos), K.FLUID, np.int8)
    centre = (nside - 1) / 2 * l0
    interior = np.max(np.abs(pos - centre), axis=1) < (nside / 2 - 5) * l0
    return pos, kind, interior, l0


def same_run(a, b):
    """Every variable of two run files equal, bit for bit (the config text and times included)."""
    with netCDF4.Dataset(a) as da, netCDF4.Dataset(b) as db:
        assert da.config_toml == db.config_toml
        assert set(da.variables) == set(db.variables)
        for name in da.variables:
            x, y = np.asarray(da[name][...]), np.asarray(db[name][...])
            np.testing.assert_array_equal(x, y, err_msg=name)


def small_tank3d(tables: str, end="1.0", height=0.6, fluid_height=0.4, span=0.8, title="3-D tank") -> str:
    """The TOML of a small 3-D tank (0.8 m long, l0 = 0.04 m, Koshizuka & Oka's radii 2.1 l0, the mixed source,
    records every 0.05 s) holding still water ``fluid_height`` deep, with ``tables`` (the scene's timbers, solids,
    supply, traps) after it."""
    return f"""
title = "{title}"
[particles]
l0 = 0.04
wall_layers = 2
dummy_layers = 1
[kernel]
re_n = 2.1
re_grad = 2.1
re_lap = 2.1
[pressure]
source = "mixed"
[time]
end = {end}
output_interval = 0.05
dt_max = 0.004
[scene]
type = "tank"
dimension = 3
[scene.tank]
width = 0.8
height = {height}
fluid_width = 0.8
fluid_height = {fluid_height}
[scene.tank3d]
span = {span}
""" + tables
