"""Shared helpers for the physics tests: run a config with a per-record callback."""

from pathlib import Path

from mpsflood import config, resources
from mpsflood.diagnostics import column_top  # noqa: F401  (the tests' surface height)
from mpsflood.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = resources.configs()  # the shipped configs, as package data (the checkout's configs/ through the symlink)


def run(name, *overrides, on_record=None):
    cfg = config.load(CONFIGS / name, list(overrides))
    sim = Simulation(cfg)
    summ = sim.run(None, on_record=on_record)
    return sim, summ


