// Slice polygons and local-frame matrices for the GL renderer.
#include "render/gl/slice_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pf::render::gl {
namespace {

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }

}  // namespace

std::array<float, 3> LocalFrame::to_local(const Vec3& world) const {
    return {static_cast<float>((world[0] - centre[0]) / scale), static_cast<float>((world[1] - centre[1]) / scale),
            static_cast<float>((world[2] - centre[2]) / scale)};
}

std::array<float, 3> LocalFrame::to_local(const std::array<float, 3>& world) const {
    return to_local(Vec3{world[0], world[1], world[2]});
}

LocalFrame local_frame(const Camera& cam) {
    LocalFrame f;
    f.centre = cam.target;
    const double d = std::sqrt(dot(sub(cam.eye, cam.target), sub(cam.eye, cam.target)));
    f.scale = d > 0.0 && std::isfinite(d) ? d : 1.0;
    return f;
}

std::vector<Vec3> plane_box_polygon(const Vec3& eye, const CameraFrame& view, double depth, const Vec3& box_min,
                                    const Vec3& box_max) {
    std::array<Vec3, 8> corner{};
    std::array<double, 8> side{};
    for (int c = 0; c < 8; ++c) {
        const auto cc = static_cast<std::size_t>(c);
        corner[cc] = {(c & 1) ? box_max[0] : box_min[0], (c & 2) ? box_max[1] : box_min[1],
                      (c & 4) ? box_max[2] : box_min[2]};
        side[cc] = dot(sub(corner[cc], eye), view.forward) - depth;
    }
    std::vector<Vec3> points;
    for (int a = 0; a < 8; ++a) {
        for (int bit = 1; bit < 8; bit <<= 1) {
            const int b = a | bit;
            if (b == a) continue;  // each edge once: from the corner without the bit to the one with it
            const double sa = side[static_cast<std::size_t>(a)];
            const double sb = side[static_cast<std::size_t>(b)];
            if ((sa < 0.0 && sb < 0.0) || (sa > 0.0 && sb > 0.0) || sa == sb) continue;
            const double t = sa / (sa - sb);
            const Vec3& pa = corner[static_cast<std::size_t>(a)];
            const Vec3& pb = corner[static_cast<std::size_t>(b)];
            points.push_back({pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1]), pa[2] + t * (pb[2] - pa[2])});
        }
    }
    if (points.size() < 3) return {};
    Vec3 mid{0.0, 0.0, 0.0};
    for (const Vec3& p : points)
        for (std::size_t i = 0; i < 3; ++i) mid[i] += p[i] / static_cast<double>(points.size());
    std::vector<std::pair<double, Vec3>> by_angle;
    for (const Vec3& p : points) {
        const Vec3 d = sub(p, mid);
        by_angle.push_back({std::atan2(dot(d, view.up), dot(d, view.right)), p});
    }
    std::sort(by_angle.begin(), by_angle.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    std::vector<Vec3> polygon;
    const double box_size = std::sqrt(dot(sub(box_max, box_min), sub(box_max, box_min)));
    for (const auto& [angle, p] : by_angle) {
        // A plane through a corner or an edge finds the same point from several edges: keep one.
        if (!polygon.empty() && std::sqrt(dot(sub(p, polygon.back()), sub(p, polygon.back()))) <= 1e-12 * box_size)
            continue;
        polygon.push_back(p);
    }
    if (polygon.size() > 1 &&
        std::sqrt(dot(sub(polygon.front(), polygon.back()), sub(polygon.front(), polygon.back()))) <= 1e-12 * box_size)
        polygon.pop_back();
    if (polygon.size() < 3) return {};
    return polygon;
}

std::vector<std::array<float, 3>> slice_triangles(const Camera& cam, const Vec3& box_min, const Vec3& box_max,
                                                  const SliceStack& stack, const LocalFrame& frame) {
    const CameraFrame view = camera_frame(cam);
    std::vector<std::array<float, 3>> triangles;
    triangles.reserve(static_cast<std::size_t>(stack.count) * 12);
    for (int k = stack.count - 1; k >= 0; --k) {
        const double depth = stack.first_depth + k * stack.step;
        const std::vector<Vec3> polygon = plane_box_polygon(cam.eye, view, depth, box_min, box_max);
        for (std::size_t i = 1; i + 1 < polygon.size(); ++i) {
            triangles.push_back(frame.to_local(polygon[0]));
            triangles.push_back(frame.to_local(polygon[i]));
            triangles.push_back(frame.to_local(polygon[i + 1]));
        }
    }
    return triangles;
}

Mat4 local_view_projection(const Camera& cam, const LocalFrame& frame, double aspect) {
    const CameraFrame f = camera_frame(cam);
    const Vec3 eye{(cam.eye[0] - frame.centre[0]) / frame.scale, (cam.eye[1] - frame.centre[1]) / frame.scale,
                   (cam.eye[2] - frame.centre[2]) / frame.scale};
    // view (rows right, up, -forward; translation -R*eye), then gluPerspective, both in double.
    std::array<double, 16> v{};
    for (std::size_t c = 0; c < 3; ++c) {
        v[c * 4 + 0] = f.right[c];
        v[c * 4 + 1] = f.up[c];
        v[c * 4 + 2] = -f.forward[c];
    }
    v[12] = -dot(f.right, eye);
    v[13] = -dot(f.up, eye);
    v[14] = dot(f.forward, eye);
    v[15] = 1.0;
    const double t = 1.0 / std::tan(0.5 * cam.fov_y_deg * std::numbers::pi / 180.0);
    const double n = cam.near_m / frame.scale;
    const double fa = cam.far_m / frame.scale;
    std::array<double, 16> p{};
    p[0] = t / aspect;
    p[5] = t;
    p[10] = (fa + n) / (n - fa);
    p[11] = -1.0;
    p[14] = 2.0 * fa * n / (n - fa);
    Mat4 m{};
    for (std::size_t c = 0; c < 4; ++c)
        for (std::size_t r = 0; r < 4; ++r) {
            double s = 0.0;
            for (std::size_t k = 0; k < 4; ++k) s += p[k * 4 + r] * v[c * 4 + k];
            m[c * 4 + r] = static_cast<float>(s);
        }
    return m;
}

}  // namespace pf::render::gl
