// Node documentation generated from the declarations (`plasmaflow nodes [--markdown]`).
#pragma once

#include <string>

#include "core/node_type.hpp"

namespace pf {

std::string node_docs_text(const NodeRegistry& registry);
std::string node_docs_markdown(const NodeRegistry& registry);

}  // namespace pf
