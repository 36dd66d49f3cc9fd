// `plasmaflow volume` and graphs/volume.json end to end on small files.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "cli/cli.hpp"
#include "io/png/png_io.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace volume_cli_test {

namespace fs = std::filesystem;

// A file with a small 3D field "small" (4^3) and a larger "big" (10 x 12 x 14, both signs).
fs::path two_fields(const TempDir& dir) {
    auto small = make_field({4, 4, 4}, [](auto, auto, auto) { return 1.0; });
    auto big = make_field({10, 12, 14}, [](auto i, auto j, auto k) { return std::sin(0.5 * double(i)) * double(j + k); },
                          {1e-6, 1e-6, 1e-6});
    const fs::path file = dir / "two.h5";
    run_node("WriteHDF5", {{"field", small}, {"field2", big}},
             {{"file", file.string()}, {"field_name", std::string("small")}, {"field2_name", std::string("big")}});
    return file;
}

TEST(VolumeCli, PicksTheLargest3DDatasetAndPrintsTheRange) {
    TempDir dir;
    const fs::path file = two_fields(dir);
    const fs::path png = dir / "out.png";
    const CliResult r = cli({"volume", file.string(), "-o", png.string(), "--size", "64x48", "--slices", "32", "--method", "raycast"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("dataset: /big (10 x 12 x 14), the largest of 2 3D datasets"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("range: ["), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("diverging"), std::string::npos) << r.out;
    const Image img = render::read_png(png);
    EXPECT_EQ(img.width, 64u);
    EXPECT_EQ(img.height, 48u);
    // A named dataset is used as named.
    const CliResult named = cli({"volume", file.string(), "-o", png.string(), "--dataset", "/small", "--size", "32x32", "--method", "raycast"});
    ASSERT_EQ(named.code, 0) << named.err;
    EXPECT_NE(named.out.find("dataset: /small (4 x 4 x 4)"), std::string::npos) << named.out;
}

TEST(VolumeCli, BadArgumentsAndFilesAreClearErrors) {
    TempDir dir;
    CliResult r = cli({"volume", "--size", "12"});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--size needs WIDTHxHEIGHT"), std::string::npos) << r.err;
    r = cli({"volume", (dir / "missing.h5").string()});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("missing.h5"), std::string::npos) << r.err;
    r = cli({"volume", two_fields(dir).string(), "--dataset", "/nope", "-o", (dir / "x.png").string()});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("/nope"), std::string::npos) << r.err;
    r = cli({"volume", "--bogus"});
    EXPECT_EQ(r.code, 2);
    r = cli({"volume", two_fields(dir).string(), "--colormap", "jet", "-o", (dir / "y.png").string(), "--size", "16x16"});
    EXPECT_EQ(r.code, 2);  // rejected by graph validation: not an option of colormap
    EXPECT_NE(r.err.find("colour_map"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "y.png"));
    EXPECT_EQ(cli({"volume", "--help"}).code, 0);
    r = cli({"volume", two_fields(dir).string(), "--iterations", "1:3", "-o", (dir / "frames").string()});
    EXPECT_EQ(r.code, 2);  // a plain HDF5 file has no iterations
    EXPECT_NE(r.err.find("--iterations are for openPMD series"), std::string::npos) << r.err;
    r = cli({"volume", "--iterations", "3:1"});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("--iterations needs A:B:S"), std::string::npos) << r.err;
}

TEST(VolumeCli, SavedGraphDoesTheSameWithSet) {
    TempDir dir;
    const fs::path file = two_fields(dir);
    const std::string graph = (fs::path(PLASMAFLOW_SOURCE_DIR) / "graphs" / "volume.json").string();
    const CliResult r = cli({"run", graph, "--out", dir.path().string(), "--set", "read.file=" + file.string(), "--set",
                       "read.dataset=/big", "--set", "render.width=40", "--set", "render.height=30", "--set",
                       "render.method=raycast"});
    ASSERT_EQ(r.code, 0) << r.err;
    const Image img = render::read_png(dir / "volume.png");
    EXPECT_EQ(img.width, 40u);
    EXPECT_EQ(img.height, 30u);
    EXPECT_NE(r.out.find("render.value_hi"), std::string::npos) << r.out;
}

}  // namespace volume_cli_test
}  // namespace
}  // namespace pf::test
