"""A round pier against a square one of the same width in the paper's approach flow (1.0 m deep, 3.6 m/s, slope
1/30, Manning n 0.051): the pressure force along the stream on each (its mean over the last second, sampled
every 0.01 s: one sample is noisy, the MPS pressure of the face particles), its drag
coefficient C_d = F / (rho U^2 D h / 2) and the water level on the pier's upstream face and 1 m upstream of it.
One pier in the middle of a channel 2.0 m wide, under a deck high above the water (so that only the pier acts).

    python benchmarks/issue29/round_piers.py                  # l0 = 0.1 m, diameter 0.4 m (minutes a run)
    python benchmarks/issue29/round_piers.py --l0 0.2 --diameter 0.8 --width 3.2 --length 12

Writes benchmarks/results/round_piers_l0_<l0>_length_<length>.json.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from mpsflood import config

ROOT = Path(__file__).resolve().parents[2]

TEMPLATE = """
title = "a {shape} pier in the approach flow"
[particles]
l0 = {l0}
[physics]
slope = 0.0333333333333333
[time]
end = {end}
output_interval = 0.01
dt_max = 0.01
[scene]
type = "channel"
dimension = 3
[scene.channel]
length = {length}
depth = 1.0
velocity = 3.6
width = {width}
wall_height = 2.4
[scene.inflow]
block_length = {block}
[scene.bridge]
x = {deck_x}
clearance = 2.0
length = {deck_len}
thickness = {thick}
[[scene.bridge.piers]]
z = {zc}
width = {diameter}
shape = "{shape}"
[scene.outflow]
removal = "past_weir"
weir_height = 0.2
[scene.friction]
manning_n = 0.051
[events]
backwater_reach = 4.0
[[output.probes]]
name = "face"
type = "gauge"
x = {x_face}
z = {zc}
method = "fraction"
[[output.probes]]
name = "upstream"
type = "gauge"
x = {x_up}
z = {zc}
method = "fraction"
"""


def cfg_text(shape: str, l0: float, diameter: float, width: float, end: float, length: float = 14.0) -> str:
    deck_len = max(diameter, 4 * l0)
    deck_x = 6.0 - 0.5 * deck_len  # the pier's axis at x = 6 m
    return TEMPLATE.format(shape=shape, l0=l0, end=end, length=length, width=width, block=3.6 * end + 2.0,
                           deck_x=deck_x,
                           deck_len=deck_len, thick=2 * l0, zc=0.5 * width, diameter=diameter,
                           x_face=6.0 - 0.5 * diameter - 0.5 * l0, x_up=6.0 - 0.5 * diameter - 1.0)


def run_one(shape: str, l0: float, diameter: float, width: float, end: float, length: float = 14.0) -> dict:
    from mpsflood.scene.common3d import part_forces
    from mpsflood.simulation import Simulation

    cfg = config.loads(cfg_text(shape, l0, diameter, width, end, length))
    sim = Simulation(cfg)
    m = sim.model
    parts = sim.scene.info["force_parts"]
    fx = []

    def rec(s):  # the pier's force along the stream and the two gauges (face, upstream) at each record
        fx.append((m.t, part_forces(m.p, parts, m.l0)[1, 0], *s.probes.sample()))

    t0 = time.perf_counter()
    sim.run(None, on_record=rec)
    wall = time.perf_counter() - t0
    a = np.array(fx)
    late = a[:, 0] >= end - 1.0 - 1e-9
    f = float(a[late, 1].mean())
    out = {"shape": shape, "particles": int(m.n), "steps": int(m.steps), "wall_s": round(wall, 1),
           "force_x_N": round(f, 1), "force_x_sd_N": round(float(a[late, 1].std()), 1),
           "cd": round(f / (0.5 * 1000.0 * 3.6 ** 2 * diameter * 1.0), 3)}
    for k, name in enumerate(("face", "upstream")):
        out[f"gauge_{name}_m"] = round(float(a[late, 2 + k].mean()), 3)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--l0", type=float, default=0.1)
    ap.add_argument("--diameter", type=float, default=0.4)
    ap.add_argument("--width", type=float, default=2.0)
    ap.add_argument("--end", type=float, default=2.0)
    ap.add_argument("--length", type=float, default=14.0, help="the channel's length (m; the pier at x = 6 m)")
    args = ap.parse_args()
    rows = [run_one(s, args.l0, args.diameter, args.width, args.end, args.length) for s in ("rectangle", "round")]
    res = {"l0_m": args.l0, "diameter_m": args.diameter, "width_m": args.width, "end_s": args.end,
           "length_m": args.length, "runs": rows,
           "round_over_square_force": round(rows[1]["force_x_N"] / rows[0]["force_x_N"], 3)}
    print(json.dumps(res, indent=1))
    out = ROOT / "benchmarks" / "results" / f"round_piers_l0_{args.l0:g}_length_{args.length:g}.json"
    out.write_text(json.dumps(res, indent=1) + "\n")


if __name__ == "__main__":
    main()
