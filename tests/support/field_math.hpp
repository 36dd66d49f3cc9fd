// Small helpers that several node tests share: NaN and infinity, a float32 copy of a field, Vec3
// arithmetic, mesh vertices as Vec3 and a vector field from a function of position.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "core/data_types.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

// The same field (grid, name, unit) with float32 samples.
inline std::shared_ptr<const ScalarField3D> to_float32(const ScalarField3D& f) {
    std::vector<float> v(f.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(f.value(i));
    return std::make_shared<const ScalarField3D>(f.grid(), std::move(v), f.name(), f.unit());
}

inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// Vertex i of a mesh, in double.
inline Vec3 vtx(const TriangleMesh& m, std::uint32_t i) { return {m.vertices[i][0], m.vertices[i][1], m.vertices[i][2]}; }

using VecFn = std::function<Vec3(const Vec3&)>;

// F(position) sampled on the grid, float64 or float32.
inline std::shared_ptr<const VectorField3D> vfield(Dims3 dims, Vec3 spacing, Vec3 origin, const VecFn& f,
                                                   bool f32 = false) {
    return make_vector_field(dims, spacing, origin, f, f32);
}

}  // namespace pf::test
