#include "core/executor.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/test_nodes.hpp"

namespace pf::test {
namespace {
namespace executor_test {

class ExecutorTest : public ::testing::Test {
protected:
    ExecutorTest() { register_test_nodes(registry, probe, &cancel); }

    RunResult run(const Graph& g, std::vector<std::string> targets = {}, int threads = 2) {
        RunOptions o;
        o.targets = std::move(targets);
        o.threads = threads;
        o.cache = &cache;
        o.cancel = &cancel;
        return Executor(registry).run(g, o);
    }
    static double out(const RunResult& r, const std::string& id) {
        const NodeRecord* n = r.find(id);
        EXPECT_TRUE(n) << id;
        return n ? std::get<double>(n->outputs.at("out")) : 0.0;
    }

    NodeRegistry registry;
    Probe probe;
    std::atomic<bool> cancel{false};
    OutputCache cache{std::size_t{1} << 30};
};

// a --> sum <-- b ;  c (unrelated)
const char* kDiamond = R"(
  "nodes": [ {"id": "a", "type": "Number", "params": {"value": 2}},
             {"id": "b", "type": "Number", "params": {"value": 3}},
             {"id": "sum", "type": "Add"},
             {"id": "twice", "type": "Add"},
             {"id": "c", "type": "Number", "params": {"value": 7}} ],
  "links": [ {"from": "a.out", "to": "sum.a"}, {"from": "b.out", "to": "sum.b"},
             {"from": "sum.out", "to": "twice.a"}, {"from": "sum.out", "to": "twice.b"} ])";

TEST_F(ExecutorTest, ComputesEverySinkByDefault) {
    RunResult r = run(graph_from(kDiamond));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(out(r, "sum"), 5.0);
    EXPECT_EQ(out(r, "twice"), 10.0);
    EXPECT_EQ(out(r, "c"), 7.0);
}

TEST_F(ExecutorTest, RunsOnlyTheAncestorsOfTheRequestedOutput) {
    RunResult r = run(graph_from(kDiamond), {"sum"});
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.nodes.size(), 3u);
    EXPECT_EQ(probe.runs_of("a"), 1);
    EXPECT_EQ(probe.runs_of("sum"), 1);
    EXPECT_EQ(probe.runs_of("twice"), 0);
    EXPECT_EQ(probe.runs_of("c"), 0);
    EXPECT_EQ(r.find("c"), nullptr);
}

TEST_F(ExecutorTest, ChangedParameterRecomputesExactlyItsDependants) {
    Graph g = graph_from(kDiamond);
    ASSERT_TRUE(run(g).ok());
    EXPECT_EQ(probe.total_runs(), 5);
    RunResult same = run(g);  // nothing changed: everything from the cache
    EXPECT_EQ(probe.total_runs(), 5);
    EXPECT_EQ(same.count(NodeStatus::Cached), 5u);

    g.find("b")->params["value"] = 4.0;
    RunResult r = run(g);
    EXPECT_EQ(out(r, "twice"), 12.0);
    EXPECT_EQ(probe.runs_of("a"), 1);
    EXPECT_EQ(probe.runs_of("c"), 1);
    EXPECT_EQ(probe.runs_of("b"), 2);
    EXPECT_EQ(probe.runs_of("sum"), 2);
    EXPECT_EQ(probe.runs_of("twice"), 2);
    EXPECT_EQ(r.find("a")->status, NodeStatus::Cached);
    EXPECT_EQ(r.find("sum")->status, NodeStatus::Computed);

    g.find("b")->params["value"] = 3.0;  // back to a value seen before: cached again
    run(g);
    EXPECT_EQ(probe.runs_of("b"), 2);
    EXPECT_EQ(probe.runs_of("twice"), 2);
}

TEST_F(ExecutorTest, SettingADefaultExplicitlyKeepsTheCacheKey) {
    Graph g = graph_from(kDiamond);
    run(g);
    g.find("sum")->params["offset"] = std::int64_t{0};  // same value as the default, as an integer
    RunResult r = run(g);
    EXPECT_EQ(r.find("sum")->status, NodeStatus::Cached);
}

TEST_F(ExecutorTest, IndependentBranchesRunConcurrently) {
    Graph g = graph_from(R"("nodes": [{"id": "x", "type": "Meet"}, {"id": "y", "type": "Meet"}], "links": [])");
    RunResult r = run(g, {}, 2);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(probe.max_active.load(), 2) << "two independent nodes never overlapped with two workers";
}

TEST_F(ExecutorTest, OneWorkerRunsOneNodeAtATime) {
    Graph g = graph_from(R"("nodes": [{"id": "x", "type": "Meet"}, {"id": "y", "type": "Meet"}], "links": [])");
    probe.rendezvous = 100;  // the rendezvous counts as met: no Meet waits for a partner
    RunOptions o;
    o.threads = 1;
    RunResult r = Executor(registry).run(g, o);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(probe.max_active.load(), 1);
}

TEST_F(ExecutorTest, SameResultsWithOneTwoAndManyWorkers) {
    // A wide, deep graph: 40 chains of 10 adders from two sources.
    std::string nodes = R"({"id": "s1", "type": "Number", "params": {"value": 1.5}}, {"id": "s2", "type": "Number"})";
    std::string links;
    for (int c = 0; c < 40; ++c)
        for (int d = 0; d < 10; ++d) {
            std::string id = "n" + std::to_string(c) + "_" + std::to_string(d);
            nodes += R"(, {"id": ")" + id + R"(", "type": "Add", "params": {"offset": )" + std::to_string(c * d) + "}}";
            std::string prev = d == 0 ? "s1" : "n" + std::to_string(c) + "_" + std::to_string(d - 1);
            links += std::string(links.empty() ? "" : ", ") + R"({"from": ")" + prev + R"(.out", "to": ")" + id +
                     R"(.a"}, {"from": "s2.out", "to": ")" + id + R"(.b"})";
        }
    Graph g = graph_from(R"("nodes": [)" + nodes + R"(], "links": [)" + links + "]");
    std::vector<double> reference;
    for (int threads : {1, 2, 8}) {
        RunOptions o;
        o.threads = threads;
        RunResult r = Executor(registry).run(g, o);
        ASSERT_TRUE(r.ok());
        std::vector<double> values;
        for (const auto& n : r.nodes) values.push_back(std::get<double>(n.outputs.at("out")));
        if (reference.empty())
            reference = values;
        else
            EXPECT_EQ(values, reference) << threads << " workers";
    }
    EXPECT_EQ(reference.size(), 402u);
}

TEST_F(ExecutorTest, AFailedNodeStopsOnlyItsDependants) {
    Graph g = graph_from(R"(
      "nodes": [{"id": "src", "type": "Number"}, {"id": "bad", "type": "Fail"}, {"id": "after", "type": "Add"},
                {"id": "good", "type": "Add"}],
      "links": [{"from": "src.out", "to": "bad.in"}, {"from": "bad.out", "to": "after.a"},
                {"from": "src.out", "to": "good.a"}])");
    RunResult r = run(g);
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.find("bad")->status, NodeStatus::Failed);
    EXPECT_NE(r.find("bad")->error.find("node 'bad' (Fail)"), std::string::npos) << r.find("bad")->error;
    EXPECT_NE(r.find("bad")->error.find("deliberate failure"), std::string::npos);
    EXPECT_EQ(r.find("after")->status, NodeStatus::Skipped);
    EXPECT_NE(r.find("after")->error.find("upstream node 'bad' failed"), std::string::npos);
    EXPECT_EQ(probe.runs_of("after"), 0);
    EXPECT_EQ(r.find("good")->status, NodeStatus::Computed);
    EXPECT_EQ(out(r, "good"), 1.0);
}

TEST_F(ExecutorTest, FailuresAreNotCached) {
    Graph g = graph_from(R"("nodes": [{"id": "bad", "type": "Fail"}], "links": [])");
    run(g);
    run(g);
    EXPECT_EQ(probe.runs_of("bad"), 2);
}

TEST_F(ExecutorTest, CancellationStopsARunningNodeAndWhatFollows) {
    Graph g = graph_from(R"(
      "nodes": [{"id": "spin", "type": "Spin"}, {"id": "after", "type": "Add"}, {"id": "stop", "type": "Cancel"}],
      "links": [{"from": "spin.out", "to": "after.a"}])");
    auto t0 = std::chrono::steady_clock::now();
    RunResult r = run(g, {}, 2);
    auto seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.find("spin")->status, NodeStatus::Cancelled);
    EXPECT_EQ(r.find("after")->status, NodeStatus::Cancelled);
    EXPECT_EQ(probe.runs_of("after"), 0);
    EXPECT_LT(seconds, 9.0) << "Spin ran to its safety limit: progress() did not see the cancel flag";
}

TEST_F(ExecutorTest, CancelledBeforeStartRunsNothing) {
    cancel = true;
    RunResult r = run(graph_from(kDiamond));
    EXPECT_EQ(probe.total_runs(), 0);
    EXPECT_EQ(r.count(NodeStatus::Cancelled), 5u);
}

TEST_F(ExecutorTest, ALinkIntoAParameterTakesPrecedenceOverTheLiteral) {
    Graph g = graph_from(R"(
      "nodes": [{"id": "k", "type": "Number", "params": {"value": 10}},
                {"id": "one", "type": "Number"},
                {"id": "sum", "type": "Add", "params": {"offset": 1000}}],
      "links": [{"from": "one.out", "to": "sum.a"}, {"from": "k.out", "to": "sum.offset"}])");
    RunResult r = run(g);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(out(r, "sum"), 11.0);
    g.find("k")->params["value"] = 20.0;  // the linked value is part of the cache key
    EXPECT_EQ(out(run(g), "sum"), 21.0);
}

TEST_F(ExecutorTest, ALinkedParameterOutOfRangeFailsTheNodeNamingTheParameter) {
    Graph g = graph_from(R"(
      "nodes": [{"id": "big", "type": "Number", "params": {"value": 1000}}, {"id": "f", "type": "Field"}],
      "links": [{"from": "big.out", "to": "f.n"}])");
    RunResult r = run(g);
    ASSERT_EQ(r.find("f")->status, NodeStatus::Failed);
    EXPECT_NE(r.find("f")->error.find("parameter 'n'"), std::string::npos) << r.find("f")->error;
    EXPECT_NE(r.find("f")->error.find("out of range"), std::string::npos) << r.find("f")->error;
    g.find("big")->params["value"] = 2.5;  // a number into an integer must be integral
    RunResult frac = run(g);
    ASSERT_EQ(frac.find("f")->status, NodeStatus::Failed);
    EXPECT_NE(frac.find("f")->error.find("expected integer"), std::string::npos) << frac.find("f")->error;
}

TEST_F(ExecutorTest, CacheEvictsLeastRecentlyUsedUnderItsBudget) {
    // Each 16^3 float64 field is 32 KiB; a 80 KiB budget holds two.
    OutputCache small(80 << 10);
    auto graph_with = [](double v) {
        return graph_from(R"("nodes": [{"id": "f", "type": "Field", "params": {"n": 16, "value": )" + std::to_string(v) +
                          R"(}}], "links": [])");
    };
    RunOptions o;
    o.cache = &small;
    Executor ex(registry);
    for (double v : {1.0, 2.0, 3.0}) ex.run(graph_with(v), o);
    EXPECT_EQ(small.entries(), 2u);
    EXPECT_EQ(small.evictions(), 1u);
    EXPECT_LE(small.used_bytes(), small.budget());
    EXPECT_EQ(ex.run(graph_with(3.0), o).find("f")->status, NodeStatus::Cached);
    EXPECT_EQ(ex.run(graph_with(1.0), o).find("f")->status, NodeStatus::Computed);  // 1 was evicted
    EXPECT_EQ(probe.runs_of("f"), 4);
}

TEST_F(ExecutorTest, DataIsSharedNotCopiedBetweenConsumers) {
    Graph g = graph_from(R"(
      "nodes": [{"id": "f", "type": "Field"}, {"id": "s1", "type": "FieldSum"}, {"id": "s2", "type": "FieldSum"}],
      "links": [{"from": "f.out", "to": "s1.field"}, {"from": "f.out", "to": "s2.field"}])");
    RunResult r = run(g, {"s1", "s2", "f"});
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(out(r, "s1"), 64.0);
    auto field = value_as<ScalarField3D>(r.find("f")->outputs.at("out"));
    EXPECT_EQ(r.find("f")->output_bytes.at("out"), 64 * sizeof(double));
    // The cache, the record and nothing else hold the one object.
    EXPECT_GE(field.use_count(), 2);
    RunResult again = run(g, {"f"});
    EXPECT_EQ(value_as<ScalarField3D>(again.find("f")->outputs.at("out")).get(), field.get());
}

TEST_F(ExecutorTest, ReaderCacheKeyIncludesTheFileIdentity) {
    TempDir dir;
    { std::ofstream(dir / "a.txt") << "abc"; }
    Graph g = graph_from(R"("nodes": [{"id": "r", "type": "ReadText", "params": {"file": "a.txt"}}], "links": [])",
                         dir.path());
    EXPECT_EQ(out(run(g), "r"), 3.0);  // relative to the graph's folder
    EXPECT_EQ(run(g).find("r")->status, NodeStatus::Cached);
    { std::ofstream(dir / "a.txt") << "abcdef"; }
    RunResult r = run(g);
    EXPECT_EQ(r.find("r")->status, NodeStatus::Computed);
    EXPECT_EQ(out(r, "r"), 6.0);
}

TEST_F(ExecutorTest, RefusesAnInvalidGraphAndAnUnknownTarget) {
    Graph bad = graph_from(R"("nodes": [{"id": "s", "type": "Add"}], "links": [])");
    EXPECT_THROW(run(bad), UserError);
    EXPECT_THROW(run(graph_from(kDiamond), {"nope"}), UserError);
}

TEST_F(ExecutorTest, ReportGivesStatusTimeCacheAndSizes) {
    Graph g = graph_from(R"("nodes": [{"id": "f", "type": "Field"}, {"id": "s", "type": "FieldSum"}],
                             "links": [{"from": "f.out", "to": "s.field"}])");
    run(g);
    auto report = nlohmann::json::parse(run_report_json(run(g)));
    EXPECT_EQ(report["ok"], true);
    ASSERT_EQ(report["nodes"].size(), 2u);
    EXPECT_EQ(report["nodes"][0]["id"], "f");
    EXPECT_EQ(report["nodes"][0]["status"], "cached");
    EXPECT_EQ(report["nodes"][0]["from_cache"], true);
    EXPECT_EQ(report["nodes"][0]["outputs"]["out"]["bytes"], 64 * 8);
    EXPECT_EQ(report["nodes"][1]["outputs"]["out"]["value"], 64.0);
    EXPECT_TRUE(report["nodes"][1]["wall_seconds"].is_number());
}

}  // namespace executor_test
}  // namespace
}  // namespace pf::test
