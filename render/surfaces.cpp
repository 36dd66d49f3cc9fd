// CPU rasterisation of meshes and lines (see render/surfaces.hpp).
#include "render/surfaces.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace pf::render {
namespace {

struct Projected {
    double x = 0, y = 0, depth = 0;
    bool ok = false;
};

Vec3 to_vec(const std::array<float, 3>& v) { return {v[0], v[1], v[2]}; }

Rgb colour_of(const TransferFunction& map, const Rgba& constant, const std::vector<float>* scalars, double s) {
    if (!scalars || map.lut.empty() || std::isnan(s)) return {constant[0], constant[1], constant[2]};
    const Rgba c = map.lookup(s);
    return {c[0], c[1], c[2]};
}

}  // namespace

SurfaceBuffer rasterize_surfaces(const VolumeScene& scene) {
    SurfaceBuffer buf;
    buf.width = scene.width, buf.height = scene.height;
    const std::size_t npx = scene.width * scene.height;
    if (scene.meshes.empty() && scene.lines.empty()) return buf;
    buf.depth.assign(npx, std::numeric_limits<float>::infinity());
    buf.colour.assign(npx, Rgba{0, 0, 0, 1});
    const Camera& cam = scene.camera;
    const auto W = static_cast<long>(scene.width), H = static_cast<long>(scene.height);
    auto project = [&](const std::array<float, 3>& v) {
        Projected p;
        if (auto q = project_to_pixel(cam, scene.width, scene.height, to_vec(v)); q && q->depth > cam.near_m)
            p = {q->x, q->y, q->depth, true};
        return p;
    };
    auto plot = [&](long x, long y, double depth, const Rgb& c) {
        if (x < 0 || y < 0 || x >= W || y >= H) return;
        const std::size_t i = static_cast<std::size_t>(y) * scene.width + static_cast<std::size_t>(x);
        if (!(depth < buf.depth[i])) return;
        buf.depth[i] = static_cast<float>(depth);
        buf.colour[i] = {c[0], c[1], c[2], 1.0f};
        buf.empty = false;
    };

    for (const MeshLayer& layer : scene.meshes) {
        if (!layer.mesh) continue;
        const TriangleMesh& m = *layer.mesh;
        const std::vector<float>* scalars = nullptr;
        if (auto it = m.vertex_scalars.find(layer.scalar); !layer.scalar.empty() && it != m.vertex_scalars.end() &&
                                                            it->second.size() == m.vertices.size())
            scalars = &it->second;
        const bool normals = m.normals.size() == m.vertices.size();
        std::vector<Projected> p(m.vertices.size());
        for (std::size_t i = 0; i < p.size(); ++i) p[i] = project(m.vertices[i]);
        for (const auto& t : m.triangles) {
            if (t[0] >= p.size() || t[1] >= p.size() || t[2] >= p.size()) continue;
            const Projected &a = p[t[0]], &b = p[t[1]], &c = p[t[2]];
            if (!a.ok || !b.ok || !c.ok) continue;
            const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
            if (std::abs(area) < 1e-12) continue;
            // Face normal (world) for shading when the mesh has none.
            const Vec3 va = to_vec(m.vertices[t[0]]), vb = to_vec(m.vertices[t[1]]), vc = to_vec(m.vertices[t[2]]);
            const Vec3 e1{vb[0] - va[0], vb[1] - va[1], vb[2] - va[2]}, e2{vc[0] - va[0], vc[1] - va[1], vc[2] - va[2]};
            Vec3 fn{e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
            const double fl = std::sqrt(fn[0] * fn[0] + fn[1] * fn[1] + fn[2] * fn[2]);
            if (fl > 0) fn = {fn[0] / fl, fn[1] / fl, fn[2] / fl};
            const long x0 = std::max(0L, static_cast<long>(std::floor(std::min({a.x, b.x, c.x}))));
            const long x1 = std::min(W - 1, static_cast<long>(std::ceil(std::max({a.x, b.x, c.x}))));
            const long y0 = std::max(0L, static_cast<long>(std::floor(std::min({a.y, b.y, c.y}))));
            const long y1 = std::min(H - 1, static_cast<long>(std::ceil(std::max({a.y, b.y, c.y}))));
            for (long y = y0; y <= y1; ++y)
                for (long x = x0; x <= x1; ++x) {
                    const double px = static_cast<double>(x) + 0.5, py = static_cast<double>(y) + 0.5;
                    const double w0 = ((b.x - px) * (c.y - py) - (b.y - py) * (c.x - px)) / area;
                    const double w1 = ((c.x - px) * (a.y - py) - (c.y - py) * (a.x - px)) / area;
                    const double w2 = 1.0 - w0 - w1;
                    if (w0 < 0 || w1 < 0 || w2 < 0) continue;
                    // Perspective-correct: 1/depth is linear in screen space.
                    const double inv = w0 / a.depth + w1 / b.depth + w2 / c.depth;
                    const double depth = 1.0 / inv;
                    const std::size_t i = static_cast<std::size_t>(y) * scene.width + static_cast<std::size_t>(x);
                    if (!(depth < buf.depth[i])) continue;
                    const double q0 = w0 / a.depth / inv, q1 = w1 / b.depth / inv, q2 = w2 / c.depth / inv;
                    Vec3 n = fn;
                    if (normals) {
                        const auto &n0 = m.normals[t[0]], &n1 = m.normals[t[1]], &n2 = m.normals[t[2]];
                        n = {q0 * n0[0] + q1 * n1[0] + q2 * n2[0], q0 * n0[1] + q1 * n1[1] + q2 * n2[1],
                             q0 * n0[2] + q1 * n1[2] + q2 * n2[2]};
                        const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
                        if (l > 0) n = {n[0] / l, n[1] / l, n[2] / l};
                    }
                    const Vec3 ray = pixel_ray_direction(cam, scene.width, scene.height, px, py);
                    const double shade = 0.3 + 0.7 * std::abs(n[0] * ray[0] + n[1] * ray[1] + n[2] * ray[2]);
                    const double s = scalars ? q0 * (*scalars)[t[0]] + q1 * (*scalars)[t[1]] + q2 * (*scalars)[t[2]] : 0.0;
                    const Rgb base = colour_of(layer.colour_map, layer.colour, scalars, s);
                    plot(x, y, depth,
                         {static_cast<float>(base[0] * shade), static_cast<float>(base[1] * shade), static_cast<float>(base[2] * shade)});
                }
        }
    }
    for (const LineLayer& layer : scene.lines) {
        if (!layer.lines) continue;
        const Polylines& l = *layer.lines;
        const std::vector<float>* scalars = nullptr;
        if (auto it = l.vertex_scalars.find(layer.scalar); !layer.scalar.empty() && it != l.vertex_scalars.end() &&
                                                            it->second.size() == l.vertices.size())
            scalars = &it->second;
        const double r = std::max(0.5, 0.5 * static_cast<double>(layer.width_px));
        for (std::size_t li = 0; li + 1 < l.offsets.size(); ++li) {
            const std::size_t end = std::min<std::size_t>(l.offsets[li + 1], l.vertices.size());
            for (std::size_t v = l.offsets[li]; v + 1 < end; ++v) {
                const Projected a = project(l.vertices[v]), b = project(l.vertices[v + 1]);
                if (!a.ok || !b.ok) continue;
                const double len = std::hypot(b.x - a.x, b.y - a.y);
                if (len > 1e5) continue;
                const int steps = std::max(1, static_cast<int>(std::ceil(len * 4.0)));
                for (int k = 0; k <= steps; ++k) {
                    const double f = static_cast<double>(k) / steps;
                    const double x = a.x + f * (b.x - a.x), y = a.y + f * (b.y - a.y);
                    const double inv = (1.0 - f) / a.depth + f / b.depth;
                    const double q = f / b.depth / inv;
                    const double s = scalars ? (1.0 - q) * (*scalars)[v] + q * (*scalars)[v + 1] : 0.0;
                    const Rgb c = colour_of(layer.colour_map, layer.colour, scalars, s);
                    for (long py = static_cast<long>(std::floor(y - r)); py <= static_cast<long>(std::floor(y + r)); ++py)
                        for (long px = static_cast<long>(std::floor(x - r)); px <= static_cast<long>(std::floor(x + r)); ++px)
                            if (std::hypot(static_cast<double>(px) + 0.5 - x, static_cast<double>(py) + 0.5 - y) <= r)
                                plot(px, py, 1.0 / inv, c);
                }
            }
        }
    }
    return buf;
}

}  // namespace pf::render
