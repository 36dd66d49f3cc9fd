#include "core/graph_json.hpp"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/atomic_file.hpp"
#include "core/errors.hpp"

namespace pf {

namespace {
using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;

struct DuplicateKey : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// A key as a message may show it: control characters as \xNN (a NUL or a terminal escape from
// the file never reaches the terminal raw), at most 80 characters.
std::string printable(const std::string& key) {
    static const char* const hex = "0123456789abcdef";
    std::string out;
    for (const char c : key.substr(0, 80)) {
        const auto u = static_cast<unsigned char>(c);
        if (u < 0x20 || u == 0x7f) {
            out += "\\x";
            out += hex[u >> 4];
            out += hex[u & 15];
        } else {
            out += c;
        }
    }
    return key.size() > 80 ? out + "..." : out;
}

constexpr const char* kFormat = "plasmaflow-graph";
constexpr int kVersion = 1;

std::string kind_name(const json& j) {
    switch (j.type()) {
        case json::value_t::null: return "null";
        case json::value_t::object: return "an object";
        case json::value_t::array: return "an array";
        case json::value_t::string: return "a string";
        case json::value_t::boolean: return "a boolean";
        case json::value_t::number_integer:
        case json::value_t::number_unsigned: return "an integer";
        case json::value_t::number_float: return "a number";
        default: return "a value";
    }
}

std::optional<Value> value_from_json(const json& j) {
    if (j.is_boolean()) return Value{j.get<bool>()};
    if (j.is_number_unsigned()) {
        auto u = j.get<std::uint64_t>();
        if (u > static_cast<std::uint64_t>(INT64_MAX)) return Value{static_cast<double>(u)};
        return Value{static_cast<std::int64_t>(u)};
    }
    if (j.is_number_integer()) return Value{j.get<std::int64_t>()};
    if (j.is_number_float()) return Value{j.get<double>()};
    if (j.is_string()) return Value{j.get<std::string>()};
    if (j.is_array() && j.size() == 3 && std::all_of(j.begin(), j.end(), [](const json& e) { return e.is_number(); })) {
        if (std::all_of(j.begin(), j.end(), [](const json& e) { return e.is_number_integer(); }))
            return Value{Int3{j[0].get<std::int64_t>(), j[1].get<std::int64_t>(), j[2].get<std::int64_t>()}};
        return Value{Vec3{j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}};
    }
    return std::nullopt;
}

ordered_json value_to_json(const Value& v) {
    return std::visit(
        [](const auto& x) -> ordered_json {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::int64_t> ||
                          std::is_same_v<T, bool> || std::is_same_v<T, std::string>) {
                return x;
            } else if constexpr (std::is_same_v<T, Vec3> || std::is_same_v<T, Int3>) {
                return ordered_json::array({x[0], x[1], x[2]});
            } else {
                return nullptr;  // data values never sit in a saved graph
            }
        },
        v);
}

class Loader {
public:
    explicit Loader(Problems& problems) : problems_(problems) {}

    void problem(std::string pointer, std::string message, std::string node = {}, std::string key = {}) {
        problems_.push_back(Problem{std::move(node), std::move(key), std::move(pointer), std::move(message)});
    }

    void load(const json& root, Graph& g) {
        if (!root.is_object()) {
            problem("", "a graph file must hold a JSON object, got " + kind_name(root));
            return;
        }
        static const std::set<std::string> kKnown{"format", "version", "nodes", "links", "layout", "metadata"};
        for (const auto& [key, value] : root.items()) {
            (void)value;
            if (!kKnown.count(key))
                problem("/" + key, "unknown top-level key '" + key +
                                       "' (allowed: format, version, nodes, links, layout, metadata; "
                                       "put free-form data under 'metadata')");
        }
        if (!root.contains("format") || root["format"] != kFormat)
            problem("/format", std::string("expected \"format\": \"") + kFormat + "\"");
        if (!root.contains("version") || !root["version"].is_number_integer())
            problem("/version", "expected an integer \"version\"");
        else if (root["version"].get<std::int64_t>() != kVersion)
            problem("/version", "unsupported version " + root["version"].dump() + " (this build reads version " +
                                    std::to_string(kVersion) + ")");
        load_nodes_links_layout(root, "", g);
        if (root.contains("metadata")) {
            if (!root["metadata"].is_object())
                problem("/metadata", "expected an object, got " + kind_name(root["metadata"]));
            else
                g.metadata_json = root["metadata"].dump();
        }
    }

private:
    // "nodes", "links" and "layout" of the file (`ptr` empty) or of a subgraph body.
    void load_nodes_links_layout(const json& obj, const std::string& ptr, Graph& g) {
        if (!obj.contains("nodes") || !obj["nodes"].is_array()) {
            problem(ptr + "/nodes", "expected an array \"nodes\"");
        } else {
            const json& nodes = obj["nodes"];
            for (std::size_t i = 0; i < nodes.size(); ++i)
                load_node(nodes[i], ptr + "/nodes/" + std::to_string(i), g);
        }
        if (obj.contains("links")) {
            const json& links = obj["links"];
            if (!links.is_array()) {
                problem(ptr + "/links", "expected an array, got " + kind_name(links));
            } else {
                for (std::size_t i = 0; i < links.size(); ++i)
                    load_link(links[i], ptr + "/links/" + std::to_string(i), g);
            }
        }
        if (obj.contains("layout")) load_layout(obj["layout"], ptr + "/layout", g);
    }

    // The body of a "Subgraph" node. The parser bounds nesting (kMaxGraphJsonDepth), so it
    // bounds this recursion too.
    std::shared_ptr<const Subgraph> load_subgraph(const json& j, const std::string& ptr, const std::string& id) {
        if (!j.is_object()) {
            problem(ptr, "expected an object with \"nodes\", \"links\", \"inputs\", \"outputs\", got " + kind_name(j),
                    id);
            return nullptr;
        }
        static const std::set<std::string> kKnown{"nodes", "links", "layout", "inputs", "outputs"};
        for (const auto& [key, value] : j.items()) {
            (void)value;
            if (!kKnown.count(key))
                problem(ptr + "/" + key,
                        "unknown subgraph key '" + key + "' (allowed: nodes, links, layout, inputs, outputs)", id);
        }
        auto sub = std::make_shared<Subgraph>();
        load_nodes_links_layout(j, ptr, sub->body);
        load_exposed(j, "inputs", ptr, id, sub->inputs);
        load_exposed(j, "outputs", ptr, id, sub->outputs);
        return sub;
    }

    // "inputs" or "outputs" of a subgraph: {"NAME": "inner_node.key"}.
    void load_exposed(const json& j, const char* which, const std::string& ptr, const std::string& id,
                      std::map<std::string, Endpoint>& out) {
        if (!j.contains(which)) return;
        const json& ports = j[which];
        const std::string here = ptr + "/" + which;
        if (!ports.is_object()) {
            problem(here, "expected an object of NAME -> \"inner_node.key\", got " + kind_name(ports), id);
            return;
        }
        for (const auto& [name, target] : ports.items()) {
            if (!is_valid_key(name)) {
                problem(here + "/" + name, "'" + name + "' is not a valid port name ([A-Za-z_][A-Za-z0-9_]*)", id, name);
                continue;
            }
            auto ep = target.is_string() ? parse_endpoint(target.get<std::string>()) : std::nullopt;
            if (!ep) {
                problem(here + "/" + name,
                        "expected \"inner_node.key\", got " +
                            (target.is_string() ? "\"" + target.get<std::string>() + "\"" : kind_name(target)),
                        id, name);
                continue;
            }
            out.emplace(name, std::move(*ep));
        }
    }

    void load_node(const json& j, const std::string& ptr, Graph& g) {
        if (!j.is_object()) {
            problem(ptr, "a node must be an object, got " + kind_name(j));
            return;
        }
        NodeInstance n;
        if (!j.contains("id") || !j["id"].is_string()) {
            problem(ptr + "/id", "a node needs a string \"id\"");
        } else {
            n.id = j["id"].get<std::string>();
        }
        if (!j.contains("type") || !j["type"].is_string())
            problem(ptr + "/type", "a node needs a string \"type\"", n.id);
        else
            n.type = j["type"].get<std::string>();
        for (const auto& [key, value] : j.items()) {
            (void)value;
            if (key != "id" && key != "type" && key != "params" && key != "subgraph")
                problem(ptr + "/" + key, "unknown node key '" + key + "' (allowed: id, type, params, subgraph)", n.id);
        }
        const bool is_group = n.type == kSubgraphType;
        if (is_group && !j.contains("subgraph"))
            problem(ptr + "/subgraph", "a Subgraph node needs a \"subgraph\" object (its body)", n.id);
        if (j.contains("subgraph")) {
            if (!is_group)
                problem(ptr + "/subgraph", "only a node of type \"Subgraph\" has a \"subgraph\"", n.id);
            else
                n.subgraph = load_subgraph(j["subgraph"], ptr + "/subgraph", n.id);
        }
        // A group has no parameters of its own: inner parameters are set inside, or exposed.
        if (is_group && j.contains("params"))
            problem(ptr + "/params", "a Subgraph node has no parameters (expose an inner parameter in \"inputs\")",
                    n.id);
        if (j.contains("params")) {
            const json& params = j["params"];
            if (!params.is_object()) {
                problem(ptr + "/params", "expected an object, got " + kind_name(params), n.id);
            } else {
                for (const auto& [key, value] : params.items()) {
                    auto v = value_from_json(value);
                    if (!v)
                        problem(ptr + "/params/" + key,
                                "unsupported value " + kind_name(value) +
                                    " (a parameter is a number, integer, bool, string or [x, y, z])",
                                n.id, key);
                    else
                        n.params.emplace(key, std::move(*v));
                }
            }
        }
        g.nodes.push_back(std::move(n));
    }

    void load_link(const json& j, const std::string& ptr, Graph& g) {
        if (!j.is_object() || !j.contains("from") || !j.contains("to") || !j["from"].is_string() ||
            !j["to"].is_string()) {
            problem(ptr, "a link must be {\"from\": \"node.output\", \"to\": \"node.input\"}");
            return;
        }
        for (const auto& [key, value] : j.items()) {
            (void)value;
            if (key != "from" && key != "to") problem(ptr + "/" + key, "unknown link key '" + key + "'");
        }
        auto from = parse_endpoint(j["from"].get<std::string>());
        auto to = parse_endpoint(j["to"].get<std::string>());
        if (!from) problem(ptr + "/from", "expected \"node.output\", got \"" + j["from"].get<std::string>() + "\"");
        if (!to) problem(ptr + "/to", "expected \"node.input\", got \"" + j["to"].get<std::string>() + "\"");
        if (from && to) g.links.push_back(Link{*from, *to});
    }

    void load_layout(const json& j, const std::string& ptr, Graph& g) {
        if (!j.is_object()) {
            problem(ptr, "expected an object of node id -> [x, y], got " + kind_name(j));
            return;
        }
        for (const auto& [id, pos] : j.items()) {
            if (id == "@view") {  // the editor's view state, kept verbatim
                if (pos.is_object())
                    g.view_state_json = pos.dump();
                else
                    problem(ptr + "/@view", "expected an object (the editor's view state), got " + kind_name(pos));
                continue;
            }
            if (!pos.is_array() || pos.size() != 2 || !pos[0].is_number() || !pos[1].is_number()) {
                problem(ptr + "/" + id, "expected [x, y]", id);
                continue;
            }
            g.layout[id] = EditorPosition{pos[0].get<double>(), pos[1].get<double>()};
        }
    }

    Problems& problems_;
};

}  // namespace

LoadResult graph_from_json_text(const std::string& text, const std::filesystem::path& base_dir) {
    LoadResult result;
    result.graph.base_dir = base_dir;
    json root;
    try {
        // Deeper nesting than any graph needs is refused while parsing: nlohmann's serialiser is
        // recursive, so a 100,000-deep "metadata" would overflow the stack when saved or embedded.
        // A key given twice in one object would silently keep the last value (a parameter set
        // twice, one of two "nodes" arrays): refused, naming the key. One set of keys per object
        // being read, innermost last.
        std::vector<std::set<std::string>> keys;
        root = json::parse(text, [&keys](int depth, json::parse_event_t event, json& parsed) {
            if (depth > kMaxGraphJsonDepth)
                throw std::length_error("JSON nested deeper than " + std::to_string(kMaxGraphJsonDepth) + " levels");
            if (event == json::parse_event_t::object_start) {
                keys.emplace_back();
            } else if (event == json::parse_event_t::object_end) {
                if (!keys.empty()) keys.pop_back();
            } else if (event == json::parse_event_t::key && !keys.empty()) {
                const std::string& key = parsed.get_ref<const std::string&>();
                if (!keys.back().insert(key).second)
                    throw DuplicateKey("the key \"" + printable(key) + "\" appears twice in one object (the file "
                                       "would mean only the second): remove one");
            }
            return true;
        });
    } catch (const json::out_of_range& e) {  // 1e999: no double holds it
        result.problems.push_back(Problem{{}, {}, "", std::string("a number in the file is out of the range of a "
                                                                  "double (about 1.8e308): ") + e.what()});
        return result;
    } catch (const json::exception& e) {
        result.problems.push_back(Problem{{}, {}, "", std::string("malformed JSON: ") + e.what()});
        return result;
    } catch (const std::length_error& e) {
        result.problems.push_back(Problem{{}, {}, "", e.what()});
        return result;
    } catch (const DuplicateKey& e) {
        result.problems.push_back(Problem{{}, {}, "", e.what()});
        return result;
    }
    Loader(result.problems).load(root, result.graph);
    return result;
}

LoadResult load_graph_file(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
        LoadResult r;
        r.problems.push_back(Problem{{}, {}, "", "cannot open graph file '" + file.string() + "'"});
        return r;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    std::filesystem::path base = std::filesystem::absolute(file).parent_path();
    return graph_from_json_text(ss.str(), base);
}

namespace {

ordered_json exposed_to_json(const std::map<std::string, Endpoint>& ports) {
    ordered_json out = ordered_json::object();
    for (const auto& [name, ep] : ports) out[name] = ep.node + "." + ep.key;  // std::map: sorted
    return out;
}

// "nodes", "links" and "layout" into `obj`: the file's and every subgraph body's alike.
void nodes_links_layout_to_json(const Graph& graph, ordered_json& obj) {
    ordered_json nodes = ordered_json::array();
    for (const auto& n : graph.nodes) {
        ordered_json jn;
        jn["id"] = n.id;
        jn["type"] = n.type;
        if (!n.params.empty()) {
            ordered_json params = ordered_json::object();
            for (const auto& [key, value] : n.params) params[key] = value_to_json(value);  // std::map: sorted
            jn["params"] = std::move(params);
        }
        if (n.subgraph) {
            ordered_json sub;
            nodes_links_layout_to_json(n.subgraph->body, sub);
            sub["inputs"] = exposed_to_json(n.subgraph->inputs);
            sub["outputs"] = exposed_to_json(n.subgraph->outputs);
            jn["subgraph"] = std::move(sub);
        }
        nodes.push_back(std::move(jn));
    }
    obj["nodes"] = std::move(nodes);
    ordered_json links = ordered_json::array();
    for (const auto& l : graph.links)
        links.push_back(ordered_json{{"from", l.from.node + "." + l.from.key}, {"to", l.to.node + "." + l.to.key}});
    obj["links"] = std::move(links);
    if (!graph.layout.empty() || !graph.view_state_json.empty()) {
        ordered_json layout = ordered_json::object();
        if (!graph.view_state_json.empty()) layout["@view"] = ordered_json::parse(graph.view_state_json);
        for (const auto& [id, p] : graph.layout) layout[id] = ordered_json::array({p.x, p.y});
        obj["layout"] = std::move(layout);
    }
}

}  // namespace

std::string graph_to_json_text(const Graph& graph) {
    ordered_json root;
    root["format"] = kFormat;
    root["version"] = kVersion;
    nodes_links_layout_to_json(graph, root);
    if (graph.metadata_json != "{}" && !graph.metadata_json.empty())
        root["metadata"] = ordered_json::parse(graph.metadata_json);
    return root.dump(2) + "\n";
}

void save_graph_file(const Graph& graph, const std::filesystem::path& file) {
    const std::string text = graph_to_json_text(graph);
    write_file_atomically(file, [&](const std::filesystem::path& tmp) {
        std::ofstream out(tmp, std::ios::binary);
        out << text;
        out.close();
        if (!out)
            throw UserError(ErrorCode::WriteFailed, "cannot write graph file", ErrorContext{{}, {}, {}, tmp.string(), {}});
    });
}

Value parse_param_literal(const std::string& text) {
    try {
        json j = json::parse(text, [](int depth, json::parse_event_t, json&) {
            if (depth > kMaxGraphJsonDepth) throw std::length_error("too deep");
            return true;
        });
        if (auto v = value_from_json(j)) return *v;
    } catch (const json::exception&) {  // not JSON, or a number out of range: kept as text
    } catch (const std::length_error&) {
    }
    return Value{text};
}

}  // namespace pf
