// Subgraphs (node groups): dissolving them for a run, and making and undoing them in the editor.
// The graph file keeps groups (core/graph_json.hpp); validation and the Executor see only the
// flattened graph, whose inner nodes are named "<group>__<inner>" ("a__b__c" when nested).
#pragma once

#include <string>
#include <vector>

#include "core/graph.hpp"
#include "core/problems.hpp"

namespace pf {

// Whether any node of `g` (top level) is a group.
bool has_subgraphs(const Graph& g);

// `g` with every group dissolved, recursively: inner nodes renamed "<group>__<inner>", links
// through exposed ports rerouted to the inner endpoints (an exposed output may feed many links),
// parameters, metadata and base_dir kept, layout kept for the top-level ordinary nodes only.
// Inner nodes take their group's place in node order. Adds a problem (node id and key, JSON
// pointer into the file) for: an exposed port naming an unknown inner node or an undeclared port
// of an inner group, an invalid exposed name, a link to or from a name the group does not expose,
// a group whose id another node at its level also uses, and node ids that collide after renaming.
// A graph without groups comes back equal.
Graph flatten_subgraphs(const Graph& g, Problems& problems);

// The JSON pointer, in the file `g` was loaded from, of each node of flatten_subgraphs(g), in its
// order: "/nodes/2/subgraph/nodes/1" for the second inner node of the third top-level node.
std::vector<std::string> flattened_node_pointers(const Graph& g);

// Validation of a flattened graph points at nodes by their index there ("/nodes/5/params/x");
// this rewrites those pointers to where the node is in the file, from flattened_node_pointers.
// Pointers outside "/nodes/<i>" and indices past the list (an empty list) stay as they are.
void point_into_file(Problems& problems, const std::vector<std::string>& node_pointers);

// `g` with the nodes `ids` (and the links among them) moved into a new group `group_id`, placed
// in node order where the first of them was and at the mean of their layout positions (the body
// keeps their positions). Each link crossing the boundary goes through an exposed port: an inbound
// link through the input "<node>_<key>" of its inner endpoint, an outbound link through the output
// "<node>_<port>" (one per inner output, however many links it feeds); '-' in a node id becomes
// '_' and a name already taken gets "_2", "_3"... Throws std::invalid_argument for an empty list,
// an unknown or repeated id, and a group_id that is not a valid node id or is already used.
Graph group_nodes(const Graph& g, const std::vector<std::string>& ids, const std::string& group_id);

// The inverse of group_nodes: the inner nodes take the group's place in node order (their ids
// kept; one that an outer node already uses gets "_2", "_3"...), links through exposed ports
// go straight to the inner endpoints, and the body's layout comes back, moved by however far the
// group was moved from the mean of its body. Throws std::invalid_argument for an unknown id, a node
// that is not a group, and an outside link through a port the group does not expose or whose
// inner endpoint names no node of the group (exposed ports no link uses just go with the group).
Graph ungroup_node(const Graph& g, const std::string& group_id);

}  // namespace pf
