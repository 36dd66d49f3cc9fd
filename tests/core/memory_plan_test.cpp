// The memory plan: sizes from the information and request passes and the nodes' memory hooks,
// the budget's forms, and a run refused before any node computes.
#include "core/memory_plan.hpp"

#include <gtest/gtest.h>

#include <atomic>

#include "core/executor.hpp"
#include "tests/support/graph_text.hpp"

namespace pf::test {
namespace {
namespace memory_plan_test {

constexpr std::uint64_t MiB = std::uint64_t{1} << 20;

// Source: a float32 field of `dims` samples (described before it runs). Window: reads the
// request, like a reader, so what it gives is what its consumer asks. Corner: asks only the
// first 8 x 8 x 8 samples. Solve: needs `scratch_mb` of working memory and gives a field like its input.
class MemoryPlanTest : public ::testing::Test {
protected:
    MemoryPlanTest() {
        const auto field_decl = [](NodeDecl& d) {
            d.doc = "a test node";
            d.category = "Tests";
            d.outputs = {port("field", ValueType::ScalarField3D, "a field")};
        };
        const auto make = [this](ComputeContext& ctx) {
            ++computed;
            const FieldInfo* in = ctx.input_info("field");
            Grid3 g;
            g.dims = in ? in->grid.dims : Dims3{4, 4, 4};
            ctx.set_output("field", std::make_shared<const ScalarField3D>(g, SampleBuffer(std::vector<float>(g.size()))));
        };
        NodeDecl source;
        source.type = "Source";
        field_decl(source);
        source.params = {int3_param("dims", {64, 64, 64}, 1, 1 << 20, "samples per axis")};
        source.describe = [](ComputeContext& ctx) {
            const Int3 n = ctx.int3("dims");
            FieldInfo info;
            info.grid.dims = {static_cast<std::size_t>(n[0]), static_cast<std::size_t>(n[1]), static_cast<std::size_t>(n[2])};
            info.precision = Precision::Float32;
            ctx.set_output_info("field", info);
        };
        registry.add({source, make});

        NodeDecl opaque;  // says nothing before it runs
        opaque.type = "Opaque";
        field_decl(opaque);
        registry.add({opaque, make});

        NodeDecl window = source;
        window.type = "Window";
        window.reads_request = true;
        registry.add({window, make});

        NodeDecl corner;
        corner.type = "Corner";
        field_decl(corner);
        corner.inputs = {port("field", ValueType::ScalarField3D, "a field")};
        corner.describe = [](ComputeContext& ctx) {
            if (const FieldInfo* in = ctx.input_info("field")) {
                FieldInfo out = *in;
                out.grid.dims = {8, 8, 8};
                ctx.set_output_info("field", out);
            }
        };
        corner.request_inputs = [](ComputeContext& ctx) {
            FieldRequest r;
            r.box.lo = {0, 0, 0};
            r.box.hi = {7, 7, 7};  // spacing 1 m: the first 8 samples per axis
            ctx.request_input("field", r);
        };
        registry.add({corner, make});

        NodeDecl solve;
        solve.type = "Solve";
        field_decl(solve);
        solve.inputs = {port("field", ValueType::ScalarField3D, "a field")};
        solve.params = {integer_param("scratch_mb", 100, 0, 1 << 30, "working memory (MiB)")};
        solve.describe = [](ComputeContext& ctx) {
            if (const FieldInfo* in = ctx.input_info("field")) ctx.set_output_info("field", *in);
        };
        solve.memory = [](ComputeContext& ctx) {
            const FieldInfo* in = ctx.input_info("field");
            if (!in) throw std::runtime_error("unknown");
            MemoryNeed need;
            need.working = static_cast<std::uint64_t>(ctx.integer("scratch_mb")) * MiB;
            need.what = "its scratch";
            return need;
        };
        registry.add({solve, make});
    }

    RunOptions options(std::uint64_t limit, int threads = 1) {
        RunOptions o;
        o.threads = threads;
        o.memory_limit = MemoryLimit{limit, "a test's limit"};
        return o;
    }

    NodeRegistry registry;
    std::atomic<int> computed{0};
};

const char* kChain = R"(
  "nodes": [ {"id": "src", "type": "Source", "params": {"dims": [128, 128, 64]}},
             {"id": "solve", "type": "Solve", "params": {"scratch_mb": 300}} ],
  "links": [ {"from": "src.field", "to": "solve.field"} ])";

TEST_F(MemoryPlanTest, OutputsFromTheirInformationAndWorkingMemoryFromTheHook) {
    const MemoryPlan plan = plan_memory(graph_from(kChain), registry, options(0));
    ASSERT_EQ(plan.nodes.size(), 2u);
    const std::uint64_t field = 128 * 128 * 64 * 4;  // 4 MiB
    EXPECT_TRUE(plan.nodes[0].known);
    EXPECT_EQ(plan.nodes[0].outputs, field);
    EXPECT_EQ(plan.nodes[1].outputs, field);  // no outputs from the hook: from the information
    EXPECT_EQ(plan.nodes[1].working, 300 * MiB);
    EXPECT_EQ(plan.peak(), 2 * field + 300 * MiB);
    EXPECT_EQ(plan.nodes[plan.largest].id, "solve");
    EXPECT_EQ(computed.load(), 0) << "planning computes nothing";
}

TEST_F(MemoryPlanTest, ARunOverTheBudgetIsRefusedBeforeAnyNodeComputes) {
    try {
        Executor(registry).run(graph_from(kChain), options(200 * MiB));
        FAIL() << "expected a refusal";
    } catch (const UserError& e) {
        EXPECT_EQ(e.code(), ErrorCode::TooLarge);
        EXPECT_EQ(e.where().node_id, "solve");
        const std::string m = e.format();
        EXPECT_NE(m.find("node 'solve'"), std::string::npos) << m;
        EXPECT_NE(m.find("308 MiB"), std::string::npos) << m;  // 2 x 4 MiB + 300 MiB
        EXPECT_NE(m.find("200 MiB"), std::string::npos) << m;
        EXPECT_NE(m.find("its scratch"), std::string::npos) << m;
        EXPECT_NE(m.find("--memory-limit"), std::string::npos) << m;
    }
    EXPECT_EQ(computed.load(), 0);
    // Within the budget, or with no budget, it runs, and the result carries the plan.
    RunResult r = Executor(registry).run(graph_from(kChain), options(400 * MiB));
    EXPECT_TRUE(r.ok());
    EXPECT_EQ(r.memory_plan.peak(), 2 * 128 * 128 * 64 * 4 + 300 * MiB);
    EXPECT_TRUE(Executor(registry).run(graph_from(kChain), options(0)).ok());
    EXPECT_EQ(computed.load(), 4);
}

TEST_F(MemoryPlanTest, TheRequestsShapeThePlan) {
    // A reader of a huge grid cut by its consumer: only what it will read counts, so a small
    // piece of a file larger than memory is not refused.
    const char* g = R"(
      "nodes": [ {"id": "read", "type": "Window", "params": {"dims": [100000, 100000, 100000]}},
                 {"id": "corner", "type": "Corner"},
                 {"id": "solve", "type": "Solve", "params": {"scratch_mb": 1}} ],
      "links": [ {"from": "read.field", "to": "corner.field"}, {"from": "corner.field", "to": "solve.field"} ])";
    const MemoryPlan plan = plan_memory(graph_from(g), registry, options(64 * MiB));
    ASSERT_EQ(plan.nodes.size(), 3u);
    EXPECT_EQ(plan.nodes[0].outputs, 8u * 8 * 8 * 4);
    EXPECT_EQ(plan.nodes[2].outputs, 8u * 8 * 8 * 4);  // re-described from the corner
    EXPECT_FALSE(plan.over());
    // Without requests the reader would read it all: refused.
    RunOptions all = options(64 * MiB);
    all.use_requests = false;
    EXPECT_TRUE(plan_memory(graph_from(g), registry, all).over());
}

TEST_F(MemoryPlanTest, ConcurrentWorkingNeedsAddUpToTheThreads) {
    const char* g = R"(
      "nodes": [ {"id": "src", "type": "Source", "params": {"dims": [4, 4, 4]}},
                 {"id": "a", "type": "Solve", "params": {"scratch_mb": 100}},
                 {"id": "b", "type": "Solve", "params": {"scratch_mb": 50}},
                 {"id": "c", "type": "Solve", "params": {"scratch_mb": 10}} ],
      "links": [ {"from": "src.field", "to": "a.field"}, {"from": "src.field", "to": "b.field"},
                 {"from": "src.field", "to": "c.field"} ])";
    EXPECT_EQ(plan_memory(graph_from(g), registry, options(0, 1)).working, 100 * MiB);
    EXPECT_EQ(plan_memory(graph_from(g), registry, options(0, 2)).working, 150 * MiB);
    EXPECT_EQ(plan_memory(graph_from(g), registry, options(0, 8)).working, 160 * MiB);
}

TEST_F(MemoryPlanTest, WhatCannotBeKnownBeforeRunningIsSaidAndNotCounted) {
    const char* g = R"(
      "nodes": [ {"id": "src", "type": "Opaque"}, {"id": "solve", "type": "Solve"} ],
      "links": [ {"from": "src.field", "to": "solve.field"} ])";
    const MemoryPlan plan = plan_memory(graph_from(g), registry, options(1));
    ASSERT_EQ(plan.nodes.size(), 2u);
    EXPECT_FALSE(plan.nodes[0].known);
    EXPECT_NE(plan.nodes[0].what.find("known only when it runs"), std::string::npos);
    EXPECT_FALSE(plan.nodes[1].known);  // its input's grid is unknown: the hook throws
    EXPECT_EQ(plan.peak(), 0u);
    EXPECT_FALSE(plan.over());  // unknown is not refused
}

TEST(MemoryLimit, ParsesSizesSharesAndNone) {
    EXPECT_EQ(parse_memory_limit("16G")->bytes, std::uint64_t{16} << 30);
    EXPECT_EQ(parse_memory_limit("16GiB")->bytes, std::uint64_t{16} << 30);
    EXPECT_EQ(parse_memory_limit("512M")->bytes, std::uint64_t{512} << 20);
    EXPECT_EQ(parse_memory_limit("512m")->bytes, std::uint64_t{512} << 20);
    EXPECT_EQ(parse_memory_limit("1.5T")->bytes, std::uint64_t{3} << 39);
    EXPECT_EQ(parse_memory_limit("2048K")->bytes, std::uint64_t{2} << 20);
    EXPECT_EQ(parse_memory_limit("1000000")->bytes, 1000000u);
    EXPECT_EQ(parse_memory_limit("none")->bytes, 0u);
    const std::uint64_t phys = physical_memory_bytes();
    ASSERT_GT(phys, std::uint64_t{64} << 20);
    const auto half = parse_memory_limit("50%");
    ASSERT_TRUE(half);
    EXPECT_NEAR(static_cast<double>(half->bytes), 0.5 * static_cast<double>(phys), 1.0);
    for (const char* bad : {"", "0", "-1G", "12X", "150%", "abc", "1e999", "G", "5 G", "nan"})
        EXPECT_FALSE(parse_memory_limit(bad)) << bad;
    const MemoryLimit d = default_memory_limit();
    EXPECT_NEAR(static_cast<double>(d.bytes), kDefaultMemoryFraction * static_cast<double>(phys), 1.0);
    EXPECT_NE(d.source.find("physical memory"), std::string::npos) << d.source;
}

TEST(MemoryLimit, BytesAreWrittenForPeople) {
    EXPECT_EQ(bytes_text(12), "12 B");
    EXPECT_EQ(bytes_text(4096), "4.0 KiB");
    EXPECT_EQ(bytes_text(312 * MiB), "312 MiB");
    EXPECT_EQ(bytes_text(std::uint64_t{3} << 29), "1.50 GiB");
}

}  // namespace memory_plan_test
}  // namespace
}  // namespace pf::test
