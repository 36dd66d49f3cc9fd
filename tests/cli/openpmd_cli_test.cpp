// plasmaflow inspect and run --iterations on openPMD series written by WriteOpenPMD.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "cli/cli.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace openpmd_cli_test {

namespace fs = std::filesystem;

// A fileBased series rho at iterations 10, 20, 30 (values = the iteration number).
fs::path make_series(const TempDir& dir) {
    for (int it : {10, 20, 30}) {
        auto rho = make_field({6, 6, 6}, [&](auto, auto, auto) { return -1e-3 * it; }, {1e-6, 1e-6, 1e-6});
        run_node("WriteOpenPMD", {{"field", rho}},
                 {{"file", std::string("rho_%T.h5")}, {"iteration", std::int64_t{it}}, {"time", 1e-15 * it}}, {},
                 dir.path());
    }
    return dir / "rho_%T.h5";
}

TEST(OpenPMDCli, InspectListsIterationsAndRecords) {
    TempDir dir;
    const fs::path pattern = make_series(dir);
    CliResult r = cli({"inspect", pattern.string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("3 iteration(s)"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("iteration 20 (index 1): time 2e-14 s"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("mesh test (scalar) 6 x 6 x 6 float64"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("C/m^3 (L^-3 T I)"), std::string::npos) << r.out;
    CliResult bad = cli({"inspect", (dir / "none.h5").string()});
    EXPECT_EQ(bad.code, 1);
    EXPECT_NE(bad.err.find("file not found"), std::string::npos) << bad.err;
}

TEST(OpenPMDCli, RunIterationsWritesOneFolderEachAndSharesTheCache) {
    TempDir dir;
    const fs::path pattern = make_series(dir);
    const fs::path graph = dir / "g.json";
    std::ofstream(graph) << R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "read", "type": "ReadOpenPMDMesh"},
                {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [8, 8, 8], "particles_per_species": 10}},
                {"id": "stats", "type": "FieldStatistics"},
                {"id": "write", "type": "WriteOpenPMD", "params": {"file": "out.h5"}},
                {"id": "write2", "type": "WriteHDF5", "params": {"file": "wake.h5"}}],
      "links": [{"from": "read.field", "to": "stats.field"}, {"from": "read.field", "to": "write.field"},
                {"from": "wake.rho", "to": "write2.field"}]})";
    const fs::path out = dir / "out";
    CliResult r = cli({"run", graph.string(), "--set", "read.file=" + pattern.string(), "--iterations", "10:30:10", "--out",
                 out.string()});
    ASSERT_EQ(r.code, 0) << r.err;
    for (int it : {10, 20, 30}) EXPECT_TRUE(fs::exists(out / ("iteration_" + std::to_string(it)) / "out.h5")) << it;
    // The wakefield does not depend on the iteration: computed once, then from the cache.
    EXPECT_NE(r.out.find("from cache"), std::string::npos);
    std::size_t cached = 0;
    for (std::size_t p = r.out.find(": 4 computed, 1 from cache"); p != std::string::npos;
         p = r.out.find(": 4 computed, 1 from cache", p + 1)) ++cached;
    EXPECT_EQ(cached, 2u) << r.out;
    EXPECT_NE(r.out.find("stats.mean = -0.02"), std::string::npos) << r.out;
    CliResult missing = cli({"run", graph.string(), "--set", "read.file=" + pattern.string(), "--iterations", "10:15:5",
                       "--out", out.string()});
    EXPECT_EQ(missing.code, 1);
    EXPECT_NE(missing.err.find("no iteration 15"), std::string::npos) << missing.err;
    CliResult bad = cli({"run", graph.string(), "--iterations", "5:1"});
    EXPECT_EQ(bad.code, 2);
}

TEST(OpenPMDCli, EfieldGraphOnTheSmileiSeries) {
    const fs::path graph = fs::path(PLASMAFLOW_SOURCE_DIR) / "graphs/openpmd_efield.json";
    TempDir dir;
    CliResult missing = cli({"run", graph.string(), "--set", "read.file=" + (dir / "absent.h5").string(), "--out",
                       (dir / "o").string()});
    EXPECT_EQ(missing.code, 1);
    EXPECT_NE(missing.err.find("node 'read' (ReadOpenPMDMesh), parameter 'file'"), std::string::npos) << missing.err;
    EXPECT_NE(missing.err.find("file not found"), std::string::npos) << missing.err;
    const fs::path smilei = fs::path(PLASMAFLOW_SHARED_DIR) / "data/real/smilei/Fields0.h5";
    if (!fs::exists(smilei)) GTEST_SKIP() << smilei << " is absent; the run on real data is skipped";
    CliResult r = cli({"run", graph.string(), "--out", (dir / "o").string()});  // the graph's default: the Smilei file
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("read.iteration = 544"), std::string::npos) << r.out;
    CliResult inspect = cli({"inspect", (dir / "o" / "efield_openpmd.h5").string()});
    EXPECT_NE(inspect.out.find("iteration 544"), std::string::npos) << inspect.out;
    EXPECT_NE(inspect.out.find("mesh E (vector: x y z) 321 x 49 x 49 float64"), std::string::npos) << inspect.out;
    EXPECT_NE(inspect.out.find("mesh V (scalar)"), std::string::npos) << inspect.out;
    // An electric field into the potential is refused before anything runs.
    CliResult refused = cli({"validate", graph.string(), "--set", "read.record=Ex"});
    EXPECT_EQ(refused.code, 2);
    EXPECT_NE(refused.err.find("gives V/m (L M T^-3 I^-1) but input 'density' expects C/m^3 (L^-3 T I)"),
              std::string::npos)
        << refused.err;
}

}  // namespace openpmd_cli_test
}  // namespace
}  // namespace pf::test
