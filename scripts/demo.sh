#!/usr/bin/env bash
# The main job on the embedded default: for the simulated bump, snap and grommet, simulate a
# training corpus (6 scans) and a test scan (20 swipes), train the haptic map, and evaluate every
# measurement model, printing the error/variance curves. Results go to out/<feature>/. Ends by writing
# the report (out/report/index.html: every figure, captions, tables) and printing its path.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/setup.sh" hapticloc_cli hapticloc_python
bin="${HAPTICLOC_BUILD_DIR:-$here/build}/hapticloc"
out="${HAPTICLOC_OUT:-$here/out}"
seed="${HAPTICLOC_SEED:-1}"
models="${HAPTICLOC_MODELS:-proprio,proprio+tactile,proprio+tactile-gmm,proprio+tactile-gmm-onoff}"
for feature in bump snap grommet; do
  d="$out/$feature"
  mkdir -p "$d"
  echo "== $feature: simulate (seed $seed) -> train -> evaluate"
  "$bin" simulate --feature "$feature" --seed "$seed" --out "$d"
  "$bin" train --corpus "$d/train.csv" --out "$d/map.hlmap"
  "$bin" evaluate --map "$d/map.hlmap" --log "$d/test.csv" --out "$d" --models "$models" --seed "$seed"
  echo
done
echo "Curves and summaries: $out/<feature>/curve.csv, summary.json"
# The figures of the paper over seeds 1-3 (HAPTICLOC_REPORT_SEEDS), with captions, as one HTML page.
echo "== report: the paper's figures over seeds ${HAPTICLOC_REPORT_SEEDS:-1,2,3} (a few minutes)"
"$bin" report --out "$out/report" --seeds "${HAPTICLOC_REPORT_SEEDS:-1,2,3}"
