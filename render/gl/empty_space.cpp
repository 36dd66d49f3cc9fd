// Bricks, their value ranges, which are drawn, and the slice polygons cut to them.
#include "render/gl/empty_space.hpp"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pf::render::gl {
namespace {

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

std::size_t brick_count(std::size_t samples, std::size_t cells) {
    return samples < 2 ? 1 : (samples - 1 + cells - 1) / cells;
}

// Samples [first, last] of brick b along an axis of n samples.
std::pair<std::size_t, std::size_t> brick_samples(std::size_t b, std::size_t n, std::size_t cells) {
    if (n < 2) return {0, 0};
    return {b * cells, std::min((b + 1) * cells, n - 1)};
}

// The path between two planes over the planes' step, largest along the rays through the image's
// corners: 1 / cos of their angle to the view direction.
double corner_path_factor(const VolumeScene& scene) {
    const double tan_y = std::tan(0.5 * scene.camera.fov_y_deg * std::acos(-1.0) / 180.0);
    const double aspect = static_cast<double>(scene.width) / static_cast<double>(std::max<std::size_t>(scene.height, 1));
    return std::sqrt(1.0 + tan_y * tan_y * (1.0 + aspect * aspect));
}

// Dilates lo (minimum) and hi (maximum) by r bricks along `axis`.
void dilate(BrickRanges& b, std::size_t axis, std::size_t r) {
    if (r == 0) return;
    const std::vector<float> lo = b.lo, hi = b.hi;
    const Dims3& c = b.count;
    tbb::parallel_for(std::size_t{0}, c[0], [&](std::size_t i) {
        for (std::size_t j = 0; j < c[1]; ++j)
            for (std::size_t k = 0; k < c[2]; ++k) {
                const std::array<std::size_t, 3> at{i, j, k};
                const std::size_t from = at[axis] >= r ? at[axis] - r : 0, to = std::min(at[axis] + r, c[axis] - 1);
                float l = std::numeric_limits<float>::infinity(), h = -l;
                for (std::size_t s = from; s <= to; ++s) {
                    std::array<std::size_t, 3> n = at;
                    n[axis] = s;
                    const std::size_t idx = b.index(n[0], n[1], n[2]);
                    l = std::min(l, lo[idx]);
                    h = std::max(h, hi[idx]);
                }
                b.lo[b.index(i, j, k)] = l;
                b.hi[b.index(i, j, k)] = h;
            }
    });
}

}  // namespace

BrickRanges brick_ranges(const ScalarField3D& field, const TransferFunction& tf, TexturePrecision precision,
                         std::size_t cells) {
    const Dims3 dims = field.grid().dims;
    BrickRanges b;
    b.cells = std::max<std::size_t>(cells, 1);
    for (std::size_t a = 0; a < 3; ++a) b.count[a] = brick_count(dims[a], b.cells);
    const std::size_t total = b.count[0] * b.count[1] * b.count[2];
    b.lo.assign(total, std::numeric_limits<float>::infinity());
    b.hi.assign(total, -std::numeric_limits<float>::infinity());
    field.visit([&](const auto& v) {
        using T = std::decay_t<decltype(v[0])>;
        // One task per (x, y) brick column: every row of it is read once, each row's stretch per z brick.
        tbb::parallel_for(tbb::blocked_range2d<std::size_t>(0, b.count[0], 0, b.count[1]), [&](const auto& r) {
            std::vector<T> raw_lo(b.count[2]), raw_hi(b.count[2]);
            for (std::size_t bi = r.rows().begin(); bi != r.rows().end(); ++bi)
                for (std::size_t bj = r.cols().begin(); bj != r.cols().end(); ++bj) {
                    std::fill(raw_lo.begin(), raw_lo.end(), std::numeric_limits<T>::infinity());
                    std::fill(raw_hi.begin(), raw_hi.end(), -std::numeric_limits<T>::infinity());
                    const auto [i0, i1] = brick_samples(bi, dims[0], b.cells);
                    const auto [j0, j1] = brick_samples(bj, dims[1], b.cells);
                    for (std::size_t i = i0; i <= i1; ++i)
                        for (std::size_t j = j0; j <= j1; ++j) {
                            const T* row = v.data() + (i * dims[1] + j) * dims[2];
                            for (std::size_t bk = 0; bk < b.count[2]; ++bk) {
                                const auto [k0, k1] = brick_samples(bk, dims[2], b.cells);
                                T l = raw_lo[bk], h = raw_hi[bk];
                                for (std::size_t k = k0; k <= k1; ++k) {
                                    const T x = row[k];
                                    // NaN compares false both ways: left out, as the texture's NaN is transparent.
                                    l = x < l ? x : l;
                                    h = x > h ? x : h;
                                }
                                raw_lo[bk] = l;
                                raw_hi[bk] = h;
                            }
                        }
                    for (std::size_t bk = 0; bk < b.count[2]; ++bk) {
                        if (!(raw_lo[bk] <= raw_hi[bk])) continue;  // no finite sample
                        float tl = quantize(tf.normalized(static_cast<double>(raw_lo[bk])), precision);
                        float th = quantize(tf.normalized(static_cast<double>(raw_hi[bk])), precision);
                        if (std::isnan(tl) || std::isnan(th)) tl = 0.0f, th = 1.0f;  // never left out
                        b.lo[b.index(bi, bj, bk)] = std::min(tl, th);
                        b.hi[b.index(bi, bj, bk)] = std::max(tl, th);
                    }
                }
        });
    });
    return b;
}

Dims3 fragment_reach_cells(const VolumeScene& scene, const SliceStack& stack) {
    const Grid3& grid = scene.field->grid();
    const double path = stack.step * corner_path_factor(scene);  // m
    const double shift = scene.compositing == Compositing::Preintegrated ? path
                         : scene.compositing == Compositing::Jittered    ? 0.5 * path
                                                                          : 0.0;
    Dims3 reach{0, 0, 0};
    for (std::size_t a = 0; a < 3; ++a) {
        if (grid.dims[a] < 2 || !(grid.spacing[a] > 0.0)) continue;
        // A point s > 0 cells past the brick's last sample reads up to sample floor(s) + 1 past it
        // (the sample after a point on a sample has weight 0).
        const double s = shift / grid.spacing[a];
        const double cells = (s > 0.0 ? std::floor(s) + 1.0 : 0.0) + (scene.shading ? 1.0 : 0.0);
        reach[a] = static_cast<std::size_t>(std::ceil(std::min(cells, static_cast<double>(grid.dims[a]))));
    }
    return reach;
}

DrawnBricks drawn_bricks(const BrickRanges& ranges, const VolumeScene& scene, const SliceStack& stack,
                         std::size_t per_brick) {
    const TransferFunction& tf = scene.transfer;
    BrickRanges b = ranges;
    const Dims3 reach = fragment_reach_cells(scene, stack);
    for (std::size_t a = 0; a < 3; ++a) dilate(b, a, (reach[a] + b.cells - 1) / b.cells);
    // The largest opacity per plane a left-out sample may have, as a table opacity (per reference
    // length): 1 - (1 - alpha)^path <= (L / 255) / planes for every path up to the corner's.
    const double planes = std::max(1, stack.count);
    const double path = stack.step / tf.opacity_reference_length_m * corner_path_factor(scene);
    const double per_plane = std::clamp(scene.empty_space_levels, 0.0, 255.0) / 255.0 / planes;
    const double alpha_limit = per_plane <= 0.0 ? -1.0 : path > 0.0 ? -std::expm1(std::log1p(-std::min(per_plane, 0.5)) / path) : 1.0;
    // Pre-integrated lookups are bilinear in a table of slabs between t = f / (m - 1): they read the
    // slabs over the table steps around the values, whose extinction is the table's over those steps.
    const bool slabs = scene.compositing == Compositing::Preintegrated;
    const float steps = static_cast<float>(kPreintegratedEntries - 1);
    std::vector<std::uint8_t> block_drawn(b.lo.size(), 0);
    tbb::parallel_for(std::size_t{0}, b.lo.size(), [&](std::size_t i) {
        if (!(b.lo[i] <= b.hi[i])) return;  // every sample it reads is NaN: transparent
        float lo = b.lo[i], hi = b.hi[i];
        if (slabs) lo = std::floor(lo * steps) / steps, hi = std::ceil(hi * steps) / steps;
        block_drawn[i] = static_cast<double>(tf.max_alpha(lo, hi)) > alpha_limit;
    });
    DrawnBricks d;
    per_brick = std::max<std::size_t>(per_brick, 1);
    d.cells = b.cells * per_brick;
    for (std::size_t a = 0; a < 3; ++a) d.count[a] = (b.count[a] + per_brick - 1) / per_brick;
    d.drawn.assign(d.count[0] * d.count[1] * d.count[2], 0);
    for (std::size_t i = 0; i < b.count[0]; ++i)
        for (std::size_t j = 0; j < b.count[1]; ++j)
            for (std::size_t k = 0; k < b.count[2]; ++k)
                if (block_drawn[b.index(i, j, k)])
                    d.drawn[((i / per_brick) * d.count[1] + j / per_brick) * d.count[2] + k / per_brick] = 1;
    d.drawn_count = static_cast<std::size_t>(std::count(d.drawn.begin(), d.drawn.end(), std::uint8_t{1}));
    return d;
}

std::vector<std::array<float, 3>> brick_slice_triangles(const Camera& cam, const Grid3& grid, const DrawnBricks& bricks,
                                                        const SliceStack& stack, const LocalFrame& frame) {
    const CameraFrame view = camera_frame(cam);
    const Dims3& c = bricks.count;
    // The planes each drawn brick meets: depth in [nearest corner, farthest corner), half open so
    // that a plane on the face between two bricks is drawn by one of them only.
    std::vector<std::vector<std::uint32_t>> per_plane(static_cast<std::size_t>(std::max(stack.count, 0)));
    auto corner = [&](std::size_t a, std::size_t s) { return grid.origin[a] + static_cast<double>(s) * grid.spacing[a]; };
    struct Box {
        Vec3 lo, hi;
    };
    auto box_of = [&](std::size_t i, std::size_t j, std::size_t k) {
        const std::array<std::size_t, 3> idx{i, j, k};
        Box bx{};
        for (std::size_t a = 0; a < 3; ++a) {
            const auto [s0, s1] = brick_samples(idx[a], grid.dims[a], bricks.cells);
            bx.lo[a] = corner(a, s0);
            bx.hi[a] = corner(a, s1);
        }
        return bx;
    };
    if (stack.count <= 0 || !(stack.step > 0.0)) return {};
    for (std::size_t i = 0; i < c[0]; ++i)
        for (std::size_t j = 0; j < c[1]; ++j)
            for (std::size_t k = 0; k < c[2]; ++k) {
                const std::size_t id = (i * c[1] + j) * c[2] + k;
                if (!bricks.drawn[id]) continue;
                const Box bx = box_of(i, j, k);
                double dmin = std::numeric_limits<double>::infinity(), dmax = -dmin;
                for (int q = 0; q < 8; ++q) {
                    const Vec3 p{(q & 1) ? bx.hi[0] : bx.lo[0], (q & 2) ? bx.hi[1] : bx.lo[1], (q & 4) ? bx.hi[2] : bx.lo[2]};
                    const double d = dot({p[0] - cam.eye[0], p[1] - cam.eye[1], p[2] - cam.eye[2]}, view.forward);
                    dmin = std::min(dmin, d);
                    dmax = std::max(dmax, d);
                }
                const double first = std::ceil((dmin - stack.first_depth) / stack.step);
                const double last = std::ceil((dmax - stack.first_depth) / stack.step) - 1.0;
                for (double p = std::max(first, 0.0); p <= std::min(last, static_cast<double>(stack.count - 1)); p += 1.0) {
                    const double depth = stack.first_depth + p * stack.step;
                    if (depth < dmin || depth >= dmax) continue;  // rounding at the ends
                    per_plane[static_cast<std::size_t>(p)].push_back(static_cast<std::uint32_t>(id));
                }
            }
    std::vector<std::vector<std::array<float, 3>>> tris(per_plane.size());
    tbb::parallel_for(std::size_t{0}, per_plane.size(), [&](std::size_t p) {
        const double depth = stack.first_depth + static_cast<double>(p) * stack.step;
        for (std::uint32_t id : per_plane[p]) {
            const std::size_t k = id % c[2], j = (id / c[2]) % c[1], i = id / (c[2] * c[1]);
            const Box bx = box_of(i, j, k);
            const std::vector<Vec3> polygon = plane_box_polygon(cam.eye, view, depth, bx.lo, bx.hi);
            for (std::size_t v = 1; v + 1 < polygon.size(); ++v) {
                tris[p].push_back(frame.to_local(polygon[0]));
                tris[p].push_back(frame.to_local(polygon[v]));
                tris[p].push_back(frame.to_local(polygon[v + 1]));
            }
        }
    });
    std::size_t n = 0;
    for (const auto& t : tris) n += t.size();
    std::vector<std::array<float, 3>> out;
    out.reserve(n);
    for (std::size_t p = tris.size(); p-- > 0;) out.insert(out.end(), tris[p].begin(), tris[p].end());
    return out;
}

}  // namespace pf::render::gl
