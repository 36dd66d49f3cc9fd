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
#include <functional>
#include <string>

#include "core/data_types.hpp"

namespace pf::kernels {

struct FieldRange {
    double min = 0;       // over the finite samples; 0 when there is none
    double max = 0;
    double max_abs = 0;
    std::size_t finite = 0;
    std::size_t nonfinite = 0;
};
FieldRange field_range(const ScalarField3D& f);

// Half the 99th percentile of |value| over the finite samples (resolved to 1/4096 of the largest
// |value| by a histogram, then interpolated in the bin), with the sign of the majority of the
// samples in that top 1% tail (ties: +). 0 when there is no finite non-zero sample.
double auto_iso_value(const ScalarField3D& f, const FieldRange& range);

// Cubes: one polygon per crossed cube (marching cubes with the asymptotic decider on ambiguous
// faces; nodes/support/marching_cubes_table.hpp), about a third of the triangles of Tetrahedra:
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

struct IsosurfacePhases {
    std::function<void(double)> between;  // calling thread, between passes; may throw to stop
    std::function<bool()> cancelled;      // polled by the workers
};

struct IsosurfaceStats {
    std::size_t nan_cells = 0;   // cells skipped because a corner is NaN/Inf
    bool too_many = false;       // over 2^32 - 1 vertices: no mesh returned
};

// The coarse lattice used at a stride: ceil((n - 1) / stride) + 1 samples per axis would leave
// partial cells, so it is floor((n - 1) / stride) + 1 (up to stride - 1 last samples unused).
Dims3 isosurface_dims(const Dims3& dims, std::size_t stride);

// One vertex per crossed lattice edge (the 3 axes; for tetrahedra also the 3 face diagonals and
// the cube diagonal of the triangulation), shared by every triangle that uses it. Returns no triangles when
// cancelled; callers check.
TriangleMesh isosurface(const ScalarField3D& f, const IsosurfaceOptions& opt, const IsosurfacePhases& phases,
                        IsosurfaceStats& stats);

}  // namespace pf::kernels
