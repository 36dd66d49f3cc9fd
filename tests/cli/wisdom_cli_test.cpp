// plasmaflow wisdom: the FFT nodes of a graph are run with fft_effort=measure and FFTW's measured
// plans are kept as wisdom where PLASMAFLOW_FFTW_WISDOM points; graphs without an FFT node and bad
// graphs are refused with exit 2.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/support/cli_run.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace wisdom_cli_test {

namespace fs = std::filesystem;

// Points the wisdom files at `dir` for the test's lifetime.
struct WisdomDir {
    explicit WisdomDir(const fs::path& dir) { setenv("PLASMAFLOW_FFTW_WISDOM", dir.c_str(), 1); }
    ~WisdomDir() { unsetenv("PLASMAFLOW_FFTW_WISDOM"); }
};

TEST(WisdomCli, MeasuresTheFftNodesPlansAndKeepsThemAsWisdom) {
    TempDir dir;
    WisdomDir env(dir.path());
    write_text(dir / "g.json", R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [12, 10, 14], "particles_per_species": 0}},
                {"id": "phi", "type": "PotentialFromDensity"},
                {"id": "stats", "type": "FieldStatistics"}],
      "links": [{"from": "wake.rho", "to": "phi.density"}, {"from": "phi.potential", "to": "stats.field"}]})");
    const CliResult r = cli({"wisdom", (dir / "g.json").string()});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("measured the FFT plans of phi in"), std::string::npos) << r.out;
    const fs::path file = dir / "fftw-wisdom-f";  // the default precision is float32
    ASSERT_TRUE(fs::exists(file)) << r.out;
    std::stringstream text;
    text << std::ifstream(file).rdbuf();
    EXPECT_NE(text.str().find("fftwf_wisdom"), std::string::npos) << text.str().substr(0, 200);
    EXPECT_NE(r.out.find(file.string()), std::string::npos) << r.out;
    // --set reaches the nodes: float64 transforms go to the double-precision file.
    const CliResult d = cli({"wisdom", (dir / "g.json").string(), "--set", "phi.precision=float64"});
    ASSERT_EQ(d.code, 0) << d.err;
    EXPECT_TRUE(fs::exists(dir / "fftw-wisdom-d")) << d.out;
}

TEST(WisdomCli, AGraphWithoutAnFftNodeAndABadGraphAreRefused) {
    TempDir dir;
    WisdomDir env(dir.path());
    write_text(dir / "nofft.json", R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [8, 8, 8]}},
                {"id": "stats", "type": "FieldStatistics"}],
      "links": [{"from": "wake.rho", "to": "stats.field"}]})");
    const CliResult none = cli({"wisdom", (dir / "nofft.json").string()});
    EXPECT_EQ(none.code, 2);
    EXPECT_NE(none.err.find("has no node with an fft_effort parameter"), std::string::npos) << none.err;
    const CliResult missing = cli({"wisdom", (dir / "absent.json").string()});
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.err.find("absent.json"), std::string::npos) << missing.err;
    EXPECT_EQ(cli({"wisdom"}).code, 2);
    EXPECT_FALSE(fs::exists(dir / "fftw-wisdom-f"));
}

}  // namespace wisdom_cli_test
}  // namespace
}  // namespace pf::test
