// The caches a process keeps between runs on purpose, outside every run's cache, with their bytes
// now, for the run report ("kept") and the editor: the GL render thread's kept 3D textures (a
// second picture of the same field with another camera uploads nothing; PLASMAFLOW_GL_TEXTURE_MB).
// Callers add them to a RunResult after the run (the CLI, Python).
#pragma once

#include <vector>

#include "core/executor.hpp"

namespace pf::node {

std::vector<RunResult::Kept> process_caches();

}  // namespace pf::node
