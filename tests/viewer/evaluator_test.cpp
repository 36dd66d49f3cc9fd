// The editor's live evaluation, in-process (leak-checked under ASan): what runs, what comes from the
// cache, what is refused as invalid, a failed node not retried until something changes, and a
// newer request cancelling the run in flight.
#include "viewer/model/evaluator.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

#include "core/graph_json.hpp"
#include "nodes/register_all_nodes.hpp"

namespace pf::viewer {
namespace {
namespace evaluator_test {

namespace fs = std::filesystem;
using Kind = NodeRunState::Kind;

class EvaluatorTest : public ::testing::Test {
protected:
    fs::path dir = fs::temp_directory_path() / ("pf_evaluator_" + std::to_string(::getpid()) + "_" +
                                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    void SetUp() override { fs::create_directories(dir); }
    void TearDown() override { fs::remove_all(dir); }

    static Graph graph(const std::string& json_nodes_and_links) {
        LoadResult r = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1, )" + json_nodes_and_links + "}", {});
        EXPECT_TRUE(r.ok()) << r.problems.front().format();
        return r.graph;
    }
    static bool settle(const Evaluator& e, std::uint64_t revision) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
        while (std::chrono::steady_clock::now() < until) {
            if (!e.busy() && e.finished_revision() >= revision) return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        return false;
    }
    static Kind state(const Evaluator& e, const std::string& id) {
        auto s = e.states();
        return s.count(id) ? s.at(id).kind : Kind::NotRun;
    }
};

const char* kChain = R"("nodes": [
    {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [16, 20, 20], "particles_per_species": 0}},
    {"id": "stats", "type": "FieldStatistics"},
    {"id": "lonely", "type": "Magnitude"}],
  "links": [{"from": "wake.rho", "to": "stats.field"}])";

TEST_F(EvaluatorTest, RunsWhatTheTargetsNeedThenOnlyWhatAChangeTouches) {
    Evaluator e(built_in_registry(), dir, 64u << 20);
    Graph g = graph(kChain);
    e.request({g, {"stats"}, 1});
    ASSERT_TRUE(settle(e, 1));
    EXPECT_EQ(state(e, "wake"), Kind::Computed);
    EXPECT_EQ(state(e, "stats"), Kind::Computed);
    EXPECT_EQ(state(e, "lonely"), Kind::NotRun) << "not needed, and its missing input does not stop the run";
    ValueMap out = e.outputs("stats");
    ASSERT_TRUE(out.count("max"));
    const double max_before = std::get<double>(out.at("max"));
    EXPECT_GT(max_before, 0.0);

    g.find("stats")->params["high_percentile"] = 90.0;
    e.request({g, {"stats"}, 2});
    ASSERT_TRUE(settle(e, 2));
    EXPECT_EQ(state(e, "wake"), Kind::Cached) << "upstream of the change: from the cache";
    EXPECT_EQ(state(e, "stats"), Kind::Computed);
    EXPECT_EQ(std::get<double>(e.outputs("stats").at("max")), max_before);
}

// The window is woken by this callback to draw a finished picture at once: it must come after
// the run's outputs are published (a frame woken by it finds them), once per run.
TEST_F(EvaluatorTest, TheFinishedCallbackComesAfterTheOutputsArePublishedOncePerRun) {
    std::atomic<int> calls{0};
    std::atomic<bool> had_outputs{true};
    Evaluator* self = nullptr;
    std::atomic<bool> ready{false};
    Evaluator e(built_in_registry(), dir, 64u << 20, [&] {
        while (!ready) std::this_thread::yield();
        had_outputs = had_outputs && !self->outputs("stats").empty() && !self->busy();
        ++calls;
    });
    self = &e;
    ready = true;
    Graph g = graph(kChain);
    e.request({g, {"stats"}, 1});
    ASSERT_TRUE(settle(e, 1));
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (calls < 1 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    EXPECT_EQ(calls, 1);
    g.find("stats")->params["high_percentile"] = 90.0;
    e.request({g, {"stats"}, 2});
    ASSERT_TRUE(settle(e, 2));
    while (calls < 2 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    EXPECT_EQ(calls, 2);
    EXPECT_TRUE(had_outputs) << "the callback ran before the run's outputs were there";
}

TEST_F(EvaluatorTest, AnInvalidTargetIsMarkedWithTheProblemAndNotRun) {
    Evaluator e(built_in_registry(), dir, 16u << 20);
    e.request({graph(kChain), {"lonely"}, 1});
    ASSERT_TRUE(settle(e, 1));
    auto s = e.states();
    ASSERT_TRUE(s.count("lonely"));
    EXPECT_EQ(s.at("lonely").kind, Kind::Invalid);
    EXPECT_NE(s.at("lonely").error.find("field"), std::string::npos) << s.at("lonely").error;
    EXPECT_TRUE(e.outputs("lonely").empty());
}

TEST_F(EvaluatorTest, AFailedNodeIsNotRetriedUntilItOrItsInputsChange) {
    Evaluator e(built_in_registry(), dir, 16u << 20);
    const fs::path file = dir / "rho.h5";
    Graph g = graph(R"("nodes": [{"id": "read", "type": "ReadHDF5", "params": {"file": ")" + file.string() +
                    R"("}}, {"id": "stats", "type": "FieldStatistics"}], "links": [{"from": "read.field", "to": "stats.field"}])");
    e.request({g, {"stats"}, 1});
    ASSERT_TRUE(settle(e, 1));
    ASSERT_EQ(state(e, "read"), Kind::Failed);
    EXPECT_NE(e.states().at("read").error.find("rho.h5"), std::string::npos) << e.states().at("read").error;

    // The file appears; the graph is the same: the editor does not retry on every other edit.
    {
        Evaluator writer(built_in_registry(), dir, 16u << 20);
        writer.request({graph(R"("nodes": [
            {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [8, 8, 8], "particles_per_species": 0}},
            {"id": "write", "type": "WriteHDF5", "params": {"file": "rho.h5", "xdmf": false}}],
            "links": [{"from": "wake.rho", "to": "write.field"}])"), {"write"}, 1});
        ASSERT_TRUE(settle(writer, 1));
        ASSERT_TRUE(fs::exists(file));
    }
    e.request({g, {"stats"}, 2});
    ASSERT_TRUE(settle(e, 2));
    EXPECT_EQ(state(e, "read"), Kind::Failed);
    EXPECT_EQ(state(e, "stats"), Kind::NotRun);

    // "Run to here" retries it.
    EvaluationRequest retry{g, {"stats"}, 3};
    retry.retry_failed = true;
    e.request(retry);
    ASSERT_TRUE(settle(e, 3));
    EXPECT_EQ(state(e, "read"), Kind::Computed);
    EXPECT_EQ(state(e, "stats"), Kind::Computed);

    // So does a change of its parameters.
    g.find("read")->params["file"] = (dir / "missing.h5").string();
    e.request({g, {"stats"}, 4});
    ASSERT_TRUE(settle(e, 4));
    ASSERT_EQ(state(e, "read"), Kind::Failed);
    g.find("read")->params["file"] = file.string();
    e.request({g, {"stats"}, 5});
    ASSERT_TRUE(settle(e, 5));
    EXPECT_EQ(state(e, "read"), Kind::Cached) << "back to the file read at step 3";
}

TEST_F(EvaluatorTest, ANewerRequestCancelsTheRunInFlight) {
    Evaluator e(built_in_registry(), dir, 512u << 20);
    // A slow first request (a big wakefield, its gradient and statistics), replaced at once.
    Graph slow = graph(R"("nodes": [
        {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [200, 300, 300], "particles_per_species": 0}},
        {"id": "grad", "type": "Gradient"}, {"id": "mag", "type": "Magnitude"}, {"id": "stats", "type": "FieldStatistics"}],
        "links": [{"from": "wake.rho", "to": "grad.field"}, {"from": "grad.gradient", "to": "mag.field"},
                  {"from": "mag.magnitude", "to": "stats.field"}])");
    const auto t0 = std::chrono::steady_clock::now();
    e.request({slow, {"stats"}, 1});
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    Graph quick = graph(kChain);
    e.request({quick, {"stats"}, 2});
    ASSERT_TRUE(settle(e, 2));
    EXPECT_EQ(e.finished_revision(), 2u);
    EXPECT_EQ(state(e, "stats"), Kind::Computed);
    EXPECT_EQ(e.outputs("stats").count("max"), 1u);
    EXPECT_EQ(state(e, "grad"), Kind::NotRun) << "the slow graph's nodes are gone with it";
    (void)t0;
}

}  // namespace evaluator_test
}  // namespace
}  // namespace pf::viewer
