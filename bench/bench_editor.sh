#!/usr/bin/env bash
# The node editor's figures (issue 11), under an Xvfb of its own with llvmpipe, printed as a table
# against the targets:
#   - frames/s drawing the editor with a 50-node graph (the cost of a frame, without the wait);
#   - pictures/s in the output view while orbiting the full 241 x 401 x 401 wakefield (coarse:
#     24 slices at 0.4 of the resolution), and the time to the 256-slice picture once it rests;
#   - a parameter change on the last node of a 5-node chain, to the updated picture on screen,
#     against that node's own compute time;
#   - `plasmaflow view lwfa.h5` (the wakefield written as HDF5 + XDMF) to the first picture on
#     screen, whole process, against ParaView's pvpython opening the same file as a volume
#     (bench/paraview_view.py), under the same Xvfb.
# Usage: bench/bench_editor.sh [BUILD_DIR]   (needs xvfb; ParaView from `scripts/setup.sh bench`)
# (ParaView's XDMF reader is given the absolute path: with a bare file name it looks for
# "lwfa.xdmflwfa.h5".)
set -euo pipefail
cd "$(dirname "$0")/.."
repo="$(pwd)"
build="${1:-build}"
exe="$(pwd)/$build/cli/plasmaflow"
[ -x "$exe" ] || { echo "bench_editor: build first ($exe missing)" >&2; exit 2; }
work="$(mktemp -d /tmp/pf_bench_editor.XXXXXX)"
trap 'kill $xvfb_pid 2>/dev/null || true; rm -rf "$work"' EXIT
for n in $(seq 71 120); do
  [ -e "/tmp/.X$n-lock" ] || [ -e "/tmp/.X11-unix/X$n" ] || { display=":$n"; break; }
done
Xvfb "$display" -screen 0 1600x1000x24 -nolisten tcp >/dev/null 2>&1 &
xvfb_pid=$!
for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X${display#:}" ] && break; sleep 0.1; done
export DISPLAY="$display"
cd "$work"
now() { date +%s.%N; }
field() { python3 -c "import json,sys; r=json.load(open(sys.argv[1])); v=r
for k in sys.argv[2].split('.'): v=v[k]
print(v)" "$@"; }

# 1. 50 nodes: ten chains wakefield -> gradient -> magnitude -> downsample -> statistics.
python3 - <<'PY'
import json
nodes, links, layout = [], [], {}
for c in range(10):
    chain = [("SyntheticWakefield", {"dims": [32, 32, 32], "particles_per_species": 0}), ("Gradient", {}),
             ("Magnitude", {}), ("Downsample", {}), ("FieldStatistics", {})]
    ports = [("rho", "field"), ("gradient", "field"), ("magnitude", "field"), ("field", "field")]
    for i, (t, p) in enumerate(chain):
        nid = f"n{c}_{i}"
        nodes.append({"id": nid, "type": t, "params": p})
        layout[nid] = [i * 230, c * 150]
        if i > 0:
            links.append({"from": f"n{c}_{i-1}.{ports[i-1][0]}", "to": f"{nid}.{ports[i-1][1]}"})
json.dump({"format": "plasmaflow-graph", "version": 1, "nodes": nodes, "links": links, "layout": layout},
          open("g50.json", "w"))
PY
printf 'frames 300\nquit\n' > frames.txt
"$exe" edit g50.json --size 1400x860 --events frames.txt --bench-report r50.json > e50.log 2>&1
fps50=$(field r50.json fps)

# 2, 3. Orbit the full wakefield, then rest at 256 slices.
cat > orbit.json <<'JSON'
{"format": "plasmaflow-graph", "version": 1,
 "nodes": [{"id": "wake", "type": "SyntheticWakefield", "params": {"particles_per_species": 0}},
           {"id": "render", "type": "VolumeRender", "params": {"slices": 256}}],
 "links": [{"from": "wake.rho", "to": "render.field"}],
 "layout": {"wake": [20, 60], "render": [300, 60], "@view": {"pan": [40, 40], "zoom": 1, "shown": ["render"]}}}
JSON
printf 'wait-idle\ndrag output:render 1350,300 300\nmark refine\nwait-idle\nquit\n' > orbit.txt
"$exe" edit orbit.json --size 1400x860 --events orbit.txt --bench-report rorbit.json > eorbit.log 2>&1
orbit=$(field rorbit.json orbit_pictures_per_s)
refine=$(field rorbit.json marks_s.refine)

# 4. The last node of a 5-node chain: the colormap of the render.
cat > chain.json <<'JSON'
{"format": "plasmaflow-graph", "version": 1,
 "nodes": [{"id": "wake", "type": "SyntheticWakefield", "params": {"particles_per_species": 0}},
           {"id": "gradient", "type": "Gradient"}, {"id": "magnitude", "type": "Magnitude"},
           {"id": "downsample", "type": "Downsample"}, {"id": "render", "type": "VolumeRender"}],
 "links": [{"from": "wake.rho", "to": "gradient.field"}, {"from": "gradient.gradient", "to": "magnitude.field"},
           {"from": "magnitude.magnitude", "to": "downsample.field"}, {"from": "downsample.field", "to": "render.field"}],
 "layout": {"wake": [0, 40], "gradient": [230, 40], "magnitude": [460, 40], "downsample": [0, 300], "render": [230, 300],
            "@view": {"pan": [20, 20], "zoom": 0.9, "shown": ["render"]}}}
JSON
printf 'wait-idle\nclick node:render\nclick param:colour_map\nframes 2\nmark-edit change\nclick option:colour_map=hot\nwait-idle\nquit\n' > chain.txt
"$exe" edit chain.json --size 1400x860 --events chain.txt --bench-report rchain.json > echain.log 2>&1
change=$(field rchain.json marks_s.change)
render_s=$(field rchain.json nodes.render.seconds)

# 5. First picture of a file: ours (whole process) and ParaView's.
printf '{"format": "plasmaflow-graph", "version": 1, "nodes": [{"id": "wake", "type": "SyntheticWakefield", "params": {"particles_per_species": 0}}, {"id": "write", "type": "WriteHDF5", "params": {"file": "lwfa.h5"}}], "links": [{"from": "wake.rho", "to": "write.field"}]}\n' > write.json
"$exe" run write.json --out . > /dev/null 2>&1
t0=$(now)
"$exe" view lwfa.h5 --size 1400x860 --screenshot view.png --frames 1 --bench-report rview.json > eview.log 2>&1
t1=$(now)
ours_wall=$(python3 -c "print($t1 - $t0)")
ours_first=$(field rview.json first_picture_since_process_start_s)
pv="n/a"
if command -v pvpython >/dev/null; then
  t0=$(now)
  if pvpython "$repo/bench/paraview_view.py" "$work/lwfa.xdmf" pv.png > pv.log 2>&1; then
    t1=$(now)
    pv=$(python3 -c "print(f'{$t1 - $t0:.2f}')")
  else
    pv="failed (pv.log: $(tail -1 pv.log))"
  fi
fi

printf '\n| figure | measured | target |\n|---|---|---|\n'
printf '| editor with a 50-node graph | %.0f frames/s (%.1f ms per frame) | >= 60 frames/s |\n' "$fps50" "$(field r50.json frame_ms_median)"
printf '| output view orbiting the 241 x 401 x 401 wakefield | %.1f pictures/s (24 slices, 0.4 of the resolution) | >= 20 frames/s |\n' "$orbit"
printf '| the same view at rest, 256 slices | %.2f s to the refined picture | <= 1 s |\n' "$refine"
printf '| parameter change on the last of 5 nodes, to the picture | %.3f s, of which the node %.3f s: overhead %.0f ms | < 100 ms + the node |\n' \
  "$change" "$render_s" "$(python3 -c "print(1000*($change - $render_s))")"
printf '| `plasmaflow view lwfa.h5`, to the first picture | %.2f s from the process start to the picture on screen (%.2f s whole process, with the screenshot and exit) | < 2 s |\n' "$ours_first" "$ours_wall"
printf '| ParaView pvpython, lwfa.xdmf as a volume, same Xvfb | %s s whole process | (reference) |\n' "$pv"
