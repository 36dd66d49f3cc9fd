// PNG files of pf::Image (RGBA8, top row first) through libpng: the simplified API reads,
// the full API writes (the simplified one cannot write text chunks).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/data_types.hpp"

namespace pf::render {

// A text chunk: keyword (1-79 Latin-1 characters) and UTF-8 text, written as a compressed iTXt
// chunk before the image data (so a reader finds it without decoding the pixels).
using PngText = std::pair<std::string, std::string>;

// Writes `path` (not atomically: callers wrap it in write_file_atomically). Throws
// std::runtime_error with libpng's message on failure.
void write_png(const std::filesystem::path& path, const Image& image, const std::vector<PngText>& texts = {});
// The same PNG file as bytes in memory (Jupyter's _repr_png_).
std::string encode_png(const Image& image, const std::vector<PngText>& texts = {});
// The text chunks (tEXt, zTXt, iTXt) before the image data. Throws std::runtime_error when the
// file is not a readable PNG.
std::vector<PngText> read_png_texts(const std::filesystem::path& path);
// Reads any PNG as RGBA8. Throws std::runtime_error on failure.
Image read_png(const std::filesystem::path& path);

}  // namespace pf::render
