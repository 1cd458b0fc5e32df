#!/usr/bin/env bash
# Regenerates docs/performance.md: builds the CLI (Release), runs `hapticloc bench --matrix` on one core
# (taskset -c 0; and on two cores too once the filter has a thread count), then renders the JSON.
# Duration: per corpus ~2 min for hapticloc's 24 measurements (at today's engine; most of it the exact path at
# 100,000 particles) plus ~5-10 min for the NumPy baseline (its 2 steps of the mixture models at 100,000
# particles), measured on the shared 2-core machine under load; the 42 corpora take ~4-6 hours there, roughly
# half on a quiet machine. `--baseline-corpora bump-s1,snap-s1,grommet-s1,syn-base,...` limits the baseline
# to some corpora; `--corpora ...` limits the matrix. docs/performance.md states the measured time of the run
# it shows and per-corpus times. `--quick` shrinks every corpus and writes build/performance-quick.md
# instead of the doc: `scripts/performance.sh --quick --corpora bump-s1` is a 3-minute smoke run; over
# the whole matrix --quick still takes over an hour (15 of its corpora in 28 min, measured). Extra
# arguments are passed to `hapticloc bench --matrix`.
# Run it on a quiet machine: the figures are wall-clock times. The JSON is rewritten after every corpus, so an
# interrupted run still renders (marked as such).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HAPTICLOC_BUILD_DIR:-$here/build}"
py=/usr/bin/python3
bash "$here/scripts/setup.sh" hapticloc_cli >/dev/null
cli="$build/hapticloc"
# The code measured is the code just built: its commit (and whether the tree differed, this doc
# aside) is taken now, not when the run ends (edits made during a run are not in the binary).
commit="$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$here" diff HEAD --quiet -- . ':(exclude)docs/performance.md' 2>/dev/null || echo +dirty)"
quick=0
args=()
for a in "$@"; do
  if [ "$a" = "--quick" ]; then quick=1; fi
  args+=("$a")
done
out="$here/docs/performance.md"
json="$build/performance.json"
json2="$build/performance-2core.json"
if [ "$quick" = 1 ]; then
  out="$build/performance-quick.md"; json="$build/performance-quick.json"; json2="$build/performance-quick-2core.json"
fi
pin=()
if command -v taskset >/dev/null 2>&1; then pin=(taskset -c 0); else echo "performance.sh: no taskset; not pinned" >&2; fi
start=$(date +%s)
rm -f "$json" "$json2"
# The JSON is rewritten after every corpus: if the run stops (Ctrl-C, a baseline disagreement), the doc is
# still rendered from what was measured, says so, and this script exits non-zero.
rc=0
# OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE (set on some machines for old OpenBLAS builds) slow the baseline's
# numpy; they are unset for this command only. Its agreement check guards against wrong results.
"${pin[@]}" env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$cli" bench --matrix --json "$json" "${args[@]}" || rc=$?
# The 2-core figure: the same matrix with the filter's per-particle loops on 2 threads (no baseline).
if [ "$rc" = 0 ] && "$cli" bench --help 2>/dev/null | grep -q -- '--filter-threads'; then
  "$cli" bench --matrix --filter-threads 2 --no-python --no-agreement --build-pairs 0 --json "$json2" "${args[@]}" || rc=$?
fi
if [ ! -s "$json" ]; then
  echo "performance.sh: no JSON written (bench exited $rc)" >&2
  [ "$rc" = 0 ] && rc=1
  exit "$rc"
fi
export PERF_DATE="$(date -u +%Y-%m-%dT%H:%MZ)"
export PERF_COMMIT="$commit"
export PERF_CPU="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//') ($(nproc) cores)"
tmp="$(mktemp)"
"$py" "$here/bench/performance_report.py" "$json" "$json2" >"$tmp"
mv "$tmp" "$out"
echo "performance.sh: wrote $out in $(( $(date +%s) - start )) s (JSON: $json)" >&2
exit "$rc"
