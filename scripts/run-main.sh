#!/usr/bin/env bash
# The main job: sets up, builds (Release) and runs graphs/wakefield.json on the built-in synthetic
# laser-wakefield dataset, writing its outputs to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh release
mkdir -p out
build/cli/plasmaflow run graphs/wakefield.json --out out --report out/report.json "$@"
echo "outputs: $(pwd)/out (run report: out/report.json)"
