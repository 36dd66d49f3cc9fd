// Distance between two triangle meshes for the benchmarks (CGAL's AABB tree of the triangles;
// bench/surface_distance.cpp is the only bench file that includes CGAL).
#pragma once

#include <cstddef>

#include "core/data_types.hpp"

namespace pf::bench {

struct SurfaceDistance {
    double mean = 0;  // mean over the sample points of both meshes, m
    double max = 0;   // symmetric Hausdorff distance (over the sample points), m
    std::size_t samples = 0;
};

// Samples every vertex and every triangle centroid of each mesh (at most max_samples per mesh,
// evenly strided) and measures its distance to the nearest point of the other mesh's triangles.
SurfaceDistance surface_distance(const TriangleMesh& a, const TriangleMesh& b, std::size_t max_samples = 2000000);

}  // namespace pf::bench
