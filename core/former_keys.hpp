// Graphs saved before a key was renamed keep running: every parameter, port, link end and
// subgraph exposure that uses a declaration's former key (PortDecl/ParamDecl::former_keys) is
// renamed to the key, with one warning for each, naming the node and both keys. Every loader that
// knows the registry calls it right after loading (the CLI, Python, the editor), so the graph in
// memory, what runs and what is saved again use the current keys only.
#pragma once

#include <string>
#include <vector>

#include "core/graph.hpp"
#include "core/node_type.hpp"

namespace pf {

// Renames in place, subgraph bodies included; returns the warnings (empty: nothing was renamed).
std::vector<std::string> rename_former_keys(Graph& graph, const NodeRegistry& registry);

}  // namespace pf
