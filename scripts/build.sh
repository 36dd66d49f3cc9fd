#!/usr/bin/env bash
# Configures and builds one flavour: `release` (default, into build/), `asan` (Debug with
# AddressSanitizer + UBSan, into build-asan/) or `tsan` (ThreadSanitizer, only the test binary of
# the executor, cache and render tests, into build-tsan/) or `fuzz` (clang, libFuzzer targets of
# the core, into build-fuzz/) or `mpi` (OpenMPI, FFTW-MPI, parallel HDF5: the CLI and the MPI
# tests, into build-mpi/). Extra arguments go to CMake.
# Uses ccache when it is installed.
set -euo pipefail
cd "$(dirname "$0")/.."

flavour="${1:-release}"
targets=()
shift || true
case "$flavour" in
  release) dir=build; flags=(-DCMAKE_BUILD_TYPE=Release) ;;
  asan) dir=build-asan  # -g1: line tables are all a sanitizer stack trace needs (and 10% less compile time)
        flags=(-DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-g1" "-DCMAKE_C_FLAGS_DEBUG=-g1" -DPLASMAFLOW_SANITIZE=ON -DPLASMAFLOW_BUILD_BENCH=OFF) ;;
  tsan) dir=build-tsan; target=plasmaflow_tsan_tests
        # against a oneTBB built with TSan (scripts/tsan-tbb.sh says why)
        tbb_dir=$(scripts/tsan-tbb.sh)
        flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DPLASMAFLOW_TSAN=ON -DPLASMAFLOW_BUILD_BENCH=OFF -DTBB_DIR="$tbb_dir") ;;
  mpi) dir=build-mpi; targets=(plasmaflow plasmaflow-hdf5-reader plasmaflow_mpi_tests)
       # OpenMPI, FFTW-MPI, parallel HDF5 (scripts/setup.sh mpi); only the CLI and the MPI tests
       flags=(-DCMAKE_BUILD_TYPE=Release -DPLASMAFLOW_MPI=ON -DPLASMAFLOW_BUILD_BENCH=OFF -DPLASMAFLOW_BUILD_PYTHON=OFF) ;;
  fuzz) dir=build-fuzz  # clang + libFuzzer, the core and tests/fuzz only (warnings not fatal: GCC is the reference)
        export CC=clang CXX=clang++
        flags=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DPLASMAFLOW_FUZZ=ON -DPLASMAFLOW_BUILD_BENCH=OFF -DPLASMAFLOW_BUILD_PYTHON=OFF) ;;
  *) echo "usage: scripts/build.sh [release|asan|tsan|fuzz|mpi] [cmake args...]" >&2; exit 2 ;;
esac
if command -v ccache >/dev/null; then
  flags+=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  # Paths relative to the checkout in ccache's keys (and no working folder in them), so a clone in
  # another folder (CI's fresh clone) finds what an earlier build of the same sources compiled.
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
fi
jobs="${PLASMAFLOW_JOBS:-$(nproc)}"
werror=ON
[ "$flavour" = fuzz ] && werror=OFF
cmake -S . -B "$dir" -G Ninja -DPLASMAFLOW_WERROR="$werror" "${flags[@]}" "$@" >/dev/null
targets=("${targets[@]}")
[ -n "${target:-}" ] && targets=("$target")
args=()
[ ${#targets[@]} -gt 0 ] && args=(--target "${targets[@]}")
cmake --build "$dir" --parallel "$jobs" "${args[@]}"
