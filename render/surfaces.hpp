// CPU rasterisation of a scene's meshes and lines into a depth + colour buffer, used by the ray
// caster so that volume and surfaces share one picture: rays stop at the nearest surface and the
// surface colour is what lies behind the volume there. Surfaces are drawn opaque (their alpha is
// ignored). Meshes: per-pixel barycentric coverage of pixel centres, perspective-correct depth and
// vertex scalar, headlight shading 0.3 + 0.7 |n . view| (two-sided; vertex normals when present,
// else the face normal). Lines: samples every 0.25 px along each projected segment, every pixel
// whose centre lies within width_px / 2 of a sample.
#pragma once

#include <vector>

#include "render/colormap.hpp"
#include "render/scene.hpp"

namespace pf::render {

struct SurfaceBuffer {
    std::size_t width = 0, height = 0;
    std::vector<float> depth;  // view depth along the camera's forward axis (m); +inf = no surface
    std::vector<Rgba> colour;  // shaded colour where depth is finite
    bool empty = true;         // no mesh or line covered a pixel
};

SurfaceBuffer rasterize_surfaces(const VolumeScene& scene);

}  // namespace pf::render
