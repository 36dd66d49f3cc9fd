// Registers every built-in node type (the list is generated from nodes/*.cpp by CMake).
#pragma once

#include <cstddef>

#include "core/node_type.hpp"

namespace pf {

void register_all_nodes(NodeRegistry& registry);
std::size_t built_in_node_count();  // how many node files were found at configure time

}  // namespace pf
