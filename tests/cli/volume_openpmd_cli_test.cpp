// `plasmaflow volume` on the real openPMD files in ../shared/data/real (skipped when absent): the
// record chosen by physics, SI values and unit, the box in metres with its true aspect, a
// non-empty picture, overlays that never touch the border, and an image comparison for Smilei.
// Regenerate the golden only on purpose, after checking the new picture by eye:
//   PLASMAFLOW_UPDATE_GOLDEN=1 build/tests/plasmaflow_tests --gtest_filter='VolumeOpenPMD.Smilei*'
#include <gtest/gtest.h>


#include "kernels/image/image_difference.hpp"
#include "io/png/png_io.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/golden.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/real_data.hpp"

namespace pf::test {
namespace {
namespace volume_openpmd_cli_test {

namespace fs = std::filesystem;

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// Pixels that differ from the background colour of the corner, inside the central half.
int drawn_in_centre(const Image& img) {
    int n = 0;
    for (std::size_t y = img.height / 4; y < 3 * img.height / 4; ++y)
        for (std::size_t x = img.width / 4; x < 3 * img.width / 4; ++x) {
            const std::uint8_t* p = &img.rgba[(y * img.width + x) * 4];
            n += p[0] > 8 || p[1] > 8 || p[2] > 8;
        }
    return n;
}

struct Expected {
    std::string file;
    std::string chose;  // part of the "chose: record" line
    std::string grid;   // the grid line: samples and the box in SI
    std::string when;   // the iteration line
    std::string value;  // the colour bar's label: the record and its SI unit
};

const Expected kFiles[] = {
    {"smilei/Fields0.h5", "chose: record Rho: the charge density (11 records",
     "grid: 321 x 49 x 49 samples (x, y, z), box 16.3 x 12.2 x 12.2 um", "iteration 544, t = 8.448e-14 s",
     "value: Rho [C/m^3]"},
    {"openPMD-example-datasets/example-femm-3d.h5", "chose: record |B|: the magnetic field's magnitude (2 records: B, E; constant, passed over: E)",
     "grid: 47 x 47 x 47 samples (x, y, z), box 2.3 x 2.3 x 5.75 m", "iteration 1", "value: |B| [T]"},
    {"openPMD-example-datasets/example-femm-thetaMode.h5", "chose: record |B|: the magnetic field's magnitude",
     "grid: 93 x 93 x 47 samples (x, y, z), box 2.3 x 2.3 x 5.75 m", "thetaMode: drawn as its Cartesian volume",
     "value: |B| [T]"},
};

TEST(VolumeOpenPMD, EachRealFileGivesTheRightRecordUnitAndBox) {
    REQUIRE_FILE(real(kFiles[0].file));
    TempDir dir;
    for (const Expected& e : kFiles) {
        SCOPED_TRACE(e.file);
        const fs::path png = dir / (fs::path(e.file).stem().string() + ".png");
        const CliResult r = cli({"volume", real(e.file).string(), "-o", png.string(), "--size", "320x240", "--method", "raycast",
                                 "--slices", "64"});
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_TRUE(has(r.out, e.chose)) << r.out;
        EXPECT_TRUE(has(r.out, e.grid)) << r.out;
        EXPECT_TRUE(has(r.out, e.when)) << r.out;
        EXPECT_TRUE(has(r.out, e.value)) << r.out;
        EXPECT_FALSE(has(r.err, "spacing set to 1 m")) << r.err;
        EXPECT_FALSE(has(r.out, "nothing is drawn")) << r.out;
        const Image img = render::read_png(png);
        EXPECT_GT(drawn_in_centre(img), 2000) << "an empty picture";
    }
}

TEST(VolumeOpenPMD, RecordComponentAndIterationOptions) {
    const fs::path smilei = real("smilei/Fields0.h5");
    REQUIRE_FILE(smilei);
    TempDir dir;
    const std::string png = (dir / "v.png").string();
    CliResult r = cli({"volume", smilei.string(), "-o", png, "--size", "160x120", "--record", "Ex", "--method", "raycast"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(has(r.out, "chose: record Ex, as asked")) << r.out;
    EXPECT_TRUE(has(r.out, "diverging")) << r.out;  // a field of both signs
    const fs::path femm = real("openPMD-example-datasets/example-femm-3d.h5");
    r = cli({"volume", femm.string(), "-o", png, "--size", "160x120", "--record", "B/z", "--method", "raycast"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(has(r.out, "chose: record B/z, as asked")) << r.out;
    r = cli({"volume", femm.string(), "-o", png, "--size", "160x120", "--record", "E", "--method", "raycast"});
    ASSERT_EQ(r.code, 0) << r.err;  // a constant record drawn when asked for
    EXPECT_TRUE(has(r.out, "chose: record |E|, the magnitude of the vector record asked for")) << r.out;
    // Errors name what exists; nothing is written.
    const std::string bad = (dir / "bad.png").string();
    r = cli({"volume", smilei.string(), "-o", bad, "--record", "rho"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(has(r.err, "no mesh record 'rho'") && has(r.err, "Rho_electron") && has(r.err, "Fields0.h5")) << r.err;
    r = cli({"volume", femm.string(), "-o", bad, "--record", "B/q"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(has(r.err, "no component 'q'") && has(r.err, "x, y, z")) << r.err;
    r = cli({"volume", smilei.string(), "-o", bad, "--iteration", "7"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(has(r.err, "544")) << r.err;
    r = cli({"volume", smilei.string(), "-o", bad, "--dataset", "/data/544/Rho"});
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(has(r.err, "--record")) << r.err;
    EXPECT_FALSE(fs::exists(bad));
    r = cli({"volume", "-o", bad, "--record", "rho"});  // the built-in wakefield is no openPMD series
    EXPECT_EQ(r.code, 2);
    EXPECT_TRUE(has(r.err, "--dataset")) << r.err;
}

// No label ink on the image's outermost rows and columns, for the three files at several azimuths.
TEST(VolumeOpenPMD, OverlaysNeverTouchTheBorder) {
    REQUIRE_FILE(real(kFiles[0].file));
    const std::pair<const char*, const char*> reads[] = {{"smilei/Fields0.h5", "Rho"},
                                                         {"openPMD-example-datasets/example-femm-3d.h5", "B"},
                                                         {"openPMD-example-datasets/example-femm-thetaMode.h5", "B"}};
    for (const auto& [file, record] : reads) {
        std::map<std::string, Value> p{{"file", real(file).string()}, {"record", std::string(record)},
                                       {"theta_output", std::string("volume")}};
        if (std::string(record) == "B") p["component"] = std::string("z");
        const auto field = run_node("ReadOpenPMDMesh", {}, p).get<ScalarField3D>("field");
        ASSERT_TRUE(field) << file;
        for (double azimuth : {-60.0, 0.0, 45.0, 135.0, 200.0, 300.0}) {
            SCOPED_TRACE(testing::Message() << file << ", azimuth " << azimuth);
            std::map<std::string, Value> render{{"width", std::int64_t{320}}, {"height", std::int64_t{240}},
                                                {"slices", std::int64_t{32}}, {"method", std::string("raycast")},
                                                {"azimuth", azimuth}};
            const auto with = run_node("VolumeRender", {{"field", field}}, render).get<Image>("image");
            ASSERT_TRUE(with);
            // Label ink is near white with a dark halo; the colour maps' bright ends are not grey.
            int border_labels = 0;
            for (std::size_t y = 0; y < with->height; ++y)
                for (std::size_t x = 0; x < with->width; ++x) {
                    if (x > 0 && y > 0 && x + 1 < with->width && y + 1 < with->height) continue;
                    const std::uint8_t* a = &with->rgba[(y * with->width + x) * 4];
                    border_labels += a[0] > 128 && a[1] > 128 && a[2] > 128;  // label ink is near white
                }
            EXPECT_EQ(border_labels, 0);
        }
    }
}

TEST(VolumeOpenPMD, ASeriesGivesOneFramePerIterationWithOneColourRange) {
    const fs::path folder = real("smilei");
    REQUIRE_FILE(folder / "Fields1.h5");
    TempDir dir;
    const fs::path frames = dir / "frames";
    const CliResult r = cli({"volume", folder.string(), "--iterations", "136:600:136", "-o", frames.string() + "/", "--size",
                             "160x120", "--method", "raycast", "--slices", "32"});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(has(r.out, "4 of the 4 iterations asked for (136 to 544)")) << r.out;
    EXPECT_TRUE(has(r.out, "iteration 136: range [-5.58e6, 0]")) << r.out;
    EXPECT_TRUE(has(r.out, "series: colour range [-1.65e7, 0], colormap sequential")) << r.out;
    for (const char* n : {"000136", "000272", "000408", "000544"})
        EXPECT_TRUE(fs::exists(frames / ("volume_" + std::string(n) + ".png"))) << n;
    // Every frame was drawn with the one range: the "chose" line of each says the same.
    std::size_t manual = 0;
    for (std::size_t at = r.out.find("manual range [-16460210.8, 0]"); at != std::string::npos;
         at = r.out.find("manual range [-16460210.8, 0]", at + 1))
        ++manual;
    EXPECT_EQ(manual, 4u) << r.out;
    // Iterations the series lacks are passed over; none at all is an error naming what exists.
    const CliResult none = cli({"volume", folder.string(), "--iterations", "1:5", "-o", (dir / "none").string()});
    EXPECT_EQ(none.code, 2);
    EXPECT_TRUE(has(none.err, "136, 272, 408, 544")) << none.err;
    const CliResult file = cli({"volume", folder.string(), "--iterations", "136:544:136", "-o", (dir / "x.png").string()});
    EXPECT_EQ(file.code, 2);
    EXPECT_TRUE(has(file.err, "names a folder")) << file.err;
}

TEST(VolumeOpenPMD, SmileiChargeDensityMatchesTheCommittedImage) {
    const fs::path smilei = real("smilei/Fields0.h5");
    REQUIRE_FILE(smilei);
    const fs::path golden = fs::path(PLASMAFLOW_SOURCE_DIR) / "tests/data/golden/smilei_rho_raycast_320.png";
    TempDir dir;
    auto picture = [&](const std::string& azimuth) {
        const fs::path png = dir / ("rho" + azimuth + ".png");
        const CliResult r = cli({"volume", smilei.string(), "-o", png.string(), "--size", "320x240", "--method", "raycast",
                                 "--slices", "128", "--azimuth", azimuth, "--detail", "full"});
        EXPECT_EQ(r.code, 0) << r.err;
        return render::read_png(png);
    };
    const Image img = picture("-60");
    bool updated = false;
    const auto ref = golden_image(golden, img, updated);
    if (updated) GTEST_SKIP() << "wrote " << golden << "; check it by eye and commit it";
    ASSERT_TRUE(ref);
    const auto d = render::image_difference(img, *ref);
    EXPECT_TRUE(within_golden_tolerance(d)) << "RMS " << d.rms << ", far " << d.far_fraction;
    const auto turned = render::image_difference(picture("-50"), *ref);  // the tolerance notices a change
    EXPECT_FALSE(within_golden_tolerance(turned)) << turned.rms;
}

}  // namespace volume_openpmd_cli_test
}  // namespace
}  // namespace pf::test
