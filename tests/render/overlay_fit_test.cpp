// The overlays fit: after fit_camera_to_overlays, no axis label or tick is clipped at the image
// border and none lies over the colour bar, for boxes of very different aspect (a Smilei box of
// 0.05 x 0.25 x 0.25 um cells, a long thin one, a flat one) seen from every side.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "render/overlay.hpp"
#include "render/scene.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::render {
namespace {
namespace overlay_fit_test {

bool inside(const PixelRect& r, const PixelRect& area) {
    return r.x0 >= area.x0 && r.y0 >= area.y0 && r.x1 <= area.x1 && r.y1 <= area.y1;
}
bool overlaps(const PixelRect& a, const PixelRect& b) { return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1; }

VolumeScene scene_for(const Int3& dims, const Vec3& spacing, std::size_t w, std::size_t h, double azimuth,
                      double elevation, const std::string& label) {
    VolumeScene s;
    s.field = test::make_field({std::size_t(dims[0]), std::size_t(dims[1]), std::size_t(dims[2])},
                               [](auto, auto, auto) { return 0.0; }, spacing);
    s.width = w, s.height = h;
    s.transfer.lo = -1.553e7, s.transfer.hi = 0.0;
    s.transfer.lut.assign(256, Rgba{0.5f, 0.5f, 0.5f, 0.5f});
    s.overlays.value_label = label;
    Vec3 lo, hi;
    field_box(s.field->grid(), lo, hi);
    s.camera = orbit_camera(lo, hi, OrbitView{azimuth, elevation, 0.0, UpAxis::Z}, double(w) / double(h));
    return s;
}

double distance(const Camera& c) {
    return std::hypot(c.eye[0] - c.target[0], c.eye[1] - c.target[1], c.eye[2] - c.target[2]);
}

struct Box {
    Int3 dims;
    Vec3 spacing;
};

TEST(OverlayFit, NoLabelClippedOrOverTheColourBarForAnyAspectAndView) {
    const Box boxes[] = {{{321, 49, 49}, {5.09e-8, 2.55e-7, 2.55e-7}},  // Smilei LWFA
                         {{47, 47, 47}, {0.05, 0.05, 0.125}},          // openPMD example, m
                         {{400, 8, 8}, {1e-6, 1e-6, 1e-6}},            // long and thin
                         {{64, 64, 2}, {1e-6, 1e-6, 1e-6}}};           // flat
    const std::pair<std::size_t, std::size_t> sizes[] = {{640, 480}, {320, 240}, {1024, 1024}, {480, 720}};
    int cases = 0;
    for (const Box& b : boxes)
        for (const auto& [w, h] : sizes)
            for (double az = 0; az < 360; az += 45)
                for (double el : {-30.0, 20.0, 60.0}) {
                    VolumeScene s = scene_for(b.dims, b.spacing, w, h, az, el, "Rho_electron [C/m^3]");
                    SCOPED_TRACE(testing::Message() << "box " << b.dims[0] << "x" << b.dims[1] << "x" << b.dims[2] << ", "
                                                    << w << "x" << h << ", azimuth " << az << ", elevation " << el);
                    const double fitted = distance(s.camera);
                    ASSERT_TRUE(fit_camera_to_overlays(s, true));
                    const OverlayLayout layout = layout_overlays(s);
                    ASSERT_TRUE(layout.colour_bar);
                    ASSERT_FALSE(layout.texts.empty());
                    const PixelRect image{1, 1, long(w) - 1, long(h) - 1};  // off the border row and column
                    EXPECT_TRUE(inside(layout.bar_region, image));
                    for (const auto& t : layout.texts) {
                        const PixelRect r = text_rect(t, layout.scale);
                        EXPECT_TRUE(inside(r, image)) << "'" << t.text << "' at " << r.x0 << "," << r.y0;
                        EXPECT_FALSE(overlaps(r, layout.bar_region)) << "'" << t.text << "' over the colour bar";
                    }
                    const auto used = box_and_axes_extent(layout);
                    ASSERT_TRUE(used);
                    EXPECT_TRUE(inside(*used, overlay_free_area(s, layout)));
                    // Room is made by stepping back a little, not by shrinking the box to a thumbnail.
                    EXPECT_LT(distance(s.camera), 1.6 * fitted);
                    ++cases;
                }
    EXPECT_EQ(cases, 4 * 4 * 8 * 3);
}

TEST(OverlayFit, AFixedDistanceOnlyPansAndLabelsStayInsideTheImage) {
    VolumeScene s = scene_for({321, 49, 49}, {5.09e-8, 2.55e-7, 2.55e-7}, 320, 240, 30, 20, "Rho [C/m^3]");
    // Far too close for the box to fit: panning cannot make room, the labels are moved inside.
    Vec3 lo, hi;
    field_box(s.field->grid(), lo, hi);
    s.camera = orbit_camera(lo, hi, OrbitView{30, 20, 8e-6, UpAxis::Z}, 320.0 / 240.0);
    const Camera before = s.camera;
    EXPECT_FALSE(fit_camera_to_overlays(s, false));
    EXPECT_NEAR(distance(s.camera), distance(before), 1e-12);  // the distance the user set is kept
    Image img;
    img.width = 320, img.height = 240;
    img.rgba.assign(320 * 240 * 4, 0);
    draw_overlays(img, s);
    // Nothing of the overlays on the outermost row or column.
    for (std::size_t x = 0; x < img.width; ++x)
        for (std::size_t y : {std::size_t{0}, img.height - 1}) EXPECT_EQ(img.rgba[(y * img.width + x) * 4 + 3], 0) << x << "," << y;
}

}  // namespace overlay_fit_test
}  // namespace
}  // namespace pf::render
