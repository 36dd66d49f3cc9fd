// Kernels of the AlphaShape node, free of CGAL in this header (CGAL lives in kernels/alpha_shape/cgal/,
// a separate library, so that only two translation units pay its compile time and -frounding-math).
//
// The alpha shape of a point set (Edelsbrunner & Muecke 1994), regularized: the solid is the union
// of the Delaunay tetrahedra whose circumsphere has squared radius <= alpha (m^2); its boundary is
// the REGULAR facets (one side a solid tetrahedron, the other not), oriented outward. Predicates are
// exact (CGAL's Epick kernel: filtered doubles with an exact fallback), so duplicates, coplanar or
// cospherical points and any scale from micrometres to astronomic never crash or mis-classify.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/data_types.hpp"
#include "kernels/common/progress.hpp"

namespace pf::kernels {

enum class AlphaMethod {
    Direct,  // the exact cell test on a plain Delaunay triangulation, per alpha (the node's)
    Fixed,   // one alpha through CGAL's Fixed_alpha_shape_3 (also classifies edges/vertices): benchmark
};

enum class TriangulationMode { Auto, Sequential, Parallel };

struct AlphaShapeOptions {
    std::vector<double> alphas;   // m^2, one mesh each; empty with optimal = true
    bool optimal = false;         // CGAL's optimal alpha for `optimal_components` solid components
    std::size_t optimal_components = 1;
    double optimal_scale = 1;     // the alpha used = this x the optimal one
    AlphaMethod method = AlphaMethod::Direct;  // optimal always uses Alpha_shape_3 for the value
    TriangulationMode triangulation = TriangulationMode::Auto;
    // Auto: Parallel_tag from this many points and threads on (on 2 cores it was ~3x slower than
    // the sequential build in bench_alpha_shape: lock contention, no gain).
    std::size_t parallel_min_points = 100000;
    int parallel_min_threads = 4;
    std::size_t max_points = 0;   // 0 = all; else a uniform subsample without replacement
    std::uint64_t seed = 1;       // of the subsample
    bool normals = true;          // area-weighted vertex normals
};

struct AlphaShapeLevel {
    double alpha = 0;              // m^2
    std::size_t components = 0;    // solid components (tetrahedra connected through facets)
    TriangleMesh mesh;             // vertex scalar "component" (0-based id of the vertex's solid)
};

struct AlphaShapeResult {
    std::vector<AlphaShapeLevel> levels;  // one per alpha (one for optimal)
    std::size_t points_in = 0;            // finite input points
    std::size_t nonfinite = 0;            // points skipped for a NaN/Inf coordinate
    std::size_t points_used = 0;          // after max_points
    std::size_t distinct_points = 0;      // vertices of the triangulation
    int dimension = -1;                   // of the triangulation: < 3 means flat input, no solid
    bool parallel = false;                // the triangulation was built with Parallel_tag
    bool too_many = false;                // a mesh would need over 2^32 - 1 vertices
    // Seconds per phase, for the benchmark.
    double subsample_s = 0, triangulation_s = 0, optimal_s = 0, classification_s = 0, extraction_s = 0;
};

// Indices of a uniform random subset of `count` of the `n` items 0..n-1 (all when count >= n),
// increasing: Knuth's selection sampling (Algorithm S) on splitmix64 doubles, so every subset is
// equally likely and the result depends on (n, count, seed) only.
std::vector<std::size_t> subsample_indices(std::size_t n, std::size_t count, std::uint64_t seed);

// points: x, y, z arrays of equal length (m); points with a NaN/Inf coordinate are skipped.
AlphaShapeResult alpha_shape(const std::array<std::vector<double>, 3>& points, const AlphaShapeOptions& opt,
                             const Progress& phases);

// The implementations for each triangulation kind (kernels/alpha_shape/cgal/*.cpp); alpha_shape picks one.
AlphaShapeResult alpha_shape_sequential(const std::vector<std::array<double, 3>>& points, const AlphaShapeOptions& opt,
                                        const Progress& phases);
AlphaShapeResult alpha_shape_parallel(const std::vector<std::array<double, 3>>& points, const AlphaShapeOptions& opt,
                                      const Progress& phases);

}  // namespace pf::kernels
