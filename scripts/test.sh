#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite with CTest: a Release build, then a Debug build
# under AddressSanitizer + UBSan (skip the latter with PLASMAFLOW_SKIP_SANITIZE=1).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
jobs="${PLASMAFLOW_JOBS:-$(nproc)}"

scripts/build.sh release
ctest --test-dir build --output-on-failure -j "$jobs"

if [ "${PLASMAFLOW_SKIP_SANITIZE:-0}" != "1" ]; then
  scripts/build.sh asan
  ctest --test-dir build-asan --output-on-failure -j "$jobs"
fi
echo "all tests passed"
