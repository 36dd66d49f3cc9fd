// Kernels of the FieldLines node: seed points (a lattice over the sampled box, or random points
// drawn with probability proportional to |F|) and the parallel tracing of the lines
// dx/ds = F/|F| (arc length s in metres) by RK45 (Dormand-Prince) or RK4 through a trilinear
// interpolation of the components. See nodes/FieldLines.cpp for the stopping rules.
// The OpenCL versions (trace_field_lines_on_device, field_line_max_magnitude_on_device) are
// defined in nodes/FieldLines.cpp, next to their OpenCL C source.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/data_types.hpp"
#include "kernels/common/progress.hpp"

namespace pf::kernels {

enum class FieldLineIntegrator { RK45, RK4 };

struct FieldLineOptions {
    bool forward = true;   // trace along F
    bool backward = true;  // trace against F (both: one line through the seed)
    FieldLineIntegrator integrator = FieldLineIntegrator::RK45;
    double tolerance = 1e-6;        // rk45: local error per step / step length
    double min_step = 0.01;         // rk45: in units of the smallest cell size
    double max_step = 2.0;          // rk45: in units of the smallest cell size
    double step = 0.25;             // rk4: in units of the smallest cell size
    double min_magnitude = 0.0;     // absolute, in the field's unit: lines stop where |F| is below
    double max_length = 0.0;        // m, a whole line (both halves); 0 = 2 x the box diagonal
    std::size_t max_steps = 100000; // a whole line (both halves)
    double closure_distance = 0.5;  // in units of the smallest cell size; 0 = no loop detection
};

struct FieldLineStats {
    std::size_t closed = 0;   // lines that closed on themselves
    std::size_t dropped = 0;  // seeds that gave no line (weak, NaN or in-plane-zero field)
    std::size_t too_many = 0; // vertices traced when over 2^32 - 1 (then no lines are returned)
};

// The sampled box: [origin, origin + (dims - 1) * spacing] per axis.
void field_line_box(const Grid3& g, Vec3& lo, Vec3& hi);
// The smallest spacing over the axes with more than one sample (the smallest spacing if none).
double field_line_cell(const Grid3& g);
// Largest finite |F| over the samples (0 when there is none).
double field_line_max_magnitude(const VectorField3D& f);
// About `count` points on a regular lattice over the box, cell-centred, spaced alike on every
// axis with extent; one-sample axes get the plane's coordinate. Order: x slowest, z fastest.
std::vector<Vec3> field_line_lattice_seeds(const Grid3& g, std::size_t count);
// `count` points: a voxel drawn with probability |F| / sum |F| (non-finite samples weigh 0),
// then a uniform point of the voxel's cell (its half-spacing box, cut to the sampled box).
// Point i depends on (seed, i) only: the result is the same for any thread count. Empty when
// every weight is 0.
std::vector<Vec3> field_line_random_seeds(const VectorField3D& f, std::size_t count, std::uint64_t seed);
// One line per seed that moves (in seed order); vertex_scalars "magnitude" (|F| in the field's
// unit) and "seed" (the index of the line's seed). Seeds outside the box (see field_line_box)
// give no line. Returns no lines when cancelled; callers check.
Polylines trace_field_lines(const VectorField3D& f, const std::vector<Vec3>& seeds, const FieldLineOptions& opt,
                            const Progress& ph, FieldLineStats* stats = nullptr);

}  // namespace pf::kernels
