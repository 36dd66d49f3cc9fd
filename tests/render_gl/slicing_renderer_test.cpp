// Value mappings, threads, oversize fields, slice geometry, agreement with the ray caster.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "render/gl/gl_renderer.hpp"
#include "render/gl/slice_geometry.hpp"
#include "tests/render_gl/gl_test_support.hpp"

namespace pf::test {
namespace {
namespace slicing_renderer_test {

// A smooth blob with both signs, like a small charge density.
std::shared_ptr<const ScalarField3D> blob_field(Dims3 dims) {
    Grid3 g{dims, {1e-7, 1e-7, 1e-7}, {0, -1e-6, -1e-6}};
    std::vector<float> v(g.size());
    for (std::size_t i = 0; i < dims[0]; ++i)
        for (std::size_t j = 0; j < dims[1]; ++j)
            for (std::size_t k = 0; k < dims[2]; ++k) {
                const double x = double(i) / double(dims[0] - 1) - 0.5, y = double(j) / double(dims[1] - 1) - 0.5,
                             z = double(k) / double(dims[2] - 1) - 0.5;
                const double r2 = x * x + y * y + z * z;
                v[g.index(i, j, k)] = float(std::exp(-r2 / 0.03) - 0.6 * std::exp(-((x - 0.2) * (x - 0.2) + y * y) / 0.01));
            }
    return std::make_shared<const ScalarField3D>(g, std::move(v), "rho", "C/m^3");
}

render::TransferFunction ramp_transfer(double ref) {
    render::TransferFunction tf;
    tf.lo = -0.6;
    tf.hi = 1.0;
    tf.opacity_reference_length_m = ref;
    for (int i = 0; i < 256; ++i) {
        const float t = (float(i) + 0.5f) / 256.0f;
        const float m = std::abs(2.0f * t - 0.75f);
        tf.lut.push_back({t, 0.3f, 1.0f - t, std::min(1.0f, 0.8f * m)});
    }
    return tf;
}

render::VolumeScene blob_scene(std::size_t size, int slices, double azimuth) {
    auto field = blob_field({24, 32, 28});
    Vec3 lo{}, hi{};
    render::field_box(field->grid(), lo, hi);
    render::VolumeScene s;
    s.field = field;
    s.transfer = ramp_transfer(5e-7);
    s.width = size;
    s.height = size;
    s.slices = slices;
    s.camera = render::orbit_camera(lo, hi, render::OrbitView{azimuth, 25.0, 0.0}, 1.0);
    s.background = {0.1f, 0.1f, 0.1f, 1.0f};
    return s;
}

// A kept texture re-classified for a new value mapping has the dims of the first upload.
TEST(GlRenderer, NewValueMappingClassifiesAgain) {
    PF_REQUIRE_GL();
    auto scene = blob_scene(48, 64, 30.0);
    render::SlicingReport first, second;
    render::render_slicing(scene, &first);
    scene.transfer.hi = 2.0;
    render::render_slicing(scene, &second);
    EXPECT_TRUE(second.uploaded);
    EXPECT_EQ(second.texture_dims, (Dims3{24, 32, 28}));
}

// Two renders at once from two threads (both served by the render thread) give the sequential images.
TEST(GlRenderer, ConcurrentCallsOnTwoThreads) {
    PF_REQUIRE_GL();
    const auto s1 = blob_scene(40, 48, 10.0), s2 = blob_scene(40, 48, 100.0);
    const Image r1 = render::render_slicing(s1), r2 = render::render_slicing(s2);
    Image c1, c2;
    std::thread t1([&] { c1 = render::render_slicing(s1); });
    std::thread t2([&] { c2 = render::render_slicing(s2); });
    t1.join();
    t2.join();
    EXPECT_EQ(c1.rgba, r1.rgba);
    EXPECT_EQ(c2.rgba, r2.rgba);
}

// A side over GL_MAX_3D_TEXTURE_SIZE (2048 on llvmpipe) is resampled over the same box, with a warning.
TEST(GlRenderer, OversizeFieldIsResampledWithAWarning) {
    PF_REQUIRE_GL();
    auto field = constant_field({2, 2, 3000}, 1.0, {1, 1, 0.001});
    auto scene = face_on_scene(field, flat_transfer({1, 1, 1, 0.5f}, 1.0), 32, 32);
    render::SlicingReport report;
    const Image img = render::render_slicing(scene, &report);
    ASSERT_EQ(report.warnings.size(), 1u);
    EXPECT_NE(report.warnings[0].find("resampled"), std::string::npos);
    EXPECT_LE(report.texture_dims[2], 2048u);
    EXPECT_EQ(report.texture_dims[0], 2u);
    EXPECT_FALSE(img.rgba.empty());
}

TEST(GlGeometry, PlaneBoxPolygons) {
    const Vec3 lo{0, 0, 0}, hi{2, 2, 2};
    render::Camera cam;
    cam.eye = {1, 1, 10};
    cam.target = {1, 1, 1};
    const auto frame = render::camera_frame(cam);
    EXPECT_EQ(render::gl::plane_box_polygon(cam.eye, frame, 9.0, lo, hi).size(), 4u);  // a face-parallel square
    EXPECT_TRUE(render::gl::plane_box_polygon(cam.eye, frame, 12.5, lo, hi).empty());  // behind the box
    render::Camera diag;
    diag.eye = {10, 10, 10};
    diag.target = {1, 1, 1};
    diag.up = {0, 0, 1};
    // Through the centre, perpendicular to the main diagonal: a regular hexagon.
    const double centre_depth = std::sqrt(3.0) * 9.0;
    const auto hex = render::gl::plane_box_polygon(diag.eye, render::camera_frame(diag), centre_depth, lo, hi);
    ASSERT_EQ(hex.size(), 6u);
    for (const Vec3& p : hex) EXPECT_NEAR(p[0] + p[1] + p[2], 3.0, 1e-9);
    // Through a corner only: no polygon, no crash.
    EXPECT_TRUE(render::gl::plane_box_polygon(diag.eye, render::camera_frame(diag), std::sqrt(3.0) * 8.0, lo, hi).empty());
    // Farthest plane first, all inside the box.
    const auto stack = render::slice_stack(diag, lo, hi, 16);
    const auto lf = render::gl::local_frame(diag);
    const auto tris = render::gl::slice_triangles(diag, lo, hi, stack, lf);
    ASSERT_FALSE(tris.empty());
    EXPECT_EQ(tris.size() % 3, 0u);
}

// Both methods follow the contract (same planes, same classification, same table and opacity
// correction), so the same scene gives nearly the same picture: measured RMS 0.01 (f32) and 0.12
// (u8), max 1, in 8-bit units. Budget: RMS 0.5 and max 3 (the ray caster's early termination is
// < 0.5 unit; rasterisation and ray entry round differently at the box's silhouette).
TEST(GlRenderer, AgreesWithTheRayCaster) {
    PF_REQUIRE_GL();
    for (auto c : {render::Compositing::Jittered, render::Compositing::Point, render::Compositing::Preintegrated})
        for (auto p : {render::TexturePrecision::F32, render::TexturePrecision::U8}) {
            auto scene = blob_scene(64, 96, 40.0);
            scene.precision = p;
            scene.compositing = c;
            scene.shading = p == render::TexturePrecision::F32;  // shading agrees too
            const Image gl = render::render_slicing(scene);
            const Image cpu = render::render_raycast(scene);
            const auto d = image_diff(gl, cpu);
            std::cout << "slicing vs raycast, compositing " << int(c) << ", precision " << int(p) << ": RMS " << d.rms
                      << ", max " << d.max << "\n";
            EXPECT_LT(d.rms, 0.5) << "compositing " << int(c) << ", precision " << int(p);
            EXPECT_LE(d.max, 3) << "compositing " << int(c) << ", precision " << int(p);
            EXPECT_GT(image_diff(gl, Image{64, 64, std::vector<std::uint8_t>(gl.rgba.size(), 26)}).rms, 5.0);
        }
}

}  // namespace slicing_renderer_test
}  // namespace
}  // namespace pf::test
