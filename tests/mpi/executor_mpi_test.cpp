// The executor on 1-4 ranks: the same graph gives the serial results (gathered), nodes on slabs
// read and compute only their rows, nodes without distributed code run on rank 0 with their inputs
// gathered, and a failure on one rank is the node's failure on every rank, naming the rank.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>

#include "core/executor.hpp"
#include "core/slabs.hpp"
#include "nodes/register_all_nodes.hpp"
#include "tests/mpi/mpi_test_support.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;
using test::SharedDir;
using test::world;


// A charge density with structure along every axis, 17 x 11 x 9 (17 rows: uneven on 2-4 ranks).
std::shared_ptr<const ScalarField3D> density() {
    return test::make_field({17, 11, 9}, [](std::size_t i, std::size_t j, std::size_t k) {
        const double x = static_cast<double>(i) - 8.3, y = static_cast<double>(j) - 5.1, z = static_cast<double>(k) - 4.2;
        return 1e-6 * std::exp(-(x * x / 20 + y * y / 9 + z * z / 7)) * (1 + 0.1 * std::sin(static_cast<double>(i * j + k)));
    }, {2e-7, 3e-7, 2.5e-7}, {-1e-6, 0, 5e-7});
}

// Rank 0 writes the density to dir/rho.h5; everyone waits for it.
void write_density(const SharedDir& dir) {
    if (world().rank() == 0)
        test::run_node("WriteHDF5", {{"field", Value{density()}}}, {{"file", std::string("rho.h5")}, {"field_name", std::string("/rho")}},
                       {}, dir.path());
    world().barrier();
}

RunResult run_graph(const Graph& g, const fs::path& out, bool distributed, const NodeRegistry& reg = test::registry()) {
    RunOptions o;
    o.output_dir = out;
    o.threads = 1;
    if (distributed) o.communicator = &world();
    return Executor(reg).run(g, o);
}

std::shared_ptr<const ScalarField3D> scalar_out(const RunResult& r, const std::string& id, const std::string& port) {
    const NodeRecord* n = r.find(id);
    if (!n) return nullptr;
    auto it = n->outputs.find(port);
    return it == n->outputs.end() ? nullptr : value_as<ScalarField3D>(it->second);
}

TEST(ExecutorMpi, SlabsGiveTheSerialResultAndReadOnlyTheirRows) {
    SharedDir dir;
    write_density(dir);
    const Graph g = test::graph_from(R"("nodes": [
        {"id": "read", "type": "ReadHDF5", "params": {"file": "rho.h5", "dataset": "/rho"}},
        {"id": "grad", "type": "Gradient", "params": {"order": "4"}},
        {"id": "mag", "type": "Magnitude"}],
      "links": [{"from": "read.field", "to": "grad.field"}, {"from": "grad.gradient", "to": "mag.field"}])",
                                     dir.path());
    const RunResult dist = run_graph(g, dir.path(), true);
    ASSERT_TRUE(dist.ok()) << (dist.nodes.empty() ? "" : dist.nodes.back().error);
    const int P = world().size();
    for (const auto& n : dist.nodes) EXPECT_EQ(n.distributed, P > 1) << n.id;
    // Each rank read about its share of the rows (plus two ghost rows per side for order 4).
    const NodeRecord* read = dist.find("read");
    ASSERT_TRUE(read && read->bytes_read);
    const RowRange mine = slab_rows(17, world().rank(), P);
    const std::uint64_t plane = 11 * 9 * 8;
    EXPECT_LE(*read->bytes_read, (mine.count + 4) * plane);
    EXPECT_GE(*read->bytes_read, mine.count * plane);

    const Grid3 whole = std::get<FieldInfo>(dist.find("mag")->output_info.at("magnitude")).grid;
    const Value all = gather_rows(dist.find("mag")->outputs.at("magnitude"), whole, world());
    if (world().rank() != 0) return;
    const RunResult serial = run_graph(g, dir.path(), false);
    ASSERT_TRUE(serial.ok());
    auto want = scalar_out(serial, "mag", "magnitude");
    auto got = value_as<ScalarField3D>(all);
    ASSERT_TRUE(want && got);
    ASSERT_EQ(got->grid(), want->grid());
    // The same arithmetic on the same samples: equal, not just close.
    for (std::size_t i = 0; i < want->size(); ++i) ASSERT_EQ(got->value(i), want->value(i)) << "sample " << i;
}

// Reads dataset `name` of an HDF5 file whole, as doubles.
std::vector<double> read_dataset(const fs::path& file, const char* name) {
    std::vector<double> v;
    hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return v;
    hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    if (d >= 0) {
        hid_t s = H5Dget_space(d);
        v.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
        H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
        H5Sclose(s);
        H5Dclose(d);
    }
    H5Fclose(f);
    return v;
}

TEST(ExecutorMpi, TheEfieldGraphWritesTheSerialFile) {
    SharedDir dir;
    write_density(dir);
    auto loaded = load_graph_file(fs::path(PLASMAFLOW_SOURCE_DIR) / "graphs/efield.json");
    ASSERT_TRUE(loaded.problems.empty());
    Graph g = loaded.graph;
    g.base_dir = dir.path();
    for (auto& n : g.nodes)
        if (n.id == "read") {
            n.params["file"] = std::string("rho.h5");
            n.params["dataset"] = std::string("/rho");
        }
    fs::create_directories(dir / "dist");
    world().barrier();
    const RunResult dist = run_graph(g, dir / "dist", true);
    ASSERT_TRUE(dist.ok()) << dist.nodes.back().error;
    if (world().rank() != 0) return;
    fs::create_directories(dir / "serial");
    const RunResult serial = run_graph(g, dir / "serial", false);
    ASSERT_TRUE(serial.ok());
    for (const char* name : {"/V", "/E"}) {
        const auto a = read_dataset(dir / "serial/efield.h5", name), b = read_dataset(dir / "dist/efield.h5", name);
        ASSERT_FALSE(a.empty()) << name;
        ASSERT_EQ(a.size(), b.size()) << name;
        double peak = 0, worst = 0;
        for (std::size_t i = 0; i < a.size(); ++i) {
            peak = std::max(peak, std::abs(a[i]));
            worst = std::max(worst, std::abs(a[i] - b[i]));
        }
        // float32 output: the distributed transforms round differently from the serial ones.
        EXPECT_LE(worst, 1e-5 * peak) << name;
    }
}

// A node on slabs that fails on the last rank only (as a read error in one rank's rows would).
NodeRegistry with_failing_node() {
    NodeRegistry reg;
    register_all_nodes(reg);
    NodeType t;
    t.decl.type = "FailOnLastRank";
    t.decl.label = "fail on the last rank";
    t.decl.category = "Test";
    t.decl.doc = "passes its field through, except on the last rank";
    t.decl.inputs = {port("field", ValueType::ScalarField3D, "in")};
    t.decl.outputs = {port("field", ValueType::ScalarField3D, "out")};
    t.decl.distribution = Distribution::Slabs;
    t.decl.describe = [](ComputeContext& ctx) {
        if (const FieldInfo* f = ctx.input_info("field")) ctx.set_output_info("field", *f);
    };
    t.decl.request_inputs = [](ComputeContext& ctx) { ctx.request_input("field", ctx.request()); };
    t.compute = [](ComputeContext& ctx) {
        const Communicator& c = ctx.communicator();
        if (c.distributed() && c.rank() == c.size() - 1)
            throw ctx.error(ErrorCode::BadInput, "field", "bad samples in this rank's rows", "rho.h5");
        ctx.set_output("field", Value{ctx.input<ScalarField3D>("field")});
    };
    reg.add(std::move(t));
    return reg;
}

TEST(ExecutorMpi, AFailureOnOneRankFailsTheNodeOnEveryRankAndNamesTheRank) {
    if (world().size() < 2) GTEST_SKIP() << "needs two ranks";
    SharedDir dir;
    write_density(dir);
    const NodeRegistry reg = with_failing_node();
    const Graph g = test::graph_from(R"("nodes": [
        {"id": "read", "type": "ReadHDF5", "params": {"file": "rho.h5", "dataset": "/rho"}},
        {"id": "bad", "type": "FailOnLastRank"},
        {"id": "write", "type": "WriteHDF5", "params": {"file": "never.h5"}}],
      "links": [{"from": "read.field", "to": "bad.field"}, {"from": "bad.field", "to": "write.field"}])",
                                     dir.path());
    const RunResult r = run_graph(g, dir.path(), true, reg);
    EXPECT_FALSE(r.ok());
    const NodeRecord* bad = r.find("bad");
    ASSERT_TRUE(bad);
    EXPECT_EQ(bad->status, NodeStatus::Failed);
    const std::string last = "rank " + std::to_string(world().size() - 1) + " of " + std::to_string(world().size());
    EXPECT_NE(bad->error.find(last), std::string::npos) << bad->error;
    EXPECT_NE(bad->error.find("bad samples"), std::string::npos) << bad->error;
    EXPECT_EQ(r.find("write")->status, NodeStatus::Skipped);
    EXPECT_FALSE(fs::exists(dir / "never.h5"));
}

TEST(ExecutorMpi, NodesWithoutDistributedCodeRunOnRankZeroOnTheGatheredField) {
    SharedDir dir;
    write_density(dir);
    // Downsample has no distributed code: it runs on rank 0 on the gathered density.
    const Graph g = test::graph_from(R"("nodes": [
        {"id": "read", "type": "ReadHDF5", "params": {"file": "rho.h5", "dataset": "/rho"}},
        {"id": "coarse", "type": "Downsample"}],
      "links": [{"from": "read.field", "to": "coarse.field"}])",
                                     dir.path());
    const RunResult r = run_graph(g, dir.path(), true);
    ASSERT_TRUE(r.ok()) << r.find("coarse")->error;
    EXPECT_EQ(r.find("read")->distributed, world().size() > 1);
    EXPECT_FALSE(r.find("coarse")->distributed);
    // The memory plan: rank 0 holds the gathered density (the whole field, float64 here) besides
    // its own rows; the other ranks do not run the node.
    const auto planned = [&](const std::string& id) {
        for (const NodeMemory& m : r.memory_plan.nodes)
            if (m.id == id) return m;
        ADD_FAILURE() << id << " is not in the plan";
        return NodeMemory{};
    };
    const NodeMemory coarse = planned("coarse");
    EXPECT_TRUE(coarse.known);
    if (world().size() > 1 && world().rank() == 0) {
        EXPECT_GE(coarse.working, density()->size() * sizeof(double)) << coarse.what;
        EXPECT_NE(coarse.what.find("gathered on rank 0"), std::string::npos) << coarse.what;
    }
    if (world().rank() != 0) {
        EXPECT_EQ(coarse.outputs + coarse.working, 0u) << coarse.what;
        EXPECT_TRUE(r.find("coarse")->on_rank_zero);
        EXPECT_TRUE(r.find("coarse")->outputs.empty());
        return;
    }
    const RunResult serial = run_graph(g, dir.path(), false);
    auto want = scalar_out(serial, "coarse", "field");
    auto got = scalar_out(r, "coarse", "field");
    ASSERT_TRUE(want && got);
    ASSERT_EQ(got->grid(), want->grid());
    for (std::size_t i = 0; i < want->size(); ++i) ASSERT_EQ(got->value(i), want->value(i)) << "sample " << i;
}

}  // namespace
}  // namespace pf
