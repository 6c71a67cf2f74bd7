"""Where the 3-D still water packs denser (docs/three_d.md, "Where the error is: in the water, not in the log"):
configs/hydrostatic_3d.toml to 1.5 s, at each record the top layer's height (as many of the highest particles as
the tank has lattice columns, their mean + l0 / 2) and the interior's mean n*/n0 (3 l0 from the walls, the bed
and the surface).

    NUMBA_NUM_THREADS=1 python benchmarks/issue39/still_tank_settling.py [KEY=VALUE ...]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from mpsflood import config
from mpsflood import kinds as K
from mpsflood.simulation import Simulation

ROOT = Path(__file__).resolve().parents[2]


def main(overrides: list[str]) -> None:
    cfg = config.load(ROOT / "configs" / "hydrostatic_3d.toml", ["time.end=1.5", "time.output_interval=0.25",
                                                                  *overrides])
    sim = Simulation(cfg)

    def rec(s):
        m = s.model
        l0 = m.l0
        f = m.kind == K.FLUID
        p = m.pos[f]
        y = p[:, 1]
        lo, hi = p.min(axis=0), p.max(axis=0)
        inner = ((p[:, 0] > lo[0] + 3 * l0) & (p[:, 0] < hi[0] - 3 * l0) & (p[:, 2] > lo[2] + 3 * l0)
                 & (p[:, 2] < hi[2] - 3 * l0) & (y > 3 * l0) & (y < np.percentile(y, 99) - 3 * l0))
        cols = int(round((hi[0] - lo[0] + l0) * (hi[2] - lo[2] + l0) / l0 ** 2))
        top = np.sort(y)[-cols:].mean() + 0.5 * l0
        print(f"t {m.t:.2f} s: top layer + l0/2 {top:.4f} m (started at {cfg.scene.tank.fluid_height:g}); interior "
              f"n*/n0 {np.mean(m.n_star[f][inner]) / m.n0:.4f}", flush=True)

    sim.run(None, on_record=rec)


if __name__ == "__main__":
    main(sys.argv[1:])
