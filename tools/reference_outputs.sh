#!/usr/bin/env bash
# Writes the result folders that a refactor must keep the same (apart from timings), at reduced sizes:
#   tools/reference_outputs.sh BINARY OUT_DIR [NAME_REGEX]   then   tools/compare_results.py BEFORE_DIR AFTER_DIR
# Each command's standard output goes to OUT_DIR/<name>/stdout.txt.
set -euo pipefail
bin=$1
out=$2
only=${3:-}
mkdir -p "$out"
run() {
  local name=$1
  shift
  if [[ -n $only && ! $name =~ $only ]]; then return; fi
  mkdir -p "$out/$name"
  "$bin" "$@" --quiet --out "$out/$name/results" > "$out/$name/stdout.txt"
}
run optimize-cmaes optimize --task sphere --dim 10 --optimizer cma-es
run optimize-crs2 optimize --task sphere --dim 10 --optimizer nlopt:GN_CRS2_LM --max-evals 20000
run optimize-rbmes optimize --task sphere --dim 10 --optimizer rbm-es --max-evals 20000
run compare-rosenbrock compare --task rosenbrock --dim 4 --optimizers cma-es,nlopt:GN_CRS2_LM,rbm-es --trials 3 \
  --max-evals 8000
run compare-fitT4 compare --task fit:T4 --task-settings '{"basis_learner":{"max_epochs":300}}' \
  --optimizers cma-es,rbm-es --trials 2 --max-evals 3000
run fit fit --trials 2 --max-epochs 1500
run snake snake --episodes 60
run paper paper --trials 1 --max-epochs 1500 --episodes 60
