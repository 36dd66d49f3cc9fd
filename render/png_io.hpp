// PNG files of pf::Image (RGBA8, top row first) through libpng's simplified API.
#pragma once

#include <filesystem>

#include "core/data_types.hpp"

namespace pf::render {

// Writes `path` (not atomically: callers wrap it in write_file_atomically). Throws
// std::runtime_error with libpng's message on failure.
void write_png(const std::filesystem::path& path, const Image& image);
// Reads any PNG as RGBA8. Throws std::runtime_error on failure.
Image read_png(const std::filesystem::path& path);

}  // namespace pf::render
