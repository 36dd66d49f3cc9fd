// A problem found in a graph: what, and where (node id, port or parameter key, JSON pointer).
#pragma once

#include <string>
#include <vector>

namespace pf {

struct Problem {
    std::string node_id;       // empty for graph-level problems
    std::string key;           // port or parameter key, if any
    std::string json_pointer;  // e.g. "/nodes/3/params/value"; empty when not from a file
    std::string message;

    // "node 'iso', parameter 'value' (/nodes/3/params/value): expected a number, got a string"
    std::string format() const;
};

using Problems = std::vector<Problem>;

}  // namespace pf
