// Kernels of the Isosurface node: the data range and the automatic iso-value of a scalar field,
// and a watertight isosurface by marching cubes (face ambiguities resolved by the asymptotic
// decider; the table: marching_cubes_table.hpp) or by marching tetrahedra (each grid cube split
// into the 6 tetrahedra of the Kuhn/Freudenthal triangulation around its main diagonal); see
// nodes/Isosurface.cpp for the trade. Samples >= iso are "above" (inside); the triangles are
// wound counter-clockwise seen from the side of lower values, where the normals point. Parallel
// over x-slabs, deterministic for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>
#include <functional>
#include <string>
#include <utility>

#include "core/data_types.hpp"
#include "kernels/common/progress.hpp"

namespace pf::kernels {

struct FieldRange {
    double min = 0;       // over the finite samples; 0 when there is none
    double max = 0;
    double max_abs = 0;
    std::size_t finite = 0;
    std::size_t nonfinite = 0;
};
// Over samples [begin, end) (flat indices; all by default: an MPI rank's own rows).
FieldRange field_range(const ScalarField3D& f, std::size_t begin = 0, std::size_t end = SIZE_MAX);

// Half the 99th percentile of |value| over the finite samples (resolved to 1/4096 of the largest
// |value| by a histogram, then interpolated in the bin), with the sign of the majority of the
// samples in that top 1% tail (ties: +). 0 when there is no finite non-zero sample.
double auto_iso_value(const ScalarField3D& f, const FieldRange& range);
// Its two steps, for ranks that add their histograms: counts of |value| of samples [begin, end)
// in 4096 bins over [0, max_abs] (negative values first, then the others), and the iso-value
// from the counts of all samples (range: of all of them).
std::vector<std::uint64_t> abs_value_histogram(const ScalarField3D& f, double max_abs, std::size_t begin = 0,
                                               std::size_t end = SIZE_MAX);
double iso_from_abs_histogram(const std::vector<std::uint64_t>& counts, const FieldRange& range);

// Cubes: one polygon per crossed cube (marching cubes with the asymptotic decider on ambiguous
// faces; kernels/isosurface/marching_cubes_table.hpp), about a third of the triangles of Tetrahedra:
// the 6 Kuhn tetrahedra per cube, no ambiguity at all. Both watertight and 2-manifold.
enum class IsosurfaceMethod { Cubes, Tetrahedra };

struct IsosurfaceOptions {
    IsosurfaceMethod method = IsosurfaceMethod::Cubes;
    double iso = 0;
    std::size_t stride = 1;                 // use every stride-th sample per axis
    bool normals = true;                    // per-vertex normals -grad f / |grad f|
    const ScalarField3D* color = nullptr;   // same dims: sampled trilinearly at each vertex
    std::string scalar_name = "value";      // the vertex scalar: the color field, else iso
    std::size_t chunks = 16;                // parallel passes; between() runs between them
};

struct IsosurfaceStats {
    std::size_t nan_cells = 0;   // cells skipped because a corner is NaN/Inf
    bool too_many = false;       // over 2^32 - 1 vertices: no mesh returned
};

// The coarse lattice used at a stride: ceil((n - 1) / stride) + 1 samples per axis would leave
// partial cells, so it is floor((n - 1) / stride) + 1 (up to stride - 1 last samples unused).
Dims3 isosurface_dims(const Dims3& dims, std::size_t stride);

// A piece of a field to extract part of the surface from (an MPI rank's rows, kernels/isosurface/
// isosurface_ranks.hpp): its samples (and the color field's) are rows [row0, row0 + dims[0]) of
// `lattice`, the whole field's grid (same y, z, spacing). Slab c of the coarse lattice (at the
// options' stride) is the vertices of plane c's edges (in the plane, and towards plane c + 1) and
// the triangles of the cells between planes c and c + 1; [first_plane, end_plane) are extracted.
struct IsosurfacePiece {
    Grid3 lattice;
    std::size_t row0 = 0, color_row0 = 0;
    std::size_t first_plane = 0, end_plane = 0;
};

// The rows [lo, hi) of a lattice of `rows` rows that slabs [first_plane, end_plane) read at this
// stride: their planes, the next one, and one row more each side for the normals' central
// differences.
std::pair<std::size_t, std::size_t> isosurface_piece_rows(std::size_t rows, std::size_t stride, std::size_t first_plane,
                                                          std::size_t end_plane);

// The surface of slabs [first_plane, end_plane), numbered as the whole surface numbers them from
// slab first_plane on: concatenating the pieces of consecutive plane ranges, each one's indices
// shifted by the vertices before it, gives the whole surface. A triangle index >= the piece's
// vertex count refers to the next piece's vertices (index - count). Vertices of skipped (NaN)
// cells are kept: drop_unused_vertices, once the pieces are joined.
TriangleMesh isosurface_planes(const ScalarField3D& piece, const IsosurfaceOptions& opt, const IsosurfacePiece& where,
                               const Progress& phases, IsosurfaceStats& stats);

// Removes the vertices no triangle uses, keeping the order of the others.
void drop_unused_vertices(TriangleMesh& mesh);

// One vertex per crossed lattice edge (the 3 axes; for tetrahedra also the 3 face diagonals and
// the cube diagonal of the triangulation), shared by every triangle that uses it. Returns no triangles when
// cancelled; callers check.
TriangleMesh isosurface(const ScalarField3D& f, const IsosurfaceOptions& opt, const Progress& phases,
                        IsosurfaceStats& stats);

}  // namespace pf::kernels
