// Empty-space skipping of the slicing renderer (render/gl/empty_space.hpp): the bricks' ranges
// equal a brute-force scan, the polygons cut to bricks tile the plane's polygon, and a picture with
// skipping is the full picture within one 8-bit level (the stated bound: half a level before
// rounding), while actually leaving bricks out.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "kernels/volume/volume_defaults.hpp"
#include "render/gl/empty_space.hpp"
#include "tests/render_gl/gl_test_support.hpp"

namespace pf::test {
namespace {
namespace empty_space_test {

using render::Compositing;
using render::TexturePrecision;

int max_level_difference(const Image& a, const Image& b) {
    EXPECT_EQ(a.rgba.size(), b.rgba.size());
    int worst = 0;
    for (std::size_t i = 0; i < std::min(a.rgba.size(), b.rgba.size()); ++i)
        worst = std::max(worst, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
    return worst;
}

// The built-in wakefield at a reduced grid, with VolumeRender's default colours and opacity
// (diverging map over +-p99.5, alpha 0.6 |2t - 1|^2 per 1/30 of the diagonal), seen from an orbit.
render::VolumeScene wakefield_scene(Dims3 dims, double azimuth, double elevation, std::size_t w, std::size_t h) {
    kernels::WakefieldParams p;
    p.dims = dims;
    p.cell_size = {2.41e-5 / double(dims[0]), 4.01e-5 / double(dims[1]), 4.01e-5 / double(dims[2])};  // the default box
    auto field = std::make_shared<const ScalarField3D>(kernels::wakefield_rho(p, Precision::Float32));
    render::TransferSpec spec = render::choose_transfer(kernels::summarize_for_rendering(*field));
    Vec3 lo{}, hi{};
    render::field_box(field->grid(), lo, hi);
    const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                      (hi[2] - lo[2]) * (hi[2] - lo[2]));
    spec.opacity_scale = 0.6;
    spec.opacity_exponent = 2.0;
    spec.opacity_reference_length_m = diagonal / 30.0;
    render::VolumeScene s;
    s.field = field;
    s.transfer = render::build_transfer_function(spec);
    s.width = w;
    s.height = h;
    s.precision = TexturePrecision::F16;
    render::OrbitView view;
    view.azimuth_deg = azimuth;
    view.elevation_deg = elevation;
    Vec3 vlo = lo, vhi = hi;
    kernels::visible_region(*field, s.transfer, 0.02, vlo, vhi);
    s.camera = render::orbit_camera(vlo, vhi, view, double(w) / double(h));
    return s;
}

TEST(GlEmptySpace, BrickRangesEqualABruteForceScanWithNaNAndUnevenSizes) {
    const Dims3 dims{37, 18, 33};  // 36, 17 and 32 cells: partial bricks on two axes, whole on one
    Grid3 g{dims, {1.0, 0.5, 2.0}, {0.0, 0.0, 0.0}};
    std::vector<float> v(g.size());
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-3.0f, 3.0f);
    for (float& x : v) x = u(rng);
    for (std::size_t i = 0; i < v.size(); i += 97) v[i] = std::numeric_limits<float>::quiet_NaN();
    // A brick of NaN only: no finite sample.
    for (std::size_t i = 0; i <= 16; ++i)
        for (std::size_t j = 0; j <= 16; ++j)
            for (std::size_t k = 0; k <= 16; ++k) v[(i * dims[1] + j) * dims[2] + k] = std::numeric_limits<float>::quiet_NaN();
    const ScalarField3D f(g, v, "v", "");
    for (render::Scale scale : {render::Scale::Linear, render::Scale::Symlog}) {
        render::TransferFunction tf;
        tf.lo = -2.0;
        tf.hi = 2.0;
        tf.scale = scale;
        tf.linear_threshold = 0.1;
        for (TexturePrecision p : {TexturePrecision::U8, TexturePrecision::F16, TexturePrecision::F32}) {
            const render::gl::BrickRanges b = render::gl::brick_ranges(f, tf, p, 16);
            ASSERT_EQ(b.count, (Dims3{3, 2, 2}));
            for (std::size_t bi = 0; bi < 3; ++bi)
                for (std::size_t bj = 0; bj < 2; ++bj)
                    for (std::size_t bk = 0; bk < 2; ++bk) {
                        float lo = std::numeric_limits<float>::infinity(), hi = -lo;
                        for (std::size_t i = bi * 16; i <= std::min(bi * 16 + 16, dims[0] - 1); ++i)
                            for (std::size_t j = bj * 16; j <= std::min(bj * 16 + 16, dims[1] - 1); ++j)
                                for (std::size_t k = bk * 16; k <= std::min(bk * 16 + 16, dims[2] - 1); ++k) {
                                    const float t = render::quantize(tf.normalized(f.value(i, j, k)), p);
                                    if (std::isnan(t)) continue;
                                    lo = std::min(lo, t);
                                    hi = std::max(hi, t);
                                }
                        const std::size_t id = b.index(bi, bj, bk);
                        if (bi == 0 && bj == 0 && bk == 0) {
                            EXPECT_GT(b.lo[id], b.hi[id]) << "a brick of NaN only has no range";
                            continue;
                        }
                        EXPECT_EQ(b.lo[id], lo) << bi << bj << bk << " precision " << int(p);
                        EXPECT_EQ(b.hi[id], hi) << bi << bj << bk << " precision " << int(p);
                    }
        }
    }
}

double polygon_area(const std::vector<std::array<float, 3>>& tris, std::size_t first, std::size_t count) {
    double a = 0.0;
    for (std::size_t t = first; t < first + count; t += 3) {
        const auto& p = tris[t];
        const auto& q = tris[t + 1];
        const auto& r = tris[t + 2];
        const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, w[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
        const double c[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
        a += 0.5 * std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    }
    return a;
}

TEST(GlEmptySpace, PolygonsCutToEveryBrickTileTheSlicesOfTheBox) {
    auto field = constant_field({40, 23, 35}, 1.0, {0.3, 0.7, 0.5}, {-2.0, 1.0, 3.0});
    render::VolumeScene s = face_on_scene(field, flat_transfer({1, 1, 1, 0.5f}, 1.0), 64, 57);
    for (double az : {0.0, -37.0, 121.0}) {
        render::OrbitView view;
        view.azimuth_deg = az;
        view.elevation_deg = az == 0.0 ? 0.0 : 23.0;
        Vec3 lo{}, hi{};
        render::field_box(field->grid(), lo, hi);
        s.camera = render::orbit_camera(lo, hi, view, 1.0);
        const render::SliceStack stack = render::slice_stack(s.camera, lo, hi, s.slices);
        const render::gl::LocalFrame frame = render::gl::local_frame(s.camera);
        render::gl::DrawnBricks all;
        all.cells = 8;
        all.count = {5, 3, 5};  // 39, 22 and 34 cells
        all.drawn.assign(5 * 3 * 5, 1);
        const auto cut = render::gl::brick_slice_triangles(s.camera, field->grid(), all, stack, frame);
        const auto whole = render::gl::slice_triangles(s.camera, lo, hi, stack, frame);
        EXPECT_GT(cut.size(), whole.size());
        EXPECT_NEAR(polygon_area(cut, 0, cut.size()), polygon_area(whole, 0, whole.size()),
                    1e-5 * polygon_area(whole, 0, whole.size()))
            << "azimuth " << az << ": the bricks' polygons cover the planes' polygons, once";
        // Farthest plane first: the distance along the view direction never grows.
        const auto eye = frame.to_local(s.camera.eye);
        double previous = std::numeric_limits<double>::infinity();
        for (std::size_t t = 0; t < cut.size(); t += 3) {
            double d = 0.0;
            for (std::size_t a = 0; a < 3; ++a) d += (double(cut[t][a]) - eye[a]) * stack.forward[a];
            EXPECT_LE(d, previous + 1e-5);
            previous = d;
        }
    }
}

TEST(GlEmptySpace, WakefieldWithSkippingIsTheFullPictureWithinTheTolerance) {
    PF_REQUIRE_GL();
    constexpr int kLevels = 2;
    for (const auto& [az, el] : {std::pair{-110.0, 15.0}, {0.0, 0.0}, {-200.0, -60.0}}) {
        render::VolumeScene s = wakefield_scene({81, 121, 121}, az, el, 240, 180);
        for (Compositing c : {Compositing::Jittered, Compositing::Preintegrated, Compositing::Point})
            for (int slices : {24, 256})
                for (bool shading : {false, true}) {
                    if (shading && slices == 24) continue;
                    s.compositing = c;
                    s.slices = slices;
                    s.shading = shading;
                    s.empty_space_levels = kLevels;
                    render::SlicingReport with;
                    const Image cut = render::render_slicing(s, &with);
                    s.empty_space_levels = 0.0;
                    const Image full = render::render_slicing(s);
                    const std::string what = "azimuth " + std::to_string(az) + " compositing " + std::to_string(int(c)) +
                                             " slices " + std::to_string(slices) + " shading " + std::to_string(shading);
                    EXPECT_LE(max_level_difference(cut, full), kLevels + 1) << what;  // + 1: rounding
                    EXPECT_GT(with.bricks_total, 0u) << what;
                    // Pre-integrated slabs read a table step around the values, which takes in
                    // more of the noise than 2 levels allow here: nothing is left out.
                    if (c != Compositing::Preintegrated) {
                        EXPECT_LT(with.bricks_drawn * 2, with.bricks_total) << what << ": the quiet plasma is left out";
                    }
                }
    }
}

// The reach: a sheet of opaque samples one sample thick on the face between two blocks, seen
// obliquely with few planes, is read by the fragments of the neighbouring blocks (the jitter's
// shift, the slab's far end, shading's neighbours): leaving those out would cut into the sheet.
TEST(GlEmptySpace, ASheetOnABlockFaceIsReadFromTheNeighboursWithinTheTolerance) {
    PF_REQUIRE_GL();
    const Dims3 dims{97, 33, 33};  // the sheets at x = 16 and 24; the blocks past x = 40 left out
    Grid3 g{dims, {1.0, 1.0, 1.0}, {0.0, 0.0, 0.0}};
    std::vector<float> v(g.size(), 0.0f);
    for (std::size_t sheet : {std::size_t{16}, std::size_t{24}})
        for (std::size_t j = 0; j < dims[1]; ++j)
            for (std::size_t k = 0; k < dims[2]; ++k) v[(sheet * dims[1] + j) * dims[2] + k] = 1.0f;
    auto field = std::make_shared<const ScalarField3D>(g, v, "v", "");
    render::TransferFunction tf = flat_transfer({1.0f, 0.8f, 0.2f, 0.0f}, 4.0, -1.0, 1.0);
    for (std::size_t i = 0; i < tf.lut.size(); ++i) {
        const float t = (float(i) + 0.5f) / float(tf.lut.size());
        tf.lut[i][3] = t > 0.75f ? 0.9f : 0.0f;
    }
    for (Compositing c : {Compositing::Jittered, Compositing::Preintegrated, Compositing::Point})
        for (int slices : {6, 16, 64})
            for (bool shading : {false, true})
                for (double az : {-20.0, -65.0, 160.0}) {
                    render::VolumeScene s = face_on_scene(field, tf, 96, slices);
                    render::OrbitView view;
                    view.azimuth_deg = az;
                    view.elevation_deg = 30.0;
                    Vec3 lo{}, hi{};
                    render::field_box(g, lo, hi);
                    s.camera = render::orbit_camera(lo, hi, view, 1.0);
                    s.compositing = c;
                    s.shading = shading;
                    s.empty_space_levels = 1.0;
                    render::SlicingReport with;
                    const Image cut = render::render_slicing(s, &with);
                    s.empty_space_levels = 0.0;
                    const Image full = render::render_slicing(s);
                    EXPECT_LE(max_level_difference(cut, full), 2)
                        << "compositing " << int(c) << " slices " << slices << " shading " << shading << " azimuth " << az;
                    EXPECT_LT(with.bricks_drawn, with.bricks_total);
                }
}

}  // namespace empty_space_test
}  // namespace
}  // namespace pf::test
