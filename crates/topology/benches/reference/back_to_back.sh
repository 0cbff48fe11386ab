#!/bin/bash
# Ours and the references, alternately, on the benchmark graphs (the measured figures of
# docs/performance.md): for each N, ours (`persistence_cputime`), then compare.py (giotto-ph,
# ripser.py and GUDHI; median of 15 calls each at N = 120, 5 at N = 1,000, 1 above) on
# each weight kind, three times (once at N >= 100,000), then ours again.
#
# usage: back_to_back.sh BIN_DIR WORK_DIR [PYTHON]
#   BIN_DIR holds the release examples persistence_cputime and export
#   (`cargo build --release -p topology --example persistence_cputime --example export`).
# Summarise the output with table.py.
set -euo pipefail
bin=$1
work=$2
py=${3:-python3}
cmp="$(dirname "$0")/compare.py"
mkdir -p "$work"
for n in 120 1000 20000 100000; do
  for kind in smooth uniform; do
    "$bin/export" "$n" "$kind" 7 "$work/g_${n}_$kind" > /dev/null
  done
  if [ "$n" -ge 100000 ]; then reps=1; else reps=3; fi
  if [ "$n" -le 120 ]; then calls=15; elif [ "$n" -le 1000 ]; then calls=5; else calls=1; fi
  for r in $(seq "$reps"); do
    echo "ours $r $("$bin/persistence_cputime" "$n" | tail -n +2 | tr '\n' ' ')"
    for kind in smooth uniform; do
      echo "ref $n $kind $r $("$py" "$cmp" "$work/g_${n}_$kind" --repeat "$calls")"
    done
  done
  echo "ours end $("$bin/persistence_cputime" "$n" | tail -n +2 | tr '\n' ' ')"
done
