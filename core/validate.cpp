#include "core/validate.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <string_view>
#include <optional>
#include <cstdint>
#include <unordered_map>

namespace pf {

namespace {

std::string range_text(const ParamDecl& d) {
    std::string lo = d.min ? plain_to_string(Value{*d.min}) : "-inf";
    std::string hi = d.max ? plain_to_string(Value{*d.max}) : "+inf";
    return "[" + lo + ", " + hi + "]";
}

bool in_range(const ParamDecl& d, double x) {
    if (std::isnan(x)) return false;
    if (d.min && x < *d.min) return false;
    if (d.max && x > *d.max) return false;
    return true;
}

std::string describe_type(const Value& v) {
    auto t = natural_type(v);
    return t ? std::string(value_type_name(*t)) : std::string("data");
}

// The parameters of a node as written (defaults applied, links not), for declaration hooks.
std::map<std::string, Value, std::less<>> literal_params(const NodeInstance& node, const NodeDecl& decl) {
    std::map<std::string, Value, std::less<>> params;
    for (const auto& pd : decl.params) params[pd.key] = literal_param_value(node, pd);
    return params;
}

}  // namespace

std::string check_param_value(const ParamDecl& decl, const Value& raw) {
    auto v = coerce_plain(raw, decl.type);
    if (!v)
        return "expected " + std::string(value_type_name(decl.type)) + ", got " + describe_type(raw) + " " +
               plain_to_string(raw);
    switch (decl.type) {
        case ValueType::Number: {
            double x = std::get<double>(*v);
            if (!std::isfinite(x)) return "value must be finite";
            if (!in_range(decl, x))
                return "value " + plain_to_string(*v) + " out of range " + range_text(decl) +
                       (decl.unit.empty() ? "" : " " + decl.unit);
            break;
        }
        case ValueType::Integer: {
            double x = static_cast<double>(std::get<std::int64_t>(*v));
            if (!in_range(decl, x)) return "value " + plain_to_string(*v) + " out of range " + range_text(decl);
            break;
        }
        case ValueType::Vec3:
        case ValueType::Int3: {
            auto c = coerce_plain(*v, ValueType::Vec3);
            const Vec3& a = std::get<Vec3>(*c);
            for (double x : a) {
                if (!std::isfinite(x)) return "components must be finite";
                if (!in_range(decl, x))
                    return "value " + plain_to_string(*v) + " has a component out of range " + range_text(decl) +
                           (decl.unit.empty() ? "" : " " + decl.unit);
            }
            break;
        }
        case ValueType::Enum: {
            const std::string& s = std::get<std::string>(*v);
            bool found = false;
            std::string list;
            for (const auto& o : decl.options) {
                found = found || o == s;
                list += (list.empty() ? "" : ", ") + o;
            }
            if (!found) return "'" + s + "' is not one of: " + list;
            break;
        }
        default:
            break;
    }
    return {};
}

Value literal_param_value(const NodeInstance& node, const ParamDecl& decl) {
    auto it = node.params.find(decl.key);
    const Value& raw = it == node.params.end() ? decl.default_value : it->second;
    if (is_empty(raw)) return {};
    auto v = coerce_plain(raw, decl.type);
    return v ? *v : Value{};
}

Problems check_output_paths(const Graph& graph, const NodeRegistry& registry, const std::filesystem::path& output_dir,
                            const std::vector<std::string>& only) {
    const std::set<std::string> checked(only.begin(), only.end());
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path root = fs::weakly_canonical(fs::absolute(output_dir), ec);
    Problems problems;
    for (std::size_t i = 0; i < graph.nodes.size(); ++i) {
        const NodeInstance& n = graph.nodes[i];
        const NodeType* t = registry.find(n.type);
        if (!t || (!checked.empty() && !checked.count(n.id))) continue;
        for (const auto& pd : t->decl.params) {
            if (pd.file_role != FileRole::Output) continue;
            const Value v = literal_param_value(n, pd);
            const auto* text = std::get_if<std::string>(&v);
            if (!text || text->empty()) continue;
            // weakly_canonical resolves the symlinks of the existing part and normalises the rest.
            const fs::path target = fs::weakly_canonical(root / fs::path(*text), ec);
            const fs::path rel = target.lexically_relative(root);
            if (!ec && !rel.empty() && *rel.begin() != ".." && rel != ".") continue;
            problems.push_back(Problem{n.id, pd.key, "/nodes/" + std::to_string(i) + "/params/" + pd.key,
                                       "writes '" + *text + "', which resolves to " + target.string() +
                                           ", outside the output folder " + root.string() +
                                           " (writers write only inside --out; --allow-writes-anywhere lifts this)"});
        }
    }
    return problems;
}

Problems validate_graph(const Graph& graph, const NodeRegistry& registry) {
    Problems problems;
    auto add = [&](std::string node, std::string key, std::string ptr, std::string msg) {
        problems.push_back(Problem{std::move(node), std::move(key), std::move(ptr), std::move(msg)});
    };
    // Everything below works on node positions and builds message text only for a problem: a
    // graph may have a million nodes (10^6 validate in about a second, bench_engine).
    const std::size_t count = graph.nodes.size();
    std::unordered_map<std::string_view, std::size_t> position;  // id -> first node with it
    position.reserve(count);
    const auto index_of = [&](const std::string& id) -> std::optional<std::size_t> {
        auto it = position.find(id);
        if (it == position.end()) return std::nullopt;
        return it->second;
    };

    // Nodes, their types and parameter values.
    std::vector<const NodeDecl*> decls(count, nullptr);
    for (std::size_t i = 0; i < count; ++i) {
        const NodeInstance& n = graph.nodes[i];
        const auto ptr = [i] { return "/nodes/" + std::to_string(i); };
        if (!is_valid_node_id(n.id))
            add(n.id, {}, ptr() + "/id",
                "invalid node id '" + n.id + "' (letters, digits, '_' and '-', starting with a letter or '_')");
        const bool first = position.emplace(n.id, i).second;
        if (!first) add(n.id, {}, ptr() + "/id", "duplicate node id '" + n.id + "'");
        const NodeType* type = registry.find(n.type);
        if (!type) {
            add(n.id, {}, ptr() + "/type", "unknown node type '" + n.type + "' (see `plasmaflow nodes`)");
            continue;
        }
        const NodeDecl& d = type->decl;
        if (first) decls[i] = &d;
        for (const auto& [key, value] : n.params) {
            const ParamDecl* pd = d.find_param(key);
            if (!pd) {
                std::string list;
                for (const auto& p : d.params) list += (list.empty() ? "" : ", ") + p.key;
                add(n.id, key, ptr() + "/params/" + key,
                    "unknown parameter '" + key + "' of " + n.type + " (parameters: " + list + ")");
                continue;
            }
            std::string why = check_param_value(*pd, value);
            if (!why.empty()) add(n.id, key, ptr() + "/params/" + key, why);
        }
    }

    // Links: endpoints exist, types are compatible, one link per input or parameter.
    // Output dimensions inferred by a node's hook (readers), computed once per node on demand.
    std::unordered_map<std::size_t, std::map<std::string, UnitDimension>> inferred;
    auto produced_dimension = [&](std::size_t node, const NodeDecl& d, const PortDecl& out) -> std::optional<UnitDimension> {
        if (out.dimension) return out.dimension;
        if (!d.output_dimensions) return std::nullopt;
        auto it = inferred.find(node);
        if (it == inferred.end()) {
            std::map<std::string, UnitDimension> dims;
            try {
                dims = d.output_dimensions(literal_params(graph.nodes[node], d), graph.base_dir);
            } catch (...) {  // a hook must not throw; if it does, the dimension stays unknown
            }
            it = inferred.emplace(node, std::move(dims)).first;
        }
        auto found = it->second.find(out.key);
        if (found == it->second.end()) return std::nullopt;
        return found->second;
    };
    // Per node: the inputs and parameters links arrive at (a handful each), and its successors.
    struct Arrival {
        std::string_view key;
        int links = 0;
        bool param = false;
    };
    std::vector<std::vector<Arrival>> arrivals(count);
    std::vector<std::vector<std::size_t>> successors(count);
    const auto arrived = [&](std::size_t node, std::string_view key) -> Arrival* {
        for (auto& a : arrivals[node])
            if (a.key == key) return &a;
        return nullptr;
    };
    for (std::size_t i = 0; i < graph.links.size(); ++i) {
        const Link& l = graph.links[i];
        const auto ptr = [i] { return "/links/" + std::to_string(i); };
        const auto text = [&] { return l.from.node + "." + l.from.key + " -> " + l.to.node + "." + l.to.key; };
        const auto from = index_of(l.from.node), to = index_of(l.to.node);
        if (!from) add(l.from.node, {}, ptr() + "/from", "link " + text() + ": no node '" + l.from.node + "'");
        if (!to) add(l.to.node, {}, ptr() + "/to", "link " + text() + ": no node '" + l.to.node + "'");
        if (!from || !to || !decls[*from] || !decls[*to]) continue;
        const NodeDecl& fd = *decls[*from];
        const NodeDecl& td = *decls[*to];
        const PortDecl* out = fd.find_output(l.from.key);
        if (!out) {
            std::string list;
            for (const auto& p : fd.outputs) list += (list.empty() ? "" : ", ") + p.key;
            add(l.from.node, l.from.key, ptr() + "/from",
                "link " + text() + ": " + fd.type + " has no output '" + l.from.key + "' (outputs: " + list + ")");
        }
        const PortDecl* in = td.find_input(l.to.key);
        const ParamDecl* param = in ? nullptr : td.find_param(l.to.key);
        if (!in && !param) {
            std::string list;
            for (const auto& p : td.inputs) list += (list.empty() ? "" : ", ") + p.key;
            add(l.to.node, l.to.key, ptr() + "/to",
                "link " + text() + ": " + td.type + " has no input or parameter '" + l.to.key + "' (inputs: " + list + ")");
        }
        if (out && (in || param)) {
            ValueType want = in ? in->type : param->type;
            if (!link_compatible(out->type, want))
                add(l.to.node, l.to.key, ptr(),
                    "link " + text() + ": incompatible types, " + std::string(value_type_name(out->type)) + " into " +
                        std::string(value_type_name(want)));
            else if (in && in->dimension)
                if (auto have = produced_dimension(*from, fd, *out); have && *have != *in->dimension)
                    add(l.to.node, l.to.key, ptr(),
                        "link " + text() + ": physical dimensions differ, " + fd.type + " output '" + out->key +
                            "' gives " + dimension_text(*have) + " but input '" + in->key + "' expects " +
                            dimension_text(*in->dimension));
        }
        Arrival* a = arrived(*to, l.to.key);
        if (!a) a = &arrivals[*to].emplace_back(Arrival{l.to.key, 0, false});
        if (++a->links == 2) add(l.to.node, l.to.key, ptr(), "'" + l.to.key + "' has more than one incoming link");
        if (param) a->param = true;
        successors[*from].push_back(*to);
    }

    // Required inputs linked; required parameters set or linked.
    for (std::size_t i = 0; i < count; ++i) {
        const NodeInstance& n = graph.nodes[i];
        if (!decls[i]) continue;
        for (const auto& in : decls[i]->inputs)
            if (!in.optional && !arrived(i, in.key))
                add(n.id, in.key, "/nodes/" + std::to_string(i),
                    "required input '" + in.key + "' (" + std::string(value_type_name(in.type)) + ") is not linked");
        for (const auto& p : decls[i]->params)
            if (p.required() && !n.params.count(p.key)) {
                const Arrival* a = arrived(i, p.key);
                if (!a || !a->param)
                    add(n.id, p.key, "/nodes/" + std::to_string(i) + "/params",
                        "missing required parameter '" + p.key + "' (" + std::string(value_type_name(p.type)) + ")");
            }
    }

    // Cycles: depth-first search; each back edge closes a cycle, reported once with its nodes.
    // Iterative (an explicit stack of (node, next successor)): a chain of a million nodes must not
    // overflow the call stack.
    enum class Mark : std::uint8_t { White, Grey, Black };
    std::vector<Mark> mark(count, Mark::White);
    std::vector<std::size_t> path;
    std::set<std::set<std::string>> reported;
    struct Frame {
        std::size_t node;
        std::size_t next = 0;
    };
    std::vector<Frame> stack;
    for (std::size_t root = 0; root < count; ++root) {
        if (mark[root] != Mark::White || position.at(graph.nodes[root].id) != root) continue;  // duplicates: the first
        stack.push_back({root});
        mark[root] = Mark::Grey;
        path.push_back(root);
        while (!stack.empty()) {
            Frame& f = stack.back();
            const auto& succ = successors[f.node];
            if (f.next == succ.size()) {
                mark[f.node] = Mark::Black;
                path.pop_back();
                stack.pop_back();
                continue;
            }
            const std::size_t next = succ[f.next++];
            if (mark[next] == Mark::White) {
                mark[next] = Mark::Grey;
                path.push_back(next);
                stack.push_back({next});
            } else if (mark[next] == Mark::Grey) {
                auto start = std::find(path.begin(), path.end(), next);
                std::set<std::string> key;
                std::string text;
                for (auto it = start; it != path.end(); ++it) {
                    key.insert(graph.nodes[*it].id);
                    text += graph.nodes[*it].id + " -> ";
                }
                if (reported.insert(key).second) add(graph.nodes[next].id, {}, "/links", "cycle: " + text + graph.nodes[next].id);
            }
        }
    }

    return problems;
}

}  // namespace pf
