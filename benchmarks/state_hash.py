"""Bit-for-bit check of the 2-D path: run a config to a time and print a hash of positions and pressures.

    python benchmarks/state_hash.py                       # sg07 to 0.3 s and the peer dam break to 0.1 s
    NUMBA_NUM_THREADS=1 python benchmarks/state_hash.py   # the same on one thread (must print the same hashes)
    python benchmarks/state_hash.py --all                 # also the stabilizers (the still-water set) and 3-D
    python benchmarks/state_hash.py CONFIG T [KEY=VALUE ...]

The hashes depend on the machine and the library versions (numba compiles for the host CPU): compare before and
after on one machine, in one environment.

Refactors that claim "results unchanged" compare these hashes before and after.
"""

from __future__ import annotations

import hashlib
import sys

import numpy as np

CASES = (("configs/sg07.toml", 0.3, ()), ("configs/dambreak_pysph.toml", 0.1, ()))
# --all: every stabilizer and the extrapolated surface pressure on the still tank (the bench's still-water set),
# the same with the weakly compressible PPE and SPS on the dam break, and two 3-D scenes
STILL = ("pressure.gradient=corrected", "stabilization.ds=true", "shifting.scheme=ops", "pressure.source=mixed",
         "free_surface.pressure=extrapolated", "stabilization.ds_distance=0.9", "pressure.min_radius=1.2")
MORE = (("configs/hydrostatic.toml", 0.2, STILL),
        ("configs/dambreak_pysph.toml", 0.05, ("pressure.sound_speed_factor=4.2", "turbulence.model=smagorinsky",
                                               "pressure.laplacian=hl", "pressure.gradient=cmps")),
        ("configs/hydrostatic_3d.toml", 0.2, ("turbulence.model=smagorinsky", "scene.tank.width=0.2",
                                              "scene.tank.fluid_width=0.2", "scene.tank3d.span=0.2",
                                              "pressure.sound_speed_factor=0")),
        ("configs/spheric_test2.toml", 0.04, ()))


def state_hash(path: str, t_end: float, overrides=()) -> tuple[str, int, int]:
    from mpsflood import config
    from mpsflood.simulation import Simulation

    cfg = config.load(path, list(overrides))
    sim = Simulation(cfg)
    sim.run(t_end=t_end)
    m = sim.model
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(m.pos).tobytes())
    h.update(np.ascontiguousarray(m.p).tobytes())
    return h.hexdigest()[:16], m.steps, m.n


def main(argv: list[str]) -> None:
    if argv and argv[0] == "--all":
        cases = CASES + MORE
    else:
        cases = CASES if not argv else [(argv[0], float(argv[1]), tuple(argv[2:]))]
    for path, t, ov in cases:
        digest, steps, n = state_hash(path, t, ov)
        print(f"{path} t={t}{' ' + ' '.join(ov) if ov else ''}: {digest}  ({steps} steps, {n} particles)")


if __name__ == "__main__":
    main(sys.argv[1:])
