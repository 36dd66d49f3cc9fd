// The contract's view-aligned slice planes (render/scene.hpp, slice_stack()) cut to the volume's
// box, as triangles ready for GL. Pure geometry, no GL: testable on its own.
#pragma once

#include <array>
#include <vector>

#include "render/scene.hpp"

namespace pf::render::gl {

// Where GL coordinates come from: local = (world - centre) / scale, so that the numbers the GPU
// sees are of order one whatever the SI size of the scene (micrometre boxes, far-away origins).
struct LocalFrame {
    Vec3 centre{0.0, 0.0, 0.0};  // m
    double scale = 1.0;          // m per local unit, > 0
    std::array<float, 3> to_local(const Vec3& world) const;
    std::array<float, 3> to_local(const std::array<float, 3>& world) const;
};

LocalFrame local_frame(const Camera& cam);

// Triangles (3 vertices each, local coordinates) of every plane of `stack` clipped to the box,
// farthest plane first; planes that miss the box give none. A plane's polygon has 3..6 corners.
std::vector<std::array<float, 3>> slice_triangles(const Camera& cam, const Vec3& box_min, const Vec3& box_max,
                                                  const SliceStack& stack, const LocalFrame& frame);

// The polygon of the plane dot(p - eye, forward) = depth inside the box, in order around its
// centre (world coordinates); fewer than 3 points when the plane misses the box.
std::vector<Vec3> plane_box_polygon(const Vec3& eye, const CameraFrame& view, double depth, const Vec3& box_min,
                                    const Vec3& box_max);

// Column-major matrices in the local frame, computed in double: world -> eye and eye -> clip,
// the same transforms as view_matrix() / projection_matrix() of the contract.
Mat4 local_view_projection(const Camera& cam, const LocalFrame& frame, double aspect);

}  // namespace pf::render::gl
