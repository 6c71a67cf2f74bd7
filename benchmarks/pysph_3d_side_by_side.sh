#!/usr/bin/env bash
# mpsflood against PySPH on SPHERIC test 2 (the 3-D dam break with a box), one after the other on this machine.
#   benchmarks/pysph_3d_side_by_side.sh [DX] [THREADS...]          (run from the project root)
# DX defaults to 0.04 m (PySPH's dx, mpsflood's l0), THREADS to "1 2". PySPH 1.0b2 is installed on first use into
# ${PYSPH_VENV:-${TMPDIR:-/tmp}/pysph-venv} (pip install pysph: about 3 minutes of compiling; the example compiles
# its kernels once more on its first run). mpsflood is the project's .venv (make install).
# Speed: both codes run the first TF s (default 1.0; TF=0.1 is the issue's PySPH measure) without output after a
# warm-up that fills both JIT caches; prints each code's wall seconds per simulated second (PySPH: its solve
# time; mpsflood: the run's wall time less its first, compiling step) and the ratio.
# Accuracy (ACCURACY=1, long: PySPH about 726 s on 2 threads at dx = 0.04, mpsflood about 5 min): both to 6 s,
# then each code's H2 and H4 mean absolute errors against the experiment over 0-6 s, by two gauge measures
# ('top': the highest fluid particle within 1.5 dx of the gauge line, the issue's PySPH figures; 'column': the
# top of the water standing on the floor, mpsflood's default), and mpsflood's P1 / P3 scores.
set -u
dx=${1:-0.04}; shift || true
threads=${*:-1 2}
tf=${TF:-1.0}
here=$(cd "$(dirname "$0")" && pwd)
venv=${PYSPH_VENV:-${TMPDIR:-/tmp}/pysph-venv}
py=${MPSFLOOD_PY:-.venv/bin/python}
[[ -x $py ]] || { echo "no $py: run make install in the project root first (or set MPSFLOOD_PY)"; exit 2; }
if [[ ! -x $venv/bin/python ]] || ! "$venv/bin/python" -c "import pysph" 2>/dev/null; then
  echo "installing PySPH into $venv (about 3 minutes)"
  python3 -m venv "$venv" && "$venv/bin/pip" install -q pysph || { echo "PySPH install failed"; exit 2; }
fi
out=$(mktemp -d); export OPENBLAS_NUM_THREADS=1
pysph() { OMP_NUM_THREADS=$1 "$venv/bin/python" "$here/pysph_db3d_bench.py" --dx "$dx" -q "${@:2}"; }
pysph 1 --tf 0.001 --disable-output -d "$out/w1" >/dev/null 2>&1
pysph 2 --tf 0.001 --disable-output --openmp -d "$out/w2" >/dev/null 2>&1
NUMBA_NUM_THREADS=1 $py "$here/spheric_test2.py" speed --end 0.002 --set particles.l0=$dx >/dev/null 2>&1
for th in $threads; do
  omp=(); [[ $th -gt 1 ]] && omp=(--openmp)
  pysph "$th" --tf "$tf" --disable-output "${omp[@]}" -d "$out/pysph_$th" > "$out/pysph_$th.log" 2>&1 \
    || echo "PySPH run failed: $out/pysph_$th.log"
  NUMBA_NUM_THREADS=$th $py "$here/spheric_test2.py" speed --end "$tf" --set particles.l0=$dx \
    --json "$out/mps_$th.json" > "$out/mps_$th.log" 2>&1 || echo "mpsflood run failed: $out/mps_$th.log"
done
if [[ ${ACCURACY:-0} == 1 ]]; then
  th=${threads##* }; omp=(); [[ $th -gt 1 ]] && omp=(--openmp)
  pysph "$th" --tf 6.0 --disable-output "${omp[@]}" -d "$out/pysph_acc" > "$out/pysph_acc.log" 2>&1 \
    || echo "PySPH run failed: $out/pysph_acc.log"
  NUMBA_NUM_THREADS=$th $py -m mpsflood.cli run configs/spheric_test2.toml -o "$out/mps_acc.nc" \
    --set particles.l0=$dx > "$out/mps_acc.log" 2>&1 || echo "mpsflood run failed: $out/mps_acc.log"
fi
$py - "$out" $threads <<'PY'
import json, os, sys
import numpy as np
from mpsflood import validation as V
out, threads = sys.argv[1], sys.argv[2:]
for th in threads:
    try:
        b = json.load(open(f"{out}/pysph_{th}/bench.json")); m = json.load(open(f"{out}/mps_{th}.json"))
    except OSError as e:
        print(f"threads {th}: missing output ({e})"); continue
    ps = b["solve_wall_s"] / b["t_final"]; ms = m["wall_s_per_sim_s"]
    print(f"threads {th}: PySPH dam_break_3d {ps:7.1f} wall s/sim s ({b['nfluid']} fluid + {b['nboundary']} solid, "
          f"{b['steps']} steps) | mpsflood {ms:7.1f} wall s/sim s ({m['fluid']} fluid of {m['particles']}, "
          f"{m['steps']} steps) | mpsflood is {ps / ms:.2f}x faster")
if os.path.exists(f"{out}/pysph_acc/gauges.npz") or os.path.exists(f"{out}/mps_acc.nc"):
    try:
        g = np.load(f"{out}/pysph_acc/gauges.npz")
        for meth in ("top", "column", "fraction"):
            s = V.spheric_test2_scores({"time": g["t"], "H2": g[f"H2_{meth}"], "H4": g[f"H4_{meth}"]})
            print(f"PySPH gauges ({meth!r}): H2 MAE {s['H2_mae']:.4f} m, H4 MAE {s['H4_mae']:.4f} m to {s['t_end']:.3g} s")
    except OSError as e:
        print(f"PySPH accuracy run: missing output ({e})")
    if os.path.exists(f"{out}/mps_acc.nc"):
        sys.argv = ["spheric_test2.py", "score", f"{out}/mps_acc.nc", "--records"]
        sys.path.insert(0, "benchmarks")
        import spheric_test2
        spheric_test2.main(sys.argv[1:])
print(f"logs and outputs: {out}")
PY
