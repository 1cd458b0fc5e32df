#!/usr/bin/env bash
# The whole test suite (the command .ci/run calls), in three stages:
#   1. setup.sh + Release build + ctest (build/ or $HAPTICLOC_BUILD_DIR)
#   2. the library's tests under AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/), failing on
#      any report. Left out there: tests labelled "slow" (the paper's experiments), the tests that run the
#      CLI as a process (tests/cli, tests/robustness_cli: the CLI is a thin shell over the library, whose
#      parsers the fuzz stage covers under the same sanitizers), and the Python module and its tests
#      (label "python": an uninstrumented interpreter cannot load an ASan module)
#   3. clang libFuzzer targets of every parser (build-fuzz/), each run briefly from its committed seeds
#      in fuzz/corpus/<target>; new inputs go to a temporary directory, never into the repository
# Knobs: HAPTICLOC_SKIP_ASAN=1, HAPTICLOC_SKIP_FUZZ=1, HAPTICLOC_FUZZ_SECONDS (default 48 per target: 5 targets,
# 240 s in all),
# HAPTICLOC_FUZZ_SEED (default 1: CI's fuzzing is reproducible; the long run in docs/errors.md varies it).
# The long fuzz run is documented in docs/errors.md.
set -Eeuo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
jobs="$(nproc)"
stage_times=()
current="release"
trap 'echo "hapticloc test: FAILED in stage $current (${stage_times[*]:-})" >&2' ERR
stage() {  # stage NAME START_SECONDS
  stage_times+=("$1 $(( $(date +%s) - $2 ))s")
}

# -- 1. Release build + ctest
t0=$(date +%s)
bash "$here/scripts/setup.sh"
build="${HAPTICLOC_BUILD_DIR:-$here/build}"
ctest --test-dir "$build" --output-on-failure -j "$jobs"
stage "release" "$t0"

# -- 2. ASan + UBSan build of everything, whole suite. A sanitizer report aborts the test -> ctest fails.
if [ "${HAPTICLOC_SKIP_ASAN:-0}" != "1" ]; then
  t0=$(date +%s)
  current="asan+ubsan"
  asan="$here/build-asan"
  # -O1 -g1 (line tables: symbolized reports) as the sanitizer docs advise; compiles ~30-50 % faster
  # than -O2 -g, which is most of this stage.
  cmake -S "$here" -B "$asan" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAPTICLOC_SANITIZE=ON \
        -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DHAPTICLOC_BUILD_BENCH=OFF -DHAPTICLOC_BUILD_PYTHON=OFF \
        -DHAPTICLOC_CLI_TESTS=OFF -DHAPTICLOC_SLOW_TESTS=OFF >/dev/null
  # Only the library's test binaries: no test here runs the CLI, and the slow findings are not built.
  cmake --build "$asan" -j "$jobs" --target hapticloc_library_tests
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
    ctest --test-dir "$asan" --output-on-failure -j "$jobs" -LE "slow|python"
  stage "asan+ubsan" "$t0"
fi

# -- 3. libFuzzer: only the fuzz targets and the libraries they need.
if [ "${HAPTICLOC_SKIP_FUZZ:-0}" != "1" ]; then
  t0=$(date +%s)
  current="fuzz"
  fuzz="$here/build-fuzz"
  cmake -S "$here" -B "$fuzz" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
        -DHAPTICLOC_FUZZ=ON -DHAPTICLOC_BUILD_TESTS=OFF -DHAPTICLOC_BUILD_BENCH=OFF >/dev/null
  cmake --build "$fuzz" -j "$jobs" --target hapticloc_fuzz
  secs="${HAPTICLOC_FUZZ_SECONDS:-48}"
  work="$(mktemp -d)"
  trap 'rm -rf "$work"' EXIT
  artifacts="${HAPTICLOC_FUZZ_ARTIFACTS:-${TMPDIR:-/tmp}/hapticloc-fuzz-artifacts}"  # crash reproducers, kept
  mkdir -p "$artifacts"
  for target in fuzz_log_reader fuzz_sidecar fuzz_map_file fuzz_sim_config fuzz_option_values; do
    case "$target" in
      fuzz_log_reader) seeds=csv ;;
      fuzz_sidecar) seeds=sidecar ;;
      fuzz_map_file) seeds=map ;;
      fuzz_sim_config) seeds=sim_config ;;
      fuzz_option_values) seeds=options ;;
    esac
    mkdir -p "$work/$target"
    echo "== fuzz $target: ${secs}s from fuzz/corpus/$seeds"
    # First directory receives new inputs (temporary); the committed seeds are read only.
    if ! ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
         "$fuzz/fuzz/$target" -max_total_time="$secs" -seed="${HAPTICLOC_FUZZ_SEED:-1}" -rss_limit_mb=2048 -timeout=10 -max_len=65536 \
         -artifact_prefix="$artifacts/$target-" -print_final_stats=1 \
         "$work/$target" "$here/fuzz/corpus/$seeds" > "$work/$target.log" 2>&1; then
      tail -n 60 "$work/$target.log"
      echo "hapticloc test: FAILED: $target found a crash; reproducer in $artifacts/$target-*" >&2
      exit 1
    fi
    grep -E "^stat::number_of_executed_units|^Done" "$work/$target.log" || true
  done
  stage "fuzz" "$t0"
fi

echo "hapticloc test: ALL PASSED (${stage_times[*]})"
