#include "bench/alpha_reference.hpp"

#include <CGAL/Alpha_shape_3.h>
#include <CGAL/Alpha_shape_cell_base_3.h>
#include <CGAL/Alpha_shape_vertex_base_3.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <chrono>
#include <iterator>

namespace pf::bench {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Tds = CGAL::Triangulation_data_structure_3<CGAL::Alpha_shape_vertex_base_3<K>, CGAL::Alpha_shape_cell_base_3<K>>;
using Dt = CGAL::Delaunay_triangulation_3<K, Tds>;
using Shape = CGAL::Alpha_shape_3<Dt>;

double since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ReferenceTimes reference_alpha_shape(const std::vector<std::array<double, 3>>& in, double alpha, bool optimal) {
    ReferenceTimes r;
    std::vector<K::Point_3> points;
    points.reserve(in.size());
    for (const auto& p : in) points.emplace_back(p[0], p[1], p[2]);
    auto t0 = std::chrono::steady_clock::now();
    Dt dt(points.begin(), points.end());
    r.delaunay_s = since(t0);
    t0 = std::chrono::steady_clock::now();
    Shape shape(dt, alpha, Shape::REGULARIZED);
    r.alpha_s = since(t0);
    t0 = std::chrono::steady_clock::now();
    std::vector<Shape::Facet> facets;
    shape.get_alpha_shape_facets(std::back_inserter(facets), Shape::REGULAR);
    r.extract_s = since(t0);
    r.facets = facets.size();
    r.components = shape.number_of_solid_components(alpha);
    if (optimal) {
        t0 = std::chrono::steady_clock::now();
        (void)shape.find_optimal_alpha(1);
        r.optimal_s = since(t0);
    }
    return r;
}

}  // namespace pf::bench
