"""Shared helpers for the physics tests: run a config with a per-record callback."""

from pathlib import Path

from mpsflood import config
from mpsflood.diagnostics import column_top  # noqa: F401  (the tests' surface height)
from mpsflood.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


def run(name, *overrides, on_record=None):
    cfg = config.load(CONFIGS / name, list(overrides))
    sim = Simulation(cfg)
    summ = sim.run(None, on_record=on_record)
    return sim, summ


