// The graph as inert data: node instances with stable ids, their literal parameter values and
// links. Loading, editing and validation work on this; the Executor runs it and never edits it.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/value.hpp"

namespace pf {

struct Subgraph;

// The reserved node type of a group: its body is inline (NodeInstance::subgraph), and
// flatten_subgraphs (core/subgraph.hpp) dissolves it before validation and execution.
inline constexpr const char* kSubgraphType = "Subgraph";

struct NodeInstance {
    std::string id;    // stable; [A-Za-z_][A-Za-z0-9_-]*
    std::string type;  // NodeDecl::type
    std::map<std::string, Value> params;  // only the values the graph sets; the rest take defaults
    // The body of a node of type "Subgraph"; null for every other node. Shared and immutable so
    // that copying a graph (the editor's undo snapshots) does not copy whole bodies.
    std::shared_ptr<const Subgraph> subgraph = nullptr;
};

// "node.port" on both ends; the target is an input port or a parameter of the target node.
struct Endpoint {
    std::string node;
    std::string key;
    bool operator==(const Endpoint&) const = default;
    auto operator<=>(const Endpoint&) const = default;
};

struct Link {
    Endpoint from;
    Endpoint to;
    bool operator==(const Link&) const = default;
};

struct EditorPosition {
    double x = 0.0;
    double y = 0.0;
    bool operator==(const EditorPosition&) const = default;
};

class Graph {
public:
    std::vector<NodeInstance> nodes;
    std::vector<Link> links;
    std::map<std::string, EditorPosition> layout;  // editor view state, by node id
    std::string metadata_json = "{}";  // free-form "metadata" object, kept verbatim (compact JSON)
    // The node editor's view (zoom, pan, shown outputs, camera): compact JSON saved as
    // layout["@view"] ("@" is never a node id); the headless run ignores it. "" = none.
    std::string view_state_json;
    std::filesystem::path base_dir;    // folder of the graph file: relative input paths start here

    const NodeInstance* find(std::string_view id) const;
    NodeInstance* find(std::string_view id);
    // Links arriving at node `id`.
    std::vector<const Link*> links_into(std::string_view id) const;
    // Nodes whose outputs nothing in the graph consumes.
    std::vector<std::string> sinks() const;
    // `targets` and everything upstream of them, in graph order.
    std::vector<std::string> ancestors_of(const std::vector<std::string>& targets) const;

    bool operator==(const Graph& o) const {
        return nodes.size() == o.nodes.size() && same_nodes(o) && links == o.links &&
               layout == o.layout && metadata_json == o.metadata_json &&
               view_state_json == o.view_state_json;
    }

private:
    bool same_nodes(const Graph& o) const;
};

// A group: a graph inside a node, and the ports it shows outside. Outside links name them
// "group.NAME": into an exposed input (an inner input port or parameter), from an exposed output.
struct Subgraph {
    Graph body;  // nodes, links and layout; body.metadata_json and base_dir are unused
    std::map<std::string, Endpoint> inputs;   // NAME -> inner "node.key" (input port or parameter)
    std::map<std::string, Endpoint> outputs;  // NAME -> inner "node.port"
    bool operator==(const Subgraph& o) const { return body == o.body && inputs == o.inputs && outputs == o.outputs; }
};

bool is_valid_node_id(std::string_view id);

// Whether `key` can name a port, parameter or exposed subgraph port: [A-Za-z_][A-Za-z0-9_]*.
bool is_valid_key(std::string_view key);

// Parses "node.key" into an endpoint; nullopt when there is no dot or either side is empty.
std::optional<Endpoint> parse_endpoint(std::string_view text);

}  // namespace pf
