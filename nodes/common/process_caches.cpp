#include "nodes/common/process_caches.hpp"

#include <string>

#if PLASMAFLOW_HAVE_GL_RENDERER
#include "render/gl/gl_renderer.hpp"
#endif

namespace pf::node {

std::vector<RunResult::Kept> process_caches() {
    std::vector<RunResult::Kept> kept;
#if PLASMAFLOW_HAVE_GL_RENDERER
    const render::KeptTextures t = render::kept_textures();
    kept.push_back({"gl_kept_textures", t.bytes, render::kept_texture_budget_bytes(),
                    std::to_string(t.count) + " 3D textures the GL render thread keeps for the next picture of "
                                              "the same field (PLASMAFLOW_GL_TEXTURE_MB)"});
#endif
    return kept;
}

}  // namespace pf::node
