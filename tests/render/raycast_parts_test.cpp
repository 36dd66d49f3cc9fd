// Sort-last ray casting (render/scene.hpp, RaycastPart): the field cut into x-parts (the slabs of
// an MPI run: part p of P owns rows [n p / P, n (p + 1) / P)), each part cast alone on only the
// rows it reads (raycast_part_rows), the partial images composited in x order (composite_beyond)
// and finished over the background, against render_raycast on the whole field. Grids of 23 and
// 37 rows (uneven parts), cameras whose rays go towards +x, towards -x, across x (perspective:
// some pixels each way) and from close by; jittered, point and pre-integrated compositing,
// shading, the three texture precisions, NaN voxels. The bound: RMS <= 0.1 8-bit levels and no
// value more than 1 level off (float rounding of the split composite and early ray termination
// within a part); one part over every row is render_raycast byte for byte.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/slabs.hpp"
#include "kernels/image/image_difference.hpp"
#include "render/scene.hpp"
#include "render/transfer_function_defaults.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace raycast_parts_test {

using render::Compositing;
using render::TexturePrecision;
using FieldPtr = std::shared_ptr<const ScalarField3D>;

// RMS bound of a composite of parts against render_raycast (8-bit levels, RGB): see the top.
constexpr double kPartsRms = 0.1;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A shell with waves of both signs and a bright blob near the box's x faces, so that every part
// boundary crosses something visible and the rays that stop early stop in several parts.
FieldPtr structured(std::size_t nx, bool with_nan = false) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return make_field({nx, 19, 17}, [=](std::size_t i, std::size_t j, std::size_t k) {
        if (with_nan && j == 9 && (i % 7 == 3) && k > 4) return nan;
        const double x = (double(i) - 0.45 * double(nx)) / double(nx) * 10.0, y = double(j) - 9.3, z = double(k) - 7.9;
        const double r = std::sqrt(x * x + y * y + z * z);
        return 2.0 * std::exp(-0.5 * (r - 6.0) * (r - 6.0)) + 0.4 * std::sin(0.8 * x) * std::cos(0.5 * y + 0.3 * z) +
               3.0 * std::exp(-0.3 * ((x + 4) * (x + 4) + y * y + (z - 2) * (z - 2)));
    }, {0.4e-6, 0.25e-6, 0.3e-6}, {-2e-6, 1e-6, 0.5e-6});
}

render::VolumeScene scene_for(const FieldPtr& f, render::OrbitView view, std::size_t w, std::size_t h, int slices,
                              Compositing c, bool shading, TexturePrecision p, double opacity_scale = 0.6) {
    render::VolumeScene s;
    s.field = f;
    render::TransferSpec spec;
    spec.colormap = render::Colormap::Sequential;
    spec.lo = -0.5, spec.hi = 3.0;
    spec.opacity_scale = opacity_scale;
    spec.opacity_exponent = 2.0;
    Vec3 lo, hi;
    render::field_box(f->grid(), lo, hi);
    const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                      (hi[2] - lo[2]) * (hi[2] - lo[2]));
    spec.opacity_reference_length_m = diagonal / 30.0;
    s.transfer = render::build_transfer_function(spec);
    s.camera = render::orbit_camera(lo, hi, view, static_cast<double>(w) / static_cast<double>(h));
    s.width = w, s.height = h, s.slices = slices;
    s.compositing = c;
    s.shading = shading;
    s.precision = p;
    s.background = {0.1f, 0.15f, 0.3f, 1.0f};
    return s;
}

// Part p of `parts`: the rows it owns, as world x bounds shared with its neighbours.
render::RaycastPart part_of(const Grid3& g, std::size_t p, std::size_t parts) {
    const RowRange own = slab_rows(g.dims[0], static_cast<int>(p), static_cast<int>(parts));
    render::RaycastPart part;
    part.whole = g;
    part.x_lo = p == 0 ? -kInf : g.origin[0] + static_cast<double>(own.begin) * g.spacing[0];
    part.x_hi = p + 1 == parts ? kInf : g.origin[0] + static_cast<double>(own.end()) * g.spacing[0];
    return part;
}

// Every part cast on the rows it reads (plus `extra` rows each side where the field has them),
// composited in x order and finished: what the ranks of an MPI run compute.
Image in_parts(const render::VolumeScene& scene, std::size_t parts, std::size_t extra = 0,
               std::vector<render::RowSpan>* spans = nullptr) {
    const Grid3& g = scene.field->grid();
    render::PartialImage acc;
    for (std::size_t p = 0; p < parts; ++p) {
        const render::RaycastPart part = part_of(g, p, parts);
        const render::RowSpan need = render::raycast_part_rows(scene, part);
        if (spans) spans->push_back(need);
        render::VolumeScene mine = scene;
        if (need.end > need.begin) {
            const std::size_t a = need.begin >= extra ? need.begin - extra : 0;
            const std::size_t b = std::min(g.dims[0], need.end + extra);
            mine.field = value_as<ScalarField3D>(cut_rows(Value{scene.field}, RowRange{a, b - a}));
        }
        const render::PartialImage image = render::render_raycast_part(mine, part);
        if (p == 0) acc = image;
        else render::composite_beyond(acc, image, scene.camera);
    }
    return render::finish_partial(acc, scene.background);
}

struct Camera {
    const char* name;
    render::OrbitView view;
};

// Up z: azimuth 0 looks from +x (rays towards -x), 180 from -x (towards +x); 90 looks along -y,
// across x, so that the perspective rays go towards +x on one half and -x on the other.
std::vector<Camera> cameras() {
    return {{"from +x", {0.0, 10.0, 0.0, render::UpAxis::Z}},
            {"from -x", {180.0, -20.0, 0.0, render::UpAxis::Z}},
            {"across x", {90.0, 0.0, 0.0, render::UpAxis::Z}},
            {"default orbit", {-110.0, 15.0, 0.0, render::UpAxis::Z}},
            {"close, up y", {35.0, 40.0, 4e-6, render::UpAxis::Y}},
            {"along x, up x", {0.0, 89.0, 0.0, render::UpAxis::X}}};
}

TEST(RaycastParts, OnePartOverEveryRowIsRenderRaycastByteForByte) {
    const auto f = structured(23);
    for (auto c : {Compositing::Jittered, Compositing::Point, Compositing::Preintegrated}) {
        const auto scene = scene_for(f, {-110.0, 15.0, 0.0, render::UpAxis::Z}, 64, 48, 64, c, true, TexturePrecision::F16);
        const Image whole = render::render_raycast(scene);
        EXPECT_TRUE(in_parts(scene, 1).rgba == whole.rgba);
    }
}

TEST(RaycastParts, CompositedPartsAreTheSerialImageForEveryCameraAndCompositing) {
    double worst = 0.0;
    int worst_max = 0;
    std::size_t cases = 0;
    for (std::size_t nx : {23u, 37u})
        for (const Camera& cam : cameras())
            for (auto c : {Compositing::Jittered, Compositing::Point, Compositing::Preintegrated})
                for (bool shading : {false, true}) {
                    const auto f = structured(nx);
                    const auto scene = scene_for(f, cam.view, 72, 56, nx == 23 ? 64 : 150, c, shading,
                                                 nx == 23 ? TexturePrecision::F32 : TexturePrecision::U8);
                    const Image whole = render::render_raycast(scene);
                    for (std::size_t parts : {2u, 3u, 4u, 7u}) {
                        SCOPED_TRACE(std::string(cam.name) + ", " + std::to_string(nx) + " rows, " +
                                     std::to_string(parts) + " parts, compositing " + std::to_string(int(c)) +
                                     (shading ? ", shading" : ""));
                        const render::ImageDifference d = render::image_difference(in_parts(scene, parts), whole);
                        EXPECT_LE(d.rms, kPartsRms);
                        EXPECT_LE(d.max, 1);
                        worst = std::max(worst, d.rms);
                        worst_max = std::max(worst_max, d.max);
                        ++cases;
                    }
                }
    std::printf("raycast parts: %zu cases, worst RMS %.4f, worst max %d (8-bit levels)\n", cases, worst, worst_max);
}

TEST(RaycastParts, OpaqueRaysStopWithinTheirPartAndNaNVoxelsStayTransparent) {
    // Opacity scale 40: most rays stop within a few samples (early termination in the front part),
    // and NaN voxels on several rows of each part (F16 keeps them).
    const auto f = structured(37, true);
    for (const Camera& cam : cameras())
        for (auto c : {Compositing::Jittered, Compositing::Preintegrated}) {
            SCOPED_TRACE(cam.name);
            const auto scene = scene_for(f, cam.view, 64, 64, 96, c, true, TexturePrecision::F16, 40.0);
            const Image whole = render::render_raycast(scene);
            const render::ImageDifference d = render::image_difference(in_parts(scene, 4), whole);
            EXPECT_LE(d.rms, kPartsRms);
            EXPECT_LE(d.max, 1);
        }
}

TEST(RaycastParts, APieceWithMoreRowsGivesTheSameImageAndOneShortOfRowsIsRefused) {
    const auto f = structured(37);
    const auto scene = scene_for(f, {-60.0, 25.0, 0.0, render::UpAxis::Z}, 64, 64, 128, Compositing::Preintegrated,
                                 true, TexturePrecision::F32);
    std::vector<render::RowSpan> spans;
    const Image tight = in_parts(scene, 3, 0, &spans);
    EXPECT_TRUE(in_parts(scene, 3, 5).rgba == tight.rgba);
    // The spans cover each part's rows with room for shading and the slabs' back ends, and start
    // on block boundaries.
    ASSERT_EQ(spans.size(), 3u);
    for (std::size_t p = 0; p < 3; ++p) {
        const RowRange own = slab_rows(37, static_cast<int>(p), 3);
        EXPECT_LE(spans[p].begin, own.begin > 0 ? own.begin - 1 : 0);
        EXPECT_GE(spans[p].end, std::min<std::size_t>(37, own.end() + 2));
        EXPECT_EQ(spans[p].begin % 8, 0u);
    }
    render::VolumeScene short_scene = scene;
    const render::RaycastPart middle = part_of(f->grid(), 1, 3);
    const render::RowSpan need = render::raycast_part_rows(scene, middle);
    short_scene.field = value_as<ScalarField3D>(cut_rows(Value{f}, RowRange{need.begin + 1, need.end - need.begin - 1}));
    EXPECT_THROW(render::render_raycast_part(short_scene, middle), std::invalid_argument);
    // A part of no width holds nothing.
    render::RaycastPart none = middle;
    none.x_hi = none.x_lo;
    const render::RowSpan empty = render::raycast_part_rows(scene, none);
    EXPECT_EQ(empty.end, empty.begin);
}

TEST(RaycastParts, ThePartsOrderFollowsEachPixelsRayDirection) {
    const auto f = structured(23);
    const auto scene = scene_for(f, {90.0, 0.0, 0.0, render::UpAxis::Z}, 40, 20, 32, Compositing::Point, false,
                                 TexturePrecision::F32);
    // Across x: the left and right halves of the image go opposite ways along x.
    const int left = render::ray_x_sign(scene.camera, 40, 20, 0, 10), right = render::ray_x_sign(scene.camera, 40, 20, 39, 10);
    EXPECT_EQ(left, -right);
    EXPECT_NE(left, 0);
    // Two one-pixel parts: red at small x, blue beyond it; each pixel gets the nearer in front.
    render::PartialImage near_x, far_x;
    near_x.width = far_x.width = 40, near_x.height = far_x.height = 20;
    near_x.rgba.assign(40 * 20 * 4, 0.0f), far_x.rgba.assign(40 * 20 * 4, 0.0f);
    for (std::size_t i = 0; i < 40 * 20; ++i) {
        near_x.rgba[i * 4 + 0] = 0.5f, near_x.rgba[i * 4 + 3] = 0.5f;
        far_x.rgba[i * 4 + 2] = 0.5f, far_x.rgba[i * 4 + 3] = 0.5f;
    }
    render::composite_beyond(near_x, far_x, scene.camera);
    for (std::size_t px : {0u, 39u}) {
        const float* c = &near_x.rgba[(10 * 40 + px) * 4];
        const bool towards_plus_x = render::ray_x_sign(scene.camera, 40, 20, px, 10) > 0;
        EXPECT_FLOAT_EQ(c[0], towards_plus_x ? 0.5f : 0.25f);
        EXPECT_FLOAT_EQ(c[2], towards_plus_x ? 0.25f : 0.5f);
        EXPECT_FLOAT_EQ(c[3], 0.75f);
    }
}

}  // namespace raycast_parts_test
}  // namespace
}  // namespace pf::test
