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

// Checks one plain value against a parameter declaration; empty string when fine.
std::string check_param_value(const ParamDecl& decl, const Value& v);

}  // namespace pf
