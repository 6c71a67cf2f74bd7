"""The 2-D still tank (configs/hydrostatic.toml) over 10 s: the bottom row's mean pressure against rho g H and its
RMS deviation, and the surface's drift (the median column top against H - l0 / 2), over 1-2, 1-10 and 9-10 s,
records every 0.01 s (tests/test_physics.py's measure, run ten times longer).

    NUMBA_NUM_THREADS=1 python benchmarks/issue39/still_tank_10s.py

An older tree beside it: ``git archive OLD mpsflood configs | tar -x -C /tmp/old`` (with mpsflood/configs linked to
../configs there) and ``PYTHONPATH=/tmp/old NUMBA_CACHE_DIR=/tmp/nc_old``.
"""

from __future__ import annotations

import numpy as np

from mpsflood import config, resources
from mpsflood import kinds as K
from mpsflood.diagnostics import column_top
from mpsflood.simulation import Simulation


def main() -> None:
    recs = []

    def rec(sim):
        m = sim.model
        if m.t >= 1.0 - 1e-9:
            W = sim.cfg.scene.tank.width
            bot = ((m.kind == K.WALL) & (np.abs(m.pos[:, 1] + 0.5 * m.l0) < 1e-9) & (m.pos[:, 0] > 0.25 * W)
                   & (m.pos[:, 0] < 0.75 * W))
            recs.append((m.t, m.p[bot].mean(), column_top(m.pos, m.kind, m.l0)))

    cfg = config.load(resources.configs() / "hydrostatic.toml", ["time.end=10.0", "time.output_interval=0.01"])
    Simulation(cfg).run(None, on_record=rec)
    t, p, top = np.array(recs).T
    H, l0 = cfg.scene.tank.fluid_height, cfg.particles.l0
    p = p / (cfg.physics.rho * cfg.physics.g * H)
    for a, b in ((1, 2), (1, 10), (9, 10)):
        s = (t >= a - 1e-9) & (t <= b + 1e-9)
        print(f"2-D still tank over {a}-{b} s: bottom pressure mean {100 * (p[s].mean() - 1):+.2f} %, RMS "
              f"{100 * np.sqrt(np.mean((p[s] - 1) ** 2)):.2f} %; surface drift at most "
              f"{np.abs(top[s] - (H - 0.5 * l0)).max() / l0:.2f} l0")


if __name__ == "__main__":
    main()
