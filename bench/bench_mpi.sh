#!/usr/bin/env bash
# Issue 18's figures, printed as tables: the full 241 x 401 x 401 free-space potential (float32,
# point kernel) read from a file and summarised (bench/mpi_potential.json) on N = 1, 2 and 4 MPI
# ranks (4 oversubscribes this 2-core machine), each rank's peak resident memory (VmHWM, from GNU
# time) and the wall time of the whole process; the serial build's run of the same graph as the
# reference, in the same run. Then the largest cubic grid whose potential the memory plan admits
# per rank at N = 1 (24 GiB) and N = 4 (6 GiB each on this machine, 24 GiB each on four), from the
# plan each rank checks (plasmaflow validate). Last, the readers' independent reads against MPI-IO
# collective and independent reads.
# Usage: bench/bench_mpi.sh [MPI_BUILD_DIR] [SERIAL_BUILD_DIR]   (scripts/build.sh mpi and release)
set -euo pipefail
cd "$(dirname "$0")/.."
mpi_exe="$(pwd)/${1:-build-mpi}/cli/plasmaflow"
serial_exe="$(pwd)/${2:-build}/cli/plasmaflow"
[ -x "$mpi_exe" ] || { echo "bench_mpi: scripts/build.sh mpi first ($mpi_exe missing)" >&2; exit 2; }
work="$(mktemp -d /tmp/pf_bench_mpi.XXXXXX)"
trap 'rm -rf "$work"' EXIT
mpirun=(mpirun --allow-run-as-root --oversubscribe --mca btl self,vader --mca btl_vader_single_copy_mechanism none)

# The main job's density, written once (the built-in wakefield, 241 x 401 x 401 float32).
cat > "$work/density.json" <<'JSON'
{"format": "plasmaflow-graph", "version": 1,
 "nodes": [{"id": "wake", "type": "SyntheticWakefield", "params": {"particles_per_species": 0}},
           {"id": "write", "type": "WriteHDF5", "params": {"file": "rho.h5", "field_name": "/rho"}}],
 "links": [{"from": "wake.rho", "to": "write.field"}]}
JSON
"$mpi_exe" run "$work/density.json" --out "$work" > "$work/density.log" 2>&1 || { cat "$work/density.log"; exit 1; }

run() {  # label, command...: prints "label  seconds  peak per rank (GiB)"
  local label=$1
  shift
  local t0 t1
  t0=$(date +%s.%N)
  "$@" > "$work/run.log" 2>&1 || { cat "$work/run.log"; exit 1; }
  t1=$(date +%s.%N)
  local peaks
  peaks=$(grep -o "rank-peak-kB [0-9]*" "$work/run.log" | awk '{printf "%.2f ", $2 / 1048576}')
  printf "| %-34s | %7.2f | %-24s |\n" "$label" "$(echo "$t1 - $t0" | bc)" "$peaks"
}
echo "Potential of 241 x 401 x 401 (float32, free, point kernel), read from HDF5, whole process:"
echo "| run                                | seconds | peak RSS per rank (GiB)  |"
echo "|---|---|---|"
time_rank=(/usr/bin/time -f "rank-peak-kB %M")
[ -x "$serial_exe" ] && run "serial build" "${time_rank[@]}" "$serial_exe" run bench/mpi_potential.json --set read.file="$work/rho.h5" --out "$work/o"
for n in 1 2 4; do
  run "mpirun -np $n" "${mpirun[@]}" -np $n "${time_rank[@]}" "$mpi_exe" run bench/mpi_potential.json \
    --set read.file="$work/rho.h5" --out "$work/o"
done

# The largest cube n^3 whose potential the memory plan admits (plasmaflow validate: every node's
# outputs and working memory on each rank, against its limit), by bisection on n, reading only the
# metadata of a file that declares the grid (never written).
tests_exe="$(pwd)/${1:-build-mpi}/tests/mpi/plasmaflow_mpi_tests"
fits() {  # ranks, limit, n
  "$tests_exe" --empty-h5 "$work/big.h5" "$3" "$3" "$3" || exit 1
  "${mpirun[@]}" -np "$1" "$mpi_exe" validate bench/mpi_potential.json --set read.file="$work/big.h5" \
    --memory-limit "$2" > "$work/validate.log" 2>&1
}
largest() {  # ranks, limit
  local lo=64 hi=4096 mid
  while [ $((hi - lo)) -gt 4 ]; do
    mid=$(((lo + hi) / 2))
    if fits "$1" "$2" "$mid"; then lo=$mid; else hi=$mid; fi
  done
  echo "$lo"
}
echo
echo "Largest n^3 potential (float32, free) the memory plan admits:"
echo "| ranks | memory per rank | largest n | cells (billions) |"
echo "|---|---|---|---|"
for case in "1 24G" "4 6G" "4 24G"; do
  set -- $case
  n=$(largest "$1" "$2")
  printf "| %d | %s | %d | %.2f |\n" "$1" "$2" "$n" "$(echo "$n^3 / 10^9" | bc -l)"
done
echo "(4 ranks at 6G: this 24 GiB machine shared by 4 ranks; at 24G: four 24-GiB machines.)"

# The readers' way of reading a rank's rows against parallel HDF5's MPI-IO reads (collective and
# independent), 241 x 401 x 401 float32 from the page cache: tests/mpi/read_hdf5_mpi_test.cpp.
echo
echo "Reading each rank's rows of a 241 x 401 x 401 float32 field (best and median of 10, two rounds):"
for n in 2 4; do
  PLASMAFLOW_TIMING_DIR="$work" "${mpirun[@]}" -np $n "$tests_exe" --gtest_also_run_disabled_tests \
    --gtest_filter='ReadHDF5Mpi.DISABLED_CollectiveAgainstIndependentReads' | grep "best"
done
