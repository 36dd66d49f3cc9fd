// libFuzzer target: any bytes as a graph file, through the loader, the validator (against the
// test node types, which cover every port and parameter type) and the `--set` literal parser.
// Besides "no crash, no sanitizer report", it checks the format's own promise: a graph that
// loads without problems saves to text that loads back to the same text (byte-stable save).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/graph_json.hpp"
#include "core/node_type.hpp"
#include "core/validate.hpp"
#include "tests/support/test_nodes.hpp"

namespace {

const pf::NodeRegistry& registry() {
    static pf::test::Probe probe;
    static pf::NodeRegistry r = [] {
        pf::NodeRegistry reg;
        pf::test::register_test_nodes(reg, probe);
        return reg;
    }();
    return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    const pf::LoadResult loaded = pf::graph_from_json_text(text, "/nonexistent-fuzz-dir");
    (void)pf::validate_graph(loaded.graph, registry());
    if (loaded.ok()) {
        const std::string saved = pf::graph_to_json_text(loaded.graph);
        const pf::LoadResult again = pf::graph_from_json_text(saved, "/nonexistent-fuzz-dir");
        if (!again.ok() || pf::graph_to_json_text(again.graph) != saved) {
            std::fprintf(stderr, "save -> load -> save is not byte-stable for:\n%s\n", saved.c_str());
            std::abort();
        }
    }
    (void)pf::parse_param_literal(text.substr(0, 512));
    return 0;
}
