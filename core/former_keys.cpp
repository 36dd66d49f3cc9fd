#include "core/former_keys.hpp"

#include <map>
#include <memory>

#include "core/subgraph.hpp"

namespace pf {
namespace {

std::string warning(const std::string& node, const std::string& type, const char* what, const std::string& old_key,
                    const std::string& key) {
    return "node '" + node + "' (" + type + "): " + what + " '" + old_key + "' is now '" + key +
           "'; the old key still works (save the graph to update it)";
}

// The current key of what `key` names at the input side of `d` (an input port or a parameter),
// or "" when `key` is current or unknown.
std::string renamed_input(const NodeDecl& d, const std::string& key, const char*& what) {
    if (d.find_input(key) || d.find_param(key)) return {};
    if (const PortDecl* p = d.find_input_by_any_key(key)) {
        what = "input";
        return p->key;
    }
    if (const ParamDecl* p = d.find_param_by_any_key(key)) {
        what = "parameter";
        return p->key;
    }
    return {};
}

std::string renamed_output(const NodeDecl& d, const std::string& key) {
    if (d.find_output(key)) return {};
    const PortDecl* p = d.find_output_by_any_key(key);
    return p ? p->key : std::string();
}

void rename_in(Graph& g, const NodeRegistry& registry, const std::string& prefix, std::vector<std::string>& warnings) {
    std::map<std::string, const NodeType*, std::less<>> types;
    for (NodeInstance& n : g.nodes) {
        if (n.subgraph) {
            auto body = std::make_shared<Subgraph>(*n.subgraph);
            const std::size_t before = warnings.size();
            rename_in(body->body, registry, prefix + n.id + "/", warnings);
            for (auto& [name, end] : body->inputs) {
                const NodeInstance* inner = body->body.find(end.node);
                const NodeType* t = inner ? registry.find(inner->type) : nullptr;
                const char* what = "";
                if (t)
                    if (std::string key = renamed_input(t->decl, end.key, what); !key.empty()) {
                        warnings.push_back(warning(prefix + n.id + "/" + end.node, inner->type, what, end.key, key));
                        end.key = key;
                    }
            }
            for (auto& [name, end] : body->outputs) {
                const NodeInstance* inner = body->body.find(end.node);
                const NodeType* t = inner ? registry.find(inner->type) : nullptr;
                if (t)
                    if (std::string key = renamed_output(t->decl, end.key); !key.empty()) {
                        warnings.push_back(warning(prefix + n.id + "/" + end.node, inner->type, "output", end.key, key));
                        end.key = key;
                    }
            }
            if (warnings.size() != before) n.subgraph = std::move(body);  // bodies are shared: a new one
            continue;
        }
        const NodeType* t = registry.find(n.type);
        types.emplace(n.id, t);
        if (!t) continue;
        for (auto it = n.params.begin(); it != n.params.end();) {
            const ParamDecl* pd = t->decl.find_param(it->first) ? nullptr : t->decl.find_param_by_any_key(it->first);
            if (!pd || n.params.count(pd->key)) {  // current, unknown, or both keys given: validation says
                ++it;
                continue;
            }
            warnings.push_back(warning(prefix + n.id, n.type, "parameter", it->first, pd->key));
            n.params.emplace(pd->key, std::move(it->second));
            it = n.params.erase(it);
        }
    }
    for (Link& l : g.links) {
        if (auto to = types.find(l.to.node); to != types.end() && to->second) {
            const char* what = "";
            if (std::string key = renamed_input(to->second->decl, l.to.key, what); !key.empty()) {
                warnings.push_back(warning(prefix + l.to.node, to->second->decl.type, what, l.to.key, key));
                l.to.key = key;
            }
        }
        if (auto from = types.find(l.from.node); from != types.end() && from->second)
            if (std::string key = renamed_output(from->second->decl, l.from.key); !key.empty()) {
                warnings.push_back(warning(prefix + l.from.node, from->second->decl.type, "output", l.from.key, key));
                l.from.key = key;
            }
    }
}

}  // namespace

std::vector<std::string> rename_former_keys(Graph& graph, const NodeRegistry& registry) {
    std::vector<std::string> warnings;
    rename_in(graph, registry, "", warnings);
    return warnings;
}

}  // namespace pf
