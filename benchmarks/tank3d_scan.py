"""The 3-D still tank under sets of overrides: the bottom pressure's mean and RMS deviation over 1-2 s, the
surface two ways, the RMS fluid speed (the figures of docs/three_d.md, "Results"; tests/test_3d.py asserts them for
the config as shipped).

    python benchmarks/tank3d_scan.py "" "pressure.sound_speed_factor=0" "time.dt_max=0.002"

Each argument is one run: space-separated --set overrides of configs/hydrostatic_3d.toml ("" for the config).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from mpsflood import config, resources
from mpsflood.diagnostics import still_tank3d
from mpsflood.simulation import Simulation


def scan_point(overrides, name="hydrostatic_3d.toml", t_end=2.0, t_first=1.0) -> dict:
    """One run; its figures over t_first to t_end (records every 0.02 s)."""
    recs = []

    def rec(sim):
        m, s = sim.model, sim.cfg.scene
        if m.t < t_first - 1e-9:
            return
        ncol = round(s.tank.fluid_width / m.l0) * round((s.tank3d.fluid_span or s.tank3d.span) / m.l0)
        recs.append(still_tank3d(m.pos, m.vel, m.p, m.kind, m.l0, s.tank.width, s.tank3d.span, ncol))

    cfg = config.load(resources.configs() / name, [f"time.end={t_end}", "time.output_interval=0.02", *overrides])
    t0 = time.perf_counter()
    sim = Simulation(cfg)
    sim.run(None, on_record=rec)
    H, l0 = cfg.scene.tank.fluid_height, cfg.particles.l0
    p, layer, median, speed = np.array(recs).T
    p = p / (cfg.physics.rho * cfg.physics.g * H)
    ref = H - 0.5 * l0
    return {"overrides": list(overrides), "mean": p.mean() - 1, "rms": float(np.sqrt(np.mean((p - 1) ** 2))),
            "top_layer_l0": float(np.abs(layer - ref).max() / l0), "column_median_l0": float(np.abs(median - ref).max()
                                                                                              / l0),
            "rms_speed": float(speed.mean()), "wall_s": time.perf_counter() - t0}


def main(argv) -> None:
    for line in argv or [""]:
        r = scan_point(line.split())
        print(f"{line or 'the config':60s} mean {100 * r['mean']:+.2f} %  RMS {100 * r['rms']:.2f} %  surface "
              f"{r['top_layer_l0']:.2f} l0 (top layer) / {r['column_median_l0']:.2f} l0 (column median)  "
              f"speed {1e3 * r['rms_speed']:.0f} mm/s  {r['wall_s']:.0f} s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
