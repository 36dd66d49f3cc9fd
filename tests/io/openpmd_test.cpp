// The openPMD layer under the reader nodes: physical dimensions known before anything runs,
// reads of only the box and stride asked for, and cache keys that hold the iteration and the file.
// The nodes' own tests are tests/nodes/ReadOpenPMDMesh_test.cpp, ReadOpenPMDParticles_test.cpp and
// WriteOpenPMD_test.cpp; the real files, openpmd_real_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/executor.hpp"
#include "core/validate.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/openpmd/openpmd.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/openpmd_files.hpp"

namespace pf::test {
namespace {
namespace openpmd_test {

namespace fs = std::filesystem;
using namespace openpmd_files;

TEST(OpenPMDDimensions, CaughtBeforeAnythingRunsWhenOnlyTheFileKnowsThem) {
    TempDir dir;
    const fs::path p = vector_file(dir);  // E: an electric field
    Graph g;
    g.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}, {"component", std::string("y")}}});
    g.nodes.push_back({"crop", "Crop", {}});  // passes the dimension on; validation cannot know it
    g.nodes.push_back({"potential", "PotentialFromDensity", {}});
    g.links.push_back({{"read", "field"}, {"crop", "field"}});
    g.links.push_back({{"crop", "field"}, {"potential", "density"}});
    ASSERT_TRUE(validate_graph(g, registry()).empty());
    // The information pass reads the file's unitDimension and carries it through Crop.
    const Problems problems = describe_graph(g, registry());
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].node_id, "potential");
    EXPECT_EQ(problems[0].key, "density");
    const std::string want = "input 'density' expects C/m^3 (L^-3 T I) but crop.field will give V/m (L M T^-3 I^-1)";
    EXPECT_NE(problems[0].message.find(want), std::string::npos) << problems[0].message;
    RunOptions opt;
    try {
        Executor(registry()).run(g, opt);
        ADD_FAILURE() << "ran";
    } catch (const UserError& e) {
        EXPECT_EQ(e.code(), ErrorCode::BadGraph);
        EXPECT_NE(e.format().find(want), std::string::npos) << e.format();
    }
}

TEST(OpenPMDRequests, ReadsOnlyTheBoxAndStrideAskedWithTheSameSamples) {
    TempDir dir;
    MeshSpec m;
    m.order = "F";
    m.labels = {"x", "y", "z"};  // F: HDF5 dims reversed (z, y, x)
    m.dims = {14, 10, 12};
    m.spacing = {1, 2, 3};
    m.offset = {10, 20, 30};
    m.position = {0.5, 0, 0};
    const fs::path p = mesh_file(dir, m);
    Graph g;
    g.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}}});
    g.nodes.push_back({"crop", "Crop", {{"begin", Int3{2, 3, 4}}, {"end", Int3{6, 7, 9}}}});
    g.links.push_back({{"read", "field"}, {"crop", "field"}});
    RunOptions with, without;
    without.use_requests = false;
    const RunResult a = Executor(registry()).run(g, with), b = Executor(registry()).run(g, without);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a.find("read")->bytes_read.value_or(0), 4u * 4 * 5 * 8);  // float64 in the file
    EXPECT_EQ(b.find("read")->bytes_read.value_or(0), 12u * 10 * 14 * 8);
    auto fa = value_as<ScalarField3D>(a.find("crop")->outputs.at("field"));
    auto fb = value_as<ScalarField3D>(b.find("crop")->outputs.at("field"));
    ASSERT_EQ(fa->grid(), fb->grid());
    for (std::size_t i = 0; i < fa->size(); ++i) ASSERT_EQ(fa->value(i), fb->value(i));
    // A preview of the reader at twice the spacing is its stride [2, 2, 2].
    Graph only;
    only.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}}});
    RunOptions preview;
    preview.output_coarsening["read"] = 2.0;
    const RunResult c = Executor(registry()).run(only, preview);
    only.nodes[0].params["stride"] = Int3{2, 2, 2};
    const RunResult d = Executor(registry()).run(only, without);
    ASSERT_TRUE(c.ok() && d.ok());
    auto fc = value_as<ScalarField3D>(c.find("read")->outputs.at("field"));
    auto fd = value_as<ScalarField3D>(d.find("read")->outputs.at("field"));
    ASSERT_EQ(fc->grid(), fd->grid());
    for (std::size_t i = 0; i < fc->size(); ++i) ASSERT_EQ(fc->value(i), fd->value(i));
}

TEST(OpenPMDCache, IterationAndFileAreInTheKey) {
    TempDir dir;
    const fs::path p = series_file(dir);
    Graph g;
    g.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}}});
    OutputCache cache(64 << 20);
    RunOptions opt;
    opt.cache = &cache;
    Executor ex(registry());
    EXPECT_EQ(ex.run(g, opt).find("read")->status, NodeStatus::Computed);
    EXPECT_EQ(ex.run(g, opt).find("read")->status, NodeStatus::Cached);
    g.nodes[0].params["iteration_index"] = std::int64_t{0};
    EXPECT_EQ(ex.run(g, opt).find("read")->status, NodeStatus::Computed);
    EXPECT_EQ(ex.run(g, opt).find("read")->status, NodeStatus::Cached);
    // A pattern names no single file: the key holds the files of the selected iteration.
    TempDir d2;
    MeshSpec m;
    auto write = [&](double unit) {
        h5::File f = h5::create_file(d2 / "it_7.h5");
        root_attributes(f, "1.1.0", "fileBased");
        iteration_group(f, "7", 0);
        m.unit_si = unit;
        write_scalar_mesh(f, "7", m);
        m.dims = {4, 3, 6};  // a different size next time, so the identity differs even within a second
    };
    write(1.0);
    g.nodes[0].params = {{"file", (d2 / "it_%T.h5").string()}};
    auto first = ex.run(g, opt);
    EXPECT_EQ(first.find("read")->status, NodeStatus::Computed);
    write(2.0);
    auto second = ex.run(g, opt);
    EXPECT_EQ(second.find("read")->status, NodeStatus::Computed);
    EXPECT_EQ(value_as<ScalarField3D>(second.find("read")->outputs.at("field"))->value(1, 0, 0), 200.0);
}

TEST(OpenPMDDimensions, ElectricFieldIntoPotentialIsRefusedAtValidation) {
    TempDir dir;
    const fs::path p = vector_file(dir);
    Graph g;
    g.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}, {"component", std::string("y")}}});
    g.nodes.push_back({"potential", "PotentialFromDensity", {}});
    g.links.push_back({{"read", "field"}, {"potential", "density"}});
    Problems ps = validate_graph(g, registry());
    ASSERT_EQ(ps.size(), 1u);
    EXPECT_NE(ps[0].message.find("V/m (L M T^-3 I^-1)"), std::string::npos) << ps[0].message;
    EXPECT_NE(ps[0].message.find("C/m^3 (L^-3 T I)"), std::string::npos) << ps[0].message;
    TempDir d2;
    MeshSpec m;
    g.nodes[0].params = {{"file", mesh_file(d2, m).string()}};
    EXPECT_TRUE(validate_graph(g, registry()).empty());
}

TEST(OpenPMDDimensions, Text) {
    EXPECT_EQ(dimension_text(dimension::charge_density()), "C/m^3 (L^-3 T I)");
    EXPECT_EQ(dimension_text(dimension::make(0, 0, 0, 0, 1)), "K (theta)");
    EXPECT_EQ(dimension::potential().over(dimension::length()), dimension::electric_field());
    EXPECT_EQ(dimension_from_unit("V/m"), dimension::electric_field());
    EXPECT_FALSE(dimension_from_unit(""));
}

}  // namespace openpmd_test
}  // namespace
}  // namespace pf::test
