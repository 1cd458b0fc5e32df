#!/usr/bin/env bash
# Regenerates docs/results.md: the paper's experiments (bump, snap, grommet; every model; tactile SVD)
# over the seeds in $HAPTICLOC_SEEDS (default 1,2,3), in process through `hapticloc results`; then the
# insertion tasks on day A and drifted days B ($HAPTICLOC_TASK_TRIALS trials, default 100) through
# `hapticloc task-results`; then the findings with fitted parameters and the real recording through
# `hapticloc fit-results`.
# Never edit docs/results.md by hand. Extra arguments go to `hapticloc results` (e.g. --work DIR).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$here/scripts/setup.sh" hapticloc_cli
bin="${HAPTICLOC_BUILD_DIR:-$here/build}/hapticloc"
"$bin" results --seeds "${HAPTICLOC_SEEDS:-1,2,3}" --out "$here/docs/results.md" "$@"
# The insertion tasks and drift (issue 12): appended as their own section of the same file.
"$bin" task-results --trials "${HAPTICLOC_TASK_TRIALS:-100}" --seed "${HAPTICLOC_TASK_SEED:-1}" --out "$here/docs/results.md"
# The findings with parameters fitted to each training corpus (issue 10), and the real recording
# shipped in data/ (imported by its example's importer, the only code that knows that sensor): their
# own section of the same file. $HAPTICLOC_FIT_SEEDS (default: $HAPTICLOC_SEEDS, else 1,2,3).
real="$(mktemp -d)"
trap 'rm -rf "$real"' EXIT
/usr/bin/python3 "$here/examples/eflesh/import_eflesh.py" --data "$here/data/eflesh-spatial-resolution" --out "$real/eflesh"
"$bin" fit-results --seeds "${HAPTICLOC_FIT_SEEDS:-${HAPTICLOC_SEEDS:-1,2,3}}" --out "$here/docs/results.md" \
    --real-train "$real/eflesh/train.csv" --real-test "$real/eflesh/test.csv" \
    --real-label "eFlesh pass 5 (data/eflesh-spatial-resolution, imported by examples/eflesh/import_eflesh.py: passes 1–4 train, pass 5 test, baseline-subtracted channels)"
