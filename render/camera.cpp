// Camera, orbit, matrices and projection helpers of the rendering contract (render/scene.hpp).
#include <algorithm>
#include <array>
#include <vector>
#include <cmath>
#include <numbers>

#include "render/scene.hpp"

namespace pf::render {
namespace {

constexpr double deg = std::numbers::pi / 180.0;

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 mul(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 unit(const Vec3& a) {
    const double n = std::sqrt(dot(a, a));
    return n > 0.0 ? mul(a, 1.0 / n) : Vec3{0.0, 0.0, 0.0};
}

Vec3 axis_vector(int axis) {
    Vec3 v{0.0, 0.0, 0.0};
    v[static_cast<std::size_t>(axis)] = 1.0;
    return v;
}

}  // namespace

void field_box(const Grid3& grid, Vec3& box_min, Vec3& box_max) {
    for (std::size_t a = 0; a < 3; ++a) {
        box_min[a] = grid.origin[a];
        const double cells = grid.dims[a] > 0 ? static_cast<double>(grid.dims[a] - 1) : 0.0;
        box_max[a] = grid.origin[a] + cells * grid.spacing[a];
    }
}

double fit_distance(double radius, double fov_y_deg, double aspect) {
    const double half_y = 0.5 * fov_y_deg * deg;
    const double half_x = std::atan(std::tan(half_y) * std::max(aspect, 1e-6));
    const double half = std::min(half_y, half_x);
    return radius / std::sin(half);
}

Camera orbit_camera(const Vec3& box_min, const Vec3& box_max, const OrbitView& view, double aspect) {
    const int u = view.up_axis == UpAxis::X ? 0 : view.up_axis == UpAxis::Y ? 1 : 2;
    const Vec3 ua = axis_vector(u);
    const Vec3 aa = axis_vector((u + 1) % 3);
    const Vec3 ba = axis_vector((u + 2) % 3);
    const double az = view.azimuth_deg * deg;
    const double el = std::clamp(view.elevation_deg, -89.9, 89.9) * deg;
    const Vec3 horizontal = add(mul(aa, std::cos(az)), mul(ba, std::sin(az)));
    const Vec3 out = add(mul(horizontal, std::cos(el)), mul(ua, std::sin(el)));
    // The camera's up is the derivative of `out` by elevation: always orthogonal to the view.
    const Vec3 up = add(mul(horizontal, -std::sin(el)), mul(ua, std::cos(el)));

    Camera cam;
    cam.target = mul(add(box_min, box_max), 0.5);
    const double radius = 0.5 * std::sqrt(dot(sub(box_max, box_min), sub(box_max, box_min)));
    const double r = radius > 0.0 ? radius : 1e-9;
    const double dist = view.distance_m > 0.0 ? view.distance_m : 1.05 * fit_distance(r, cam.fov_y_deg, aspect);
    cam.eye = add(cam.target, mul(out, dist));
    cam.up = up;
    cam.near_m = std::max(dist - 1.5 * r, dist * 1e-3);
    cam.far_m = dist + 1.5 * r;
    return cam;
}

CameraFrame camera_frame(const Camera& cam) {
    CameraFrame f;
    f.forward = unit(sub(cam.target, cam.eye));
    Vec3 right = cross(f.forward, cam.up);
    if (dot(right, right) < 1e-24) {  // up parallel to the view: pick any orthogonal direction
        right = cross(f.forward, std::abs(f.forward[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0});
    }
    f.right = unit(right);
    f.up = cross(f.right, f.forward);
    return f;
}

bool visible_part(const Camera& cam, double aspect, const Vec3& box_min, const Vec3& box_max, Vec3& vis_min,
                  Vec3& vis_max) {
    const CameraFrame f = camera_frame(cam);
    const double ty = std::tan(0.5 * cam.fov_y_deg * deg), tx = ty * std::max(aspect, 1e-6);
    // The frustum as planes n . (p - eye) >= c (the far plane is ignored: everything is nearer).
    struct Plane {
        Vec3 n;
        double c;
    };
    auto comb = [](const Vec3& a, double wa, const Vec3& b, double wb) {
        return Vec3{a[0] * wa + b[0] * wb, a[1] * wa + b[1] * wb, a[2] * wa + b[2] * wb};
    };
    const std::array<Plane, 5> planes{{{f.forward, cam.near_m},
                                       {comb(f.forward, tx, f.right, -1), 0},
                                       {comb(f.forward, tx, f.right, 1), 0},
                                       {comb(f.forward, ty, f.up, -1), 0},
                                       {comb(f.forward, ty, f.up, 1), 0}}};
    auto side = [&](const Plane& pl, const Vec3& p) { return dot(pl.n, sub(p, cam.eye)) - pl.c; };
    bool any = false;
    auto take = [&](const Vec3& p) {
        for (int a = 0; a < 3; ++a) {
            vis_min[a] = any ? std::min(vis_min[a], p[a]) : p[a];
            vis_max[a] = any ? std::max(vis_max[a], p[a]) : p[a];
        }
        any = true;
    };
    // Each face of the box clipped by every plane (Sutherland-Hodgman): the part of the box's
    // surface in view. With the near plane's corners inside the box, that bounds the part in view.
    for (int axis = 0; axis < 3; ++axis)
        for (int hi = 0; hi < 2; ++hi) {
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            std::vector<Vec3> poly;
            for (int k = 0; k < 4; ++k) {
                Vec3 p{};
                p[static_cast<std::size_t>(axis)] = hi ? box_max[static_cast<std::size_t>(axis)] : box_min[static_cast<std::size_t>(axis)];
                const bool bu = k == 1 || k == 2, bv = k >= 2;
                p[static_cast<std::size_t>(u)] = bu ? box_max[static_cast<std::size_t>(u)] : box_min[static_cast<std::size_t>(u)];
                p[static_cast<std::size_t>(v)] = bv ? box_max[static_cast<std::size_t>(v)] : box_min[static_cast<std::size_t>(v)];
                poly.push_back(p);
            }
            for (const Plane& pl : planes) {
                std::vector<Vec3> out;
                for (std::size_t k = 0; k < poly.size(); ++k) {
                    const Vec3& a = poly[k];
                    const Vec3& b = poly[(k + 1) % poly.size()];
                    const double da = side(pl, a), db = side(pl, b);
                    if (da >= 0) out.push_back(a);
                    if ((da >= 0) != (db >= 0)) out.push_back(comb(a, 1.0 - da / (da - db), b, da / (da - db)));
                }
                poly = std::move(out);
                if (poly.empty()) break;
            }
            for (const Vec3& p : poly) take(p);
        }
    const double near = cam.near_m;
    for (int sx = -1; sx <= 1; sx += 2)
        for (int sy = -1; sy <= 1; sy += 2) {
            Vec3 p = comb(cam.eye, 1.0, f.forward, near);
            p = comb(p, 1.0, f.right, sx * near * tx);
            p = comb(p, 1.0, f.up, sy * near * ty);
            bool inside = true;
            for (std::size_t a = 0; a < 3; ++a) inside = inside && p[a] >= box_min[a] && p[a] <= box_max[a];
            if (inside) take(p);
        }
    return any;
}

Mat4 view_matrix(const Camera& cam) {
    const CameraFrame f = camera_frame(cam);
    Mat4 m{};
    for (int c = 0; c < 3; ++c) {
        const auto cc = static_cast<std::size_t>(c);
        m[cc * 4 + 0] = static_cast<float>(f.right[cc]);
        m[cc * 4 + 1] = static_cast<float>(f.up[cc]);
        m[cc * 4 + 2] = static_cast<float>(-f.forward[cc]);
    }
    m[12] = static_cast<float>(-dot(f.right, cam.eye));
    m[13] = static_cast<float>(-dot(f.up, cam.eye));
    m[14] = static_cast<float>(dot(f.forward, cam.eye));
    m[15] = 1.0f;
    return m;
}

Mat4 projection_matrix(const Camera& cam, double aspect) {
    const double f = 1.0 / std::tan(0.5 * cam.fov_y_deg * deg);
    const double n = cam.near_m;
    const double fa = cam.far_m;
    Mat4 m{};
    m[0] = static_cast<float>(f / aspect);
    m[5] = static_cast<float>(f);
    m[10] = static_cast<float>((fa + n) / (n - fa));
    m[11] = -1.0f;
    m[14] = static_cast<float>(2.0 * fa * n / (n - fa));
    return m;
}

Mat4 multiply(const Mat4& a, const Mat4& b) {
    Mat4 m{};
    for (std::size_t c = 0; c < 4; ++c) {
        for (std::size_t r = 0; r < 4; ++r) {
            float s = 0.0f;
            for (std::size_t k = 0; k < 4; ++k) s += a[k * 4 + r] * b[c * 4 + k];
            m[c * 4 + r] = s;
        }
    }
    return m;
}

std::optional<PixelPoint> project_to_pixel(const Camera& cam, std::size_t width, std::size_t height,
                                           const Vec3& world) {
    const CameraFrame f = camera_frame(cam);
    const Vec3 d = sub(world, cam.eye);
    const double depth = dot(d, f.forward);
    if (!(depth > 0.0)) return std::nullopt;
    const double aspect = static_cast<double>(width) / static_cast<double>(height);
    const double t = std::tan(0.5 * cam.fov_y_deg * deg);
    const double ndc_x = dot(d, f.right) / (depth * t * aspect);
    const double ndc_y = dot(d, f.up) / (depth * t);
    PixelPoint p;
    p.x = (ndc_x + 1.0) * 0.5 * static_cast<double>(width);
    p.y = (1.0 - ndc_y) * 0.5 * static_cast<double>(height);
    p.depth = depth;
    return p;
}

Vec3 pixel_ray_direction(const Camera& cam, std::size_t width, std::size_t height, double x, double y) {
    const CameraFrame f = camera_frame(cam);
    const double aspect = static_cast<double>(width) / static_cast<double>(height);
    const double t = std::tan(0.5 * cam.fov_y_deg * deg);
    const double ndc_x = 2.0 * x / static_cast<double>(width) - 1.0;
    const double ndc_y = 1.0 - 2.0 * y / static_cast<double>(height);
    return unit(add(f.forward, add(mul(f.right, ndc_x * t * aspect), mul(f.up, ndc_y * t))));
}

SliceStack slice_stack(const Camera& cam, const Vec3& box_min, const Vec3& box_max, int slices) {
    SliceStack s;
    s.forward = camera_frame(cam).forward;
    const Vec3 centre = mul(add(box_min, box_max), 0.5);
    const double r = 0.5 * std::sqrt(dot(sub(box_max, box_min), sub(box_max, box_min)));
    const double dc = dot(sub(centre, cam.eye), s.forward);
    s.count = std::max(slices, 1);
    s.step = 2.0 * r / s.count;
    s.first_depth = dc - r + 0.5 * s.step;
    return s;
}

}  // namespace pf::render
