#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite with CTest: a Release build, then a Debug build
# under AddressSanitizer + UBSan, then a ThreadSanitizer build of the executor, cache and render
# tests (against a oneTBB built with TSan: scripts/tsan-tbb.sh), then the libFuzzer targets (clang)
# for PLASMAFLOW_FUZZ_SECONDS each, then the MPI flavour (scripts/build.sh mpi) under mpirun on 1-4
# ranks. PLASMAFLOW_SKIP_SANITIZE=1 skips the sanitizer and fuzz stages, PLASMAFLOW_SKIP_MPI=1 the MPI one,
# for a quicker local loop. Each stage prints its time; a sanitizer report
# fails its test (tests/CMakeLists.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="${PLASMAFLOW_JOBS:-$(nproc)}"
stage_start=$SECONDS
stage() {  # prints how long the previous stage took, then names the next
  echo "=== stage done in $((SECONDS - stage_start)) s; next: $1" >&2
  stage_start=$SECONDS
}

stage "setup"
scripts/setup.sh
# PoCL (the OpenCL tests' device) caches compiled kernels; keep them in the build tree, writable.
export POCL_CACHE_DIR="${POCL_CACHE_DIR:-$PWD/build/pocl-cache}"
mkdir -p "$POCL_CACHE_DIR"
stage "release build"
scripts/build.sh release
stage "release tests"
ctest --test-dir build --output-on-failure -j "$jobs"

if [ "${PLASMAFLOW_SKIP_SANITIZE:-0}" != "1" ]; then
  stage "asan build"
  scripts/build.sh asan
  stage "asan tests"
  # The CLI stress test runs the main graph 50 times per case in Release; a few suffice here.
  # So does the soak test (1,000 runs of a graph in one process): 100 under ASan.
  # --repeat until-pass:2: LeakSanitizer's own tracer sometimes crashes at the exit of a process that
  # used PoCL ("Tracer caught signal 11 ... LeakSanitizer has encountered a fatal error", seen once
  # in about 300 OpenCL test processes, after the test itself passed). A test fails only if it fails
  # twice; the log keeps both attempts.
  PLASMAFLOW_STRESS_RUNS="${PLASMAFLOW_STRESS_RUNS:-3}" PLASMAFLOW_SOAK_RUNS="${PLASMAFLOW_SOAK_RUNS:-100}" \
    ctest --test-dir build-asan --output-on-failure -j "$jobs" --repeat until-pass:2
  stage "tsan build (oneTBB with TSan, then the executor, cache and render tests)"
  scripts/build.sh tsan
  stage "tsan tests"
  ctest --test-dir build-tsan --output-on-failure -j "$jobs"
  stage "fuzz build (clang, libFuzzer: the graph loader, validator and --set parser; the PLY/OBJ/OFF, HDF5 and openPMD readers)"
  scripts/build.sh fuzz
  stage "fuzz run (PLASMAFLOW_FUZZ_SECONDS=${PLASMAFLOW_FUZZ_SECONDS:-30} per target; a crash or sanitizer report fails)"
  # Seeds: the example graphs for the loader; meshes and HDF5/openPMD files (contiguous, chunked +
  # gzip, particles) written by the release build for the readers.
  mkdir -p build-fuzz/corpus/graph_json build-fuzz/corpus/mesh build-fuzz/seeds/mesh \
    build-fuzz/corpus/hdf5 build-fuzz/corpus/openpmd build-fuzz/seeds/hdf5
  for seeds in mesh:seed_meshes hdf5:seed_hdf5; do
    build/cli/plasmaflow run "tests/fuzz/${seeds#*:}.json" --out "build-fuzz/seeds/${seeds%%:*}" > build-fuzz/seeds.log 2>&1 ||
      { cat build-fuzz/seeds.log; exit 1; }
  done
  fuzz() {  # target, corpus folder, seed folders...
    local target=$1 corpus=$2
    shift 2
    if ! "build-fuzz/tests/fuzz/$target" -max_total_time="${PLASMAFLOW_FUZZ_SECONDS:-30}" -timeout=10 \
        -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="build-fuzz/$target-" "$corpus" "$@" \
        > "build-fuzz/$target.log" 2>&1; then
      tail -n 60 "build-fuzz/$target.log"
      echo "$target found a failing input (build-fuzz/$target-crash-*): add it as a regression test" >&2
      exit 1
    fi
    echo "$target:"
    grep -E "^#[0-9]+[[:space:]]+DONE|stat::number_of_executed_units|stat::peak_rss_mb" "build-fuzz/$target.log"
  }
  fuzz fuzz_graph_json build-fuzz/corpus/graph_json graphs/
  fuzz fuzz_mesh_read build-fuzz/corpus/mesh build-fuzz/seeds/mesh tests/fuzz/seeds
  fuzz fuzz_hdf5_read build-fuzz/corpus/hdf5 build-fuzz/seeds/hdf5
  fuzz fuzz_openpmd build-fuzz/corpus/openpmd build-fuzz/seeds/hdf5
fi
if [ "${PLASMAFLOW_SKIP_MPI:-0}" != "1" ]; then
  # Last: installing parallel HDF5 beside the serial one must not change what the other flavours found.
  stage "mpi setup and build (OpenMPI, FFTW-MPI, parallel HDF5; the CLI and the MPI tests only)"
  scripts/setup.sh mpi
  scripts/build.sh mpi
  stage "mpi tests (mpirun -np 1, 2, 3 and 4; the CLI on the efield graph; a killed rank)"
  ctest --test-dir build-mpi --output-on-failure
fi
stage "end"
echo "all tests passed"
