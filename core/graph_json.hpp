// The saved graph format (JSON), version 1:
//   { "format": "plasmaflow-graph", "version": 1,
//     "nodes":  [ {"id": "read", "type": "SomeReader", "params": {"file": "rho.h5"}} ],
//     "links":  [ {"from": "read.field", "to": "stats.field"} ],
//     "layout": { "read": [120, 40] },          // editor positions, optional
//     "metadata": { ... } }                      // free-form, kept verbatim, optional
// Subgraphs (node groups): a node of the reserved type "Subgraph" carries its body inline,
//   {"id": "g", "type": "Subgraph", "subgraph": {"nodes": [...], "links": [...], "layout": {...},
//    "inputs": {"NAME": "inner_node.key"}, "outputs": {"NAME": "inner_node.port"}}}
// and links outside name its exposed ports "g.NAME" (to an input, from an output). An exposed
// input is an inner input port or parameter; bodies nest. NAME is [A-Za-z_][A-Za-z0-9_]*. The
// loader keeps groups as they are; flatten_subgraphs (core/subgraph.hpp) dissolves them to run.
// Saving sorts object keys, keeps node and link order, and writes only the parameters the graph
// sets, so load -> save -> load gives the same graph and save is byte-stable.
#pragma once

#include <filesystem>
#include <string>

#include "core/graph.hpp"
#include "core/problems.hpp"

namespace pf {

struct LoadResult {
    Graph graph;
    Problems problems;  // every problem the loader saw; the graph holds what could be read
    bool ok() const { return problems.empty(); }
};

// The deepest nesting a graph file may have (objects and arrays); deeper files are refused.
inline constexpr int kMaxGraphJsonDepth = 256;

LoadResult graph_from_json_text(const std::string& text, const std::filesystem::path& base_dir);
LoadResult load_graph_file(const std::filesystem::path& file);

std::string graph_to_json_text(const Graph& graph);
// Writes atomically (temporary file in the same folder, then rename). Throws UserError.
void save_graph_file(const Graph& graph, const std::filesystem::path& file);

// Parses a literal parameter value as written on the command line (`--set n.p=VALUE`): JSON when
// it parses as JSON (numbers, true/false, [x,y,z], "quoted"), else the raw text as a string.
Value parse_param_literal(const std::string& text);

}  // namespace pf
