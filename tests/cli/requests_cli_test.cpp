// The request pass from the command line: --preview, --no-requests, the report's request, grid and
// bytes_read, and validate refusing a dimension that only the information pass knows.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/cli_run.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace requests_cli_test {

namespace fs = std::filesystem;

// A reader of the built-in wakefield (no file: ReadHDF5's built-in dataset) and a crop of it.
const char* kGraph = R"({"format": "plasmaflow-graph", "version": 1,
  "nodes": [{"id": "read", "type": "ReadHDF5"},
            {"id": "crop", "type": "Crop", "params": {"begin": [100, 150, 150], "end": [140, 250, 250]}},
            {"id": "stats", "type": "FieldStatistics"}],
  "links": [{"from": "read.field", "to": "crop.field"}, {"from": "crop.field", "to": "stats.field"}]})";

nlohmann::json report_node(const fs::path& report, const std::string& id) {
    std::ifstream in(report);
    const auto j = nlohmann::json::parse(in);
    for (const auto& n : j["nodes"])
        if (n["id"] == id) return n;
    return {};
}

TEST(RequestsCli, ReportSaysWhatWasAskedAndPreviewCoarsens) {
    TempDir dir;
    std::ofstream(dir / "g.json") << kGraph;
    const CliResult r = cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string(), "--report",
                             (dir / "r.json").string()});
    ASSERT_EQ(r.code, 0) << r.err;
    const auto read = report_node(dir / "r.json", "read");
    ASSERT_TRUE(read["request"].is_object()) << read.dump();  // the crop's box
    EXPECT_EQ(read["grid"]["field"]["dims"], nlohmann::json::array({40, 100, 100}));
    const CliResult p = cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string(), "--report",
                             (dir / "p.json").string(), "--preview", "read=2"});
    ASSERT_EQ(p.code, 0) << p.err;
    EXPECT_EQ(report_node(dir / "p.json", "crop")["grid"]["field"]["dims"], nlohmann::json::array({20, 50, 50}));
    const CliResult n = cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string(), "--report",
                             (dir / "n.json").string(), "--no-requests"});
    ASSERT_EQ(n.code, 0) << n.err;
    EXPECT_EQ(report_node(dir / "n.json", "read")["request"], "full");
    EXPECT_EQ(report_node(dir / "n.json", "read")["grid"]["field"]["dims"], nlohmann::json::array({241, 401, 401}));
    // Bad previews are named.
    for (const std::vector<std::string>& bad : {std::vector<std::string>{"--preview", "read=0.5"},
                                                std::vector<std::string>{"--preview", "read"},
                                                std::vector<std::string>{"--preview", "nobody=2"}}) {
        std::vector<std::string> args{"run", (dir / "g.json").string(), "--out", (dir / "out").string()};
        args.insert(args.end(), bad.begin(), bad.end());
        const CliResult b = cli(args);
        EXPECT_EQ(b.code, 2) << bad[1];
        EXPECT_NE(b.err.find("--preview"), std::string::npos) << b.err;
    }
}

TEST(RequestsCli, ValidateRefusesADimensionKnownOnlyFromTheInformationPass) {
    TempDir dir;
    std::ofstream(dir / "g.json") << R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [8, 8, 8], "particles_per_species": 10}},
                {"id": "pot", "type": "PotentialFromDensity"},
                {"id": "crop", "type": "Crop"},
                {"id": "again", "type": "PotentialFromDensity"}],
      "links": [{"from": "wake.rho", "to": "pot.density"}, {"from": "pot.potential", "to": "crop.field"},
                {"from": "crop.field", "to": "again.density"}]})";
    const CliResult v = cli({"validate", (dir / "g.json").string()});
    EXPECT_EQ(v.code, 2);
    EXPECT_NE(v.err.find("node 'again'"), std::string::npos) << v.err;
    EXPECT_NE(v.err.find("crop.field will give V"), std::string::npos) << v.err;
    const CliResult r = cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string()});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("node 'again'"), std::string::npos) << r.err;
}

}  // namespace requests_cli_test
}  // namespace
}  // namespace pf::test
