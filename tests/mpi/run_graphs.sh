#!/usr/bin/env bash
# The CLI under mpirun (ctest: mpi_cli_*): `plasmaflow run` of the efield graph, unchanged, on 1-4
# ranks writes what the serial run writes (checked by the gtest binary's compare mode), the report
# holds every rank's timings, a rank that is killed stops the others (no hang), and an interrupt
# (SIGTERM to every rank, as a batch scheduler sends; Ctrl-C, SIGINT to mpirun) stops all ranks
# without a file written.
# usage: run_graphs.sh PLASMAFLOW_EXE MPI_TESTS_EXE MODE   (MODE: ranks | killed | interrupted)
set -euo pipefail
exe=$1 tests_exe=$2 mode=$3
src="$(cd "$(dirname "$0")/../.." && pwd)"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mpirun=(mpirun --allow-run-as-root --oversubscribe --mca btl self,vader --mca btl_vader_single_copy_mechanism none)

# A small density, written by a serial run (no mpirun: the MPI build runs serially).
"$exe" run "$src/tests/mpi/small_density.json" --out "$dir" > "$dir/density.log" 2>&1 || { cat "$dir/density.log"; exit 1; }

if [ "$mode" = ranks ]; then
  # The reference: the default (serial) build when it is there, as CI builds it first; -np 1 must
  # give its values bit for bit.
  serial_exe="$exe"
  [ -x "$src/build/cli/plasmaflow" ] && serial_exe="$src/build/cli/plasmaflow"
  "$serial_exe" run "$src/graphs/efield.json" --set read.file="$dir/rho.h5" --set read.dataset=/rho --out "$dir/serial" \
    > "$dir/serial.log" 2>&1 || { cat "$dir/serial.log"; exit 1; }
  for n in 1 2 3 4; do
    timeout 240 "${mpirun[@]}" -np $n "$exe" run "$src/graphs/efield.json" --set read.file="$dir/rho.h5" \
      --set read.dataset=/rho --out "$dir/np$n" --report "$dir/np$n.json" > "$dir/np$n.log" 2>&1 ||
      { echo "mpirun -np $n failed:"; cat "$dir/np$n.log"; exit 1; }
    grep -q "done in" "$dir/np$n.log" || { echo "-np $n: no summary from rank 0"; cat "$dir/np$n.log"; exit 1; }
    # Rank 0 alone prints the summary.
    [ "$(grep -c "done in" "$dir/np$n.log")" = 1 ] || { echo "-np $n: more than one rank printed"; cat "$dir/np$n.log"; exit 1; }
    ranks=$(python3 -c "import json,sys; print(len(json.load(open(sys.argv[1])).get('ranks', [None])))" "$dir/np$n.json")
    [ "$ranks" = "$n" ] || { echo "-np $n: the report lists $ranks ranks"; exit 1; }
    tolerance=1e-5  # float32 output: the distributed transforms round differently
    [ "$n" = 1 ] && tolerance=0
    "$tests_exe" --compare-h5 "$dir/serial/efield.h5" "$dir/np$n/efield.h5" $tolerance /V /E ||
      { echo "-np $n: efield.h5 differs from the serial run's"; exit 1; }
    echo "-np $n: efield.h5 equals $serial_exe's (relative tolerance $tolerance); the report lists $n ranks"
  done
  # The main job's graph, unchanged but at a coarser grid of the same wake (a preview: seconds).
  # Distributed: the source (each rank makes its rows), statistics, potential, gradient,
  # isosurface and the protons' writer; the field lines, volume picture and the other writers
  # run on rank 0 on gathered inputs.
  wake=(run "$src/graphs/wakefield.json" --set 'wake.dims=[97,161,161]')
  "$serial_exe" "${wake[@]}" --out "$dir/wake_serial" > "$dir/wake_serial.log" 2>&1 || { cat "$dir/wake_serial.log"; exit 1; }
  ply_body() { python3 -c "
import sys
b = open(sys.argv[1], 'rb').read()
head, body = b.split(b'end_header\n', 1)
sys.stdout.buffer.write(b'\n'.join(l for l in head.split(b'\n') if not l.startswith(b'comment')) + body)" "$1"; }
  for n in 1 2 3 4; do
    out="$dir/wake_np$n"
    timeout 240 "${mpirun[@]}" -np $n "$exe" "${wake[@]}" --out "$out" --report "$out.json" > "$out.log" 2>&1 ||
      { echo "wakefield, mpirun -np $n failed:"; cat "$out.log"; exit 1; }
    tolerance=1e-5
    [ "$n" = 1 ] && tolerance=0
    # Made on slabs and joined or gathered exactly: the density, its histogram, the particles.
    "$tests_exe" --compare-h5 "$dir/wake_serial/wakefield.h5" "$out/wakefield.h5" 0 /rho /rho_histogram/counts \
      /rho_histogram/edges /electrons/x /electrons/y /electrons/z > "$out.compare" &&
      "$tests_exe" --compare-h5 "$dir/wake_serial/protons.h5" "$out/protons.h5" 0 /protons/x /protons/y /protons/z >> "$out.compare" &&
      "$tests_exe" --compare-h5 "$dir/wake_serial/wakefield.h5" "$out/wakefield.h5" $tolerance /V >> "$out.compare" ||
      { echo "wakefield -np $n: the files differ from the serial run's"; cat "$out.compare"; exit 1; }
    # The field lines follow E = -grad V, whose float rounding differs on several ranks: the same
    # lines (their count) at -np > 1, the same vertices at -np 1.
    lines_tolerance=1e300
    [ "$n" = 1 ] && lines_tolerance=0
    "$tests_exe" --compare-h5 "$dir/wake_serial/wakefield.h5" "$out/wakefield.h5" $lines_tolerance /field_lines/offsets > "$out.compare" ||
      { echo "wakefield -np $n: another number of field lines"; cat "$out.compare"; exit 1; }
    [ "$n" = 1 ] && { "$tests_exe" --compare-h5 "$dir/wake_serial/wakefield.h5" "$out/wakefield.h5" 0 /field_lines/vertices > "$out.compare" ||
      { echo "wakefield -np 1: the field lines differ"; cat "$out.compare"; exit 1; }; }
    # The isosurface is extracted on the ranks and joined: the serial mesh byte for byte.
    cmp -s <(ply_body "$dir/wake_serial/sheath.ply") <(ply_body "$out/sheath.ply") ||
      { echo "wakefield -np $n: sheath.ply differs from the serial mesh"; exit 1; }
    [ -s "$out/wakefield.png" ] || { echo "wakefield -np $n: no picture"; exit 1; }
    echo "-np $n: the wakefield graph's files equal the serial run's (V within $tolerance, the mesh byte for byte)"
  done
  exit 0
fi

if [ "$mode" = killed ]; then
  # The built-in 241 x 401 x 401 density takes seconds: kill rank 1 while the graph runs.
  "${mpirun[@]}" -np 2 "$exe" run "$src/graphs/efield.json" --out "$dir/killed" > "$dir/killed.log" 2>&1 &
  launcher=$!
  for _ in $(seq 100); do
    pids=$(pgrep -f "$exe run $src/graphs/efield.json --out $dir/killed" | grep -v "^$launcher\$" || true)
    [ "$(echo "$pids" | wc -w)" -ge 2 ] && break
    sleep 0.1
  done
  sleep 1
  victim=$(echo "$pids" | tail -n 1)
  [ -n "$victim" ] || { echo "no rank to kill"; cat "$dir/killed.log"; exit 1; }
  kill -9 "$victim"
  start=$SECONDS
  rc=0
  timeout 120 tail --pid="$launcher" -f /dev/null || { echo "mpirun did not stop within 120 s of a killed rank"; kill -9 $launcher; exit 1; }
  wait "$launcher" || rc=$?
  [ "$rc" != 0 ] || { echo "mpirun exited 0 after a rank was killed"; cat "$dir/killed.log"; exit 1; }
  echo "a killed rank stopped the run in $((SECONDS - start)) s (mpirun exit $rc):"
  tail -n 5 "$dir/killed.log"
  exit 0
fi
if [ "$mode" = interrupted ]; then
  # The built-in density (seconds of work): interrupt while the ranks are in the graph.
  ranks_of() { pgrep -f "$exe run $src/graphs/efield.json --out $1" | grep -v "^$2\$" || true; }
  start_run() {  # out folder; sets launcher
    "${mpirun[@]}" -np 2 "$exe" run "$src/graphs/efield.json" --out "$1" > "$1.log" 2>&1 &
    launcher=$!
    for _ in $(seq 100); do
      [ "$(ranks_of "$1" "$launcher" | wc -w)" -ge 2 ] && break
      sleep 0.1
    done
    sleep 1.5
  }
  finish_run() {  # out folder, what was sent; sets rc
    rc=0
    timeout 120 tail --pid="$launcher" -f /dev/null || { echo "$2: mpirun did not stop within 120 s"; kill -9 $launcher; exit 1; }
    wait "$launcher" || rc=$?
    [ -z "$(ranks_of "$1" "$launcher")" ] || { echo "$2: ranks still run after mpirun stopped"; exit 1; }
    [ "$rc" != 0 ] || { echo "$2: mpirun exited 0"; cat "$1.log"; exit 1; }
    # Nothing written, not even in part (writers write a temporary file and rename it).
    if [ -d "$1" ] && [ -n "$(ls -A "$1")" ]; then echo "$2: files left in the output folder:"; ls -la "$1"; exit 1; fi
  }
  # SIGTERM to every rank (a scheduler's cancel or time limit): the ranks agree to stop after the
  # running node, exit 130 and say so once.
  start_run "$dir/term"
  ranks=$(ranks_of "$dir/term" "$launcher")
  [ -n "$ranks" ] || { echo "no ranks to signal"; cat "$dir/term.log"; exit 1; }
  start=$SECONDS
  kill -TERM $ranks
  finish_run "$dir/term" "SIGTERM to the ranks"
  [ "$rc" = 130 ] || { echo "SIGTERM to the ranks: mpirun exit $rc, not 130 (cancelled)"; cat "$dir/term.log"; exit 1; }
  [ "$(grep -c "^cancelled after" "$dir/term.log")" = 1 ] || { echo "SIGTERM: no single 'cancelled' summary"; cat "$dir/term.log"; exit 1; }
  echo "SIGTERM to both ranks stopped the run in $((SECONDS - start)) s, exit 130: $(grep "^cancelled after" "$dir/term.log")"
  # Ctrl-C (SIGINT to mpirun): mpirun ends the ranks (SIGTERM, then SIGKILL after
  # odls_base_sigkill_timeout, 1 s by default, when a collective node is still running).
  start_run "$dir/int"
  start=$SECONDS
  kill -INT "$launcher"
  finish_run "$dir/int" "SIGINT to mpirun"
  echo "Ctrl-C (SIGINT to mpirun) stopped both ranks in $((SECONDS - start)) s (mpirun exit $rc), nothing written"
  exit 0
fi
echo "usage: run_graphs.sh PLASMAFLOW_EXE MPI_TESTS_EXE ranks|killed|interrupted" >&2
exit 2
