// CPU ray caster against the compositing equation and on degenerate inputs.
#include <gtest/gtest.h>

#include <cmath>

#include "render/scene.hpp"
#include "render/transfer_function_defaults.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::render {
namespace {
namespace raycast_test {

// A table of one colour and one alpha at every value.
TransferFunction flat_tf(Rgba c, double reference_m) {
    TransferFunction tf;
    tf.lo = 0.0, tf.hi = 1.0;
    tf.lut.assign(256, c);
    tf.opacity_reference_length_m = reference_m;
    return tf;
}

VolumeScene scene_of(std::shared_ptr<const ScalarField3D> f, TransferFunction tf, OrbitView view, std::size_t w,
                     std::size_t h, int slices) {
    VolumeScene s;
    s.field = std::move(f);
    s.transfer = std::move(tf);
    Vec3 lo, hi;
    field_box(s.field->grid(), lo, hi);
    s.camera = orbit_camera(lo, hi, view, static_cast<double>(w) / static_cast<double>(h));
    s.width = w, s.height = h, s.slices = slices;
    s.background = {0.1f, 0.2f, 0.4f, 1.0f};
    return s;
}

const std::uint8_t* pixel(const Image& img, std::size_t x, std::size_t y) { return &img.rgba[(y * img.width + x) * 4]; }

TEST(RenderRaycast, UniformCubeFaceOnMatchesTheCompositingEquation) {
    // A 21^3 cube of side D = 20 cm; the table gives alpha 0.3 per 5 cm, colour (1, 0.5, 0).
    auto cube = test::make_field({21, 21, 21}, [](auto, auto, auto) { return 0.5; }, {0.01, 0.01, 0.01});
    const double D = 0.2, ref = 0.05;
    const Rgba c{1.0f, 0.5f, 0.0f, 0.3f};
    const Rgba bg{0.1f, 0.2f, 0.4f, 1.0f};
    // The continuous answer: transmittance T = (1 - 0.3)^(D / ref); pixel = c (1 - T) + bg T.
    const double T = std::pow(1.0 - 0.3, D / ref);
    double previous_error = 1.0;
    for (int slices : {8, 32, 128, 512}) {
        OrbitView v;
        v.up_axis = UpAxis::Y;  // azimuth 0: the eye on +z, the centre pixel's ray along -z
        const VolumeScene s = scene_of(cube, flat_tf(c, ref), v, 33, 33, slices);
        const Image img = render_raycast(s);
        const std::uint8_t* p = pixel(img, 16, 16);
        // The discrete answer of the contract: n planes inside the box, each a slab of `step`.
        const SliceStack st = slice_stack(s.camera, {0, 0, 0}, {D, D, D}, slices);
        const double entry = s.camera.eye[2] - D, exit = s.camera.eye[2];  // depths of the faces z = D, z = 0
        int n = 0;
        for (int k = 0; k < st.count; ++k) {
            const double d = st.first_depth + k * st.step;
            n += d >= entry - 1e-12 && d <= exit + 1e-12;
        }
        const double Tn = std::pow(1.0 - 0.3, n * st.step / ref);
        for (std::size_t ch = 0; ch < 3; ++ch) {
            const double exact = 255.0 * (c[ch] * (1.0 - Tn) + bg[ch] * Tn);
            EXPECT_NEAR(p[ch], exact, 0.5 + 1e-3 + 255.0 / 512.0) << "slices " << slices << " channel " << ch;
        }
        // Against the continuous answer: at most one plane too many or too few, so the error is
        // bounded by T |ln 0.7| step / ref (+ rounding), and it shrinks as slices grow.
        const double bound = 255.0 * T * (std::pow(0.7, -st.step / ref) - 1.0) * (c[0] - bg[0]) + 1.0;
        const double err = std::abs(p[0] - 255.0 * (c[0] * (1.0 - T) + bg[0] * T));
        EXPECT_LE(err, bound) << "slices " << slices;
        if (slices >= 128) {
            EXPECT_LE(err, previous_error + 1.0) << "slices " << slices;
        }
        previous_error = err;
        EXPECT_EQ(p[3], 255);
    }
    EXPECT_LE(previous_error, 1.5);  // 512 slices: within 1.5 levels of the continuous answer
}

TEST(RenderRaycast, EmptyVolumeRendersTheBackgroundExactly) {
    auto f = test::make_field({9, 9, 9}, [](auto i, auto j, auto k) { return double(i + j + k); });
    TransferFunction tf = flat_tf({1, 1, 1, 0}, 1.0);
    const Image img = render_raycast(scene_of(f, tf, {30, 20, 0, UpAxis::Z}, 40, 30, 64));
    for (std::size_t p = 0; p < 40 * 30; ++p) {
        EXPECT_EQ(img.rgba[p * 4 + 0], 26);  // round(0.1 * 255)
        EXPECT_EQ(img.rgba[p * 4 + 1], 51);
        EXPECT_EQ(img.rgba[p * 4 + 2], 102);
        EXPECT_EQ(img.rgba[p * 4 + 3], 255);
    }
    // A table that is transparent below 0.5, with all values below it: every block is skipped.
    TransferSpec spec;
    spec.lo = 100, spec.hi = 200;
    const Image skipped = render_raycast(scene_of(f, build_transfer_function(spec), {}, 16, 16, 64));
    for (std::size_t p = 0; p < 16 * 16; ++p) EXPECT_EQ(skipped.rgba[p * 4 + 2], 102);
    VolumeScene none;
    none.width = 3, none.height = 2;
    const Image bg = render_raycast(none);
    EXPECT_EQ(bg.rgba.size(), 24u);
    EXPECT_EQ(bg.rgba[3], 255);
}

TEST(RenderRaycast, ConstantSingleVoxelAndFlatFieldsRenderWithoutTrouble) {
    auto constant = test::make_field({5, 5, 5}, [](auto, auto, auto) { return 7.0; });
    TransferSpec spec = choose_transfer(DataSummary{125, 0, 7, 7, 7, 7, 7, 0, 0, 0});
    spec.opacity_reference_length_m = 1.0;
    const Image a = render_raycast(scene_of(constant, build_transfer_function(spec), {}, 20, 20, 32));
    EXPECT_NE(pixel(a, 10, 10)[0], 26);  // something drawn
    // One hot voxel in the middle of 9^3 zeros: a visible spot in the centre, background at the corners.
    auto hot = test::make_field({9, 9, 9}, [](auto i, auto j, auto k) { return i == 4 && j == 4 && k == 4 ? 1.0 : 0.0; });
    TransferSpec r;
    r.opacity_reference_length_m = 0.1;
    const Image b = render_raycast(scene_of(hot, build_transfer_function(r), {}, 31, 31, 256));
    EXPECT_GT(pixel(b, 15, 15)[0], 26 + 20);
    EXPECT_EQ(pixel(b, 0, 0)[0], 26);
    // A field of one sample, or one sample thick: no volume, the background.
    auto one = test::make_field({1, 1, 1}, [](auto, auto, auto) { return 1.0; });
    const Image c = render_raycast(scene_of(one, build_transfer_function(r), {}, 8, 8, 16));
    EXPECT_EQ(pixel(c, 4, 4)[2], 102);
    auto slab = test::make_field({6, 6, 1}, [](auto, auto, auto) { return 1.0; });
    EXPECT_EQ(pixel(render_raycast(scene_of(slab, build_transfer_function(r), {}, 8, 8, 16)), 4, 4)[2], 102);
    // NaN voxels are transparent; the rest still draws (U8 falls back to F16 storage).
    auto holes = test::make_field({9, 9, 9}, [](auto i, auto, auto) { return i < 4 ? std::nan("") : 1.0; });
    VolumeScene s = scene_of(holes, build_transfer_function(r), {}, 31, 31, 64);
    s.precision = TexturePrecision::U8;
    const Image d = render_raycast(s);
    EXPECT_GT(pixel(d, 15, 15)[0], 26 + 20);
}

TEST(RenderRaycast, OppositeAzimuthsOfAMirrorSymmetricFieldAreMirrorImages) {
    // Symmetric under x -> -x about the centre, not under y or z: seen from +x and -x, the images
    // are left-right mirrors (the ray samples the same values in the same order).
    auto f = test::make_field({17, 13, 11}, [](auto i, auto j, auto k) {
        const double x = double(i) - 8.0, y = double(j) - 3.0, z = double(k) - 7.0;
        return std::exp(-(x * x) / 20.0 - (y * y) / 8.0 - (z * z) / 5.0) + 0.5 * std::exp(-(double(j) - 10.0) * (double(j) - 10.0) / 3.0);
    });
    TransferSpec spec;
    spec.opacity_reference_length_m = 2.0;
    const TransferFunction tf = build_transfer_function(spec);
    const Image a = render_raycast(scene_of(f, tf, {0, 15, 0, UpAxis::Z}, 48, 40, 128));
    const Image b = render_raycast(scene_of(f, tf, {180, 15, 0, UpAxis::Z}, 48, 40, 128));
    int differing = 0, drawn = 0;
    for (std::size_t y = 0; y < 40; ++y)
        for (std::size_t x = 0; x < 48; ++x) {
            for (std::size_t ch = 0; ch < 3; ++ch) {
                const int d = std::abs(int(pixel(a, x, y)[ch]) - int(pixel(b, 47 - x, y)[ch]));
                EXPECT_LE(d, 2) << x << "," << y;
                differing += d > 0;
            }
            drawn += pixel(a, x, y)[0] != 26;
        }
    EXPECT_GT(drawn, 200);
    EXPECT_LT(differing, 48 * 40 / 10);
    // The field is not symmetric in y: the unmirrored images differ, so the test can fail.
    int unmirrored = 0;
    for (std::size_t p = 0; p < 48 * 40 * 4; ++p) unmirrored += std::abs(int(a.rgba[p]) - int(b.rgba[p])) > 8;
    EXPECT_GT(unmirrored, 50);
}

TEST(RenderRaycast, EmptySpaceSkippingDoesNotChangeThePicture) {
    // Sparse blobs in a 40^3 box; table A is exactly transparent below t = 0.2 (blocks skipped),
    // table B has alpha 1e-6 there instead (no block skipped). They agree within one level.
    auto f = test::make_field({40, 40, 40}, [](auto i, auto j, auto k) {
        auto g = [](double x, double c) { return (x - c) * (x - c); };
        return std::exp(-(g(double(i), 10) + g(double(j), 12) + g(double(k), 30)) / 20.0) +
               std::exp(-(g(double(i), 30) + g(double(j), 28) + g(double(k), 9)) / 30.0);
    });
    TransferSpec spec;
    spec.opacity_reference_length_m = 3.0;
    TransferFunction a = build_transfer_function(spec);
    for (std::size_t i = 0; i < 52; ++i) a.lut[i][3] = 0.0f;
    TransferFunction b = a;
    for (std::size_t i = 0; i < 52; ++i) b.lut[i][3] = 1e-6f;
    // Every compositing: pre-integrated slabs reach from an empty block into a visible one.
    for (auto c : {Compositing::Jittered, Compositing::Point, Compositing::Preintegrated}) {
        auto sa = scene_of(f, a, {35, 25, 0, UpAxis::Z}, 64, 64, 200), sb = scene_of(f, b, {35, 25, 0, UpAxis::Z}, 64, 64, 200);
        sa.compositing = sb.compositing = c;
        const Image ia = render_raycast(sa);
        const Image ib = render_raycast(sb);
        int drawn = 0;
        for (std::size_t p = 0; p < ia.rgba.size(); ++p) {
            EXPECT_LE(std::abs(int(ia.rgba[p]) - int(ib.rgba[p])), 1) << "compositing " << int(c) << ", byte " << p;
            drawn += p % 4 == 1 && std::abs(int(ia.rgba[p]) - 51) > 3;
        }
        EXPECT_GT(drawn, 100);
    }
}

TEST(RenderRaycast, ShadingDarkensOnlyWhereTheGradientIsAcrossTheRay) {
    // t rises along x. Seen along x (azimuth 0: the eye on +x), n is parallel to the ray: factor 1,
    // the unshaded picture. Seen along y, n is across the ray: factor 0.35. A constant field has no
    // gradient: unshaded whatever the view.
    auto ramp = test::make_field({24, 24, 24}, [](auto i, auto, auto) { return double(i); });
    TransferSpec spec;
    spec.lo = 0.0, spec.hi = 23.0;
    spec.opacity_reference_length_m = 20.0;
    const TransferFunction tf = build_transfer_function(spec);
    auto brightness = [](const Image& img) {
        double sum = 0.0;
        for (std::size_t p = 0; p < img.rgba.size(); p += 4) sum += img.rgba[p] + img.rgba[p + 1] + img.rgba[p + 2];
        return sum;
    };
    for (auto c : {Compositing::Jittered, Compositing::Point, Compositing::Preintegrated}) {
        SCOPED_TRACE(int(c));
        auto along = scene_of(ramp, tf, {0, 0, 0, UpAxis::Z}, 48, 48, 64), across = scene_of(ramp, tf, {90, 0, 0, UpAxis::Z}, 48, 48, 64);
        along.background = across.background = {0, 0, 0, 1};
        along.compositing = across.compositing = c;
        const Image plain_along = render_raycast(along), plain_across = render_raycast(across);
        along.shading = across.shading = true;
        const Image lit_along = render_raycast(along), lit_across = render_raycast(across);
        EXPECT_NEAR(brightness(lit_along) / brightness(plain_along), 1.0, 0.02);
        // 0.35 on the central ray; perspective tilts the others up to 15 deg towards the gradient.
        EXPECT_GT(brightness(lit_across) / brightness(plain_across), 0.34);
        EXPECT_LT(brightness(lit_across) / brightness(plain_across), 0.45);
        auto flat = scene_of(test::make_field({8, 8, 8}, [](auto, auto, auto) { return 5.0; }), tf, {30, 20, 0, UpAxis::Z}, 32, 32, 64);
        flat.compositing = c;
        const Image a = render_raycast(flat);
        flat.shading = true;
        EXPECT_EQ(render_raycast(flat).rgba, a.rgba);
    }
}

TEST(RenderRaycast, InvalidScenesThrow) {
    auto f = test::make_field({3, 3, 3}, [](auto, auto, auto) { return 1.0; });
    VolumeScene s = scene_of(f, flat_tf({1, 1, 1, 1}, 1.0), {}, 4, 4, 4);
    s.slices = 0;
    EXPECT_THROW(render_raycast(s), std::invalid_argument);
    s.slices = 4;
    s.transfer.opacity_reference_length_m = 0.0;
    EXPECT_THROW(render_raycast(s), std::invalid_argument);
}

TEST(RenderCamera, ProjectionRaysAndMatricesAgree) {
    const Camera cam = orbit_camera({0, 0, 0}, {2, 1, 1}, {-60, 25, 0, UpAxis::Z}, 1.5);
    const Mat4 mvp = multiply(projection_matrix(cam, 1.5), view_matrix(cam));
    for (const Vec3 w : {Vec3{0, 0, 0}, Vec3{2, 1, 1}, Vec3{1.3, 0.2, 0.9}}) {
        const auto p = project_to_pixel(cam, 300, 200, w);
        ASSERT_TRUE(p);
        // The ray through that pixel passes through the point.
        const Vec3 d = pixel_ray_direction(cam, 300, 200, p->x, p->y);
        const Vec3 e{w[0] - cam.eye[0], w[1] - cam.eye[1], w[2] - cam.eye[2]};
        const double len = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        for (std::size_t a = 0; a < 3; ++a) EXPECT_NEAR(d[a], e[a] / len, 1e-9);
        // The GL matrices put it at the same place.
        float clip[4] = {0, 0, 0, 0};
        for (std::size_t r = 0; r < 4; ++r)
            clip[r] = mvp[0 * 4 + r] * float(w[0]) + mvp[1 * 4 + r] * float(w[1]) + mvp[2 * 4 + r] * float(w[2]) + mvp[12 + r];
        EXPECT_NEAR((clip[0] / clip[3] + 1.0) * 150.0, p->x, 1e-3);
        EXPECT_NEAR((1.0 - clip[1] / clip[3]) * 100.0, p->y, 1e-3);
        EXPECT_GT(clip[2] / clip[3], -1.0f);  // inside near/far
        EXPECT_LT(clip[2] / clip[3], 1.0f);
    }
    // Fit: every box corner is inside the image.
    for (int c = 0; c < 8; ++c) {
        const auto p = project_to_pixel(cam, 300, 200, {c & 1 ? 2.0 : 0.0, c & 2 ? 1.0 : 0.0, c & 4 ? 1.0 : 0.0});
        ASSERT_TRUE(p);
        EXPECT_GT(p->x, 0.0);
        EXPECT_LT(p->x, 300.0);
        EXPECT_GT(p->y, 0.0);
        EXPECT_LT(p->y, 200.0);
    }
    // Up Z, azimuth -90: looking along +y with +x to the right; +z up in the image.
    const Camera side = orbit_camera({-1, -1, -1}, {1, 1, 1}, {-90, 0, 0, UpAxis::Z}, 1.0);
    EXPECT_GT(project_to_pixel(side, 100, 100, {1, 0, 0})->x, 50.0);
    EXPECT_LT(project_to_pixel(side, 100, 100, {0, 0, 1})->y, 50.0);
    EXPECT_LT(side.eye[1], -1.0);
    // Straight down the up axis: still a valid frame.
    const Camera top = orbit_camera({0, 0, 0}, {1, 1, 1}, {0, 90, 0, UpAxis::Z}, 1.0);
    const CameraFrame fr = camera_frame(top);
    EXPECT_NEAR(fr.right[0] * fr.right[0] + fr.right[1] * fr.right[1] + fr.right[2] * fr.right[2], 1.0, 1e-9);
}

}  // namespace raycast_test
}  // namespace
}  // namespace pf::render
