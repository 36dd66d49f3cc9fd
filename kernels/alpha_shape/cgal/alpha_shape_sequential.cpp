// kernels::alpha_shape with a sequential Delaunay triangulation (see alpha_shape_impl.hpp).
#include "kernels/alpha_shape/cgal/alpha_shape_impl.hpp"

namespace pf::kernels {

AlphaShapeResult alpha_shape_sequential(const std::vector<std::array<double, 3>>& points, const AlphaShapeOptions& opt,
                                        const Progress& phases) {
    return cgal_alpha::run<CGAL::Sequential_tag>(points, opt, phases);
}

}  // namespace pf::kernels
