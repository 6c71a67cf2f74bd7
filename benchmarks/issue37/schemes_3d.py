"""The pressure schemes 3-D gained with the one model (issue 37), each on the 3-D still tank over 10 s and on
SPHERIC test 2 over its first seconds, beside the configs as shipped: the table of docs/three_d.md ("Schemes in
3-D"), so a user can choose.

    NUMBA_NUM_THREADS=1 python benchmarks/issue37/schemes_3d.py tank [--end 10] [--json OUT]
    NUMBA_NUM_THREADS=1 python benchmarks/issue37/schemes_3d.py spheric [--end 1.5] [--json OUT]
    ... [--options "SET ..." "SET ..."]   other override sets than the schemes ("" for the config as shipped;
                                          the 3-D radii study of issue 39: benchmarks/issue39/radii_3d.sh)

The measures, fixed before any run: the still tank's bottom pressure (mean and RMS deviation from rho g H over 1 s
to the end), the surface (top layer and column median, the largest distance from H - l0/2, in l0) and the RMS
fluid speed (benchmarks/tank3d_scan.py); SPHERIC's H2 and H4 mean absolute errors (the config's 'fraction'
gauges), P1's first time above 1 kPa and P1's filtered peak, against the experiment over 0 s to the end
(mpsflood.validation.spheric_test2_scores); wall seconds on one thread.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

# each beside the config as shipped; the HS sources take no weakly compressible term (the config refuses it)
OPTIONS = ("", "pressure.source=hs pressure.sound_speed_factor=0",
           "pressure.source=hs_ecs pressure.sound_speed_factor=0", "pressure.gradient=cmps", "pressure.laplacian=hl",
           "free_surface.criterion=centroid",
           # the stabilizers and the extrapolated surface pressure, 3-D since their kernels were made dimension-free
           "pressure.gradient=corrected", "pressure.gradient=corrected pressure.min_radius=1.2", "shifting.scheme=ops",
           "stabilization.ds=true", "free_surface.pressure=extrapolated")


def tank(end: float, options=OPTIONS, save=lambda rows: None) -> list:
    from tank3d_scan import scan_point

    out = []
    for opt in options:
        r = scan_point(opt.split(), t_end=end, t_first=1.0)
        r["option"] = opt or "as shipped"
        out.append(r)
        save(out)
        print(f"{r['option']:34s} bottom p mean {100 * r['mean']:+.2f} %  RMS {100 * r['rms']:.2f} %  surface "
              f"{r['top_layer_l0']:.2f} / {r['column_median_l0']:.2f} l0  speed {1e3 * r['rms_speed']:.1f} mm/s  "
              f"{r['wall_s']:.0f} s", flush=True)
    return out


def spheric(end: float, options=OPTIONS, save=lambda rows: None) -> list:
    import subprocess
    import tempfile

    from mpsflood.output.probes import read_probes
    from mpsflood.validation import spheric_test2_scores

    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, opt in enumerate(options):
            path = Path(tmp) / f"run{k}.nc"
            cmd = [str(Path(sys.executable).with_name("mpsflood")), "run", str(ROOT / "configs" / "spheric_test2.toml"),
                   "-o", str(path), "--set", f"time.end={end}", "--set", "output.particles=false"]
            for o in opt.split():
                cmd += ["--set", o]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            wall = time.perf_counter() - t0
            sc = spheric_test2_scores(read_probes(path), t_end=end)
            r = {"option": opt or "as shipped", "wall_s": wall, **sc}
            out.append(r)
            save(out)
            print(f"{r['option']:34s} H2 {sc['H2_mae']:.4f} m  H4 {sc['H4_mae']:.4f} m  P1 > 1 kPa at "
                  f"{sc['P1_first_1kPa']:.3f} s (exp. {sc['P1_first_1kPa_ref']:.3f})  P1 peak (filtered) "
                  f"{sc['P1_peak_filtered'] / 1e3:.2f} kPa (exp. {sc['P1_peak_filtered_ref'] / 1e3:.2f})  "
                  f"{wall:.0f} s", flush=True)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case", choices=("tank", "spheric"))
    ap.add_argument("--end", type=float)
    ap.add_argument("--json")
    ap.add_argument("--skip", type=int, default=0, help="leave out the first SKIP options (already measured)")
    ap.add_argument("--options", nargs="+", help="override sets to run instead of the schemes")
    a = ap.parse_args(argv)
    opts = (a.options if a.options is not None else OPTIONS)[a.skip:]
    def save(rows):  # after every option, so a failed one keeps the rows before it
        if a.json:
            Path(a.json).write_text(json.dumps(rows, indent=1, default=float))

    (tank(a.end or 10.0, opts, save) if a.case == "tank" else spheric(a.end or 1.5, opts, save))


if __name__ == "__main__":
    main()
