"""The 3-D floating log's draft by three surfaces of the water (docs/three_d.md, "Where the error is: in the
water, not in the log"): the column median (the test's), the top layer, and the p = 0 line of the water's own
pressure; each the mean over the records from 0.5 s to the end, 2 l0 clear of the log.

    NUMBA_NUM_THREADS=1 python benchmarks/issue39/draft_measures.py 0.5 1.5          # specific gravity, end (s)
    NUMBA_NUM_THREADS=1 python benchmarks/issue39/draft_measures.py 0.7 2.5
    NUMBA_NUM_THREADS=1 python benchmarks/issue39/draft_measures.py 0.5 1.5 particles.l0=0.016 \\
        scene.tank.width=0.352 scene.tank.fluid_width=0.352 scene.tank3d.span=0.384 scene.timbers.1.x=0.176
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.diagnostics import column_tops3d, pressure_zero_height
from mpsflood.scene.supply import segment_draft
from mpsflood.simulation import Simulation

ROOT = Path(__file__).resolve().parents[2]


def main(sg: float, end: float, overrides: list[str]) -> None:
    cfg = config.load(ROOT / "configs" / "archimedes_3d.toml",
                      [f"scene.timbers.1.specific_gravity={sg}", f"time.end={end}", *overrides])
    tb = cfg.scene.timbers[0]
    d, x = tb.diameter, tb.x
    sim = Simulation(cfg)
    rows = []

    def rec(s):
        m = s.model
        if m.t < 0.5 - 1e-9:
            return
        far = np.abs(m.pos[:, 0] - x) >= 0.5 * d + 2 * m.l0
        tops = column_tops3d(m.pos, m.kind, m.l0, far)  # the test's surface: their median + l0 / 2
        surface = float(np.median(tops)) + 0.5 * m.l0
        y = m.pos[(m.kind == K.FLUID) & far, 1]
        top = np.sort(y)[-tops.size:].mean() + 0.5 * m.l0  # as many of the highest particles as there are columns
        bottom = m.timbers.bodies[0].centre[1] - 0.5 * d
        p0 = pressure_zero_height(m.pos, m.kind, m.p, m.l0, far, surface - 3 * m.l0)
        rows.append((surface - bottom, top - bottom, p0 - bottom))

    sim.run(None, on_record=rec)
    target = segment_draft(d, sg)
    col, top, p0 = np.mean(rows, axis=0)
    print(f"sg {sg} {' '.join(overrides)}: Archimedes {target:.4f} m; column median {col:.4f} "
          f"({col / target - 1:+.2%}), top layer {top:.4f} ({top / target - 1:+.2%}), p = 0 line {p0:.4f} "
          f"({p0 / target - 1:+.2%}) over {len(rows)} records")


if __name__ == "__main__":
    main(float(sys.argv[1]), float(sys.argv[2]), sys.argv[3:])
