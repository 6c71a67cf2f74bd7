#!/usr/bin/env bash
# The 3-D radii study (issue 39, item 1): re_n = re_grad = re_lap = R for R = 2.1 l0 (the 3-D tank configs as
# shipped, Koshizuka & Oka), 2.6 and 3.1 l0 (the code's default, which the 3-D channel configs take), on one thread:
#   SPHERIC test 2 (configs/spheric_test2.toml, l0 0.04 m) to 1.5 s: H2 and H4 mean absolute errors (the config's
#     gauges), P1's first time above 1 kPa and its filtered peak, against the experiment;
#   the 3-D still tank (configs/hydrostatic_3d.toml) to 3 s: the bottom row's pressure, mean and RMS deviation from
#     rho g H over 1-3 s, the surface, the RMS speed;
#   wall seconds of each.
# The rule, fixed before any run: R is acceptable when the still tank's mean is within 1 % of rho g H and its RMS
# within 2 % (tests/test_3d.py's limits), SPHERIC's H2 and H4 errors are each at most 1.2 times the smallest of the
# three radii's, and P1's first time above 1 kPa is within 0.03 s of the experiment's (0.393 s). The 3-D default is
# the cheapest acceptable R (for the channel, whose outcome is a jam, its fates are the fragility study's to decide).
#   NUMBA_NUM_THREADS=1 benchmarks/issue39/radii_3d.sh [OUTDIR]     (default benchmarks/results/issue39)
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-benchmarks/results/issue39}
mkdir -p "$out"
py=${PYTHON:-.venv/bin/python}
sets=()
# 3.1 l0 needs wall_layers + dummy_layers >= 3.1 (the configs have 2 + 1): one more dummy layer, as the channel has
for R in 2.1 2.6 3.1; do sets+=("kernel.re_n=$R kernel.re_grad=$R kernel.re_lap=$R$([[ $R == 3.1 ]] && echo " particles.dummy_layers=2")"); done
"$py" benchmarks/issue37/schemes_3d.py spheric --end 1.5 --json "$out/radii_3d_spheric.json" --options "${sets[@]}" \
  | tee "$out/radii_3d_spheric.txt"
"$py" benchmarks/issue37/schemes_3d.py tank --end 3 --json "$out/radii_3d_tank.json" --options "${sets[@]}" \
  | tee "$out/radii_3d_tank.txt"
