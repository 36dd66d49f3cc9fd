// OpenGL renderer of a VolumeScene (render/scene.hpp): the paper's texture-based volume rendering
// (the field as a 3D texture, view-aligned slices through its box drawn back to front with alpha
// blending) plus lit triangle meshes and coloured polylines, headless (see gl_context.hpp).
//
// Draw order, per the contract's compositing rule: clear to the background; meshes, then lines,
// with depth test and depth write; then the slices farthest first with depth test and no depth
// write, so a slice fragment behind a surface is hidden and one in front is blended over it.
// Blending happens in a 32-bit float colour buffer (8-bit blending of hundreds of faint slices
// would round away most of the picture); the final value is round(clamp(x, 0, 1) * 255) on the CPU.
// Mesh or line layers with alpha < 1 are blended over what is behind them at the time they are
// drawn (no sorting among surfaces): exact only for opaque surfaces.
//
// Threads: render_slicing() may be called from any thread, also concurrently. Every GL call runs
// on the render thread (render_thread.hpp), which keeps one context for the process; the caller's
// thread does the CPU work (classification into the texture's format, in the caller's TBB arena)
// and waits for the GL work. A field's classified 3D texture is kept on the render thread, so
// the next image of the same field with the same value mapping (another camera, another colour
// or opacity table over the same range) only draws.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/scene.hpp"

namespace pf::render {

// nullopt when a GL 3.3 core context can be created here (OSMesa or EGL), else why not.
std::optional<std::string> gl_unavailable_reason();

struct SlicingReport {
    std::string context;              // backend, renderer and GL version
    Dims3 texture_dims{0, 0, 0};      // samples per field axis (x, y, z) in the 3D texture
    TexturePrecision precision = TexturePrecision::F32;  // as uploaded (U8 becomes F16 with NaNs)
    bool uploaded = false;            // the field was classified and uploaded by this call
    double context_s = 0.0;           // starting the render thread and its context (0 when running)
    double upload_s = 0.0;            // classification + texture upload
    double geometry_s = 0.0;          // the slices' polygons (cut to the drawn bricks)
    std::size_t bricks_total = 0;     // empty-space skipping: bricks of the field (0: not used)
    std::size_t bricks_drawn = 0;     // of which the slices were drawn through (all when not cut)
    double draw_s = 0.0;              // drawing until finished (glFinish)
    double readback_s = 0.0;          // glReadPixels + conversion to 8 bit
    std::vector<std::string> warnings;  // e.g. the field was resampled to fit the texture limits
};

// Renders the scene (volume, meshes, lines; overlays are the caller's). Throws std::runtime_error
// with a clear text when GL fails, std::invalid_argument for an invalid scene.
Image render_slicing(const VolumeScene& scene, SlicingReport* report = nullptr);

// Largest texture the renderer uploads, in bytes; a larger field is resampled (trilinearly, the
// box unchanged) to fit, with a warning. Also bounded per side by GL_MAX_3D_TEXTURE_SIZE.
inline constexpr double kMaxVolumeTextureBytes = 2.0 * (1ull << 30);

// Kept textures: keyed by the field object (while it is alive) and its value mapping (range,
// scale, linear threshold, requested precision). Textures of fields that no longer exist are
// dropped; the others are dropped least recently used first when their total exceeds the budget,
// never one a render is using. The budget: PLASMAFLOW_GL_TEXTURE_MB (MiB), else 1 GiB.
inline constexpr std::size_t kDefaultKeptTextureBytes = std::size_t{1} << 30;
std::size_t kept_texture_budget_bytes();
// Drops every kept texture that no render is using (the next image classifies and uploads again).
void drop_kept_textures();
struct KeptTextures {
    std::size_t count = 0, bytes = 0;
};
KeptTextures kept_textures();  // what the render thread keeps now ({0, 0} where there is no GL)

}  // namespace pf::render
