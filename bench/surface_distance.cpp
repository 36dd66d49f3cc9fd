#include "bench/surface_distance.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pf::bench {
namespace {

using K = CGAL::Simple_cartesian<double>;  // distances only: no predicates to get wrong
using Point = K::Point_3;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

Point point(const std::array<float, 3>& v) { return {v[0], v[1], v[2]}; }

std::vector<Point> samples(const TriangleMesh& m, std::size_t max_samples) {
    std::vector<Point> all;
    all.reserve(m.vertices.size() + m.triangles.size());
    for (const auto& v : m.vertices) all.push_back(point(v));
    for (const auto& t : m.triangles)
        all.push_back(CGAL::centroid(point(m.vertices[t[0]]), point(m.vertices[t[1]]), point(m.vertices[t[2]])));
    if (all.size() <= max_samples) return all;
    std::vector<Point> out;
    const double step = double(all.size()) / double(max_samples);
    for (std::size_t i = 0; i < max_samples; ++i) out.push_back(all[std::size_t(double(i) * step)]);
    return out;
}

struct Sum {
    double total = 0, max = 0;
};

// Distances from the sample points of `from` to the triangles of `to`.
Sum one_way(const TriangleMesh& from, const TriangleMesh& to, std::size_t max_samples, std::size_t& n) {
    std::vector<Triangle> tris;
    tris.reserve(to.triangles.size());
    for (const auto& t : to.triangles) tris.emplace_back(point(to.vertices[t[0]]), point(to.vertices[t[1]]), point(to.vertices[t[2]]));
    Tree tree(tris.begin(), tris.end());
    tree.build();
    tree.accelerate_distance_queries();
    const std::vector<Point> pts = samples(from, max_samples);
    if (!pts.empty()) (void)tree.squared_distance(pts[0]);  // builds the lazy search structures before the threads query
    n += pts.size();
    return oneapi::tbb::parallel_reduce(
        oneapi::tbb::blocked_range<std::size_t>(0, pts.size(), 4096), Sum{},
        [&](const oneapi::tbb::blocked_range<std::size_t>& r, Sum s) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const double d = std::sqrt(tree.squared_distance(pts[i]));
                s.total += d;
                s.max = std::max(s.max, d);
            }
            return s;
        },
        [](Sum a, Sum b) { return Sum{a.total + b.total, std::max(a.max, b.max)}; });
}

}  // namespace

SurfaceDistance surface_distance(const TriangleMesh& a, const TriangleMesh& b, std::size_t max_samples) {
    SurfaceDistance d;
    if (a.triangles.empty() || b.triangles.empty()) return {NAN, NAN, 0};
    const Sum ab = one_way(a, b, max_samples, d.samples);
    const Sum ba = one_way(b, a, max_samples, d.samples);
    d.mean = (ab.total + ba.total) / double(d.samples);
    d.max = std::max(ab.max, ba.max);
    return d;
}

}  // namespace pf::bench
