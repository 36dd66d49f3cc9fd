// The reference of bench_alpha_shape: CGAL's general Alpha_shape_3 used the textbook way
// (default vertex/cell bases, alpha as double, REGULARIZED, built on a sequential Delaunay
// triangulation), with its REGULAR facets collected by get_alpha_shape_facets.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace pf::bench {

struct ReferenceTimes {
    double delaunay_s = 0, alpha_s = 0, extract_s = 0, optimal_s = 0;
    std::size_t facets = 0;
    std::size_t components = 0;
};

// optimal: also time find_optimal_alpha(1).
ReferenceTimes reference_alpha_shape(const std::vector<std::array<double, 3>>& points, double alpha, bool optimal);

}  // namespace pf::bench
