"""Bit-for-bit check of the 2-D path: run a config to a time and print a hash of positions and pressures.

    python benchmarks/state_hash.py                       # sg07 to 0.3 s and the peer dam break to 0.1 s
    NUMBA_NUM_THREADS=1 python benchmarks/state_hash.py   # the same on one thread (must print the same hashes)

Refactors that claim "results unchanged" compare these hashes before and after.
"""

from __future__ import annotations

import hashlib
import sys

import numpy as np

CASES = (("configs/sg07.toml", 0.3), ("configs/dambreak_pysph.toml", 0.1))


def state_hash(path: str, t_end: float) -> tuple[str, int, int]:
    from mpsflood import config
    from mpsflood.simulation import Simulation

    cfg = config.load(path)
    sim = Simulation(cfg)
    sim.run(t_end=t_end)
    m = sim.model
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(m.pos).tobytes())
    h.update(np.ascontiguousarray(m.p).tobytes())
    return h.hexdigest()[:16], m.steps, m.n


def main(argv: list[str]) -> None:
    cases = CASES if not argv else [(argv[0], float(argv[1]))]
    for path, t in cases:
        digest, steps, n = state_hash(path, t)
        print(f"{path} t={t}: {digest}  ({steps} steps, {n} particles)")


if __name__ == "__main__":
    main(sys.argv[1:])
