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


def run(name, *overrides, on_record=None):
    cfg = config.load(CONFIGS / name, list(overrides))
    sim = Simulation(cfg)
    summ = sim.run(None, on_record=on_record)
    return sim, summ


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
