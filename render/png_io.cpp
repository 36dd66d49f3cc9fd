// PNG reading and writing with libpng's png_image API (handles every colour type and bit depth).
#include "render/png_io.hpp"

#include <png.h>

#include <cstring>
#include <stdexcept>
#include <string>

namespace pf::render {

void write_png(const std::filesystem::path& path, const Image& image) {
    if (image.width == 0 || image.height == 0 || image.rgba.size() != image.width * image.height * 4)
        throw std::runtime_error("invalid image: " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                                 " with " + std::to_string(image.rgba.size()) + " bytes");
    png_image png;
    std::memset(&png, 0, sizeof png);
    png.version = PNG_IMAGE_VERSION;
    png.width = static_cast<png_uint_32>(image.width);
    png.height = static_cast<png_uint_32>(image.height);
    png.format = PNG_FORMAT_RGBA;
    if (!png_image_write_to_file(&png, path.string().c_str(), 0, image.rgba.data(), 0, nullptr)) {
        const std::string msg = png.message;
        png_image_free(&png);
        throw std::runtime_error("cannot write PNG: " + msg);
    }
}

Image read_png(const std::filesystem::path& path) {
    png_image png;
    std::memset(&png, 0, sizeof png);
    png.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&png, path.string().c_str()))
        throw std::runtime_error("cannot read PNG " + path.string() + ": " + png.message);
    png.format = PNG_FORMAT_RGBA;
    Image img;
    img.width = png.width;
    img.height = png.height;
    img.rgba.resize(PNG_IMAGE_SIZE(png));
    if (!png_image_finish_read(&png, nullptr, img.rgba.data(), 0, nullptr)) {
        const std::string msg = png.message;
        png_image_free(&png);
        throw std::runtime_error("cannot read PNG " + path.string() + ": " + msg);
    }
    return img;
}

}  // namespace pf::render
