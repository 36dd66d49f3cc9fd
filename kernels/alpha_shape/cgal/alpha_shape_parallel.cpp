// kernels::alpha_shape with CGAL's Parallel_tag Delaunay triangulation: points inserted from TBB
// tasks (in the caller's task arena) under a lock grid (see alpha_shape_impl.hpp).
#ifndef CGAL_LINKED_WITH_TBB
#error "CGAL's Parallel_tag needs TBB: link CGAL::TBB_support"
#endif
#include "kernels/alpha_shape/cgal/alpha_shape_impl.hpp"

namespace pf::kernels {

AlphaShapeResult alpha_shape_parallel(const std::vector<std::array<double, 3>>& points, const AlphaShapeOptions& opt,
                                      const Progress& phases) {
    return cgal_alpha::run<CGAL::Parallel_tag>(points, opt, phases);
}

}  // namespace pf::kernels
