#!/usr/bin/env bash
# How an ensemble should use this machine's cores: one member of CONFIG (a first slice, to END s) alone on 1
# thread, alone on 2 threads, and two of it side by side on 1 thread each (what `mpsflood ensemble --workers 2
# --threads 1` does). Prints each run's wall time (the run file's run_wall_s, kernels cached by a warm-up) and the
# members finished per unit of a lone 1-thread member's time; mpsflood.cost.WORKER_SHARE is the side-by-side
# slowdown. Run it on a quiet machine:
#   bash benchmarks/ensemble_workers.sh configs/fragility_piers_3d.toml 0.4
set -euo pipefail
CONFIG=${1:-configs/fragility_piers_3d.toml}
END=${2:-0.4}
OUT=$(mktemp -d)
MPS=${MPSFLOOD:-mpsflood}
PY=${PYTHON:-python}
one() { NUMBA_NUM_THREADS=$1 "$MPS" run "$CONFIG" --set time.end="$END" --set time.output_interval="$END" \
  --set output.particles=false --no-progress -o "$OUT/$2.nc" > "$OUT/$2.log" 2>&1; }
one 1 warm
one 1 alone1
one 2 alone2
one 1 beside_a & one 1 beside_b & wait
"$PY" - "$OUT" <<'PY'
import sys
import netCDF4
out = sys.argv[1]
w = {k: float(netCDF4.Dataset(f"{out}/{k}.nc").run_wall_s) for k in ("alone1", "alone2", "beside_a", "beside_b")}
beside = 0.5 * (w["beside_a"] + w["beside_b"])
print(f"alone on 1 thread {w['alone1']:.1f} s; alone on 2 threads {w['alone2']:.1f} s; two side by side on 1 thread "
      f"each {w['beside_a']:.1f} and {w['beside_b']:.1f} s")
print(f"members per lone 1-thread member's time: 1 worker x 2 threads {w['alone1'] / w['alone2']:.2f}, 2 workers x "
      f"1 thread {2 * w['alone1'] / beside:.2f}; side-by-side slowdown {beside / w['alone1']:.2f}")
PY
rm -rf "$OUT"
