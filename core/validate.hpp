// Graph validation against the registry's declarations. Reports every problem at once.
#pragma once

#include "core/graph.hpp"
#include "core/node_type.hpp"
#include "core/problems.hpp"

namespace pf {

// Checks: duplicate or malformed node ids, unknown node types, unknown parameters, missing
// required parameters, wrong value types, values out of range or not among enum options,
// links from/to unknown nodes or ports, incompatible link types, required inputs without a link,
// inputs or parameters with more than one link, and cycles (naming the nodes in each).
Problems validate_graph(const Graph& graph, const NodeRegistry& registry);

// The value of a parameter after defaults and coercion to the declared type (no link applied).
// Empty Value when it is unset and has no default.
Value literal_param_value(const NodeInstance& node, const ParamDecl& decl);

// Writers write only inside the run's output folder: every output-path parameter (FileRole::Output)
// must stay inside `output_dir` after normalisation, following symlinks of the parts that exist
// (an absolute path, "..", or a link that points out is refused). One problem per offending
// parameter, naming the node, the parameter and the path it resolves to.
// `only`: when not empty, the node ids to check (the nodes a run needs).
Problems check_output_paths(const Graph& graph, const NodeRegistry& registry, const std::filesystem::path& output_dir,
                            const std::vector<std::string>& only = {});

// Checks one plain value against a parameter declaration; empty string when fine.
std::string check_param_value(const ParamDecl& decl, const Value& v);

}  // namespace pf
