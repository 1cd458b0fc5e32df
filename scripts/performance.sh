#!/usr/bin/env bash
# Regenerates docs/performance.md: builds the CLI (Release), runs `hapticloc bench --matrix` on one core
# (taskset -c 0; and on two cores too once the filter has a thread count), then renders the JSON.
# A full run takes about 1.5-2 hours on the 2-core development machine (docs/performance.md states the
# measured time of the run it shows); `scripts/performance.sh --quick` is a 2-minute smoke run that writes
# build/performance-quick.md instead of the doc. Extra arguments are passed to `hapticloc bench --matrix`
# (e.g. --corpora bump-s1,syn-6in). Run it on a quiet machine: the figures are wall-clock times.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HAPTICLOC_BUILD_DIR:-$here/build}"
py=/usr/bin/python3
bash "$here/scripts/setup.sh" hapticloc_cli >/dev/null
cli="$build/hapticloc"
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
"${pin[@]}" "$cli" bench --matrix --json "$json" "${args[@]}" || rc=$?
# The 2-core figure only means something once the filter step can use threads.
if [ "$rc" = 0 ] && "$cli" bench --help 2>/dev/null | grep -q -- '--threads'; then
  "$cli" bench --matrix --threads 2 --no-python --build-pairs 0 --json "$json2" "${args[@]}" || rc=$?
fi
if [ ! -s "$json" ]; then
  echo "performance.sh: no JSON written (bench exited $rc)" >&2
  [ "$rc" = 0 ] && rc=1
  exit "$rc"
fi
export PERF_DATE="$(date -u +%Y-%m-%dT%H:%MZ)"
export PERF_COMMIT="$(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$here" diff --quiet 2>/dev/null || echo +dirty)"
export PERF_CPU="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//') ($(nproc) cores)"
tmp="$(mktemp)"
"$py" "$here/bench/performance_report.py" "$json" "$json2" >"$tmp"
mv "$tmp" "$out"
echo "performance.sh: wrote $out in $(( $(date +%s) - start )) s (JSON: $json)" >&2
exit "$rc"
