// `plasmaflow edit [GRAPH.json]` and `plasmaflow view [FILE.h5|SERIES]`: the node editor.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "core/node_type.hpp"

namespace pf {

extern const char* const kEditUsage;

// args: everything after "edit" / "view". Exit codes as run_cli's.
int cmd_edit(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out, std::ostream& err);
int cmd_view(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out, std::ostream& err);

}  // namespace pf
