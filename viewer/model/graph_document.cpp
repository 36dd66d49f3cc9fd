#include "viewer/model/graph_document.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <stdexcept>

#include "core/former_keys.hpp"
#include "core/graph_json.hpp"
#include "core/subgraph.hpp"
#include "core/validate.hpp"

namespace pf::editor {

namespace {

std::string endpoint_text(const Endpoint& e) { return e.node + "." + e.key; }

// "VolumeRender" -> "volume_render": ids read like the rest of a hand-written graph.
std::string id_stem(const std::string& type) {
    std::string out;
    for (std::size_t i = 0; i < type.size(); ++i) {
        unsigned char c = static_cast<unsigned char>(type[i]);
        if (std::isupper(c)) {
            bool boundary = i > 0 && (std::islower(static_cast<unsigned char>(type[i - 1])) ||
                                      (i + 1 < type.size() && std::islower(static_cast<unsigned char>(type[i + 1])) &&
                                       std::isupper(static_cast<unsigned char>(type[i - 1]))));
            if (boundary) out += '_';
            out += static_cast<char>(std::tolower(c));
        } else if (std::isalnum(c) || c == '_') {
            out += static_cast<char>(c);
        } else {
            out += '_';
        }
    }
    if (out.empty() || std::isdigit(static_cast<unsigned char>(out[0]))) out = "node_" + out;
    return out;
}

// The stem of an id that already carries a counter ("iso_3" -> "iso"), so copies count on.
std::string strip_counter(const std::string& id) {
    auto pos = id.find_last_of('_');
    if (pos == std::string::npos || pos + 1 == id.size() || pos == 0) return id;
    for (std::size_t i = pos + 1; i < id.size(); ++i)
        if (!std::isdigit(static_cast<unsigned char>(id[i]))) return id;
    return id.substr(0, pos);
}

std::string problem_key(const Problem& p) { return p.node_id + "\x1f" + p.key + "\x1f" + p.message; }

// Problems of a graph whose subgraphs are flattened first (validation knows only registered types).
Problems graph_problems(const Graph& g, const NodeRegistry& registry) {
    if (!has_subgraphs(g)) return validate_graph(g, registry);
    Problems problems;
    Graph flat = flatten_subgraphs(g, problems);
    if (!problems.empty()) return problems;
    return validate_graph(flat, registry);
}

}  // namespace

GraphDocument::GraphDocument(const NodeRegistry& registry, Graph graph)
    : registry_(registry), graph_(std::move(graph)), saved_graph_(graph_) {}

template <class F>
EditResult GraphDocument::apply(const std::string& name, F&& edit) {
    Graph next = graph_;
    EditResult r = edit(next);
    if (!r.ok) return r;
    if (next == graph_) return r;  // nothing changed: no undo step
    commit(name, std::move(graph_), std::move(next));
    return r;
}

void GraphDocument::commit(const std::string& name, Graph before, Graph after) {
    graph_ = std::move(after);
    ++revision_;
    if (gesture_depth_ > 0) {
        if (!gesture_) gesture_ = Step{name, std::move(before)};
        return;
    }
    undo_.push_back(Step{name, std::move(before)});
    if (undo_.size() > kUndoDepth) undo_.erase(undo_.begin());
    redo_.clear();
}

void GraphDocument::begin_gesture(std::string name) {
    if (gesture_depth_++ == 0) gesture_.reset();
    (void)name;  // the step takes the name of the first command in it ("Set node.key"), which says more
}

void GraphDocument::end_gesture() {
    if (gesture_depth_ == 0) return;
    if (--gesture_depth_ > 0) return;
    if (gesture_ && !(gesture_->before == graph_)) {
        undo_.push_back(std::move(*gesture_));
        if (undo_.size() > kUndoDepth) undo_.erase(undo_.begin());
        redo_.clear();
    }
    gesture_.reset();
}

const std::string& GraphDocument::undo_name() const {
    static const std::string none;
    return undo_.empty() ? none : undo_.back().name;
}

const std::string& GraphDocument::redo_name() const {
    static const std::string none;
    return redo_.empty() ? none : redo_.back().name;
}

bool GraphDocument::undo() {
    if (gesture_depth_ > 0) end_gesture();  // an undo in the middle of a drag ends the drag first
    if (undo_.empty()) return false;
    Step s = std::move(undo_.back());
    undo_.pop_back();
    std::string view = graph_.view_state_json;  // the view is not part of the history
    redo_.push_back(Step{s.name, std::move(graph_)});
    graph_ = std::move(s.before);
    graph_.view_state_json = std::move(view);
    ++revision_;
    return true;
}

bool GraphDocument::redo() {
    if (redo_.empty()) return false;
    Step s = std::move(redo_.back());
    redo_.pop_back();
    std::string view = graph_.view_state_json;
    undo_.push_back(Step{s.name, std::move(graph_)});
    graph_ = std::move(s.before);
    graph_.view_state_json = std::move(view);
    ++revision_;
    return true;
}

std::string GraphDocument::unique_id(const std::string& stem) const {
    std::set<std::string, std::less<>> used;
    for (const auto& n : graph_.nodes) used.insert(n.id);
    if (!used.count(stem)) return stem;
    for (int i = 2;; ++i) {
        std::string id = stem + "_" + std::to_string(i);
        if (!used.count(id)) return id;
    }
}

Problems GraphDocument::problems() const { return graph_problems(graph_, registry_); }

EditResult GraphDocument::add_node(const std::string& type, EditorPosition position) {
    if (!registry_.find(type)) return EditResult::refused("unknown node type '" + type + "'");
    return apply("Add " + type, [&](Graph& g) {
        NodeInstance n;
        n.id = unique_id(id_stem(type));
        n.type = type;
        g.layout[n.id] = position;
        EditResult r;
        r.new_ids.push_back(n.id);
        g.nodes.push_back(std::move(n));
        return r;
    });
}

EditResult GraphDocument::remove_nodes(const std::vector<std::string>& ids) {
    for (const auto& id : ids)
        if (!graph_.find(id)) return EditResult::refused("no node '" + id + "' to remove");
    std::set<std::string, std::less<>> gone(ids.begin(), ids.end());
    return apply(ids.size() == 1 ? "Delete " + ids[0] : "Delete " + std::to_string(ids.size()) + " nodes", [&](Graph& g) {
        std::erase_if(g.nodes, [&](const NodeInstance& n) { return gone.count(n.id) > 0; });
        std::erase_if(g.links, [&](const Link& l) { return gone.count(l.from.node) || gone.count(l.to.node); });
        for (const auto& id : ids) g.layout.erase(id);
        return EditResult{};
    });
}

std::string GraphDocument::connect_refusal(const Endpoint& from, const Endpoint& to) const {
    const NodeInstance* src = graph_.find(from.node);
    const NodeInstance* dst = graph_.find(to.node);
    if (!src) return "no node '" + from.node + "'";
    if (!dst) return "no node '" + to.node + "'";
    if (from.node == to.node) return "link " + endpoint_text(from) + " -> " + endpoint_text(to) + ": a node cannot feed itself";
    // Ports of a subgraph are its exposed names; of other nodes, the declaration's.
    if (src->subgraph) {
        if (!src->subgraph->outputs.count(from.key))
            return "node '" + from.node + "' has no output '" + from.key + "'";
    } else if (const NodeType* t = registry_.find(src->type); t && !t->decl.find_output(from.key)) {
        return "node '" + from.node + "' (" + src->type + ") has no output '" + from.key + "'";
    }
    if (dst->subgraph) {
        if (!dst->subgraph->inputs.count(to.key)) return "node '" + to.node + "' has no input '" + to.key + "'";
    } else if (const NodeType* t = registry_.find(dst->type); t && !t->decl.find_input(to.key) && !t->decl.find_param(to.key)) {
        return "node '" + to.node + "' (" + dst->type + ") has no input or parameter '" + to.key + "'";
    }
    // Everything else (types, physical dimensions, cycles) is what validation says of the graph
    // with the link: the one set of rules the CLI applies too. Problems the graph already has are
    // not this link's fault.
    Graph with = graph_;
    std::erase_if(with.links, [&](const Link& l) { return l.to == to; });
    Problems before_problems = graph_problems(with, registry_);
    with.links.push_back(Link{from, to});
    Problems after_problems = graph_problems(with, registry_);
    std::set<std::string> known;
    for (const auto& p : before_problems) known.insert(problem_key(p));
    for (const auto& p : after_problems) {
        if (known.count(problem_key(p))) continue;
        // A required input left unlinked elsewhere is not caused by this link; only messages about
        // the link itself, its target or a cycle are.
        bool about_link = p.message.find("link ") != std::string::npos || p.message.find("cycle") != std::string::npos ||
                          (p.node_id == to.node && p.key == to.key);
        if (about_link) return p.message;
    }
    return {};
}

EditResult GraphDocument::connect(const Endpoint& from, const Endpoint& to) {
    if (std::string why = connect_refusal(from, to); !why.empty()) return EditResult::refused(why);
    return apply("Connect " + endpoint_text(from) + " -> " + endpoint_text(to), [&](Graph& g) {
        std::erase_if(g.links, [&](const Link& l) { return l.to == to; });
        g.links.push_back(Link{from, to});
        return EditResult{};
    });
}

EditResult GraphDocument::disconnect(const Endpoint& to) {
    auto it = std::find_if(graph_.links.begin(), graph_.links.end(), [&](const Link& l) { return l.to == to; });
    if (it == graph_.links.end()) return EditResult::refused("nothing is linked into " + endpoint_text(to));
    return apply("Disconnect " + endpoint_text(to), [&](Graph& g) {
        std::erase_if(g.links, [&](const Link& l) { return l.to == to; });
        return EditResult{};
    });
}

EditResult GraphDocument::set_param(const std::string& node, const std::string& key, const Value& value) {
    const NodeInstance* n = graph_.find(node);
    if (!n) return EditResult::refused("no node '" + node + "'");
    const NodeType* t = registry_.find(n->type);
    const ParamDecl* pd = t ? t->decl.find_param(key) : nullptr;
    if (!pd) return EditResult::refused("node '" + node + "' (" + n->type + ") has no parameter '" + key + "'");
    if (std::string why = check_param_value(*pd, value); !why.empty())
        return EditResult::refused("node '" + node + "', parameter '" + key + "': " + why);
    Value stored = *coerce_plain(value, pd->type);
    return apply("Set " + node + "." + key, [&](Graph& g) {
        g.find(node)->params[key] = stored;
        return EditResult{};
    });
}

EditResult GraphDocument::reset_param(const std::string& node, const std::string& key) {
    const NodeInstance* n = graph_.find(node);
    if (!n) return EditResult::refused("no node '" + node + "'");
    return apply("Reset " + node + "." + key, [&](Graph& g) {
        g.find(node)->params.erase(key);
        return EditResult{};
    });
}

EditResult GraphDocument::move_nodes(const std::vector<std::string>& ids, double dx, double dy) {
    for (const auto& id : ids)
        if (!graph_.find(id)) return EditResult::refused("no node '" + id + "' to move");
    return apply("Move", [&](Graph& g) {
        for (const auto& id : ids) {
            EditorPosition& p = g.layout[id];
            p.x += dx;
            p.y += dy;
        }
        return EditResult{};
    });
}

EditResult GraphDocument::set_position(const std::string& node, EditorPosition position) {
    if (!graph_.find(node)) return EditResult::refused("no node '" + node + "' to move");
    return apply("Move", [&](Graph& g) {
        g.layout[node] = position;
        return EditResult{};
    });
}

EditResult GraphDocument::rename(const std::string& id, const std::string& new_id) {
    if (!graph_.find(id)) return EditResult::refused("no node '" + id + "' to rename");
    if (id == new_id) return EditResult{};
    if (!is_valid_node_id(new_id))
        return EditResult::refused("'" + new_id + "' is not a valid node id (a letter or _, then letters, digits, _ or -)");
    if (graph_.find(new_id)) return EditResult::refused("a node '" + new_id + "' already exists");
    return apply("Rename " + id + " to " + new_id, [&](Graph& g) {
        g.find(id)->id = new_id;
        for (auto& l : g.links) {
            if (l.from.node == id) l.from.node = new_id;
            if (l.to.node == id) l.to.node = new_id;
        }
        if (auto it = g.layout.find(id); it != g.layout.end()) {
            g.layout[new_id] = it->second;
            g.layout.erase(id);
        }
        return EditResult{};
    });
}

std::string GraphDocument::copy(const std::vector<std::string>& ids) const {
    std::set<std::string, std::less<>> chosen(ids.begin(), ids.end());
    Graph part;
    for (const auto& n : graph_.nodes)
        if (chosen.count(n.id)) part.nodes.push_back(n);
    for (const auto& l : graph_.links)
        if (chosen.count(l.from.node) && chosen.count(l.to.node)) part.links.push_back(l);
    for (const auto& [id, p] : graph_.layout)
        if (chosen.count(id)) part.layout[id] = p;
    return graph_to_json_text(part);
}

EditResult GraphDocument::paste(const std::string& json, double dx, double dy) {
    LoadResult loaded = graph_from_json_text(json, graph_.base_dir);
    if (!loaded.ok()) {
        std::string why = "the clipboard holds no plasmaflow graph: " + loaded.problems.front().format();
        if (loaded.problems.size() > 1) why += " (and " + std::to_string(loaded.problems.size() - 1) + " more)";
        return EditResult::refused(why);
    }
    if (loaded.graph.nodes.empty()) return EditResult::refused("the clipboard's graph has no nodes");
    rename_former_keys(loaded.graph, registry_);  // copied from a graph of an older version
    return apply("Paste", [&](Graph& g) {
        std::set<std::string, std::less<>> used;
        for (const auto& n : g.nodes) used.insert(n.id);
        std::map<std::string, std::string, std::less<>> renamed;
        EditResult r;
        for (auto n : loaded.graph.nodes) {
            std::string stem = strip_counter(n.id), id = n.id;
            for (int i = 2; used.count(id); ++i) id = stem + "_" + std::to_string(i);
            used.insert(id);
            renamed[n.id] = id;
            EditorPosition p{};
            if (auto it = loaded.graph.layout.find(n.id); it != loaded.graph.layout.end()) p = it->second;
            g.layout[id] = EditorPosition{p.x + dx, p.y + dy};
            n.id = id;
            r.new_ids.push_back(id);
            g.nodes.push_back(std::move(n));
        }
        for (auto l : loaded.graph.links) {
            auto f = renamed.find(l.from.node);
            auto t = renamed.find(l.to.node);
            if (f == renamed.end() || t == renamed.end()) continue;
            l.from.node = f->second;
            l.to.node = t->second;
            g.links.push_back(std::move(l));
        }
        return r;
    });
}

EditResult GraphDocument::duplicate(const std::vector<std::string>& ids, double dx, double dy) {
    for (const auto& id : ids)
        if (!graph_.find(id)) return EditResult::refused("no node '" + id + "' to duplicate");
    if (ids.empty()) return EditResult::refused("nothing selected to duplicate");
    EditResult r = paste(copy(ids), dx, dy);
    if (r.ok && !undo_.empty() && gesture_depth_ == 0) undo_.back().name = "Duplicate";
    return r;
}

EditResult GraphDocument::group(const std::vector<std::string>& ids, const std::string& group_id) {
    std::string id = group_id.empty() ? unique_id("group") : group_id;
    try {
        Graph grouped = group_nodes(graph_, ids, id);
        return apply("Group " + std::to_string(ids.size()) + " nodes", [&](Graph& g) {
            std::string view = g.view_state_json;
            g = std::move(grouped);
            g.view_state_json = std::move(view);
            EditResult r;
            r.new_ids.push_back(id);
            return r;
        });
    } catch (const std::invalid_argument& e) {
        return EditResult::refused(e.what());
    }
}

EditResult GraphDocument::ungroup(const std::string& group_id) {
    try {
        Graph flat = ungroup_node(graph_, group_id);
        return apply("Ungroup " + group_id, [&](Graph& g) {
            std::string view = g.view_state_json;
            g = std::move(flat);
            g.view_state_json = std::move(view);
            return EditResult{};
        });
    } catch (const std::invalid_argument& e) {
        return EditResult::refused(e.what());
    }
}

void GraphDocument::replace_graph(Graph graph, std::string step_name) {
    if (graph == graph_) return;
    commit(step_name, std::move(graph_), std::move(graph));
}

void GraphDocument::set_view_state(std::string compact_json) { graph_.view_state_json = std::move(compact_json); }

}  // namespace pf::editor
