"""Calibrate and check the cost model of ``mpsflood check``'s predicted wall time (mpsflood/cost.py).

    NUMBA_NUM_THREADS=1 python benchmarks/cost_model.py calibrate     # seconds per particle-step, two radii each
    python benchmarks/cost_model.py predict CONFIG [KEY=VALUE ...]      # the prediction alone (as check prints it)

``calibrate`` runs, after a warm-up that compiles the kernels, sg07 (2-D) and pier_jam_3d (3-D) for a few tenths of a
second at the kernel radii 2.1 and 3.1 l0, and prints each case's seconds per particle-step and the line a_d + b
n_nb through the two radii of each dimension (mpsflood.cost.COST); the thread gain is the ratio of a run on one
thread and on two (run it again with NUMBA_NUM_THREADS=2).
"""

from __future__ import annotations

import sys
import time

CASES = {2: ("configs/sg07.toml", 1.0), 3: ("configs/pier_jam_3d.toml", 0.15)}


def timed(path, end, overrides=()):
    from mpsflood import config
    from mpsflood.simulation import Simulation

    warm = Simulation(config.load(path, [*overrides, "time.end=0.002", "time.output_interval=0.002"]))
    warm.run(None)
    sim = Simulation(config.load(path, [*overrides, f"time.end={end}", f"time.output_interval={end}"]))
    t0 = time.perf_counter()
    sim.run(None)
    wall = time.perf_counter() - t0
    n = len(sim.model.pos)
    return wall, n, sim.model.steps


def calibrate():
    from mpsflood.cost import neighbours

    for dim, (path, end) in CASES.items():
        pts = []
        for re in (2.1, 3.1):
            ov = [f"kernel.re_n={re}", f"kernel.re_grad={re}", f"kernel.re_lap={re}"]
            wall, n, steps = timed(path, end, ov)
            c = wall / (n * steps)
            nb = neighbours(re, dim)
            pts.append((nb, c))
            print(f"{dim}-D {path} re {re}: {n} particles, {steps} steps, {wall:.1f} s, {c * 1e6:.3f} us per "
                  f"particle-step ({nb} neighbours)", flush=True)
        (n1, c1), (n2, c2) = pts
        b = (c2 - c1) / (n2 - n1)
        print(f"  {dim}-D: a = {(c1 - b * n1) * 1e6:.3f} us, b = {b * 1e6:.4f} us per neighbour", flush=True)


def predict(path, overrides):
    from mpsflood import config
    from mpsflood.cost import line
    from mpsflood.cost import predict as pr
    from mpsflood.physics.step import Model
    from mpsflood.scene import build

    cfg = config.load(path, overrides)
    scene = build(cfg)
    print(line(pr(cfg, Model(cfg, scene), len(scene.pos))))


if __name__ == "__main__":
    if sys.argv[1:2] == ["calibrate"]:
        calibrate()
    else:
        predict(sys.argv[2], sys.argv[3:])
