#include "core/graph.hpp"

#include <algorithm>
#include <map>
#include <set>

namespace pf {

const NodeInstance* Graph::find(std::string_view id) const {
    for (const auto& n : nodes)
        if (n.id == id) return &n;
    return nullptr;
}

NodeInstance* Graph::find(std::string_view id) {
    for (auto& n : nodes)
        if (n.id == id) return &n;
    return nullptr;
}

std::vector<const Link*> Graph::links_into(std::string_view id) const {
    std::vector<const Link*> out;
    for (const auto& l : links)
        if (l.to.node == id) out.push_back(&l);
    return out;
}

std::vector<std::string> Graph::sinks() const {
    std::set<std::string, std::less<>> producers;
    for (const auto& l : links) producers.insert(l.from.node);
    std::vector<std::string> out;
    for (const auto& n : nodes)
        if (!producers.count(n.id)) out.push_back(n.id);
    return out;
}

std::vector<std::string> Graph::ancestors_of(const std::vector<std::string>& targets) const {
    std::map<std::string_view, std::vector<std::string_view>, std::less<>> upstream;
    for (const auto& l : links) upstream[l.to.node].push_back(l.from.node);
    std::set<std::string_view, std::less<>> needed;
    std::vector<std::string_view> stack(targets.begin(), targets.end());
    while (!stack.empty()) {
        std::string_view id = stack.back();
        stack.pop_back();
        if (!needed.insert(id).second) continue;
        if (auto it = upstream.find(id); it != upstream.end())
            for (std::string_view from : it->second)
                if (!needed.count(from)) stack.push_back(from);
    }
    std::vector<std::string> out;
    for (const auto& n : nodes)
        if (needed.count(n.id)) out.push_back(n.id);
    return out;
}

bool Graph::same_nodes(const Graph& o) const {
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        const auto& a = nodes[i];
        const auto& b = o.nodes[i];
        if (a.id != b.id || a.type != b.type || a.params != b.params) return false;
        // Deep: two graphs that differ only inside a group are different graphs.
        if (bool(a.subgraph) != bool(b.subgraph)) return false;
        if (a.subgraph && a.subgraph != b.subgraph && !(*a.subgraph == *b.subgraph)) return false;
    }
    return true;
}

bool is_valid_node_id(std::string_view id) {
    if (id.empty() || id.size() > 128) return false;
    auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
    auto digit = [](char c) { return c >= '0' && c <= '9'; };
    if (!alpha(id[0])) return false;
    return std::all_of(id.begin(), id.end(), [&](char c) { return alpha(c) || digit(c) || c == '-'; });
}

bool is_valid_key(std::string_view key) {
    if (key.empty()) return false;
    auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
    auto digit = [](char c) { return c >= '0' && c <= '9'; };
    if (!alpha(key[0])) return false;
    return std::all_of(key.begin(), key.end(), [&](char c) { return alpha(c) || digit(c); });
}

std::optional<Endpoint> parse_endpoint(std::string_view text) {
    auto dot = text.find('.');
    if (dot == std::string_view::npos || dot == 0 || dot + 1 >= text.size()) return std::nullopt;
    return Endpoint{std::string(text.substr(0, dot)), std::string(text.substr(dot + 1))};
}

}  // namespace pf
