// render_slicing's meshes and lines: silhouettes, colouring, and depth compositing with the volume.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "render/gl/gl_renderer.hpp"
#include "tests/render_gl/gl_test_support.hpp"

namespace pf::test {
namespace {
namespace slicing_surfaces_test {

using render::Rgba;

// A UV sphere (lon x lat quads), per-vertex normals, vertex scalar "z".
std::shared_ptr<const TriangleMesh> uv_sphere(double radius, Vec3 centre, int lon = 64, int lat = 32) {
    auto m = std::make_shared<TriangleMesh>();
    auto& z = m->vertex_scalars["z"];
    for (int i = 0; i <= lat; ++i) {
        const double th = std::numbers::pi * i / lat;
        for (int j = 0; j < lon; ++j) {
            const double ph = 2 * std::numbers::pi * j / lon;
            const std::array<float, 3> n{float(std::sin(th) * std::cos(ph)), float(std::sin(th) * std::sin(ph)),
                                         float(std::cos(th))};
            m->normals.push_back(n);
            m->vertices.push_back({float(centre[0] + radius * n[0]), float(centre[1] + radius * n[1]),
                                   float(centre[2] + radius * n[2])});
            z.push_back(n[2]);
        }
    }
    for (int i = 0; i < lat; ++i)
        for (int j = 0; j < lon; ++j) {
            const auto a = std::uint32_t(i * lon + j), b = std::uint32_t(i * lon + (j + 1) % lon);
            const auto c = std::uint32_t((i + 1) * lon + j), d = std::uint32_t((i + 1) * lon + (j + 1) % lon);
            m->triangles.push_back({a, c, b});
            m->triangles.push_back({b, c, d});
        }
    return m;
}

render::VolumeScene surface_scene(std::size_t size) {
    render::VolumeScene s;
    s.width = size;
    s.height = size;
    s.camera = render::orbit_camera({-1, -1, -1}, {1, 1, 1}, render::OrbitView{}, 1.0);
    s.background = {0.0f, 0.0f, 0.0f, 1.0f};
    return s;
}

bool is_background(const std::uint8_t* p) { return p[0] == 0 && p[1] == 0 && p[2] == 0; }

TEST(GlSurfaces, SphereSilhouette) {
    PF_REQUIRE_GL();
    const std::size_t n = 101;
    auto scene = surface_scene(n);
    render::MeshLayer layer;
    layer.mesh = uv_sphere(1.0, {0, 0, 0});
    layer.colour = {0.8f, 0.6f, 0.4f, 1.0f};
    scene.meshes.push_back(layer);
    const Image img = render::render_slicing(scene);
    const double dist = std::sqrt(scene.camera.eye[0] * scene.camera.eye[0] + scene.camera.eye[1] * scene.camera.eye[1] +
                                  scene.camera.eye[2] * scene.camera.eye[2]);
    // Silhouette radius in pixels: the cone tangent to the sphere, through the perspective.
    const double silhouette_px = std::tan(std::asin(1.0 / dist)) / std::tan(15.0 * std::numbers::pi / 180.0) * n / 2.0;
    int inside = 0, outside = 0;
    for (std::size_t y = 0; y < n; ++y)
        for (std::size_t x = 0; x < n; ++x) {
            const double r = std::hypot(x + 0.5 - n / 2.0, y + 0.5 - n / 2.0);
            if (r < silhouette_px - 1.5) {
                ASSERT_FALSE(is_background(pixel(img, x, y))) << x << "," << y;
                ++inside;
            } else if (r > silhouette_px + 1.5) {
                ASSERT_TRUE(is_background(pixel(img, x, y))) << x << "," << y;
                ++outside;
            }
        }
    EXPECT_GT(inside, 1500);
    EXPECT_GT(outside, 5000);
    // The centre faces the headlight: the full base colour; the rim is darker.
    const std::uint8_t* c = pixel(img, 50, 50);
    EXPECT_NEAR(c[0], 204, 2);
    EXPECT_NEAR(c[1], 153, 2);
    EXPECT_NEAR(c[2], 102, 2);
    EXPECT_LT(pixel(img, 50 + std::size_t(silhouette_px) - 2, 50)[0], 150);
}

TEST(GlSurfaces, SphereColouredByVertexScalar) {
    PF_REQUIRE_GL();
    auto scene = surface_scene(64);
    render::MeshLayer layer;
    layer.mesh = uv_sphere(1.0, {0, 0, 0});
    layer.scalar = "z";
    layer.colour_map.lo = -1.0;
    layer.colour_map.hi = 1.0;
    layer.colour_map.lut = {{0, 0, 1, 1}, {1, 0, 0, 1}};  // blue at z = -1, red at z = +1
    scene.meshes.push_back(layer);
    const Image img = render::render_slicing(scene);
    const std::uint8_t* top = pixel(img, 32, 24);     // +z is up in the image
    const std::uint8_t* bottom = pixel(img, 32, 40);
    EXPECT_GT(top[0], top[2] + 40);
    EXPECT_GT(bottom[2], bottom[0] + 40);
}

TEST(GlSurfaces, LinePixelsFollowItsProjection) {
    PF_REQUIRE_GL();
    const std::size_t n = 80;
    auto scene = surface_scene(n);
    auto lines = std::make_shared<Polylines>();
    lines->vertices = {{0.0f, -1.0f, 0.5f}, {0.0f, 0.0f, 0.5f}, {0.0f, 1.0f, 0.5f}};
    lines->offsets = {0, 3};
    render::LineLayer layer;
    layer.lines = lines;
    layer.colour = {0.0f, 1.0f, 0.0f, 1.0f};
    layer.width_px = 1.0f;
    scene.lines.push_back(layer);
    const Image img = render::render_slicing(scene);
    const auto a = render::project_to_pixel(scene.camera, n, n, {0.0, -1.0, 0.5});
    const auto b = render::project_to_pixel(scene.camera, n, n, {0.0, 1.0, 0.5});
    ASSERT_TRUE(a && b);
    ASSERT_LT(a->x, b->x);  // +y is to the right looking along -x with z up
    EXPECT_NEAR(a->y, b->y, 1e-6);
    int covered_columns = 0;
    for (auto x = std::size_t(a->x + 2); x + 2 < std::size_t(b->x); ++x) {
        const auto y = std::size_t(a->y);
        bool hit = false;
        for (std::size_t yy = y - 1; yy <= y + 1; ++yy) hit = hit || pixel(img, x, yy)[1] == 255;
        covered_columns += hit ? 1 : 0;
        EXPECT_TRUE(is_background(pixel(img, x, y - 3)));
        EXPECT_TRUE(is_background(pixel(img, x, y + 3)));
    }
    EXPECT_GT(covered_columns, int(b->x - a->x) - 6);
    EXPECT_TRUE(is_background(pixel(img, std::size_t(a->x) - 3, std::size_t(a->y))));
}

// A sphere inside a uniform cube: the centre pixel is the volume between the front face and the
// sphere composited over the sphere; the volume behind the sphere must not show (depth test).
TEST(GlSurfaces, VolumeCompositesOverOpaqueMesh) {
    PF_REQUIRE_GL();
    const double a = 0.5, ref = 4.0;
    auto field = constant_field({9, 9, 9}, 1.0, {1, 1, 1}, {-4, -4, -4});
    const int slices = 256;
    auto scene = face_on_scene(field, flat_transfer({1, 1, 1, float(a)}, ref), 63, slices);
    render::MeshLayer layer;
    layer.mesh = uv_sphere(2.0, {0, 0, 0});
    layer.colour = {0.0f, 0.0f, 1.0f, 1.0f};
    scene.meshes.push_back(layer);
    const Image img = render::render_slicing(scene);
    const auto stack = render::slice_stack(scene.camera, {-4, -4, -4}, {4, 4, 4}, slices);
    const double dist = scene.camera.eye[0];
    auto composite = [&](double near_depth, double far_depth) {
        int count = 0;
        for (int k = 0; k < stack.count; ++k) {
            const double d = stack.first_depth + k * stack.step;
            count += (d > near_depth && d < far_depth) ? 1 : 0;
        }
        return 1.0 - std::pow(1.0 - a, count * stack.step / ref);
    };
    const double front = composite(dist - 4, dist - 2);
    const std::uint8_t* c = pixel(img, 31, 31);
    EXPECT_NEAR(c[0], 255.0 * front, 1.5);
    EXPECT_NEAR(c[2], 255.0 * (front + (1 - front) * 1.0), 1.5);
    // Beside the sphere: the ray crosses the whole cube (front to back face) over black.
    const auto side = render::project_to_pixel(scene.camera, 63, 63, {4.0, 2.5, 0.0});
    ASSERT_TRUE(side);
    const std::uint8_t* s = pixel(img, std::size_t(side->x), 31);
    const double full = composite(dist - 4, dist + 4);
    EXPECT_NEAR(s[0], 255.0 * full, 6.0);  // ray slightly oblique: a longer path
    EXPECT_GT(s[0], c[0] + 20);
}

}  // namespace slicing_surfaces_test
}  // namespace
}  // namespace pf::test
