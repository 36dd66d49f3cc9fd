#include "core/subgraph.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/executor.hpp"
#include "core/graph_json.hpp"
#include "core/validate.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/test_nodes.hpp"

namespace pf::test {
namespace {
namespace subgraph_test {

// wake -> [g: grad -> mag] -> stats, and the group's output feeds a second outside node too.
// g nests a group `inner` (norm -> abs) to check "a__b__c" naming and rerouting through levels.
const char* kNested = R"({
  "format": "plasmaflow-graph", "version": 1,
  "nodes": [
    {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [10, 12, 12], "particles_per_species": 50}},
    {"id": "g", "type": "Subgraph", "subgraph": {
      "nodes": [
        {"id": "grad", "type": "Gradient", "params": {"order": "4"}},
        {"id": "inner", "type": "Subgraph", "subgraph": {
          "nodes": [{"id": "mag", "type": "Magnitude"}],
          "links": [],
          "inputs": {"v": "mag.field"}, "outputs": {"m": "mag.magnitude"}}}
      ],
      "links": [{"from": "grad.gradient", "to": "inner.v"}],
      "layout": {"grad": [0, 0], "inner": [100, 0]},
      "inputs": {"field": "grad.field"},
      "outputs": {"magnitude": "inner.m"}}},
    {"id": "stats", "type": "FieldStatistics"},
    {"id": "stats2", "type": "FieldStatistics", "params": {"bins": 8}}
  ],
  "links": [{"from": "wake.rho", "to": "g.field"}, {"from": "g.magnitude", "to": "stats.field"},
            {"from": "g.magnitude", "to": "stats2.field"}],
  "layout": {"wake": [0, 0], "g": [200, 0], "stats": [400, 0]},
  "metadata": {"author": "tests"}
})";

// The same computation without groups.
const char* kPlain = R"({
  "format": "plasmaflow-graph", "version": 1,
  "nodes": [
    {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [10, 12, 12], "particles_per_species": 50}},
    {"id": "grad", "type": "Gradient", "params": {"order": "4"}},
    {"id": "mag", "type": "Magnitude"},
    {"id": "stats", "type": "FieldStatistics"},
    {"id": "stats2", "type": "FieldStatistics", "params": {"bins": 8}}
  ],
  "links": [{"from": "wake.rho", "to": "grad.field"}, {"from": "grad.gradient", "to": "mag.field"},
            {"from": "mag.magnitude", "to": "stats.field"}, {"from": "mag.magnitude", "to": "stats2.field"}],
  "layout": {"wake": [0, 0], "grad": [150, 10], "mag": [250, 30.5], "stats": [400, 0]}
})";

Graph load(const std::string& text) {
    LoadResult r = graph_from_json_text(text, "/base");
    for (const auto& p : r.problems) ADD_FAILURE() << p.format();
    return r.graph;
}

bool mentions(const Problems& problems, const std::string& pointer, const std::string& needle) {
    for (const auto& p : problems)
        if (p.json_pointer == pointer && p.format().find(needle) != std::string::npos) return true;
    return false;
}

std::string all(const Problems& problems) {
    std::string s;
    for (const auto& p : problems) s += p.format() + "\n";
    return s;
}

// Node order and link order do not matter to what a graph computes or shows.
Graph canonical(Graph g) {
    std::sort(g.nodes.begin(), g.nodes.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
    std::sort(g.links.begin(), g.links.end(),
              [](const Link& a, const Link& b) { return std::tie(a.from, a.to) < std::tie(b.from, b.to); });
    return g;
}

// Every plain output of every node, as text: "stats.max = 1.5e+06".
std::map<std::string, std::string> plain_outputs(const RunResult& r) {
    std::map<std::string, std::string> out;
    for (const auto& n : r.nodes)
        for (const auto& [port, v] : n.outputs)
            if (natural_type(v)) out[n.id + "." + port] = plain_to_string(v);
    return out;
}

RunResult run(const Graph& g, const NodeRegistry& reg) {
    Problems problems = validate_graph(g, reg);
    EXPECT_TRUE(problems.empty()) << all(problems);
    RunOptions o;
    o.threads = 2;
    return Executor(reg).run(g, o);
}

TEST(Subgraph, JsonRoundTripIsByteStableWithNesting) {
    const Graph first = load(kNested);
    ASSERT_EQ(first.nodes.size(), 4u);
    ASSERT_TRUE(first.nodes[1].subgraph);
    const Subgraph& g = *first.nodes[1].subgraph;
    EXPECT_EQ(first.nodes[1].type, kSubgraphType);
    EXPECT_EQ(g.inputs.at("field"), (Endpoint{"grad", "field"}));
    EXPECT_EQ(g.outputs.at("magnitude"), (Endpoint{"inner", "m"}));
    EXPECT_EQ(g.body.layout.at("inner").x, 100.0);
    ASSERT_TRUE(g.body.nodes[1].subgraph);
    EXPECT_EQ(g.body.nodes[1].subgraph->outputs.at("m"), (Endpoint{"mag", "magnitude"}));
    EXPECT_EQ(first.links[0].to, (Endpoint{"g", "field"}));

    const std::string saved = graph_to_json_text(first);
    const Graph second = load(saved);
    EXPECT_EQ(first, second);
    EXPECT_EQ(graph_to_json_text(second), saved);
    // A stable key order inside the body too: nodes, links, layout, inputs, outputs.
    const auto saved_json = nlohmann::ordered_json::parse(saved);
    std::vector<std::string> keys;
    for (const auto& [key, value] : saved_json["nodes"][1]["subgraph"].items()) keys.push_back(key);
    EXPECT_EQ(keys, (std::vector<std::string>{"nodes", "links", "layout", "inputs", "outputs"}));

    // Equality looks inside groups, however deep.
    Graph changed = second;
    auto sub = std::make_shared<Subgraph>(*changed.nodes[1].subgraph);
    auto inner = std::make_shared<Subgraph>(*sub->body.nodes[1].subgraph);
    inner->body.nodes[0].params["name"] = std::string("x");
    sub->body.nodes[1].subgraph = inner;
    changed.nodes[1].subgraph = sub;
    EXPECT_FALSE(changed == first);
    changed = second;
    sub = std::make_shared<Subgraph>(*changed.nodes[1].subgraph);
    sub->outputs["other"] = Endpoint{"grad", "gradient"};
    changed.nodes[1].subgraph = sub;
    EXPECT_FALSE(changed == first);
}

TEST(Subgraph, MalformedSubgraphJsonGivesProblemsWithPointers) {
    const LoadResult r = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [
      {"id": "a", "type": "Subgraph", "subgraph": 3},
      {"id": "b", "type": "Subgraph"},
      {"id": "c", "type": "Gradient", "subgraph": {"nodes": []}},
      {"id": "d", "type": "Subgraph", "params": {"x": 1}, "subgraph": {"nodes": [], "colour": 1,
         "inputs": {"1x": "n.in", "ok": "nodot", "num": 5}, "outputs": []}},
      {"id": "e", "type": "Subgraph", "subgraph": {"links": {}, "layout": {"n": [1]},
         "nodes": [{"id": "n", "type": "Magnitude", "params": {"v": {"x": 1}}},
                   {"id": "deeper", "type": "Subgraph", "subgraph": {"nodes": [7]}}]}}
    ]})",
                                              {});
    const Problems& p = r.problems;
    EXPECT_TRUE(mentions(p, "/nodes/0/subgraph", "expected an object")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/1/subgraph", "needs a \"subgraph\" object")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/2/subgraph", "only a node of type \"Subgraph\"")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/3/params", "no parameters")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/3/subgraph/colour", "unknown subgraph key 'colour'")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/3/subgraph/inputs/1x", "not a valid port name")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/3/subgraph/inputs/ok", "expected \"inner_node.key\", got \"nodot\"")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/3/subgraph/inputs/num", "got an integer")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/3/subgraph/outputs", "expected an object")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/4/subgraph/links", "expected an array")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/4/subgraph/layout/n", "expected [x, y]")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/4/subgraph/nodes/0/params/v", "unsupported value an object")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/4/subgraph/nodes/1/subgraph/nodes/0", "must be an object")) << all(p);
    EXPECT_EQ(p.size(), 13u) << all(p);
    // A group without "nodes" says so where the body is.
    const LoadResult empty = graph_from_json_text(
        R"({"format": "plasmaflow-graph", "version": 1, "nodes": [{"id": "g", "type": "Subgraph", "subgraph": {}}]})", {});
    EXPECT_TRUE(mentions(empty.problems, "/nodes/0/subgraph/nodes", "expected an array")) << all(empty.problems);
}

TEST(Subgraph, NestingDeeperThanTheJsonLimitIsRefused) {
    std::string deep = R"({"id": "x", "type": "Magnitude"})";
    for (int i = 0; i < 100; ++i)  // 3 JSON levels per group: 300 > kMaxGraphJsonDepth
        deep = R"({"id": "g", "type": "Subgraph", "subgraph": {"nodes": [)" + deep + "]}}";
    const LoadResult r =
        graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [)" + deep + "]}", {});
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_NE(r.problems[0].message.find("nested deeper than"), std::string::npos) << r.problems[0].message;
}

TEST(Subgraph, FlattenRenamesReroutesAndKeepsWhatItShould) {
    const Graph g = load(kNested);
    EXPECT_TRUE(has_subgraphs(g));
    Problems problems;
    const Graph flat = flatten_subgraphs(g, problems);
    ASSERT_TRUE(problems.empty()) << all(problems);
    EXPECT_FALSE(has_subgraphs(flat));
    std::vector<std::string> ids;
    for (const auto& n : flat.nodes) ids.push_back(n.id);
    EXPECT_EQ(ids, (std::vector<std::string>{"wake", "g__grad", "g__inner__mag", "stats", "stats2"}));
    EXPECT_EQ(std::get<std::string>(flat.find("g__grad")->params.at("order")), "4");
    EXPECT_EQ(canonical(flat).links, canonical(load(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [],
      "links": [{"from": "wake.rho", "to": "g__grad.field"}, {"from": "g__grad.gradient", "to": "g__inner__mag.field"},
                {"from": "g__inner__mag.magnitude", "to": "stats.field"},
                {"from": "g__inner__mag.magnitude", "to": "stats2.field"}]})"))
                                     .links);
    EXPECT_EQ(flat.layout.size(), 2u) << "the group's own position goes with it";
    EXPECT_EQ(flat.layout.count("wake"), 1u);
    EXPECT_EQ(flat.metadata_json, g.metadata_json);
    EXPECT_EQ(flat.base_dir, "/base");
    EXPECT_EQ(flattened_node_pointers(g),
              (std::vector<std::string>{"/nodes/0", "/nodes/1/subgraph/nodes/0", "/nodes/1/subgraph/nodes/1/subgraph/nodes/0",
                                        "/nodes/2", "/nodes/3"}));
    // No groups: the same graph back, and pointers that change nothing.
    const Graph plain = load(kPlain);
    EXPECT_FALSE(has_subgraphs(plain));
    EXPECT_EQ(flatten_subgraphs(plain, problems), plain);
    EXPECT_TRUE(problems.empty());
}

TEST(Subgraph, FlattenedGroupsComputeExactlyWhatTheUngroupedGraphDoes) {
    const RunResult plain = run(load(kPlain), registry());
    ASSERT_TRUE(plain.ok());
    // The hand-written nested groups, and a group made by group_nodes.
    Problems problems;
    const Graph nested = flatten_subgraphs(load(kNested), problems);
    const Graph grouped = flatten_subgraphs(group_nodes(load(kPlain), {"grad", "mag"}, "grp"), problems);
    ASSERT_TRUE(problems.empty()) << all(problems);
    const RunResult a = run(nested, registry()), b = run(grouped, registry());
    ASSERT_TRUE(a.ok());
    ASSERT_TRUE(b.ok());
    const auto expected = plain_outputs(plain);
    EXPECT_GT(expected.count("stats.max"), 0u);
    auto renamed = [](std::map<std::string, std::string> m, const std::string& grad, const std::string& mag) {
        std::map<std::string, std::string> out;
        for (auto& [k, v] : m) {
            std::string key = k;
            if (key.rfind(grad + ".", 0) == 0) key = "grad" + key.substr(grad.size());
            if (key.rfind(mag + ".", 0) == 0) key = "mag" + key.substr(mag.size());
            out[key] = v;
        }
        return out;
    };
    EXPECT_EQ(renamed(plain_outputs(a), "g__grad", "g__inner__mag"), expected);
    EXPECT_EQ(renamed(plain_outputs(b), "grp__grad", "grp__mag"), expected);
    // Bit for bit, not only as printed.
    for (const auto* r : {&a, &b})
        for (const char* port : {"min", "max", "mean", "std", "median"})
            EXPECT_EQ(std::get<double>(r->find("stats")->outputs.at(port)),
                      std::get<double>(plain.find("stats")->outputs.at(port)))
                << port;
}

TEST(Subgraph, AnExposedInputCanBeAParameter) {
    NodeRegistry reg;
    Probe probe;
    register_test_nodes(reg, probe);
    const Graph g = load(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [
      {"id": "n", "type": "Number", "params": {"value": 5}},
      {"id": "g", "type": "Subgraph", "subgraph": {
        "nodes": [{"id": "one", "type": "Number", "params": {"value": 1}}, {"id": "add", "type": "Add"}],
        "links": [{"from": "one.out", "to": "add.a"}, {"from": "one.out", "to": "add.b"}],
        "inputs": {"offset": "add.offset"}, "outputs": {"sum": "add.out"}}},
      {"id": "twice", "type": "Add"}],
      "links": [{"from": "n.out", "to": "g.offset"}, {"from": "g.sum", "to": "twice.a"}, {"from": "g.sum", "to": "twice.b"}]})");
    Problems problems;
    const RunResult r = run(flatten_subgraphs(g, problems), reg);
    ASSERT_TRUE(problems.empty()) << all(problems);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(std::get<double>(r.find("g__add")->outputs.at("out")), 7.0);  // 1 + 1 + offset 5
    EXPECT_EQ(std::get<double>(r.find("twice")->outputs.at("out")), 14.0);
}

TEST(Subgraph, FlattenReportsBadExposedPortsLinksAndCollisions) {
    const Graph g = load(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [
      {"id": "src", "type": "Number"},
      {"id": "g", "type": "Subgraph", "subgraph": {
        "nodes": [{"id": "a", "type": "Add"},
                  {"id": "h", "type": "Subgraph", "subgraph": {"nodes": [{"id": "b", "type": "Add"}],
                                                              "outputs": {"o": "b.out"}}}],
        "inputs": {"in": "ghost.a"}, "outputs": {"out": "h.missing", "ok": "a.out"}}},
      {"id": "g__a", "type": "Number"},
      {"id": "sink", "type": "Add"}],
      "links": [{"from": "src.out", "to": "g.nope"}, {"from": "g.ok", "to": "sink.a"}, {"from": "g.zip", "to": "sink.b"}]})");
    Problems p;
    const Graph flat = flatten_subgraphs(g, p);
    EXPECT_TRUE(mentions(p, "/nodes/1/subgraph/inputs/in", "group 'g' has no node 'ghost'")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/1/subgraph/outputs/out", "inner group 'h' exposes no output 'missing' (exposed: o)"))
        << all(p);
    EXPECT_TRUE(mentions(p, "/links/0", "group 'g' exposes no input 'nope' (exposed: in)")) << all(p);
    EXPECT_TRUE(mentions(p, "/links/2", "group 'g' exposes no output 'zip'")) << all(p);
    EXPECT_TRUE(mentions(p, "/nodes/2", "node id 'g__a' names two nodes (/nodes/1/subgraph/nodes/0 and /nodes/2)"))
        << all(p);
    ASSERT_EQ(p.size(), 5u) << all(p);
    for (const auto& problem : p) EXPECT_FALSE(problem.node_id.empty()) << problem.format();
    EXPECT_EQ(p[0].node_id, "g");
    EXPECT_EQ(p[0].key, "in");
    // The good link still goes through.
    EXPECT_NE(std::find(flat.links.begin(), flat.links.end(), Link{{"g__a", "out"}, {"sink", "a"}}), flat.links.end());

    // A group whose id another node of its level uses: after flattening nothing would show it.
    Problems twice;
    flatten_subgraphs(load(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [
      {"id": "g", "type": "Number"}, {"id": "g", "type": "Subgraph", "subgraph": {"nodes": []}}]})"),
                      twice);
    EXPECT_TRUE(mentions(twice, "/nodes/1", "used by this group and another node")) << all(twice);
}

TEST(Subgraph, ValidationProblemsInsideGroupsPointIntoTheFile) {
    const Graph g = load(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [
      {"id": "wake", "type": "SyntheticWakefield"},
      {"id": "g", "type": "Subgraph", "subgraph": {"nodes": [{"id": "s", "type": "FieldStatistics", "params": {"bins": -1}}],
                                                  "inputs": {"f": "s.field"}}}],
      "links": [{"from": "wake.rho", "to": "g.f"}]})");
    Problems problems;
    const Graph flat = flatten_subgraphs(g, problems);
    ASSERT_TRUE(problems.empty()) << all(problems);
    Problems v = validate_graph(flat, registry());
    point_into_file(v, flattened_node_pointers(g));
    EXPECT_TRUE(mentions(v, "/nodes/1/subgraph/nodes/0/params/bins", "node 'g__s', 'bins'")) << all(v);
}

TEST(Subgraph, GroupMakesExposedPortsAndUngroupGivesTheGraphBack) {
    Graph original = load(kPlain);
    original.links.push_back(Link{{"wake", "plasma_wavelength"}, {"mag", "name"}});  // into a parameter
    const Graph grouped = group_nodes(original, {"mag", "grad"}, "grp");
    ASSERT_EQ(grouped.nodes.size(), 4u);
    EXPECT_EQ(grouped.nodes[1].id, "grp") << "where the first grouped node was";
    ASSERT_TRUE(grouped.nodes[1].subgraph);
    EXPECT_EQ(grouped.nodes[1].type, kSubgraphType);
    const Subgraph& sub = *grouped.nodes[1].subgraph;
    EXPECT_EQ(sub.body.nodes.size(), 2u);
    EXPECT_EQ(sub.body.links, (std::vector<Link>{{{"grad", "gradient"}, {"mag", "field"}}}));
    EXPECT_EQ(sub.inputs, (std::map<std::string, Endpoint>{{"grad_field", {"grad", "field"}}, {"mag_name", {"mag", "name"}}}));
    EXPECT_EQ(sub.outputs, (std::map<std::string, Endpoint>{{"mag_magnitude", {"mag", "magnitude"}}}))
        << "one output, though it feeds two links";
    EXPECT_EQ(grouped.links, (std::vector<Link>{{{"wake", "rho"}, {"grp", "grad_field"}},
                                                {{"grp", "mag_magnitude"}, {"stats", "field"}},
                                                {{"grp", "mag_magnitude"}, {"stats2", "field"}},
                                                {{"wake", "plasma_wavelength"}, {"grp", "mag_name"}}}));
    EXPECT_EQ(grouped.layout.at("grp"), (EditorPosition{200, 20.25}));
    EXPECT_EQ(sub.body.layout.at("mag"), (EditorPosition{250, 30.5}));
    EXPECT_EQ(grouped.layout.count("mag"), 0u);

    // It saves and loads like any graph, and ungrouping gives the original back.
    const Graph reloaded = load(graph_to_json_text(grouped));
    EXPECT_EQ(reloaded, grouped);
    const Graph back = ungroup_node(reloaded, "grp");
    EXPECT_EQ(canonical(back), canonical(original));
    EXPECT_EQ(back.layout, original.layout);

    // Grouping a group nests it; two ungroups undo both.
    const Graph twice = group_nodes(grouped, {"wake", "grp"}, "outer");
    EXPECT_EQ(canonical(ungroup_node(ungroup_node(twice, "outer"), "grp")), canonical(original));
}

TEST(Subgraph, UngroupRenamesCollidingIdsAndFollowsAMovedGroup) {
    Graph g = group_nodes(load(kPlain), {"grad", "mag"}, "grp");
    // Since grouping, the editor added a node "mag" outside and moved the group by (10, -5).
    g.nodes.push_back(NodeInstance{"mag", "Magnitude", {}});
    g.nodes.push_back(NodeInstance{"mag_2", "Magnitude", {}});
    g.layout["grp"].x += 10;
    g.layout["grp"].y -= 5;
    const Graph out = ungroup_node(g, "grp");
    ASSERT_TRUE(out.find("mag_3"));
    EXPECT_EQ(out.find("mag_3")->type, "Magnitude");
    EXPECT_NE(std::find(out.links.begin(), out.links.end(), Link{{"grad", "gradient"}, {"mag_3", "field"}}), out.links.end());
    EXPECT_NE(std::find(out.links.begin(), out.links.end(), Link{{"mag_3", "magnitude"}, {"stats", "field"}}),
              out.links.end());
    EXPECT_EQ(out.layout.at("mag_3"), (EditorPosition{260, 25.5}));
    EXPECT_EQ(out.layout.at("grad"), (EditorPosition{160, 5}));
    EXPECT_EQ(out.layout.count("grp"), 0u);
    std::vector<std::string> ids;
    for (const auto& n : out.nodes) ids.push_back(n.id);
    EXPECT_EQ(ids, (std::vector<std::string>{"wake", "grad", "mag_3", "stats", "stats2", "mag", "mag_2"}));
}

template <class F>
std::string invalid_argument_of(F f) {
    try {
        f();
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "(no exception)";
}

TEST(Subgraph, GroupAndUngroupRefuseWhatTheyCannotDo) {
    const Graph g = load(kPlain);
    using V = std::vector<std::string>;
    EXPECT_NE(invalid_argument_of([&] { group_nodes(g, {}, "grp"); }).find("no nodes to group"), std::string::npos);
    EXPECT_NE(invalid_argument_of([&] { group_nodes(g, V{"grad", "ghost"}, "grp"); }).find("no node 'ghost'"),
              std::string::npos);
    EXPECT_NE(invalid_argument_of([&] { group_nodes(g, V{"grad", "grad"}, "grp"); }).find("'grad' is listed twice"),
              std::string::npos);
    for (const char* bad : {"", "1grp", "a.b", "a b"})
        EXPECT_NE(invalid_argument_of([&] { group_nodes(g, V{"grad"}, bad); }).find("not a valid node id"),
                  std::string::npos)
            << bad;
    EXPECT_NE(invalid_argument_of([&] { group_nodes(g, V{"grad"}, "stats"); }).find("'stats' is already in the graph"),
              std::string::npos);
    EXPECT_NE(invalid_argument_of([&] { group_nodes(g, V{"grad"}, "grad"); }).find("already in the graph"),
              std::string::npos);

    EXPECT_NE(invalid_argument_of([&] { ungroup_node(g, "ghost"); }).find("no node 'ghost'"), std::string::npos);
    EXPECT_NE(invalid_argument_of([&] { ungroup_node(g, "grad"); }).find("'grad' (Gradient) is not a Subgraph"),
              std::string::npos);
    Graph broken = group_nodes(g, V{"grad", "mag"}, "grp");
    broken.links.push_back(Link{{"grp", "nope"}, {"stats2", "field"}});
    EXPECT_NE(invalid_argument_of([&] { ungroup_node(broken, "grp"); }).find("group 'grp' exposes no output 'nope'"),
              std::string::npos);
}

TEST(Subgraph, ExposedNamesAreValidKeysEvenForIdsWithDashes) {
    const Graph g = load(R"({"format": "plasmaflow-graph", "version": 1, "nodes": [
      {"id": "w", "type": "SyntheticWakefield"}, {"id": "a-b", "type": "FieldStatistics"},
      {"id": "a_b", "type": "FieldStatistics"}],
      "links": [{"from": "w.rho", "to": "a-b.field"}, {"from": "w.rho", "to": "a_b.field"}]})");
    const Graph grouped = group_nodes(g, {"a-b", "a_b"}, "grp");
    const Subgraph& sub = *grouped.find("grp")->subgraph;
    EXPECT_EQ(sub.inputs, (std::map<std::string, Endpoint>{{"a_b_field", {"a-b", "field"}}, {"a_b_field_2", {"a_b", "field"}}}));
    EXPECT_EQ(load(graph_to_json_text(grouped)), grouped);
    EXPECT_EQ(canonical(ungroup_node(grouped, "grp")), canonical(g));
}

}  // namespace subgraph_test
}  // namespace
}  // namespace pf::test
