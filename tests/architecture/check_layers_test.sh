#!/usr/bin/env bash
# check_layers.sh must fail on each kind of break (ctest architecture_layers_catch_breaks): a tree
# that obeys the rules passes, and each mutation below, made alone, fails it.
set -uo pipefail
check="$(cd "$(dirname "$0")" && pwd)/check_layers.sh"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
clean() {
    rm -rf "$tmp/t"
    mkdir -p "$tmp/t"/{core,render,kernels/fft,io/hdf5,backends/opencl,nodes/common,viewer/app,cli,bench}
    cd "$tmp/t" || exit 2
    printf '#include "core/data_types.hpp"\n' > core/graph.cpp
    printf '#include "core/data_types.hpp"\n' > render/camera.cpp
    printf '#include "core/data_types.hpp"\n' > kernels/fft/fft.cpp
    printf '#include "kernels/fft/fft.hpp"\n' > io/hdf5/hdf5_file.cpp
    printf '#include "kernels/fft/fft.hpp"\n' > backends/opencl/cl_fft.cpp
    printf '#include "core/node_type.hpp"\n#include "io/hdf5/hdf5_file.hpp"\nPLASMAFLOW_REGISTER_NODE(Gradient, d, c)\n' > nodes/Gradient.cpp
    printf '#include "core/node_type.hpp"\n' > nodes/common/node_errors.hpp
    printf '#include "core/node_type.hpp"\n' > viewer/app/editor.cpp
    printf '#include "nodes/register_all_nodes.hpp"\n#include "nodes/common/software_versions.hpp"\n#include "io/hdf5/hdf5_file.hpp"\n' > cli/cli.cpp
    printf '#include "kernels/fft/fft.hpp"\n' > bench/potential.cpp
    mkdir -p docs
    printf '    static const std::vector<EnvSetting> table = {\n        {"PLASMAFLOW_GL", "auto", "...", "render/gl/gl_context.cpp", false},\n' > core/settings.cpp
    printf '| `PLASMAFLOW_GL` | auto |\n' > docs/settings.md
    printf 'const char* e = env_setting("PLASMAFLOW_GL");\n' >> render/camera.cpp
    # Lines spread so that no folder holds over a quarter of them.
    for d in core render kernels/fft io/hdf5 backends/opencl nodes/common viewer/app cli bench; do
        printf '// filler\n// filler\n// filler\n' > "$d/filler.hpp"
    done
}
failures=0
expect() {  # pass|fail DESCRIPTION
    local want=$1
    shift
    if "$check" "$tmp/t" > "$tmp/out" 2>&1; then got=pass; else got=fail; fi
    if [ "$got" != "$want" ]; then
        echo "FAILED: $* ($want expected, got $got)"; cat "$tmp/out"; failures=$((failures + 1))
    else
        echo "ok: $*"
    fi
}
clean; expect pass "a tree that keeps the rules"
clean; printf '#include "core/node_type.hpp"\n' >> kernels/fft/fft.cpp; expect fail "a kernel including the node API"
clean; printf '#include "nodes/common/node_errors.hpp"\n' >> io/hdf5/hdf5_file.cpp; expect fail "a format including nodes/"
clean; printf '#include "io/hdf5/hdf5_file.hpp"\n' >> kernels/fft/fft.cpp; expect fail "a kernel including a format"
clean; printf '  #  include "core/node_type.hpp"\n' >> backends/opencl/cl_fft.cpp; expect fail "a backend including the node API (spaced #include)"
clean; printf '#include "nodes/Gradient.hpp"\n' >> cli/cli.cpp; expect fail "the CLI reaching into a node file"
clean; printf '#include "nodes/common/opencl_node.hpp"\n' >> viewer/app/editor.cpp; expect fail "the viewer including nodes/"
clean; printf '#include "render/scene.hpp"\n' >> core/graph.cpp; expect fail "core including render/"
clean; printf '#include "io/png/png_io.hpp"\n' >> render/camera.cpp; expect fail "render including a format"
clean; mkdir -p nodes/support; expect fail "a folder beside nodes/common"
clean; printf '// helper\n' > nodes/marching_cubes.cpp; expect fail "a kernel file among the node files"
clean; for i in $(seq 200); do echo "// line" >> kernels/fft/fft.cpp; done; expect fail "one folder holding most of the lines"
clean; printf 'const char* k = R"CLC(\n__kernel void f(__global float* x) {}\n)CLC";\n' >> backends/opencl/cl_fft.cpp; expect fail "OpenCL C as a string in a C++ file"
clean; printf '__kernel void f(__global float* x) {}\n' > backends/opencl/f.cl; expect pass "OpenCL C in a .cl file"
clean; printf 'const char* e = std::getenv("PLASMAFLOW_GL");\n' >> kernels/fft/fft.cpp; expect fail "a PLASMAFLOW_ variable read with getenv outside core/settings.cpp"
clean; printf 'const char* e = env_setting("PLASMAFLOW_NEW");\n' >> io/hdf5/hdf5_file.cpp; expect fail "a variable read that the table does not list"
clean; printf '| nothing |\n' > docs/settings.md; expect fail "a listed variable missing from docs/settings.md"
[ "$failures" -eq 0 ] && echo "check_layers.sh caught every break"
exit "$failures"
