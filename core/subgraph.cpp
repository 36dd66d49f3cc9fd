#include "core/subgraph.hpp"

#include <optional>
#include <set>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include "core/graph_json.hpp"

namespace pf {

namespace {

constexpr const char* kSeparator = "__";
// A file cannot nest groups this deep (the parser stops at kMaxGraphJsonDepth); a graph built in
// code could, and the recursion below must stay off the end of the stack.
constexpr int kMaxNesting = kMaxGraphJsonDepth;

enum class Side { Into, From };  // a link's target (exposed inputs) or its source (exposed outputs)

const std::map<std::string, Endpoint>& exposed(const Subgraph& s, Side side) {
    return side == Side::Into ? s.inputs : s.outputs;
}
const char* port_noun(Side side) { return side == Side::Into ? "input" : "output"; }
std::string text_of(const Endpoint& e) { return e.node + "." + e.key; }

std::string names_of(const std::map<std::string, Endpoint>& ports) {
    std::string list;
    for (const auto& [name, ep] : ports) list += (list.empty() ? "" : ", ") + name;
    return list.empty() ? " (it exposes none)" : " (exposed: " + list + ")";
}

// One graph level's nodes by id (the first of each) and how many nodes use each id.
struct Level {
    std::unordered_map<std::string_view, const NodeInstance*> by_id;
    std::unordered_map<std::string_view, int> uses;
};

class Flattener {
public:
    explicit Flattener(Problems& problems) : problems_(problems) {}

    Graph out;
    std::vector<std::string> pointers;  // per node of out: where it is in the file

    void flatten(const Graph& g, const std::string& prefix, const std::string& ptr, int depth) {
        const Level& lv = level(g);
        for (std::size_t i = 0; i < g.nodes.size(); ++i) {
            const NodeInstance& n = g.nodes[i];
            const std::string id = prefix + n.id;
            const std::string node_ptr = ptr + "/nodes/" + std::to_string(i);
            if (!n.subgraph) {
                out.nodes.push_back(NodeInstance{id, n.type, n.params});
                pointers.push_back(node_ptr);
                continue;
            }
            // Once dissolved the group's id is gone, so validation could not see the clash.
            if (lv.uses.at(n.id) > 1)
                problem(id, {}, node_ptr,
                        "node id '" + n.id + "' is used by this group and another node, so links to it are ambiguous");
            if (depth >= kMaxNesting) {
                problem(id, {}, node_ptr, "groups nested deeper than " + std::to_string(kMaxNesting) + " levels");
                continue;
            }
            check_exposed(n, id, node_ptr);
            flatten(n.subgraph->body, id + kSeparator, node_ptr + "/subgraph", depth + 1);
        }
        for (std::size_t i = 0; i < g.links.size(); ++i) {
            const Link& l = g.links[i];
            const std::string link_ptr = ptr + "/links/" + std::to_string(i);
            auto from = resolve(g, prefix, l.from, Side::From, &link_ptr, depth);
            auto to = resolve(g, prefix, l.to, Side::Into, &link_ptr, depth);
            if (from && to) out.links.push_back(Link{std::move(*from), std::move(*to)});
        }
    }

    // Renaming can make two nodes share an id ("g__a" outside and "a" in group g). Plain
    // duplicates among top-level nodes are left to validation, which reports them already.
    void check_collisions() {
        std::unordered_map<std::string_view, std::size_t> first;
        auto renamed = [&](std::size_t k) { return pointers[k].find("/subgraph/") != std::string::npos; };
        for (std::size_t k = 0; k < out.nodes.size(); ++k) {
            auto [it, fresh] = first.emplace(out.nodes[k].id, k);
            if (!fresh && (renamed(k) || renamed(it->second)))
                problem(out.nodes[k].id, {}, pointers[k],
                        "after flattening groups, node id '" + out.nodes[k].id + "' names two nodes (" +
                            pointers[it->second] + " and " + pointers[k] + ")");
        }
    }

private:
    void problem(std::string node, std::string key, std::string ptr, std::string message) {
        problems_.push_back(Problem{std::move(node), std::move(key), std::move(ptr), std::move(message)});
    }

    const Level& level(const Graph& g) {
        auto [it, fresh] = levels_.try_emplace(&g);
        if (fresh)
            for (const auto& n : g.nodes) {
                it->second.by_id.emplace(n.id, &n);
                ++it->second.uses[n.id];
            }
        return it->second;
    }

    // Every exposed port must name an inner node (and, for an inner group, one of its ports);
    // checked once per declaration here, so resolve() reports only the outside link's own fault.
    void check_exposed(const NodeInstance& group, const std::string& id, const std::string& node_ptr) {
        const Level& body = level(group.subgraph->body);
        for (Side side : {Side::Into, Side::From}) {
            const char* noun = port_noun(side);
            for (const auto& [name, ep] : exposed(*group.subgraph, side)) {
                const std::string ptr = node_ptr + "/subgraph/" + noun + "s/" + name;
                if (!is_valid_key(name))
                    problem(id, name, ptr,
                            std::string("exposed ") + noun + " name '" + name +
                                "' is not a valid key ([A-Za-z_][A-Za-z0-9_]*)");
                auto it = body.by_id.find(ep.node);
                if (it == body.by_id.end()) {
                    problem(id, name, ptr,
                            std::string("exposed ") + noun + " '" + name + "' is '" + text_of(ep) + "', but group '" +
                                id + "' has no node '" + ep.node + "'");
                    continue;
                }
                if (it->second->subgraph && !exposed(*it->second->subgraph, side).count(ep.key))
                    problem(id, name, ptr,
                            std::string("exposed ") + noun + " '" + name + "' is '" + text_of(ep) +
                                "', but the inner group '" + ep.node + "' exposes no " + noun + " '" + ep.key + "'" +
                                names_of(exposed(*it->second->subgraph, side)));
            }
        }
    }

    // The flattened endpoint of `e`, an endpoint at level `g` whose nodes get `prefix`. Unknown
    // nodes stay as they are, for validation to name; nullopt when `e` goes through a port its
    // group does not expose (reported with `link_ptr` when given, else by check_exposed).
    std::optional<Endpoint> resolve(const Graph& g, const std::string& prefix, const Endpoint& e, Side side,
                                    const std::string* link_ptr, int depth) {
        const Level& lv = level(g);
        auto it = lv.by_id.find(e.node);
        if (it == lv.by_id.end() || !it->second->subgraph) return Endpoint{prefix + e.node, e.key};
        const NodeInstance& group = *it->second;
        const auto& ports = exposed(*group.subgraph, side);
        auto port = ports.find(e.key);
        if (port == ports.end()) {
            if (link_ptr)
                problem(prefix + group.id, e.key, *link_ptr,
                        std::string("link ") + (side == Side::Into ? "to" : "from") + " '" + text_of(e) + "': group '" +
                            prefix + group.id + "' exposes no " + port_noun(side) + " '" + e.key + "'" +
                            names_of(ports));
            return std::nullopt;
        }
        if (depth >= kMaxNesting) return std::nullopt;  // reported by flatten()
        return resolve(group.subgraph->body, prefix + group.id + kSeparator, port->second, side, nullptr, depth + 1);
    }

    Problems& problems_;
    std::unordered_map<const Graph*, Level> levels_;
};

// "<node>_<key>" as a valid key: a node id may hold '-', an exposed name may not.
std::string port_name(const Endpoint& e, const std::map<std::string, Endpoint>& taken) {
    std::string base = e.node + "_" + e.key;
    for (char& c : base)
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) c = '_';
    std::string name = base;
    for (int k = 2; taken.count(name); ++k) name = base + "_" + std::to_string(k);
    return name;
}

// The mean layout position of a body's nodes, in node order: group_nodes and ungroup_node sum in
// the same order, so an ungroup right after a group moves nothing, not even by one ulp.
std::optional<EditorPosition> mean_position(const std::vector<NodeInstance>& nodes,
                                            const std::map<std::string, EditorPosition>& layout) {
    double x = 0, y = 0;
    std::size_t count = 0;
    for (const auto& n : nodes)
        if (auto it = layout.find(n.id); it != layout.end()) {
            x += it->second.x;
            y += it->second.y;
            ++count;
        }
    if (count == 0) return std::nullopt;
    return EditorPosition{x / static_cast<double>(count), y / static_cast<double>(count)};
}

}  // namespace

bool has_subgraphs(const Graph& g) {
    for (const auto& n : g.nodes)
        if (n.subgraph) return true;
    return false;
}

Graph flatten_subgraphs(const Graph& g, Problems& problems) {
    if (!has_subgraphs(g)) return g;
    Flattener f(problems);
    f.flatten(g, "", "", 0);
    f.check_collisions();
    Graph out = std::move(f.out);
    out.metadata_json = g.metadata_json;
    out.view_state_json = g.view_state_json;
    out.base_dir = g.base_dir;
    std::unordered_set<std::string_view> groups;
    for (const auto& n : g.nodes)
        if (n.subgraph) groups.insert(n.id);
    for (const auto& [id, pos] : g.layout)
        if (!groups.count(id)) out.layout.emplace(id, pos);
    return out;
}

std::vector<std::string> flattened_node_pointers(const Graph& g) {
    std::vector<std::string> pointers;
    if (!has_subgraphs(g)) {
        for (std::size_t i = 0; i < g.nodes.size(); ++i) pointers.push_back("/nodes/" + std::to_string(i));
        return pointers;
    }
    Problems ignored;  // flatten_subgraphs reports them
    Flattener f(ignored);
    f.flatten(g, "", "", 0);
    return std::move(f.pointers);
}

void point_into_file(Problems& problems, const std::vector<std::string>& node_pointers) {
    static constexpr std::string_view kNodes = "/nodes/";
    for (auto& p : problems) {
        const std::string& ptr = p.json_pointer;
        if (ptr.compare(0, kNodes.size(), kNodes) != 0) continue;
        std::size_t end = kNodes.size(), index = 0;
        while (end < ptr.size() && ptr[end] >= '0' && ptr[end] <= '9' && end < kNodes.size() + 18)
            index = index * 10 + static_cast<std::size_t>(ptr[end++] - '0');
        if (end == kNodes.size() || (end < ptr.size() && ptr[end] != '/') || index >= node_pointers.size()) continue;
        p.json_pointer = node_pointers[index] + ptr.substr(end);
    }
}

Graph group_nodes(const Graph& g, const std::vector<std::string>& ids, const std::string& group_id) {
    if (ids.empty()) throw std::invalid_argument("group_nodes: no nodes to group");
    std::unordered_set<std::string_view> present;
    for (const auto& n : g.nodes) present.insert(n.id);
    std::set<std::string, std::less<>> members;
    for (const auto& id : ids) {
        if (!present.count(id)) throw std::invalid_argument("group_nodes: no node '" + id + "' in the graph");
        if (!members.insert(id).second) throw std::invalid_argument("group_nodes: node '" + id + "' is listed twice");
    }
    if (!is_valid_node_id(group_id))
        throw std::invalid_argument("group_nodes: '" + group_id + "' is not a valid node id ([A-Za-z_][A-Za-z0-9_-]*)");
    if (present.count(group_id))
        throw std::invalid_argument("group_nodes: a node '" + group_id + "' is already in the graph");

    auto sub = std::make_shared<Subgraph>();
    Graph out;
    out.metadata_json = g.metadata_json;
    out.view_state_json = g.view_state_json;
    out.base_dir = g.base_dir;
    std::optional<std::size_t> group_index;
    for (const auto& n : g.nodes) {
        if (!members.count(n.id)) {
            out.nodes.push_back(n);
            continue;
        }
        sub->body.nodes.push_back(n);
        if (!group_index) {
            group_index = out.nodes.size();
            out.nodes.push_back(NodeInstance{group_id, kSubgraphType, {}});
        }
    }

    std::map<Endpoint, std::string> input_of, output_of;  // inner endpoint -> its exposed name
    for (const auto& l : g.links) {
        const bool from_inside = members.count(l.from.node) > 0, to_inside = members.count(l.to.node) > 0;
        if (from_inside && to_inside) {
            sub->body.links.push_back(l);
        } else if (to_inside) {
            auto [it, fresh] = input_of.try_emplace(l.to);
            if (fresh) {
                it->second = port_name(l.to, sub->inputs);
                sub->inputs.emplace(it->second, l.to);
            }
            out.links.push_back(Link{l.from, Endpoint{group_id, it->second}});
        } else if (from_inside) {
            auto [it, fresh] = output_of.try_emplace(l.from);
            if (fresh) {
                it->second = port_name(l.from, sub->outputs);
                sub->outputs.emplace(it->second, l.from);
            }
            out.links.push_back(Link{Endpoint{group_id, it->second}, l.to});
        } else {
            out.links.push_back(l);
        }
    }

    for (const auto& [id, pos] : g.layout) (members.count(id) ? sub->body.layout : out.layout).emplace(id, pos);
    if (auto mean = mean_position(sub->body.nodes, sub->body.layout)) out.layout[group_id] = *mean;
    out.nodes[*group_index].subgraph = std::move(sub);
    return out;
}

Graph ungroup_node(const Graph& g, const std::string& group_id) {
    const NodeInstance* group = g.find(group_id);
    if (!group) throw std::invalid_argument("ungroup_node: no node '" + group_id + "' in the graph");
    if (!group->subgraph)
        throw std::invalid_argument("ungroup_node: node '" + group_id + "' (" + group->type + ") is not a Subgraph");
    const std::shared_ptr<const Subgraph> keep = group->subgraph;  // `group` points into g; this outlives edits
    const Subgraph& sub = *keep;

    std::unordered_set<std::string> used;
    for (const auto& n : g.nodes)
        if (&n != group) used.insert(n.id);
    std::vector<std::string> new_ids;
    std::map<std::string, std::string, std::less<>> renamed;  // inner id -> its id outside
    for (const auto& n : sub.body.nodes) {
        std::string id = n.id;
        for (int k = 2; used.count(id); ++k) id = n.id + "_" + std::to_string(k);
        used.insert(id);
        renamed.emplace(n.id, id);
        new_ids.push_back(std::move(id));
    }
    auto rename = [&](const Endpoint& e) {
        auto it = renamed.find(e.node);
        return it == renamed.end() ? e : Endpoint{it->second, e.key};
    };
    auto through = [&](const Endpoint& e, Side side) {
        const auto& ports = exposed(sub, side);
        auto port = ports.find(e.key);
        const std::string link = std::string("ungroup_node: link ") + (side == Side::Into ? "to" : "from") + " '" +
                                 text_of(e) + "': ";
        if (port == ports.end())
            throw std::invalid_argument(link + "group '" + group_id + "' exposes no " + port_noun(side) + " '" +
                                        e.key + "'");
        if (!renamed.count(port->second.node))
            throw std::invalid_argument(link + "its exposed " + port_noun(side) + " is '" + text_of(port->second) +
                                        "', not a node of the group");
        return rename(port->second);
    };

    Graph out;
    out.metadata_json = g.metadata_json;
    out.view_state_json = g.view_state_json;
    out.base_dir = g.base_dir;
    for (const auto& n : g.nodes) {
        if (&n != group) {
            out.nodes.push_back(n);
            continue;
        }
        for (std::size_t i = 0; i < sub.body.nodes.size(); ++i) {
            NodeInstance inner = sub.body.nodes[i];
            inner.id = new_ids[i];
            out.nodes.push_back(std::move(inner));
        }
    }
    for (const auto& l : g.links)
        out.links.push_back(Link{l.from.node == group_id ? through(l.from, Side::From) : l.from,
                                 l.to.node == group_id ? through(l.to, Side::Into) : l.to});
    for (const auto& l : sub.body.links) out.links.push_back(Link{rename(l.from), rename(l.to)});

    for (const auto& [id, pos] : g.layout)
        if (id != group_id) out.layout.emplace(id, pos);
    // The editor may have moved the group since it was made: its body moves with it.
    EditorPosition shift;
    if (auto at = g.layout.find(group_id); at != g.layout.end())
        if (auto mean = mean_position(sub.body.nodes, sub.body.layout))
            shift = EditorPosition{at->second.x - mean->x, at->second.y - mean->y};
    for (const auto& [id, pos] : sub.body.layout)
        if (auto it = renamed.find(id); it != renamed.end())
            out.layout[it->second] = shift == EditorPosition{} ? pos : EditorPosition{pos.x + shift.x, pos.y + shift.y};
    return out;
}

}  // namespace pf
