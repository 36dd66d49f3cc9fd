// Registers every built-in node type (the list is generated from nodes/*.cpp by CMake).
#pragma once

#include <cstddef>

#include "core/node_type.hpp"

namespace pf {

void register_all_nodes(NodeRegistry& registry);
// A registry of every built-in node type, built on first use and only read afterwards (for
// tools, tests and the Python module that need no registry of their own).
const NodeRegistry& built_in_registry();
std::size_t built_in_node_count();  // how many node files were found at configure time

}  // namespace pf
