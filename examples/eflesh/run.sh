#!/usr/bin/env bash
# The worked example of docs/real-data.md: the eFlesh recording -> import -> fit / train -> evaluate ->
# localize, for the baseline-subtracted and the raw channels. Usage: run.sh [OUT_DIR] [HAPTICLOC]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
out="${1:-/tmp/hapticloc-eflesh}"
hl="${2:-$root/build/hapticloc}"
for channels in baseline raw; do
  d="$out/$channels"
  /usr/bin/python3 "$here/import_eflesh.py" --data "$root/data/eflesh-spatial-resolution" --out "$d" --channels "$channels"
  "$hl" train --corpus "$d/train.csv" --out "$d/default.hlmap"             # the paper's parameters
  "$hl" fit --corpus "$d/train.csv" --out "$d/fitted.hlmap"                # chosen on passes 1-4
  "$hl" info "$d/fitted.hlmap"
  for map in default fitted; do
    echo "== $channels, $map parameters"
    "$hl" evaluate --map "$d/$map.hlmap" --log "$d/test.csv" --out "$d/eval-$map" --models tactile,tactile-gmm \
      --converge-threshold 0.5mm | tail -n 2
  done
  # One estimate per row of pass 5, as a robot would stream it.
  "$hl" localize --map "$d/fitted.hlmap" --log "$d/test.csv" --model tactile --out "$d/estimates.csv"
done
