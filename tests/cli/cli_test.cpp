#include "cli/cli.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/support/cli_run.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/scoped_env.hpp"
#include "core/settings.hpp"

namespace pf::test {
namespace {
namespace cli_test {

// A small version of the main job: wakefield -> statistics, wakefield -> writer.
const char* kSmallGraph = R"({
  "format": "plasmaflow-graph", "version": 1,
  "nodes": [
    {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [12, 16, 16], "particles_per_species": 100}},
    {"id": "stats", "type": "FieldStatistics"},
    {"id": "crop", "type": "Crop", "params": {"begin": [1, 1, 1]}},
    {"id": "write", "type": "WriteHDF5", "params": {"file": "small.h5"}}
  ],
  "links": [
    {"from": "wake.rho", "to": "stats.field"},
    {"from": "wake.rho", "to": "crop.field"},
    {"from": "crop.field", "to": "write.field"}
  ]
})";

TEST(Cli, NodesListsEveryDeclaration) {
    CliResult r = cli({"nodes"});
    EXPECT_EQ(r.code, 0);
    for (const auto& t : registry().all()) EXPECT_NE(r.out.find(t.decl.type), std::string::npos) << t.decl.type;
    CliResult md = cli({"nodes", "--markdown"});
    EXPECT_EQ(md.code, 0);
    EXPECT_NE(md.out.find("## Crop"), std::string::npos);
    EXPECT_NE(md.out.find("| `begin` | int3 | [0, 0, 0] |"), std::string::npos) << md.out;
}

TEST(Cli, SettingsListsEveryEnvironmentVariableWithItsValueNow) {
    const ScopedEnv gl("PLASMAFLOW_GL", std::string("osmesa"));
    const ScopedEnv device("PLASMAFLOW_OPENCL_DEVICE", std::nullopt);
    CliResult r = cli({"settings"});
    EXPECT_EQ(r.code, 0);
    ASSERT_FALSE(env_settings().empty());
    for (const EnvSetting& s : env_settings()) EXPECT_NE(r.out.find("\n" + std::string(s.name)), std::string::npos) << s.name;
    const auto gl_at = r.out.find("PLASMAFLOW_GL\n");
    ASSERT_NE(gl_at, std::string::npos);
    const std::string expected = "PLASMAFLOW_GL\n  now:      'osmesa'\n  unset:    auto\n";
    EXPECT_EQ(r.out.substr(gl_at, expected.size()), expected);
    CliResult j = cli({"settings", "--json"});
    EXPECT_EQ(j.code, 0);
    const auto doc = nlohmann::json::parse(j.out);
    ASSERT_EQ(doc.at("settings").size(), env_settings().size());
    for (const auto& e : doc.at("settings")) {
        if (e.at("name") == "PLASMAFLOW_GL") {
            EXPECT_EQ(e.at("value"), "osmesa");
        }
        if (e.at("name") == "PLASMAFLOW_OPENCL_DEVICE") {
            EXPECT_TRUE(e.at("value").is_null());
        }
        EXPECT_FALSE(e.at("meaning").get<std::string>().empty());
    }
    EXPECT_EQ(cli({"settings", "--bogus"}).code, 2);
    EXPECT_THROW(env_setting("PLASMAFLOW_NOT_LISTED"), std::logic_error);
}

TEST(Cli, RunWritesOutputsReportAndSummary) {
    TempDir dir;
    write_text(dir / "g.json", kSmallGraph);
    CliResult r = cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string(), "--report",
                       (dir / "report.json").string(), "--threads", "2"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / "small.h5"));
    EXPECT_NE(r.out.find("stats.max = "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("outputs in"), std::string::npos) << r.out;
    std::ifstream rep(dir / "report.json");
    auto report = nlohmann::json::parse(rep);
    EXPECT_EQ(report["ok"], true);
    EXPECT_EQ(report["nodes"].size(), 4u);
}

TEST(Cli, SetOverridesParametersAndPathsAreRelativeToTheCurrentFolder) {
    TempDir dir;
    write_text(dir / "g.json", kSmallGraph);
    CliResult r = cli({"run", (dir / "g.json").string(), "--out", (dir / "o").string(), "--set",
                       "stats.high_percentile=90", "--set", "write.file=other.h5", "--output", "write"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir / "o" / "other.h5"));
    EXPECT_EQ(r.out.find("stats."), std::string::npos) << "stats is not needed by write, so it must not run";
}

TEST(Cli, BadCommandLinesExitWithTwo) {
    TempDir dir;
    write_text(dir / "g.json", kSmallGraph);
    const std::string g = (dir / "g.json").string();
    EXPECT_EQ(cli({}).code, 2);
    EXPECT_EQ(cli({"frobnicate"}).code, 2);
    EXPECT_EQ(cli({"run"}).code, 2);
    EXPECT_EQ(cli({"run", g, "--threads", "zero"}).code, 2);
    EXPECT_EQ(cli({"run", g, "--bogus"}).code, 2);
    CliResult noparam = cli({"run", g, "--set", "stats.nope=1"});
    EXPECT_EQ(noparam.code, 2);
    EXPECT_NE(noparam.err.find("FieldStatistics has no parameter 'nope'"), std::string::npos) << noparam.err;
    CliResult nonode = cli({"run", g, "--set", "ghost.x=1"});
    EXPECT_NE(nonode.err.find("no node 'ghost'"), std::string::npos) << nonode.err;
    CliResult range = cli({"run", g, "--set", "stats.high_percentile=120"});
    EXPECT_EQ(range.code, 2);
    EXPECT_NE(range.err.find("node 'stats', 'high_percentile'"), std::string::npos) << range.err;
    EXPECT_EQ(cli({"run", g, "--output", "ghost"}).code, 2);
    CliResult empty_out = cli({"run", g, "--out", ""});  // was an uncaught exception (abort)
    EXPECT_EQ(empty_out.code, 2);
    EXPECT_NE(empty_out.err.find("--out needs a folder"), std::string::npos) << empty_out.err;
    // A number no double holds: one clear line and exit 2, in --set and in the graph file.
    CliResult huge = cli({"run", g, "--set", "stats.high_percentile=1e999"});
    EXPECT_EQ(huge.code, 2);
    EXPECT_NE(huge.err.find("1e999 is out of the range of a double"), std::string::npos) << huge.err;
    write_text(dir / "huge.json", R"({"format": "plasmaflow-graph", "version": 1,
        "nodes": [{"id": "w", "type": "SyntheticWakefield", "params": {"density": -1e999}}], "links": []})");
    CliResult in_file = cli({"validate", (dir / "huge.json").string()});
    EXPECT_EQ(in_file.code, 2);
    EXPECT_NE(in_file.err.find("out of the range of a double"), std::string::npos) << in_file.err;
}

TEST(Cli, ValidateListsEveryProblemOneLineEach) {
    TempDir dir;
    write_text(dir / "ok.json", kSmallGraph);
    CliResult ok = cli({"validate", (dir / "ok.json").string()});
    EXPECT_EQ(ok.code, 0) << ok.err;
    EXPECT_NE(ok.out.find("ok:"), std::string::npos);
    write_text(dir / "bad.json", R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "a", "type": "Nope"}, {"id": "s", "type": "FieldStatistics", "params": {"bins": -1}}],
      "links": []})");
    CliResult bad = cli({"validate", (dir / "bad.json").string()});
    EXPECT_EQ(bad.code, 2);
    EXPECT_NE(bad.err.find("unknown node type 'Nope'"), std::string::npos) << bad.err;
    EXPECT_NE(bad.err.find("'bins'"), std::string::npos) << bad.err;
    EXPECT_NE(bad.err.find("'field'"), std::string::npos) << bad.err;
    int lines = 0;
    for (char c : bad.err) lines += c == '\n';
    EXPECT_EQ(lines, 3) << bad.err;
    write_text(dir / "broken.json", "{ nope");
    EXPECT_EQ(cli({"validate", (dir / "broken.json").string()}).code, 2);
}

TEST(Cli, AFailingNodeExitsWithOneAndNamesIt) {
    TempDir dir;
    write_text(dir / "g.json", R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "read", "type": "ReadHDF5", "params": {"file": "missing.h5", "dataset": "/rho"}},
                {"id": "stats", "type": "FieldStatistics"}],
      "links": [{"from": "read.field", "to": "stats.field"}]})");
    CliResult r = cli({"run", (dir / "g.json").string(), "--out", (dir / "o").string()});
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.err.find("node 'read' (ReadHDF5)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("missing.h5"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("upstream node 'read' failed"), std::string::npos) << r.err;
}

// The README's main job, on a coarse grid of the same box: it runs, writes its files and its
// statistics describe the wakefield (ion background e*n0 inside the bubble, dense negative bunch).
TEST(Cli, MainGraphRunsOnACoarseGrid) {
    TempDir dir;
    const std::string graph = (std::filesystem::path(PLASMAFLOW_SOURCE_DIR) / "graphs" / "wakefield.json").string();
    CliResult r = cli({"run", graph, "--set", "wake.dims=[61,101,101]", "--set", "wake.particles_per_species=2000",
                       "--out", dir.path().string(), "--report", (dir / "report.json").string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir / "wakefield.h5"));
    EXPECT_TRUE(std::filesystem::exists(dir / "protons.h5"));
    std::ifstream rep(dir / "report.json");
    auto report = nlohmann::json::parse(rep);
    double max = 0, min = 0;
    for (const auto& n : report["nodes"])
        if (n["id"] == "stats") {
            max = n["outputs"]["max"]["value"].get<double>();
            min = n["outputs"]["min"]["value"].get<double>();
        }
    const double e_n0 = 1.602176634e-19 * 5e24;  // the default background charge density, C/m^3
    EXPECT_NEAR(max, e_n0, 0.1 * e_n0);
    EXPECT_LT(min, -3 * e_n0);
}

// graphs/isosurface.json driven by its node ids on a file of one's own: a closed sphere-like mesh.
TEST(Cli, IsosurfaceGraphWritesTheMeshOfAnyFile) {
    TempDir dir;
    auto rho = make_field({16, 16, 16}, [](auto i, auto j, auto k) {
        return -1e7 * std::exp(-((i - 7.5) * (i - 7.5) + (j - 7.5) * (j - 7.5) + (k - 7.5) * (k - 7.5)) / 16.0);
    }, {1e-7, 1e-7, 1e-7});
    run_node("WriteHDF5", {{"field", rho}}, {{"file", (dir / "rho.h5").string()}, {"field_name", std::string("/rho")}});
    const std::string graph = (std::filesystem::path(PLASMAFLOW_SOURCE_DIR) / "graphs" / "isosurface.json").string();
    CliResult r = cli({"run", graph, "--set", "read.file=" + (dir / "rho.h5").string(), "--set", "read.dataset=/rho",
                       "--set", "iso.value=-3.2e6", "--out", (dir / "out").string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("iso.iso_value = -3200000"), std::string::npos) << r.out;
    auto mesh = run_node("ReadMesh", {}, {{"file", (dir / "out" / "isosurface.ply").string()}}).get<TriangleMesh>("mesh");
    ASSERT_TRUE(mesh);
    EXPECT_GT(mesh->triangles.size(), 100u);
    // Closed: V - E + F = 2 for the one sphere-like surface.
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    for (const auto& t : mesh->triangles)
        for (int e = 0; e < 3; ++e) edges.insert(std::minmax(t[e], t[(e + 1) % 3]));
    EXPECT_EQ(static_cast<long>(mesh->vertices.size()) - static_cast<long>(edges.size()) +
                  static_cast<long>(mesh->triangles.size()), 2);
}

// graphs/alphashape.json on a particle file of one's own (WriteHDF5's /electrons group): two
// separated point balls give a closed two-component surface.
TEST(Cli, AlphaShapeGraphWritesTheSurfaceOfAnyParticleFile) {
    TempDir dir;
    auto p = std::make_shared<Particles>();
    p->species = "electrons";
    std::uint64_t state = 12345;
    const auto uniform = [&] {  // splitmix64, [0, 1)
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    };
    while (p->count() < 3000) {  // two balls of radius 2 um, 6 um apart
        const double x = 2 * uniform() - 1, y = 2 * uniform() - 1, z = 2 * uniform() - 1;
        if (x * x + y * y + z * z >= 1) continue;
        const double cx = p->count() % 2 ? 3e-6 : -3e-6;
        p->position[0].push_back(cx + 2e-6 * x);
        p->position[1].push_back(2e-6 * y);
        p->position[2].push_back(2e-6 * z);
    }
    run_node("WriteHDF5", {{"particles", std::shared_ptr<const Particles>(p)}},
             {{"file", (dir / "p.h5").string()}, {"particles_name", std::string("/electrons")}});
    const std::string graph = (std::filesystem::path(PLASMAFLOW_SOURCE_DIR) / "graphs" / "alphashape.json").string();
    CliResult r = cli({"run", graph, "--set", "read.file=" + (dir / "p.h5").string(), "--out", (dir / "out").string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("alpha.components = 2"), std::string::npos) << r.out;
    auto mesh = run_node("ReadMesh", {}, {{"file", (dir / "out" / "alphashape.ply").string()}}).get<TriangleMesh>("mesh");
    ASSERT_TRUE(mesh);
    EXPECT_GT(mesh->triangles.size(), 500u);
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;  // closed: every edge in two triangles
    for (const auto& t : mesh->triangles)
        for (int e = 0; e < 3; ++e) ++uses[std::minmax(t[e], t[(e + 1) % 3])];
    for (const auto& [edge, n] : uses) ASSERT_EQ(n, 2);
    EXPECT_EQ(mesh->vertex_scalars.count("component"), 1u);
}

// With no file the graph runs on the built-in wakefield's electrons.
TEST(Cli, AlphaShapeGraphRunsOnTheBuiltInParticles) {
    TempDir dir;
    const std::string graph = (std::filesystem::path(PLASMAFLOW_SOURCE_DIR) / "graphs" / "alphashape.json").string();
    CliResult r = cli({"run", graph, "--set", "read.stride=20", "--out", dir.path().string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(std::filesystem::exists(dir / "alphashape.ply"));
    EXPECT_NE(r.out.find("alpha.points_used = 10000"), std::string::npos) << r.out;
}

TEST(Cli, ShippedGraphsValidate) {
    for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(PLASMAFLOW_SOURCE_DIR) / "graphs")) {
        if (e.path().extension() != ".json") continue;
        CliResult r = cli({"validate", e.path().string()});
        EXPECT_EQ(r.code, 0) << e.path() << ": " << r.err;
    }
}

}  // namespace cli_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace cli_test {

namespace fs = std::filesystem;

TEST(Cli, ACancelledRunExits130AndSaysSo) {
    TempDir dir;
    write_text(dir / "g.json", kSmallGraph);
    std::atomic<bool> cancel{true};  // as if Ctrl-C came before the first node
    std::ostringstream out, err;
    const int code = run_cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string()}, out, err, &cancel);
    EXPECT_EQ(code, 130) << err.str();
    EXPECT_NE(err.str().find("cancelled after"), std::string::npos) << err.str();
    EXPECT_EQ(err.str().find("failed after"), std::string::npos) << err.str();
}

TEST(Cli, AReportPathThatIsAFolderIsRefusedBeforeTheRun) {
    TempDir dir;
    write_text(dir / "g.json", kSmallGraph);
    std::filesystem::create_directories(dir / "rep");
    const CliResult r = cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string(), "--report",
                             (dir / "rep").string()});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("is a folder"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << "nothing ran";
}

// Runs the CLI as a process, stderr into a file: what HDF5's own error printer writes to the
// process's stderr is seen too.
std::string cli_stderr(const std::string& args, const std::filesystem::path& log) {
    const std::string cmd = std::string(PLASMAFLOW_CLI_EXE) + " " + args + " > /dev/null 2> '" + log.string() + "'";
    EXPECT_NE(std::system(cmd.c_str()), 0);
    std::ifstream f(log);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

TEST(Cli, VolumeErrorsAreOneLineEach) {
    TempDir dir;
    const fs::path file = dir / "f.h5";
    run_node("WriteHDF5", {{"field", make_field({4, 5, 6}, [](auto i, auto, auto) { return double(i); })}},
             {{"file", file.string()}, {"xdmf", false}});
    const std::string missing =
        cli_stderr("volume '" + file.string() + "' --dataset /nope -o '" + (dir / "x.png").string() + "'", dir / "a.log");
    EXPECT_EQ(missing.find("HDF5-DIAG"), std::string::npos) << missing;
    EXPECT_NE(missing.find("/nope"), std::string::npos) << missing;
    write_text(dir / "afile", "x");
    const std::string twice = cli_stderr(
        "volume '" + file.string() + "' --size 16x16 --slices 8 -o '" + (dir / "afile" / "i.png").string() + "'",
        dir / "b.log");
    const auto first = twice.find("error: node 'write'");
    ASSERT_NE(first, std::string::npos) << twice;
    EXPECT_EQ(twice.find("error: node 'write'", first + 1), std::string::npos) << "printed twice:\n" << twice;
}

}  // namespace cli_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace cli_test {

TEST(Cli, WritersWriteOnlyInsideTheOutputFolder) {
    TempDir dir;
    write_text(dir / "g.json", kSmallGraph);
    const std::string g = (dir / "g.json").string(), out = (dir / "out").string();
    fs::create_directories(dir / "elsewhere");
    write_text(dir / "elsewhere" / "victim.txt", "keep me");
    const auto refused = [&](const std::string& file) {
        SCOPED_TRACE(file);
        const CliResult r = cli({"run", g, "--out", out, "--set", "write.file=" + file});
        EXPECT_EQ(r.code, 2) << r.out;
        EXPECT_NE(r.err.find("node 'write', 'file' (/nodes/3/params/file)"), std::string::npos) << r.err;
        EXPECT_NE(r.err.find("outside the output folder"), std::string::npos) << r.err;
        EXPECT_EQ(r.out.find("done in"), std::string::npos) << "nothing may run";
    };
    refused("../elsewhere/victim.txt");                        // .. after normalisation
    refused((dir / "elsewhere" / "victim.txt").string());      // absolute
    refused("sub/../../elsewhere/victim.txt");
    fs::create_directories(dir / "out");
    fs::create_directory_symlink(dir / "elsewhere", dir / "out" / "link");
    refused("link/victim.txt");                                // a symlink that points out
    std::ifstream victim(dir / "elsewhere" / "victim.txt");
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(victim), {}), "keep me");
    // Inside, also through folders that do not exist yet: fine. The summary names every file.
    const CliResult ok = cli({"run", g, "--out", out, "--set", "write.file=a/b/../c.h5"});
    EXPECT_EQ(ok.code, 0) << ok.err;
    EXPECT_TRUE(fs::exists(dir / "out" / "a" / "c.h5"));
    EXPECT_NE(ok.out.find("write.file = " + (dir / "out" / "a" / "c.h5").string()), std::string::npos) << ok.out;
    EXPECT_NE(ok.out.find("write.xdmf_file = " + (dir / "out" / "a" / "c.xdmf").string()), std::string::npos) << ok.out;
    // --allow-writes-anywhere lifts the rule; the validate command is unaffected.
    const CliResult anywhere = cli({"run", g, "--out", out, "--allow-writes-anywhere", "--set",
                                    "write.file=" + (dir / "elsewhere" / "new.h5").string()});
    EXPECT_EQ(anywhere.code, 0) << anywhere.err;
    EXPECT_TRUE(fs::exists(dir / "elsewhere" / "new.h5"));
    // A writer that does not run is not checked.
    const CliResult other = cli({"run", g, "--out", out, "--output", "stats", "--set", "write.file=/tmp/x.h5"});
    EXPECT_EQ(other.code, 0) << other.err;
}

}  // namespace cli_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace cli_test {

TEST(Cli, StaleTemporariesOfDeadProcessesAreRemovedAtStart) {
    TempDir dir;
    write_text(dir / "g.json", kSmallGraph);
    // A pid that surely no longer runs: a child that has exited and been reaped.
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    ASSERT_GT(child, 0);
    ::waitpid(child, nullptr, 0);
    fs::create_directories(dir / "out" / "sub");
    const fs::path dead = dir / "out" / "sub" / ("big.h5.tmp-" + std::to_string(child) + "-3");
    const fs::path alive = dir / "out" / ("mine.h5.tmp-" + std::to_string(::getppid()) + "-0");
    const fs::path other = dir / "out" / "notes.tmp-draft";
    for (const auto& p : {dead, alive, other}) write_text(p, "x");
    const CliResult r = cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(dead));
    EXPECT_NE(r.err.find("removed " + dead.string()), std::string::npos) << r.err;
    EXPECT_TRUE(fs::exists(alive)) << "a live process's temporary stays";
    EXPECT_TRUE(fs::exists(other)) << "not one of ours";
}

}  // namespace cli_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace cli_test {

// wake -> [g: grad -> mag] -> stats and -> write: a graph file with a group, as the editor saves it.
const char* kGroupedGraph = R"({
  "format": "plasmaflow-graph", "version": 1,
  "nodes": [
    {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [12, 16, 16], "particles_per_species": 100}},
    {"id": "g", "type": "Subgraph", "subgraph": {
      "nodes": [{"id": "grad", "type": "Gradient"}, {"id": "mag", "type": "Magnitude"}],
      "links": [{"from": "grad.gradient", "to": "mag.field"}],
      "layout": {"grad": [0, 0], "mag": [120, 0]},
      "inputs": {"field": "grad.field"}, "outputs": {"magnitude": "mag.magnitude"}}},
    {"id": "stats", "type": "FieldStatistics"},
    {"id": "write", "type": "WriteHDF5", "params": {"file": "mag.h5"}}
  ],
  "links": [{"from": "wake.rho", "to": "g.field"}, {"from": "g.magnitude", "to": "stats.field"},
            {"from": "g.magnitude", "to": "write.field"}],
  "layout": {"wake": [0, 0], "g": [200, 0], "stats": [400, 0], "write": [400, 100]}
})";

TEST(Cli, RunsAGraphWithASubgraphAndRecordsItFlattened) {
    TempDir dir;
    write_text(dir / "g.json", kGroupedGraph);
    const CliResult v = cli({"validate", (dir / "g.json").string()});
    EXPECT_EQ(v.code, 0) << v.err;
    EXPECT_NE(v.out.find("5 nodes, 4 links"), std::string::npos) << "counts of the flattened graph: " << v.out;
    // --set reaches inner nodes by their flattened ids.
    const CliResult r = cli({"run", (dir / "g.json").string(), "--out", (dir / "out").string(), "--report",
                             (dir / "report.json").string(), "--set", "g__grad.order=4"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("stats.max = "), std::string::npos) << r.out;
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / "mag.h5"));
    std::ifstream rep(dir / "report.json");
    const auto report = nlohmann::json::parse(rep);
    std::set<std::string> ran;
    for (const auto& n : report["nodes"]) ran.insert(n["id"].get<std::string>());
    EXPECT_EQ(ran, (std::set<std::string>{"wake", "g__grad", "g__mag", "stats", "write"}));
    // The provenance holds the graph as it ran: flattened, with the --set applied.
    const CliResult p = cli({"provenance", (dir / "out" / "mag.h5").string(), "--graph", (dir / "ran.json").string()});
    ASSERT_EQ(p.code, 0) << p.err;
    std::ifstream ran_file(dir / "ran.json");
    const auto ran_graph = nlohmann::json::parse(ran_file);
    std::set<std::string> ids;
    for (const auto& n : ran_graph["nodes"]) {
        ids.insert(n["id"].get<std::string>());
        EXPECT_NE(n["type"], "Subgraph");
        if (n["id"] == "g__grad") {
            EXPECT_EQ(n["params"]["order"], "4");
        }
    }
    EXPECT_EQ(ids, ran);
    const CliResult bad_set = cli({"validate", (dir / "g.json").string(), "--set", "g__mag.nope=1"});
    EXPECT_EQ(bad_set.code, 2);
    EXPECT_NE(bad_set.err.find("Magnitude has no parameter 'nope'"), std::string::npos) << bad_set.err;
}

TEST(Cli, ValidateNamesTheGroupOfABadExposedPort) {
    TempDir dir;
    const auto replaced = [](std::string text, const std::string& from, const std::string& to) {
        return text.replace(text.find(from), from.size(), to);
    };
    write_text(dir / "bad.json", replaced(kGroupedGraph, R"("magnitude": "mag.magnitude")", R"("magnitude": "ghost.magnitude")"));
    const CliResult r = cli({"validate", (dir / "bad.json").string()});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("node 'g', 'magnitude' (/nodes/1/subgraph/outputs/magnitude)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("group 'g' has no node 'ghost'"), std::string::npos) << r.err;
    // A validation problem inside the group names the flattened id and points into the file.
    write_text(dir / "bad2.json",
          replaced(kGroupedGraph, R"("type": "Gradient")", R"("type": "Gradient", "params": {"order": "3"})"));
    const CliResult inner = cli({"run", (dir / "bad2.json").string(), "--out", (dir / "out").string()});
    EXPECT_EQ(inner.code, 2);
    EXPECT_NE(inner.err.find("node 'g__grad', 'order' (/nodes/1/subgraph/nodes/0/params/order)"), std::string::npos)
        << inner.err;
}

}  // namespace cli_test
}  // namespace
}  // namespace pf::test
