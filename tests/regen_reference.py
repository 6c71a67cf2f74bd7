"""Rebuild the stored sg07 depth profiles used by the CI regression test (``make regen-reference``).

Runs configs/sg07.toml to t = 1.5 s and writes tests/data/sg07_depth_1p5s.csv: one row per record time, one
column per depth station (m); and the same with the full tank (scene.outflow.removal = 'tank_end') into
tests/data/sg07_tank_end_depth_1p5s.csv (the reference of the tank-fill test, whose time step is set by the jet
in the tank). Also measures the run-to-run scatter against a perturbed run (PPE tolerance 1e-9 instead of the
default) and stores it in the file header, so the test tolerance is traceable.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from mpsflood import config
from mpsflood import diagnostics as dg
from mpsflood.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
OVERRIDES = ["time.end=1.5", "time.output_interval=0.1"]
FILES = {"sg07_depth_1p5s.csv": [], "sg07_tank_end_depth_1p5s.csv": ["scene.outflow.removal=tank_end"]}


def profiles(extra=()):
    cfg = config.load(ROOT / "configs" / "sg07.toml", OVERRIDES + list(extra))
    sim = Simulation(cfg)
    st = sim.scene.stations
    rows = []

    def rec(s):
        m = s.model
        rows.append([m.t] + list(dg.depth_profile(m.pos, m.kind, st, s.station_dx, m.l0)))

    sim.run(None, on_record=rec)
    return st, np.array(rows)


def write(name, extra):
    st, ref = profiles(extra)
    _, alt = profiles(extra + ["pressure.tol=1e-9"])
    scatter = float(np.abs(ref[:, 1:] - alt[:, 1:]).max())
    rms = float(np.sqrt(np.mean((ref[:, 1:] - alt[:, 1:]) ** 2)))
    out = DATA / name
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w") as f:
        f.write(f"# sg07 depth profiles (m) to t = 1.5 s{', ' + ' '.join(extra) if extra else ''}; regenerate with "
                "`make regen-reference`\n")
        f.write(f"# scatter against a run with pressure.tol = 1e-9: max {scatter:.4f} m, rms {rms:.5f} m\n")
        f.write("time," + ",".join(f"{x:.2f}" for x in st) + "\n")
        for r in ref:
            f.write(",".join(f"{v:.4f}" for v in r) + "\n")
    print(f"wrote {out}: {ref.shape[0]} records x {len(st)} stations; scatter max {scatter:.4f} m rms {rms:.5f} m")


def main():
    for name, extra in FILES.items():
        write(name, extra)


if __name__ == "__main__":
    sys.exit(main())
