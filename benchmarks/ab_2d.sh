#!/usr/bin/env bash
# The speed of two trees, alternated in the same conditions (a refactor must be no slower):
#   benchmarks/ab_2d.sh OLD_TREE [NEW_TREE] [ROUNDS] [CASES]    (from the project root; e.g. git worktree add /tmp/old REV)
# CASES is 2d (the default), 3d or all. Per round and tree, 2d runs sg07 to 6.2 s on 2 threads, sg07 to 2 s on
# 1 thread and the peer dam break (../shared/peers/pysph/dambreak_1x2.toml) to 0.7 s on 1 thread; 3d runs SPHERIC
# test 2 (configs/spheric_test2.toml, l0 0.04 m) to 0.2 s on 1 thread and pier_jam_3d at l0 0.125 m to 0.3 s on
# 2 threads. Prints each run's wall time (compile apart) and particle-steps/s.
# Each tree runs its own code (PYTHONPATH) with this project's .venv; run each once beforehand to fill its cache.
set -u
old=$(cd "$1" && pwd); new=$(cd "${2:-.}" && pwd); rounds=${3:-3}; cases=${4:-2d}
py=$(pwd)/.venv/bin/python
peer=$(cd "$(dirname "$0")/../.." && pwd)/shared/peers/pysph/dambreak_1x2.toml
one() { (cd "$1" && PYTHONPATH=$1 NUMBA_NUM_THREADS=$2 OPENBLAS_NUM_THREADS=1 "$py" -m mpsflood.cli run "${@:3}" \
  -o /tmp/ab_2d.nc --overwrite 2>&1 | grep -E "^completed:" \
  | sed -E "s#.*wall ([0-9.]+) s \(first step incl. compile ([0-9.]+) s\), ([0-9.]+) M particle-steps/s.*#$1 $2 thread(s) ${3##*/}: wall \1 s (first step \2 s), \3 M particle-steps/s#"); }
for _ in $(seq "$rounds"); do
  for tree in "$old" "$new"; do
    if [[ $cases != 3d ]]; then
      one "$tree" 2 configs/sg07.toml
      one "$tree" 1 configs/sg07.toml --set time.end=2
      [[ -f $peer ]] && one "$tree" 1 "$peer" --set time.end=0.7
    fi
    if [[ $cases != 2d ]]; then
      one "$tree" 1 configs/spheric_test2.toml --set time.end=0.2
      one "$tree" 2 configs/pier_jam_3d.toml --set particles.l0=0.125 --set time.end=0.3
    fi
  done
done
