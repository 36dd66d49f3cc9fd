// Empty-space skipping for the slicing renderer. Most of a wakefield's box is quiet plasma whose
// table opacity is tiny but not zero (a diverging map's centre, widened by the particle noise), and
// on a software rasteriser each slice fragment costs the same whether it adds anything or not. So
// the field is cut into blocks of cells, each with the range of its (quantised, normalised)
// samples, and a slice is drawn as the polygons of the bricks (2 x 2 x 2 blocks) that can add
// something, instead of one polygon over the box.
//
// The bound, for a tolerance of L 8-bit levels: a brick is left out when every sample any of its
// fragments reads (its own, and those within the ray's reach of it: the jitter, the pre-integrated
// slab's far end, the shading's neighbours) maps to an opacity per plane of at most (L / 255) /
// planes. Leaving out a sample of opacity a changes an "over" composite by at most a per channel,
// and a ray meets each plane once, so the picture differs from the full one by at most L levels
// per channel before rounding. Inside drawn bricks the fragments are the full picture's.
//
// Pure geometry and tables, no GL: testable on its own.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "render/gl/slice_geometry.hpp"
#include "render/scene.hpp"

namespace pf::render::gl {

// Per block: the lowest and highest normalised value t (as the texture of that precision stores
// it) among the block's finite samples, a block of cells [b B, min((b + 1) B, n - 1)] per axis
// holding the samples at both ends. lo > hi: the block has no finite sample.
struct BrickRanges {
    std::size_t cells = 8;        // per block edge
    Dims3 count{0, 0, 0};         // blocks per axis (x, y, z)
    std::vector<float> lo, hi;    // index (i * count[1] + j) * count[2] + k
    std::size_t index(std::size_t i, std::size_t j, std::size_t k) const { return (i * count[1] + j) * count[2] + k; }
};
inline constexpr std::size_t kRangeBlockCells = 8;
inline constexpr std::size_t kBlocksPerBrick = 2;  // per axis: a drawn brick is 16 cells on a side
// Entries per side of the pre-integrated slab table the renderer draws with.
inline constexpr std::size_t kPreintegratedEntries = 256;

// One pass over the field (TBB): raw minimum and maximum per block, mapped through the transfer
// function's value scale (monotonic) and quantised as `precision` stores them.
BrickRanges brick_ranges(const ScalarField3D& field, const TransferFunction& tf, TexturePrecision precision,
                         std::size_t cells = kRangeBlockCells);

// How far (in cells per axis, rounded up) beyond a brick a fragment of a plane inside it reads
// the texture: the sample's shift along the ray (jittered: half the path between planes,
// pre-integrated: the whole path to the next plane, point: none) with the trilinear footprint, and
// shading's neighbours. The path between planes is step / cos(angle to the view direction),
// largest at the image corners.
Dims3 fragment_reach_cells(const VolumeScene& scene, const SliceStack& stack);

// The bricks the slices are drawn through: `per_brick` blocks per axis each.
struct DrawnBricks {
    std::size_t cells = 16;   // per brick edge
    Dims3 count{0, 0, 0};     // bricks per axis
    std::vector<std::uint8_t> drawn;
    std::size_t drawn_count = 0;
};

// Which bricks can change a pixel by more than scene.empty_space_levels in all (see the top); needs
// the ranges of scene.field at the scene's value mapping.
DrawnBricks drawn_bricks(const BrickRanges& ranges, const VolumeScene& scene, const SliceStack& stack,
                         std::size_t per_brick = kBlocksPerBrick);

// Triangles of every plane of `stack` cut to the drawn bricks (each brick's own polygon, so that
// neighbours share their edges exactly and no pixel is blended twice or missed), farthest plane
// first, in the local frame. Empty when no brick is drawn.
std::vector<std::array<float, 3>> brick_slice_triangles(const Camera& cam, const Grid3& grid, const DrawnBricks& bricks,
                                                        const SliceStack& stack, const LocalFrame& frame);

}  // namespace pf::render::gl
