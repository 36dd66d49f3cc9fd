// The CGAL side of kernels::alpha_shape, templated on the triangulation's concurrency tag and
// included by exactly two translation units (alpha_shape_sequential.cpp, alpha_shape_parallel.cpp):
// each instantiates Delaunay_triangulation_3 + Fixed_alpha_shape_3 + Alpha_shape_3 once, which
// costs ~20 s and ~1 GB of compiler memory per file.
//
// Pipeline: Delaunay triangulation of the points built from the whole range (CGAL spatially sorts
// them first; with Parallel_tag it inserts them from TBB tasks under a lock grid). Then, per
// alpha, every finite tetrahedron is marked solid when its circumsphere's squared radius is <=
// alpha, with the kernel's exact compare_squared_radius_3 (the very predicate and test that
// Fixed_alpha_shape_3 applies to cells), in parallel. Then the extraction: the solid tetrahedra
// are numbered, joined through shared facets by union-find (the solid components), and each facet
// between a solid and a non-solid tetrahedron becomes a triangle wound counter-clockwise seen from
// outside, its vertices shared. Those facets are exactly the alpha shape's REGULAR facets.
// Why not Fixed_alpha_shape_3 itself: it also classifies every edge (through a std::map) and
// vertex, which a surface does not need and which took longer than the Delaunay triangulation in
// bench_alpha_shape; it stays here as AlphaMethod::Fixed, measured by the benchmark.
// Mode optimal: CGAL's Alpha_shape_3 (REGULARIZED) computes the alpha spectrum and
// find_optimal_alpha; its alphas are doubles (ExactAlphaComparisonTag false: the exact tag made it
// 5x slower and 4x bigger), so the value found is raised by 1e-9 relative before the exact
// classification above, so that the critical tetrahedra whose rounded alpha it is stay solid.
#pragma once

#include <CGAL/Alpha_shape_3.h>
#include <CGAL/Alpha_shape_cell_base_3.h>
#include <CGAL/Alpha_shape_vertex_base_3.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Fixed_alpha_shape_3.h>
#include <CGAL/Fixed_alpha_shape_cell_base_3.h>
#include <CGAL/Fixed_alpha_shape_vertex_base_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <type_traits>

#include "kernels/alpha_shape/alpha_shape.hpp"

namespace pf::kernels::cgal_alpha {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
inline constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// Vertex info: the vertex's index in the mesh being extracted. Cell info: the solid tetrahedron's
// number (kNone when not solid).
template <class Tag>
struct Types {
    static constexpr bool parallel = std::is_same_v<Tag, CGAL::Parallel_tag>;
    using Lock = std::conditional_t<parallel, CGAL::Spatial_lock_grid_3<CGAL::Tag_priority_blocking>, CGAL::Default>;
    using VertexInfo = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K>;
    using CellInfo = CGAL::Triangulation_cell_base_with_info_3<std::uint32_t, K, CGAL::Delaunay_triangulation_cell_base_3<K>>;

    using DirectTds = CGAL::Triangulation_data_structure_3<VertexInfo, CellInfo, Tag>;
    using DirectDt = CGAL::Delaunay_triangulation_3<K, DirectTds, CGAL::Default, Lock>;

    using FixedTds = CGAL::Triangulation_data_structure_3<CGAL::Fixed_alpha_shape_vertex_base_3<K, VertexInfo>,
                                                          CGAL::Fixed_alpha_shape_cell_base_3<K, CellInfo>, Tag>;
    using FixedDt = CGAL::Delaunay_triangulation_3<K, FixedTds, CGAL::Default, Lock>;
    using FixedShape = CGAL::Fixed_alpha_shape_3<FixedDt>;

    using GeneralTds = CGAL::Triangulation_data_structure_3<CGAL::Alpha_shape_vertex_base_3<K, VertexInfo>,
                                                            CGAL::Alpha_shape_cell_base_3<K, CellInfo>, Tag>;
    using GeneralDt = CGAL::Delaunay_triangulation_3<K, GeneralTds, CGAL::Default, Lock>;
    using GeneralShape = CGAL::Alpha_shape_3<GeneralDt>;
};

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

inline std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
    while (parent[x] != x) {
        parent[x] = parent[parent[x]];  // path halving
        x = parent[x];
    }
    return x;
}

// Marks each finite cell solid (info 0) or not (kNone): squared circumradius <= alpha, exactly.
template <class Dt>
void mark_solid(const std::vector<typename Dt::Cell_handle>& cells, double alpha) {
    oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, cells.size(), 4096), [&](const auto& r) {
        const auto compare = K().compare_squared_radius_3_object();
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const auto c = cells[i];
            const bool solid = compare(c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point(),
                                       c->vertex(3)->point(), alpha) != CGAL::POSITIVE;
            c->info() = solid ? 0 : kNone;
        }
    });
}

// The boundary of the solid cells (info != kNone; see the file comment).
template <class Shape>
AlphaShapeLevel extract(Shape& shape, double alpha, bool normals, bool& too_many) {
    AlphaShapeLevel level;
    level.alpha = alpha;
    for (auto v : shape.finite_vertex_handles()) v->info() = kNone;
    std::uint32_t solid = 0;
    for (auto c : shape.finite_cell_handles())
        if (c->info() != kNone) c->info() = solid++;
    const auto solid_of = [&](typename Shape::Cell_handle c) { return shape.is_infinite(c) ? kNone : c->info(); };

    std::vector<std::uint32_t> parent(solid);
    std::iota(parent.begin(), parent.end(), 0u);
    for (auto c : shape.finite_cell_handles()) {
        if (c->info() == kNone) continue;
        for (int i = 0; i < 4; ++i) {
            const std::uint32_t n = solid_of(c->neighbor(i));
            if (n != kNone && n > c->info()) {
                const std::uint32_t a = find_root(parent, c->info()), b = find_root(parent, n);
                if (a != b) parent[std::max(a, b)] = std::min(a, b);
            }
        }
    }
    std::vector<std::uint32_t> component(solid, kNone);  // root -> compact id, in order of first cell
    for (std::uint32_t s = 0; s < solid; ++s) {
        const std::uint32_t r = find_root(parent, s);
        if (component[r] == kNone) component[r] = static_cast<std::uint32_t>(level.components++);
    }

    TriangleMesh& mesh = level.mesh;
    std::vector<float>& vertex_component = mesh.vertex_scalars["component"];
    const auto index_of = [&](typename Shape::Vertex_handle v, std::uint32_t comp) {
        if (v->info() == kNone) {
            if (mesh.vertices.size() >= kNone - 1) {
                too_many = true;
                return std::uint32_t{0};
            }
            v->info() = static_cast<std::uint32_t>(mesh.vertices.size());
            const Point& p = v->point();
            mesh.vertices.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
            vertex_component.push_back(static_cast<float>(comp));
        }
        return v->info();
    };
    for (auto c : shape.finite_cell_handles()) {
        if (c->info() == kNone) continue;
        const std::uint32_t comp = component[find_root(parent, c->info())];
        for (int i = 0; i < 4; ++i) {
            if (solid_of(c->neighbor(i)) != kNone) continue;
            // vertex_triple_index(i, .) winds facet i counter-clockwise seen from vertex i, i.e. from
            // inside this solid tetrahedron; swapping two gives the outward winding.
            const std::uint32_t a = index_of(c->vertex(Shape::vertex_triple_index(i, 0)), comp);
            const std::uint32_t b = index_of(c->vertex(Shape::vertex_triple_index(i, 2)), comp);
            const std::uint32_t d = index_of(c->vertex(Shape::vertex_triple_index(i, 1)), comp);
            if (too_many) return level;
            mesh.triangles.push_back({a, b, d});
        }
    }
    if (normals) {
        std::vector<std::array<double, 3>> sum(mesh.vertices.size(), {0, 0, 0});
        for (const auto& t : mesh.triangles) {
            const auto& p = mesh.vertices[t[0]];
            const auto& q = mesh.vertices[t[1]];
            const auto& r = mesh.vertices[t[2]];
            const double u[3] = {double(q[0]) - p[0], double(q[1]) - p[1], double(q[2]) - p[2]};
            const double w[3] = {double(r[0]) - p[0], double(r[1]) - p[1], double(r[2]) - p[2]};
            const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
            for (const auto v : t)
                for (int a = 0; a < 3; ++a) sum[v][std::size_t(a)] += n[a];  // area-weighted
        }
        mesh.normals.resize(mesh.vertices.size());
        for (std::size_t v = 0; v < sum.size(); ++v) {
            // Scale first: at micrometre sizes the squared length of a sum of cross products underflows.
            const double m = std::max({std::fabs(sum[v][0]), std::fabs(sum[v][1]), std::fabs(sum[v][2])});
            std::array<double, 3> s = sum[v];
            if (m > 0)
                for (double& x : s) x /= m;
            const double len = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
            for (int a = 0; a < 3; ++a)
                mesh.normals[v][std::size_t(a)] = len > 0 ? static_cast<float>(s[std::size_t(a)] / len) : 0.f;
        }
    }
    return level;
}

// Builds the Delaunay triangulation (with a lock grid over the points' box when parallel) and
// hands it to `use`; the lock grid lives as long as the triangulation.
template <class Dt, class Use>
void with_triangulation(const std::vector<Point>& points, bool parallel, Use&& use) {
    if constexpr (std::is_same_v<typename Dt::Concurrency_tag, CGAL::Parallel_tag>) {
        (void)parallel;
        const CGAL::Bbox_3 box = CGAL::bbox_3(points.begin(), points.end());
        typename Dt::Lock_data_structure lock(box, 50);
        Dt dt(points.begin(), points.end(), &lock);
        use(dt);
    } else {
        (void)parallel;
        Dt dt(points.begin(), points.end());
        use(dt);
    }
}

template <class Tag>
AlphaShapeResult run(const std::vector<std::array<double, 3>>& in, const AlphaShapeOptions& opt,
                     const Progress& phases) {
    using T = Types<Tag>;
    AlphaShapeResult result;
    result.parallel = T::parallel;
    const auto between = [&](double f) {
        phases.report(f);
    };
    std::vector<Point> points;
    points.reserve(in.size());
    for (const auto& p : in) points.emplace_back(p[0], p[1], p[2]);
    const std::size_t levels = opt.optimal ? 1 : opt.alphas.size();
    const auto per_level = [&](std::size_t l) { return 0.7 + 0.3 * double(l + 1) / double(std::max<std::size_t>(levels, 1)); };

    // Marks and extracts each alpha in turn on one triangulation.
    const auto finish = [&](auto& tr, const std::vector<double>& alphas, std::chrono::steady_clock::time_point t0) {
        using Tr = std::remove_reference_t<decltype(tr)>;
        std::vector<typename Tr::Cell_handle> cells;
        cells.reserve(tr.number_of_finite_cells());
        for (auto c : tr.finite_cell_handles()) cells.push_back(c);
        for (std::size_t l = 0; l < alphas.size() && !result.too_many; ++l) {
            mark_solid<Tr>(cells, alphas[l]);
            result.classification_s += seconds_since(t0);
            t0 = std::chrono::steady_clock::now();
            result.levels.push_back(extract(tr, alphas[l], opt.normals, result.too_many));
            result.extraction_s += seconds_since(t0);
            between(per_level(l));
            t0 = std::chrono::steady_clock::now();
        }
    };
    std::chrono::steady_clock::time_point triangulation_start;
    auto work = [&](auto& dt) {
        using Dt = std::remove_reference_t<decltype(dt)>;
        result.triangulation_s = seconds_since(triangulation_start);
        result.distinct_points = dt.number_of_vertices();
        result.dimension = dt.dimension();
        between(0.5);
        if (dt.dimension() < 3) return;
        auto t0 = std::chrono::steady_clock::now();
        if constexpr (std::is_same_v<Dt, typename T::FixedDt>) {
            typename T::FixedShape shape(dt, opt.alphas.front());
            for (auto c : shape.finite_cell_handles())
                c->info() = shape.classify(c) == T::FixedShape::INTERIOR ? 0 : kNone;
            result.classification_s = seconds_since(t0);
            between(0.7);
            t0 = std::chrono::steady_clock::now();
            result.levels.push_back(extract(shape, opt.alphas.front(), opt.normals, result.too_many));
            result.extraction_s = seconds_since(t0);
            between(1.0);
        } else {
            std::vector<double> alphas = opt.alphas;
            if constexpr (std::is_same_v<Dt, typename T::GeneralDt>) {
                typename T::GeneralShape shape(dt, 0, T::GeneralShape::REGULARIZED);
                double a = 0;
                if (shape.alpha_begin() != shape.alpha_end()) {
                    auto it = shape.find_optimal_alpha(opt.optimal_components);
                    a = it != shape.alpha_end() ? *it : *(shape.alpha_end() - 1);
                }
                alphas = {a * (1 + 1e-9) * opt.optimal_scale};
                result.optimal_s = seconds_since(t0);
                t0 = std::chrono::steady_clock::now();
                finish(shape, alphas, t0);
            } else {
                finish(dt, alphas, t0);
            }
        }
    };
    triangulation_start = std::chrono::steady_clock::now();
    if (opt.optimal)
        with_triangulation<typename T::GeneralDt>(points, T::parallel, work);
    else if (opt.method == AlphaMethod::Fixed && opt.alphas.size() == 1)
        with_triangulation<typename T::FixedDt>(points, T::parallel, work);
    else
        with_triangulation<typename T::DirectDt>(points, T::parallel, work);
    return result;
}

}  // namespace pf::kernels::cgal_alpha
