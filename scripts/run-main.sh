#!/usr/bin/env bash
# The main job: sets up, builds (Release) and runs graphs/wakefield.json on the built-in synthetic
# laser-wakefield dataset, writing its outputs to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release
mkdir -p out
# FFTW's measured plans for the main job's grid and its potential's kernel spectrum, once per
# machine (a few seconds, kept in ~/.cache/plasmaflow or $PLASMAFLOW_FFTW_WISDOM); the run below
# then plans nothing, reads the kernel instead of computing it, and its transforms are faster.
# A failure here is not fatal: the run plans and computes for itself.
kept="${PLASMAFLOW_FFTW_WISDOM:-${XDG_CACHE_HOME:-${HOME:-/tmp}/.cache}/plasmaflow}"
if [ ! -s "$kept/fftw-wisdom-f" ] || ! compgen -G "$kept/kernel-f-*.bin" > /dev/null; then
  build/cli/plasmaflow wisdom graphs/wakefield.json || true
fi
build/cli/plasmaflow run graphs/wakefield.json --out out --report out/report.json "$@"
echo "outputs: $(pwd)/out (run report: out/report.json)"
