"""Shared helpers for the physics tests: run a config with a per-record callback."""

from pathlib import Path

import numpy as np

from mpsflood import config
from mpsflood.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


def run(name, *overrides, on_record=None):
    cfg = config.load(CONFIGS / name, list(overrides))
    sim = Simulation(cfg)
    summ = sim.run(None, on_record=on_record)
    return sim, summ


def column_top(pos, kind, l0, x0=-np.inf, x1=np.inf, fluid=0):
    """Median over lattice columns of the highest fluid particle centre (m)."""
    sel = (kind == fluid) & (pos[:, 0] > x0) & (pos[:, 0] < x1)
    col = np.floor(pos[sel, 0] / l0).astype(int)
    top = np.full(col.max() - col.min() + 1, -np.inf)
    np.maximum.at(top, col - col.min(), pos[sel, 1])
    return float(np.median(top[np.isfinite(top)]))
