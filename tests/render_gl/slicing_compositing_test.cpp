// render_slicing against the compositing equation: uniform cubes, empty and degenerate fields.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "render/gl/gl_renderer.hpp"
#include "tests/render_gl/gl_test_support.hpp"

namespace pf::test {
namespace {
namespace slicing_compositing_test {

using render::Rgba;

// A uniform cube of side D seen face-on: along the central ray the slices inside the box are n
// samples of opacity 1 - (1-a)^(step/ref) each, so the pixel is 1 - (1-a)^(n step / ref) exactly,
// and the continuous answer 1 - (1-a)^(D/ref) differs by at most step * ln(1/(1-a)) / ref.
// Checked at micrometre scale with a far origin (the sizes of PIC data) to exercise the precision.
TEST(GlSlicing, UniformCubeMatchesCompositingEquation) {
    PF_REQUIRE_GL();
    const double cell = 1e-7, side = 8 * cell, ref = 4 * cell, a = 0.6;
    const auto field = constant_field({9, 9, 9}, 1.0, {cell, cell, cell}, {1e-3, -2e-6, 5e-6});
    double previous_tolerance = 1e9;
    for (int slices : {8, 32, 128, 512}) {
        auto scene = face_on_scene(field, flat_transfer({1.0f, 1.0f, 1.0f, float(a)}, ref), 63, slices);
        const Image img = render::render_slicing(scene);
        ASSERT_EQ(img.width, 63u);
        const std::uint8_t* centre = pixel(img, 31, 31);

        Vec3 lo{}, hi{};
        render::field_box(field->grid(), lo, hi);
        const auto stack = render::slice_stack(scene.camera, lo, hi, slices);
        const double dist = std::sqrt(std::pow(scene.camera.eye[0] - scene.camera.target[0], 2) +
                                      std::pow(scene.camera.eye[1] - scene.camera.target[1], 2) +
                                      std::pow(scene.camera.eye[2] - scene.camera.target[2], 2));
        int inside = 0;
        for (int k = 0; k < stack.count; ++k) {
            const double d = stack.first_depth + k * stack.step;
            inside += (d > dist - side / 2 && d < dist + side / 2) ? 1 : 0;
        }
        const double discrete = 1.0 - std::pow(1.0 - a, inside * stack.step / ref);
        const double continuous = 1.0 - std::pow(1.0 - a, side / ref);
        const double tolerance = 255.0 * stack.step * std::log(1.0 / (1.0 - a)) / ref + 1.0;
        EXPECT_LE(tolerance, previous_tolerance);
        previous_tolerance = tolerance;
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(centre[c], 255.0 * discrete, 1.0) << "slices " << slices << " channel " << c;
            EXPECT_NEAR(centre[c], 255.0 * continuous, tolerance) << "slices " << slices;
        }
        EXPECT_EQ(centre[3], 255);
        // A corner pixel misses the box: background exactly.
        EXPECT_EQ(pixel(img, 0, 0)[0], 0);
        EXPECT_EQ(pixel(img, 0, 0)[3], 255);
    }
    EXPECT_LT(previous_tolerance, 3.0);  // at 512 slices the continuous answer is within ~2.6 units
}

// Colour and background mix as "over": C = A c + (1 - A) background, with the background's alpha.
TEST(GlSlicing, ColouredCubeOverColouredBackground) {
    PF_REQUIRE_GL();
    const auto field = constant_field({5, 5, 5}, 0.5);
    auto scene = face_on_scene(field, flat_transfer({1.0f, 0.0f, 0.5f, 0.3f}, 2.0), 31, 256);
    scene.background = {0.0f, 0.4f, 1.0f, 0.5f};
    const Image img = render::render_slicing(scene);
    Vec3 lo{}, hi{};
    render::field_box(field->grid(), lo, hi);
    const auto stack = render::slice_stack(scene.camera, lo, hi, 256);
    const double dist = 1.05 * render::fit_distance(std::sqrt(12.0), 30.0, 1.0);
    int inside = 0;
    for (int k = 0; k < stack.count; ++k) {
        const double d = stack.first_depth + k * stack.step;
        inside += (d > dist - 2 && d < dist + 2) ? 1 : 0;
    }
    const double A = 1.0 - std::pow(0.7, inside * stack.step / 2.0);
    const std::uint8_t* c = pixel(img, 15, 15);
    EXPECT_NEAR(c[0], 255.0 * (A * 1.0 + (1 - A) * 0.0), 1.0);
    EXPECT_NEAR(c[1], 255.0 * (A * 0.0 + (1 - A) * 0.4), 1.0);
    EXPECT_NEAR(c[2], 255.0 * (A * 0.5 + (1 - A) * 1.0), 1.0);
    EXPECT_NEAR(c[3], 255.0 * (A + (1 - A) * 0.5), 1.0);
}

void expect_background_everywhere(const Image& img, const Rgba& bg) {
    for (std::size_t i = 0; i < img.rgba.size(); i += 4)
        for (std::size_t c = 0; c < 4; ++c)
            ASSERT_EQ(img.rgba[i + c], to_u8(bg[c])) << "pixel " << i / 4 << " channel " << c;
}

TEST(GlSlicing, EmptyVolumeRendersTheBackgroundExactly) {
    PF_REQUIRE_GL();
    // A table that is transparent at t = 0 and opaque above: a field at the bottom of the range.
    auto tf = flat_transfer({1.0f, 1.0f, 1.0f, 1.0f}, 1.0, -1.0, 1.0);
    for (std::size_t i = 0; i < 128; ++i) tf.lut[i][3] = 0.0f;
    const auto field = constant_field({6, 7, 8}, -1.0);
    const Rgba bg{0.2f, 0.4f, 0.6f, 1.0f};
    for (auto p : {render::TexturePrecision::U8, render::TexturePrecision::F16, render::TexturePrecision::F32}) {
        auto scene = face_on_scene(field, tf, 40, 64);
        scene.background = bg;
        scene.precision = p;
        expect_background_everywhere(render::render_slicing(scene), bg);
    }
    // No field, no meshes: the background too.
    render::VolumeScene nothing;
    nothing.width = 17;
    nothing.height = 9;
    nothing.background = bg;
    expect_background_everywhere(render::render_slicing(nothing), bg);
}

TEST(GlSlicing, DegenerateFieldsRenderWithoutCrash) {
    PF_REQUIRE_GL();
    const Rgba bg{0.0f, 0.0f, 0.0f, 1.0f};
    // A single voxel has a box of zero size: nothing to draw.
    auto one = face_on_scene(constant_field({1, 1, 1}, 3.0), flat_transfer({1, 1, 1, 1}, 1.0), 16, 64);
    expect_background_everywhere(render::render_slicing(one), bg);
    // A flat 1 x 5 x 5 sheet likewise.
    auto sheet = face_on_scene(constant_field({1, 5, 5}, 3.0), flat_transfer({1, 1, 1, 1}, 1.0), 16, 64);
    expect_background_everywhere(render::render_slicing(sheet), bg);
    // A constant field with a degenerate range (lo == hi): normalized() gives 0 everywhere.
    auto tf = flat_transfer({1, 0, 0, 0.5f}, 1.0, 2.0, 2.0);
    auto flat_range = face_on_scene(constant_field({4, 4, 4}, 2.0), tf, 16, 32);
    const Image img = render::render_slicing(flat_range);
    EXPECT_GT(pixel(img, 8, 8)[0], 100);  // the table's first entry, fully visible
    // Huge magnitudes: 1e30 in a [0, 2e30] range maps to 0.5, like any other.
    auto huge = face_on_scene(constant_field({4, 4, 4}, 1e30), flat_transfer({0, 1, 0, 0.5f}, 1.0, 0.0, 2e30), 16, 32);
    const Image big = render::render_slicing(huge);
    EXPECT_EQ(pixel(big, 8, 8)[1], pixel(img, 8, 8)[0]);
}

// NaN voxels are transparent: an all-NaN field is the background, and an 8-bit request becomes a
// 16-bit float texture (8 bits cannot hold NaN) with a warning saying so.
TEST(GlSlicing, NanVoxelsAreTransparent) {
    PF_REQUIRE_GL();
    Grid3 g{{5, 5, 5}, {1, 1, 1}, {0, 0, 0}};
    std::vector<double> v(g.size(), std::numeric_limits<double>::quiet_NaN());
    auto field = std::make_shared<const ScalarField3D>(g, std::move(v), "nan", "");
    auto scene = face_on_scene(field, flat_transfer({1, 1, 1, 1}, 1.0), 24, 64);
    scene.precision = render::TexturePrecision::U8;
    render::SlicingReport report;
    expect_background_everywhere(render::render_slicing(scene, &report), scene.background);
    EXPECT_EQ(report.precision, render::TexturePrecision::F16);
    ASSERT_EQ(report.warnings.size(), 1u);
    EXPECT_NE(report.warnings[0].find("NaN"), std::string::npos);
}

// Texture precision changes the picture by quantisation only (a smooth ramp, 8-bit units).
TEST(GlSlicing, PrecisionsAgreeOnASmoothRamp) {
    PF_REQUIRE_GL();
    Grid3 g{{16, 16, 16}, {1, 1, 1}, {0, 0, 0}};
    std::vector<float> v(g.size());
    for (std::size_t i = 0; i < 16; ++i)
        for (std::size_t j = 0; j < 16; ++j)
            for (std::size_t k = 0; k < 16; ++k) v[g.index(i, j, k)] = float(i + j + k) / 45.0f;
    auto field = std::make_shared<const ScalarField3D>(g, std::move(v), "ramp", "");
    render::TransferFunction tf = flat_transfer({0, 0, 0, 0}, 4.0);
    for (std::size_t i = 0; i < 256; ++i) {
        const float t = (float(i) + 0.5f) / 256.0f;
        tf.lut[i] = {t, 1.0f - t, 0.5f, 0.5f * t};
    }
    auto scene = face_on_scene(field, tf, 48, 96);
    scene.camera = render::orbit_camera({0, 0, 0}, {15, 15, 15}, render::OrbitView{30.0, 20.0, 0.0}, 1.0);
    scene.precision = render::TexturePrecision::F32;
    const Image f32 = render::render_slicing(scene);
    scene.precision = render::TexturePrecision::F16;
    const Image f16 = render::render_slicing(scene);
    scene.precision = render::TexturePrecision::U8;
    const Image u8 = render::render_slicing(scene);
    EXPECT_LE(image_diff(f32, f16).max, 1);
    EXPECT_LE(image_diff(f32, u8).max, 3);
    EXPECT_GT(image_diff(f32, Image{f32.width, f32.height, std::vector<std::uint8_t>(f32.rgba.size(), 0)}).rms, 10.0);
}

TEST(GlSlicing, RejectsInvalidScenes) {
    render::VolumeScene s;
    s.width = 0;
    EXPECT_THROW(render::render_slicing(s), std::invalid_argument);
    s.width = 8;
    s.height = 8;
    s.slices = 0;
    EXPECT_THROW(render::render_slicing(s), std::invalid_argument);
    s.slices = 8;
    s.field = constant_field({2, 2, 2}, 1.0);
    EXPECT_THROW(render::render_slicing(s), std::invalid_argument);  // empty lookup table
    s.transfer = flat_transfer({1, 1, 1, 1}, 0.0);
    EXPECT_THROW(render::render_slicing(s), std::invalid_argument);  // reference length 0
}

}  // namespace slicing_compositing_test
}  // namespace
}  // namespace pf::test
