#include "core/graph_json.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace graph_json_test {

const char* kGraph = R"({
  "format": "plasmaflow-graph",
  "version": 1,
  "nodes": [
    {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [16, 24, 24], "density": 5e24, "seed": 7,
                                                           "precision": "float64", "cell_size": [1e-7, 1.5e-7, 1.5e-7]}},
    {"id": "stats", "type": "FieldStatistics", "params": {"high_percentile": 99.5}},
    {"id": "flag", "type": "X", "params": {"on": true, "tiny": 1.0000000000000002, "neg": -0.0}}
  ],
  "links": [{"from": "wake.rho", "to": "stats.field"}],
  "layout": {"wake": [10, 20.5], "stats": [200, 20]},
  "metadata": {"author": "tests", "z": [1, 2], "a": {"nested": null}}
})";

TEST(GraphJson, LoadsNodesParamsLinksLayoutAndMetadata) {
    LoadResult r = graph_from_json_text(kGraph, "/base");
    ASSERT_TRUE(r.ok()) << r.problems[0].format();
    const Graph& g = r.graph;
    ASSERT_EQ(g.nodes.size(), 3u);
    EXPECT_EQ(g.nodes[0].id, "wake");
    EXPECT_EQ(std::get<Int3>(g.nodes[0].params.at("dims")), (Int3{16, 24, 24}));
    EXPECT_EQ(std::get<Vec3>(g.nodes[0].params.at("cell_size"))[1], 1.5e-7);
    EXPECT_EQ(std::get<double>(g.nodes[0].params.at("density")), 5e24);
    EXPECT_EQ(std::get<std::int64_t>(g.nodes[0].params.at("seed")), 7);
    EXPECT_EQ(std::get<bool>(g.nodes[2].params.at("on")), true);
    EXPECT_EQ(g.links.size(), 1u);
    EXPECT_EQ(g.links[0].from, (Endpoint{"wake", "rho"}));
    EXPECT_EQ(g.layout.at("wake").y, 20.5);
    EXPECT_EQ(g.base_dir, "/base");
    EXPECT_NE(g.metadata_json.find("\"author\":\"tests\""), std::string::npos);
}

TEST(GraphJson, RoundTripsExactlyAndSavesByteStable) {
    LoadResult first = graph_from_json_text(kGraph, {});
    ASSERT_TRUE(first.ok());
    const std::string saved = graph_to_json_text(first.graph);
    LoadResult second = graph_from_json_text(saved, {});
    ASSERT_TRUE(second.ok());
    EXPECT_EQ(first.graph, second.graph);
    EXPECT_EQ(graph_to_json_text(second.graph), saved);
    // Doubles survive bit for bit, including the last ulp.
    EXPECT_EQ(std::get<double>(second.graph.nodes[2].params.at("tiny")), 1.0000000000000002);
    // Stable order: format and version first, then nodes, links, layout, metadata; params sorted.
    EXPECT_LT(saved.find("\"format\""), saved.find("\"version\""));
    EXPECT_LT(saved.find("\"version\""), saved.find("\"nodes\""));
    EXPECT_LT(saved.find("\"links\""), saved.find("\"layout\""));
    EXPECT_LT(saved.find("\"cell_size\""), saved.find("\"density\""));
    EXPECT_LT(saved.find("\"density\""), saved.find("\"dims\""));
}

TEST(GraphJson, SavesAtomicallyAndLoadsFromAFile) {
    TempDir dir;
    LoadResult r = graph_from_json_text(kGraph, {});
    save_graph_file(r.graph, dir / "g.json");
    LoadResult back = load_graph_file(dir / "g.json");
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(back.graph, r.graph);
    EXPECT_EQ(back.graph.base_dir, std::filesystem::absolute(dir.path()));
    int files = 0;
    for (auto& e : std::filesystem::directory_iterator(dir.path())) files += e.is_regular_file();
    EXPECT_EQ(files, 1) << "a temporary file was left behind";
}

bool mentions(const LoadResult& r, const std::string& pointer, const std::string& needle) {
    for (const auto& p : r.problems)
        if (p.json_pointer == pointer && p.format().find(needle) != std::string::npos) return true;
    return false;
}

TEST(GraphJson, MalformedJsonSaysWhere) {
    LoadResult r = graph_from_json_text(R"({"format": "plasmaflow-graph", "nodes": [)", {});
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_NE(r.problems[0].message.find("malformed JSON"), std::string::npos);
    EXPECT_NE(r.problems[0].message.find("line 1"), std::string::npos) << r.problems[0].message;
}

TEST(GraphJson, RejectsUnknownTopLevelKeysWrongFormatAndVersion) {
    LoadResult r = graph_from_json_text(R"({"format": "other", "version": 2, "nodes": [], "colour": 1})", {});
    EXPECT_TRUE(mentions(r, "/colour", "unknown top-level key 'colour'")) << r.problems.size();
    EXPECT_TRUE(mentions(r, "/colour", "metadata"));
    EXPECT_TRUE(mentions(r, "/format", "plasmaflow-graph"));
    EXPECT_TRUE(mentions(r, "/version", "unsupported version 2"));
    EXPECT_EQ(r.problems.size(), 3u);
}

TEST(GraphJson, ReportsBadNodesLinksAndValuesEachWithItsPointer) {
    LoadResult r = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [ 3, {"type": "A"}, {"id": "n", "type": "A", "params": {"v": {"x": 1}, "w": [1, 2]}, "extra": 1} ],
      "links": [ {"from": "n", "to": "m.in"}, {"from": "n.out"} ],
      "layout": {"n": [1]} })",
                                        {});
    EXPECT_TRUE(mentions(r, "/nodes/0", "must be an object"));
    EXPECT_TRUE(mentions(r, "/nodes/1/id", "string \"id\""));
    EXPECT_TRUE(mentions(r, "/nodes/2/params/v", "unsupported value an object"));
    EXPECT_TRUE(mentions(r, "/nodes/2/params/w", "unsupported value an array"));
    EXPECT_TRUE(mentions(r, "/nodes/2/extra", "unknown node key 'extra'"));
    EXPECT_TRUE(mentions(r, "/links/0/from", "expected \"node.output\""));
    EXPECT_TRUE(mentions(r, "/links/1", "a link must be"));
    EXPECT_TRUE(mentions(r, "/layout/n", "expected [x, y]"));
    EXPECT_EQ(r.problems.size(), 8u);
}

TEST(GraphJson, MissingGraphFileIsAProblemNotACrash) {
    LoadResult r = load_graph_file("/no/such/graph.json");
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_NE(r.problems[0].message.find("/no/such/graph.json"), std::string::npos);
}

TEST(GraphJson, CommandLineLiterals) {
    EXPECT_EQ(std::get<double>(parse_param_literal("-3.2e6")), -3.2e6);
    EXPECT_EQ(std::get<std::int64_t>(parse_param_literal("12")), 12);
    EXPECT_EQ(std::get<bool>(parse_param_literal("true")), true);
    EXPECT_EQ(std::get<Vec3>(parse_param_literal("[1e-7,2e-7,3e-7]"))[2], 3e-7);
    EXPECT_EQ(std::get<Int3>(parse_param_literal("[1,2,3]")), (Int3{1, 2, 3}));
    EXPECT_EQ(std::get<std::string>(parse_param_literal("F.h5")), "F.h5");
    EXPECT_EQ(std::get<std::string>(parse_param_literal("\"quoted\"")), "quoted");
    EXPECT_EQ(std::get<std::string>(parse_param_literal("/rho")), "/rho");
}

}  // namespace graph_json_test
}  // namespace
}  // namespace pf::test

namespace pf {
namespace {
namespace graph_json_test {

TEST(GraphJson, ANumberTooLargeForADoubleIsAProblemNotACrash) {
    const LoadResult r = graph_from_json_text(
        R"({"format": "plasmaflow-graph", "version": 1, "nodes": [{"id": "a", "type": "T", "params": {"v": 1e999}}],
            "links": []})",
        {});
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_NE(r.problems[0].message.find("out of the range of a double"), std::string::npos) << r.problems[0].message;
    // On the command line the literal stays text, which validation then refuses by type.
    EXPECT_TRUE(std::holds_alternative<std::string>(parse_param_literal("1e999")));
    EXPECT_EQ(std::get<double>(parse_param_literal("1e300")), 1e300);
}

TEST(GraphJson, NestingDeeperThanTheLimitIsRefusedWhileParsing) {
    // 100,000 levels in "metadata": the serialiser (recursive) would overflow the stack on save.
    const std::string deep = std::string(100000, '[') + std::string(100000, ']');
    const LoadResult r = graph_from_json_text(
        R"({"format": "plasmaflow-graph", "version": 1, "nodes": [], "links": [], "metadata": {"x": )" + deep + "}}",
        {});
    ASSERT_EQ(r.problems.size(), 1u);
    EXPECT_NE(r.problems[0].message.find("nested deeper than 256 levels"), std::string::npos) << r.problems[0].message;
    // 200 levels are fine, and survive a save.
    const std::string ok = std::string(200, '[') + std::string(200, ']');
    const LoadResult fine = graph_from_json_text(
        R"({"format": "plasmaflow-graph", "version": 1, "nodes": [], "links": [], "metadata": {"x": )" + ok + "}}", {});
    EXPECT_TRUE(fine.ok());
    const std::string saved = graph_to_json_text(fine.graph);
    EXPECT_EQ(std::count(saved.begin(), saved.end(), '['), 200 + 2);  // + "nodes" and "links"
    EXPECT_TRUE(std::holds_alternative<std::string>(parse_param_literal(deep)));
}

TEST(GraphJson, AKeyGivenTwiceInOneObjectIsRefusedNamingIt) {
    // At the top, in a node, in params: each would silently keep only the second value.
    for (const char* text :
         {R"({"format": "plasmaflow-graph", "version": 1, "nodes": [], "links": [], "nodes": []})",
          R"({"format": "plasmaflow-graph", "version": 1, "links": [],
              "nodes": [{"id": "a", "type": "Crop", "id": "b"}]})",
          R"({"format": "plasmaflow-graph", "version": 1, "links": [],
              "nodes": [{"id": "a", "type": "Crop", "params": {"begin": [0, 0, 0], "begin": [1, 1, 1]}}]})"}) {
        const LoadResult r = graph_from_json_text(text, {});
        ASSERT_EQ(r.problems.size(), 1u) << text;
        EXPECT_NE(r.problems[0].message.find("appears twice in one object"), std::string::npos) << r.problems[0].message;
    }
    const LoadResult named = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1, "links": [],
        "nodes": [{"id": "a", "type": "Crop", "params": {"begin": [0, 0, 0], "begin": [1, 1, 1]}}]})", {});
    EXPECT_NE(named.problems[0].message.find("\"begin\""), std::string::npos) << named.problems[0].message;
    // The same key in different objects is fine; a control character in a key is shown escaped.
    const LoadResult fine = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1, "links": [],
        "nodes": [{"id": "a", "type": "Crop"}, {"id": "b", "type": "Crop"}]})", {});
    EXPECT_TRUE(fine.ok());
    const LoadResult escaped = graph_from_json_text(
        "{\"format\": \"plasmaflow-graph\", \"metadata\": {\"\\u001b[31m\": 1, \"\\u001b[31m\": 2}}", {});
    ASSERT_EQ(escaped.problems.size(), 1u);
    EXPECT_EQ(escaped.problems[0].message.find('\x1b'), std::string::npos) << "the escape reached the message raw";
    EXPECT_NE(escaped.problems[0].message.find("\\x1b[31m"), std::string::npos) << escaped.problems[0].message;
}

}  // namespace graph_json_test
}  // namespace
}  // namespace pf
