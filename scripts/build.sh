#!/usr/bin/env bash
# Configures and builds one flavour: `release` (default, into build/) or `asan` (Debug with
# AddressSanitizer + UBSan, into build-asan/). Extra arguments go to CMake.
set -euo pipefail
cd "$(dirname "$0")/.."

flavour="${1:-release}"
shift || true
case "$flavour" in
  release) dir=build; flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan) dir=build-asan; flags=(-DCMAKE_BUILD_TYPE=Debug -DPLASMAFLOW_SANITIZE=ON -DPLASMAFLOW_BUILD_BENCH=OFF) ;;
  *) echo "usage: scripts/build.sh [release|asan] [cmake args...]" >&2; exit 2 ;;
esac
jobs="${PLASMAFLOW_JOBS:-$(nproc)}"
cmake -S . -B "$dir" -G Ninja -DPLASMAFLOW_WERROR=ON "${flags[@]}" "$@" >/dev/null
cmake --build "$dir" --parallel "$jobs"
