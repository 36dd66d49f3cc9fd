// Builds a Graph from compact JSON in tests; fails the test on any load problem.
#pragma once

#include <gtest/gtest.h>

#include "core/graph_json.hpp"

namespace pf::test {

inline Graph graph_from(const std::string& nodes_and_links, const std::filesystem::path& base = {}) {
    LoadResult r = graph_from_json_text(
        R"({"format": "plasmaflow-graph", "version": 1, )" + nodes_and_links + "}", base);
    for (const auto& p : r.problems) ADD_FAILURE() << p.format();
    return r.graph;
}

}  // namespace pf::test
