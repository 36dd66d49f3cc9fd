// Golden image: the built-in wakefield at small size rendered by VolumeRender's defaults (ray
// caster, 256 x 256, 64 slices, overlays on) against tests/data/golden/wakefield_raycast_256.png.
// Tolerance: per-pixel RMS over RGB <= 1.5 8-bit levels and under 0.5% of the pixels off by more
// than 24 levels (room for compiler/optimiser rounding, not for a changed picture: a 10 degree
// turn of the camera or a 20% opacity change fails it).
// Regenerate only on purpose, after checking the new picture by eye:
//   PLASMAFLOW_UPDATE_GOLDEN=1 build/tests/plasmaflow_tests --gtest_filter='RenderGolden*'
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "kernels/image/image_difference.hpp"
#include "io/png/png_io.hpp"
#include "tests/support/golden.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace golden_test {

namespace fs = std::filesystem;

const fs::path kGolden = fs::path(PLASMAFLOW_SOURCE_DIR) / "tests" / "data" / "golden" / "wakefield_raycast_256.png";

Image render_small_wakefield(std::map<std::string, Value> extra = {}) {
    kernels::WakefieldParams p;
    p.dims = {61, 101, 101};
    p.cell_size = {241e-7 / 61, 401e-7 / 101, 401e-7 / 101};
    auto field = std::make_shared<const ScalarField3D>(kernels::wakefield_rho(p, Precision::Float32));
    std::map<std::string, Value> params{{"width", std::int64_t{256}}, {"height", std::int64_t{256}},
                                        {"slices", std::int64_t{64}}, {"method", std::string("raycast")}};
    for (auto& [k, v] : extra) params[k] = v;
    return *run_node("VolumeRender", {{"field", field}}, params).get<Image>("image");
}

TEST(RenderGolden, SmallWakefieldMatchesTheCommittedImage) {
    const Image img = render_small_wakefield();
    bool updated = false;
    const auto golden = golden_image(kGolden, img, updated);
    if (updated) GTEST_SKIP() << "wrote " << kGolden << "; check it by eye and commit it";
    ASSERT_TRUE(golden);
    const auto d = render::image_difference(img, *golden);
    EXPECT_TRUE(within_golden_tolerance(d)) << "RMS " << d.rms << ", far " << d.far_fraction;
    // The tolerance is tight enough to notice a changed picture.
    const auto turned = render::image_difference(render_small_wakefield({{"azimuth", -100.0}}), *golden);
    EXPECT_FALSE(within_golden_tolerance(turned)) << turned.rms;
    const auto fainter = render::image_difference(render_small_wakefield({{"opacity_scale", 0.48}}), *golden);
    EXPECT_FALSE(within_golden_tolerance(fainter)) << fainter.rms;
}

}  // namespace golden_test
}  // namespace
}  // namespace pf::test
