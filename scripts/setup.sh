#!/usr/bin/env bash
# Installs hapticloc's build dependencies from Debian's packages (idempotent), then configures and
# builds into build/ (or $HAPTICLOC_BUILD_DIR). Safe to run again: apt is skipped when all is present.
# Arguments, if any, are the CMake targets to build (default: everything).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
pkgs=(build-essential cmake ninja-build pkg-config libeigen3-dev libnanoflann-dev libcli11-dev nlohmann-json3-dev
      libgtest-dev libgmock-dev libbenchmark-dev clang libclang-rt-14-dev python3-numpy python3-scipy
      python3-dev pybind11-dev python3-matplotlib python3-pytest chromium)
missing=()
for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "hapticloc setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
build="${HAPTICLOC_BUILD_DIR:-$here/build}"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE="${HAPTICLOC_BUILD_TYPE:-Release}" ${HAPTICLOC_CMAKE_ARGS:-} >/dev/null
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build "$build" -j "$(nproc)" "${targets[@]}"
