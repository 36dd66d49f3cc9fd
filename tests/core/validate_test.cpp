#include "core/validate.hpp"

#include <gtest/gtest.h>

#include "tests/support/graph_text.hpp"
#include "tests/support/test_nodes.hpp"

namespace pf::test {
namespace {
namespace validate_test {

class ValidateTest : public ::testing::Test {
protected:
    ValidateTest() {
        register_test_nodes(registry, probe);
        NodeDecl d;
        d.type = "Choose";
        d.label = "Choose";
        d.category = "Test";
        d.doc = "enum, vec3 and required parameters";
        d.outputs = {port("out", ValueType::Number, "out")};
        d.params = {enum_param("mode", "fast", {"fast", "exact"}, "mode"),
                    vec3_param("spacing", {1, 1, 1}, 0.0, 1.0, "m", "spacing"),
                    path_param("file", "", FileRole::Input, "file"),
                    [] {
                        ParamDecl p = number_param("must", 0, std::nullopt, std::nullopt, "V", "required");
                        p.default_value = Value{};
                        return p;
                    }()};
        registry.add({d, [](ComputeContext& ctx) { ctx.set_output("out", 0.0); }});
    }

    Problems check(const std::string& text) { return validate_graph(graph_from(text), registry); }

    // The one problem that names `node` and contains `needle`.
    static bool has(const Problems& ps, const std::string& node, const std::string& needle) {
        for (const auto& p : ps)
            if (p.node_id == node && p.format().find(needle) != std::string::npos) return true;
        return false;
    }
    static std::string all(const Problems& ps) {
        std::string s;
        for (const auto& p : ps) s += p.format() + "\n";
        return s;
    }

    NodeRegistry registry;
    Probe probe;
};

TEST_F(ValidateTest, AValidGraphHasNoProblems) {
    auto ps = check(R"("nodes": [{"id": "a", "type": "Number"}, {"id": "s", "type": "Add"},
                                 {"id": "c", "type": "Choose", "params": {"must": 1, "mode": "exact", "spacing": [0.5, 1, 0]}}],
                       "links": [{"from": "a.out", "to": "s.a"}, {"from": "c.out", "to": "s.offset"}])");
    EXPECT_TRUE(ps.empty()) << all(ps);
}

TEST_F(ValidateTest, ReportsEveryProblemAtOnceEachNamingNodeAndKey) {
    auto ps = check(R"(
      "nodes": [
        {"id": "u", "type": "NoSuchNode"},
        {"id": "a", "type": "Number", "params": {"value": "high", "colour": 3}},
        {"id": "b", "type": "Number", "params": {"value": 1e12}},
        {"id": "c", "type": "Choose", "params": {"mode": "slow", "spacing": [0.5, 2, 0]}},
        {"id": "s", "type": "Add"},
        {"id": "t", "type": "Add"},
        {"id": "f", "type": "FieldSum"},
        {"id": "a", "type": "Number"},
        {"id": "bad.id", "type": "Number"}
      ],
      "links": [
        {"from": "a.out", "to": "t.a"}, {"from": "b.out", "to": "t.a"},
        {"from": "a.nope", "to": "t.b"},
        {"from": "a.out", "to": "t.zzz"},
        {"from": "a.out", "to": "f.field"},
        {"from": "ghost.out", "to": "t.offset"}
      ])");
    const std::string text = all(ps);
    EXPECT_TRUE(has(ps, "u", "unknown node type 'NoSuchNode'")) << text;
    EXPECT_TRUE(has(ps, "a", "'value'")) << text;
    EXPECT_TRUE(has(ps, "a", "expected number, got string")) << text;
    EXPECT_TRUE(has(ps, "a", "unknown parameter 'colour'")) << text;
    EXPECT_TRUE(has(ps, "b", "out of range [-1000000000, 1000000000]")) << text;
    EXPECT_TRUE(has(ps, "c", "'slow' is not one of: fast, exact")) << text;
    EXPECT_TRUE(has(ps, "c", "component out of range [0, 1] m")) << text;
    EXPECT_TRUE(has(ps, "c", "missing required parameter 'must'")) << text;
    EXPECT_TRUE(has(ps, "s", "required input 'a' (number) is not linked")) << text;
    EXPECT_TRUE(has(ps, "t", "'a' has more than one incoming link")) << text;
    EXPECT_TRUE(has(ps, "a", "has no output 'nope'")) << text;
    EXPECT_TRUE(has(ps, "t", "no input or parameter 'zzz'")) << text;
    EXPECT_TRUE(has(ps, "f", "incompatible types, number into ScalarField3D")) << text;
    EXPECT_TRUE(has(ps, "ghost", "no node 'ghost'")) << text;
    EXPECT_TRUE(has(ps, "a", "duplicate node id 'a'")) << text;
    EXPECT_TRUE(has(ps, "bad.id", "invalid node id")) << text;
    EXPECT_EQ(ps.size(), 15u) << text;
}

TEST_F(ValidateTest, ProblemsCarryTheJsonPointer) {
    auto ps = check(R"("nodes": [{"id": "a", "type": "Number"}, {"id": "b", "type": "Number", "params": {"value": "x"}}],
                       "links": [])");
    ASSERT_EQ(ps.size(), 1u);
    EXPECT_EQ(ps[0].json_pointer, "/nodes/1/params/value");
    EXPECT_EQ(ps[0].key, "value");
}

TEST_F(ValidateTest, CyclesAreReportedWithTheNodesInThem) {
    auto ps = check(R"(
      "nodes": [{"id": "p", "type": "Add"}, {"id": "q", "type": "Add"}, {"id": "r", "type": "Add"},
                {"id": "solo", "type": "Add"}, {"id": "src", "type": "Number"}],
      "links": [{"from": "p.out", "to": "q.a"}, {"from": "q.out", "to": "r.a"}, {"from": "r.out", "to": "p.a"},
                {"from": "solo.out", "to": "solo.a"}, {"from": "src.out", "to": "p.b"}])");
    const std::string text = all(ps);
    EXPECT_NE(text.find("cycle: p -> q -> r -> p"), std::string::npos) << text;
    EXPECT_NE(text.find("cycle: solo -> solo"), std::string::npos) << text;
    EXPECT_EQ(ps.size(), 2u) << text;
}

TEST_F(ValidateTest, IntegersFeedNumbersAndIntegralNumbersFeedIntegers) {
    EXPECT_TRUE(check(R"("nodes": [{"id": "a", "type": "Number", "params": {"value": 3}},
                                    {"id": "f", "type": "Field", "params": {"n": 2.0}}], "links": [])")
                    .empty());
    auto ps = check(R"("nodes": [{"id": "f", "type": "Field", "params": {"n": 2.5}}], "links": [])");
    ASSERT_EQ(ps.size(), 1u);
    EXPECT_NE(ps[0].message.find("expected integer"), std::string::npos) << ps[0].message;
}

TEST(DeclarationCheck, CatchesInconsistentDeclarations) {
    NodeDecl d;
    d.type = "X";
    d.category = "Test";
    d.doc = "x";
    d.params = {number_param("a", 5, 0, 1, "m", "out of its own range"), enum_param("e", "z", {"x", "y"}, "bad default"),
                number_param("a", 0, 0, 1, "m", "duplicate")};
    auto problems = check_declaration(d);
    ASSERT_EQ(problems.size(), 3u);
    NodeRegistry r;
    EXPECT_THROW(r.add({d, [](ComputeContext&) {}}), std::logic_error);
}

}  // namespace validate_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace validate_test {

// A chain src -> n1 -> n2 -> ... of Add nodes, built in memory (a file of this size takes long to
// write and parse; the JSON loader has its own tests).
Graph chain(std::size_t n, bool close_the_loop) {
    Graph g;
    g.nodes.reserve(n + 1);
    g.links.reserve(2 * n + 1);
    g.nodes.push_back({"src", "Number", {}});
    for (std::size_t i = 1; i <= n; ++i) {
        g.nodes.push_back({"n" + std::to_string(i), "Add", {}});
        const std::string prev = i == 1 ? "src" : "n" + std::to_string(i - 1);
        g.links.push_back({{prev, "out"}, {g.nodes.back().id, "a"}});
        g.links.push_back({{"src", "out"}, {g.nodes.back().id, "b"}});
    }
    if (close_the_loop) g.links.back() = Link{{"n" + std::to_string(n), "out"}, {"n1", "b"}};
    return g;
}

TEST_F(ValidateTest, AChainOfHundredsOfThousandsOfNodesValidatesWithoutRecursion) {
    // 100,000 levels: a recursive depth-first search (a few hundred bytes a frame) overflows an
    // 8 MiB stack.
    const Graph g = chain(100000, false);
    const Problems ps = validate_graph(g, registry);
    EXPECT_TRUE(ps.empty()) << ps.front().format();
    // And a cycle through all of them is still found, once.
    const Problems cyc = validate_graph(chain(100000, true), registry);
    ASSERT_EQ(cyc.size(), 2u) << all(cyc);  // the cycle, and n1.b's second link
    EXPECT_TRUE(has(cyc, "n1", "cycle: n1 -> n2 -> n3")) << cyc[0].message.substr(0, 200);
}

}  // namespace validate_test
}  // namespace
}  // namespace pf::test
