// Wood-grain rings: the default 64 jittered slices against 2048 point-sampled ones, in RMSE (8-bit,
// after a 3 x 3 box filter that averages out the jitter's per-pixel dither but keeps rings and
// bias). A thin spherical shell (a sheath one to two cells thick) and the built-in wakefield at
// the golden test's size, whose electron sheath rings at 64 point-sampled slices. The ray caster:
// the same picture on every machine.
#include <gtest/gtest.h>

#include <cmath>

#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "kernels/image/image_difference.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace rings_test {

std::shared_ptr<const ScalarField3D> thin_shell() {
    // 160^3 cells of 0.1 um, a shell of radius 6 um and Gaussian thickness sigma = 0.06 um: the
    // 64-slice step (0.43 um) is several sheath widths.
    return make_field({160, 160, 160}, [](auto i, auto j, auto k) {
        const double x = (double(i) - 79.5) * 0.1, y = (double(j) - 79.5) * 0.1, z = (double(k) - 79.5) * 0.1;
        const double d = (std::sqrt(x * x + y * y + z * z) - 6.0) / 0.06;
        return -1e6 * std::exp(-0.5 * d * d);
    }, {1e-7, 1e-7, 1e-7});
}

std::shared_ptr<const ScalarField3D> small_wakefield() {
    kernels::WakefieldParams p;
    p.dims = {61, 101, 101};
    p.cell_size = {241e-7 / 61, 401e-7 / 101, 401e-7 / 101};
    return std::make_shared<const ScalarField3D>(kernels::wakefield_rho(p, Precision::Float32));
}

Image picture(const std::shared_ptr<const ScalarField3D>& field, std::map<std::string, Value> extra) {
    std::map<std::string, Value> p{{"width", std::int64_t{256}}, {"height", std::int64_t{256}},
                                   {"method", std::string("raycast")}, {"overlays", false}};
    for (auto& [k, v] : extra) p[k] = v;
    return *run_node("VolumeRender", {{"field", field}}, p).get<Image>("image");
}

double smoothed_rmse(const std::shared_ptr<const ScalarField3D>& field, std::int64_t slices, const std::string& compositing,
                     const Image& reference) {
    return render::smoothed_image_difference(picture(field, {{"slices", slices}, {"compositing", compositing}}), reference).rms;
}

TEST(RenderRings, AThinShellAtTheDefaultSlicesIsWithinRmse1OfTheReference) {
    const auto shell = thin_shell();
    const Image reference = picture(shell, {{"slices", std::int64_t{2048}}, {"compositing", std::string("point")}});
    const double at_default = render::smoothed_image_difference(picture(shell, {}), reference).rms;  // 64, jittered
    const double coarse = smoothed_rmse(shell, 12, "jittered", reference);
    std::printf("thin shell vs 2048 point slices, 3x3-smoothed RMSE: default (64 jittered) %.2f, 12 jittered %.2f\n",
                at_default, coarse);
    EXPECT_LE(at_default, 1.0);
    EXPECT_GT(coarse, 1.0);  // the figure notices too few slices
}

TEST(RenderRings, TheWakefieldSheathRingsAtPointSamplingAndNotJittered) {
    const auto field = small_wakefield();
    const Image reference = picture(field, {{"slices", std::int64_t{2048}}, {"compositing", std::string("point")}});
    const double jittered = smoothed_rmse(field, 64, "jittered", reference);
    const double point = smoothed_rmse(field, 64, "point", reference);
    std::printf("small wakefield, 64 slices vs 2048, 3x3-smoothed RMSE: jittered %.2f, point %.2f\n", jittered, point);
    EXPECT_LE(jittered, 1.0);
    EXPECT_GT(point, 2.0 * jittered);
}

}  // namespace rings_test
}  // namespace
}  // namespace pf::test
