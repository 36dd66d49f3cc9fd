#!/usr/bin/env bash
# The layers of docs/architecture.md, checked on the source tree (ctest architecture_layers):
# every rule is a grep of #include lines, so a change that breaks one fails the test suite with
# the file and line that broke it. Usage: check_layers.sh [ROOT] (default: the repository root).
#
#   core/      includes core/ only: it knows no node, format, kernel or backend.
#   render/    includes core/ and render/: drawing only (no format, kernel, node or backend).
#   kernels/   never includes core/node_type.hpp, nodes/, io/, viewer/, cli/ or python/.
#   io/        never includes core/node_type.hpp, nodes/, backends/, viewer/, cli/ or python/.
#   backends/  never includes core/node_type.hpp, nodes/, io/, viewer/, cli/ or python/.
#   nodes/     holds node files (Name.cpp), register_all_nodes.hpp and common/ only; nothing
#              outside nodes/ and tests/ includes nodes/ except register_all_nodes.hpp and
#              nodes/common/ (the CLI, Python and the benchmarks reach formats and kernels through
#              io/ and kernels/).
#   viewer/    knows no concrete node: it includes no nodes/ header at all.
#   OpenCL C lives in .cl files beside the host code (embedded at build time, cmake/embed_cl.cmake),
#              never as a string in a C++ source.
#   environment variables: PLASMAFLOW_* is read only through env_setting() (core/settings.cpp holds
#              the one std::getenv of them), every name read is in its table, and docs/settings.md
#              names every entry of the table.
#   no folder holds more than 25% of the source lines (the layout stays a layout).
set -uo pipefail
root="${1:-$(cd "$(dirname "$0")/../.." && pwd)}"
cd "$root" || exit 2
status=0
fail() { echo "layer rule broken: $*" >&2; status=1; }

# includes FOLDER PATTERN: the #include "..." lines of FOLDER's sources that match PATTERN.
includes() {
    [ -d "$1" ] || return 0
    grep -rnE --include='*.cpp' --include='*.hpp' --include='*.h' --include='*.cl' \
        "^[[:space:]]*#[[:space:]]*include[[:space:]]+\"($2)" "$1" 2>/dev/null
}
forbid() {  # FOLDER PATTERN WHY
    local hits
    hits=$(includes "$1" "$2")
    [ -z "$hits" ] || while IFS= read -r h; do fail "$h ($3)"; done <<< "$hits"
}

forbid core '(render|kernels|io|backends|nodes|viewer|cli|python)/' "core knows no concrete node, format, kernel or backend"
forbid render '(kernels|io|backends|nodes|viewer|cli|python)/' "render/ draws; formats are io/, numerics kernels/"
for layer in kernels io backends; do
    forbid "$layer" 'core/node_type\.hpp|nodes/|viewer/|cli/|python/' "$layer/ never sees the node API"
done
forbid kernels 'io/' "kernels take plain data; files are io/'s"
forbid io 'backends/' "formats run on the host"
forbid backends 'io/' "backends compute; files are io/'s"
forbid viewer 'nodes/' "the viewer knows roles, not node names"
for app in cli python bench; do
    hits=$(includes "$app" 'nodes/' | grep -vE '"nodes/(register_all_nodes\.hpp|common/)')
    [ -z "$hits" ] || while IFS= read -r h; do fail "$h ($app/ reaches formats and kernels through io/ and kernels/)"; done <<< "$hits"
done

hits=$(grep -rnE --include='*.cpp' --include='*.hpp' '__kernel[[:space:]]+void' core render kernels io backends nodes viewer cli python 2>/dev/null)
[ -z "$hits" ] || while IFS= read -r h; do fail "$h (OpenCL C goes in a .cl file beside its host code)"; done <<< "$hits"

hits=$(grep -rnE --include='*.cpp' --include='*.hpp' 'getenv\("PLASMAFLOW_' core render kernels io backends nodes viewer cli python 2>/dev/null | grep -v '^core/settings\.cpp:')
[ -z "$hits" ] || while IFS= read -r h; do fail "$h (read PLASMAFLOW_* through env_setting(), core/settings.hpp)"; done <<< "$hits"
if [ -f core/settings.cpp ]; then
    listed=$(grep -oE '\{"PLASMAFLOW_[A-Z0-9_]+"' core/settings.cpp | tr -d '{"' | sort -u)
    for name in $(grep -rhoE --include='*.cpp' --include='*.hpp' 'env_setting\("PLASMAFLOW_[A-Z0-9_]+"' core render kernels io backends nodes viewer cli python 2>/dev/null | sed 's/.*("//; s/"$//' | sort -u); do
        grep -qx "$name" <<< "$listed" || fail "$name is read but not listed in core/settings.cpp"
    done
    for name in $listed; do
        grep -qw "$name" docs/settings.md 2>/dev/null || fail "$name (core/settings.cpp) is not in docs/settings.md"
    done
fi

if [ -d nodes ]; then
    for f in nodes/*; do
        case "$f" in
            nodes/CMakeLists.txt|nodes/register_all_nodes.hpp|nodes/common) ;;
            nodes/[A-Z]*.cpp) grep -q "PLASMAFLOW_REGISTER_NODE(" "$f" || fail "$f is in nodes/ but registers no node" ;;
            *) fail "$f: nodes/ holds one file per node and common/; kernels go to kernels/, formats to io/" ;;
        esac
    done
fi

# The largest folder's share of the source lines (*.cpp, *.hpp, *.cl outside tests/ and bench/).
total=0
declare -A lines
while IFS= read -r f; do
    n=$(wc -l < "$f")
    total=$((total + n))
    d=$(dirname "$f")
    lines[$d]=$(( ${lines[$d]:-0} + n ))
done < <(find core render kernels io backends nodes viewer cli python \( -name '*.cpp' -o -name '*.hpp' -o -name '*.cl' \) 2>/dev/null)
if [ "$total" -gt 0 ]; then
    for d in "${!lines[@]}"; do
        if [ $(( ${lines[$d]} * 100 )) -gt $(( total * 25 )) ]; then
            fail "$d holds ${lines[$d]} of $total source lines (over 25%): split it by what its files are"
        fi
    done
fi
[ "$status" -eq 0 ] && echo "architecture: every layer rule holds ($total source lines)"
exit "$status"
