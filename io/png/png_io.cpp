// PNG reading with libpng's png_image API (every colour type and bit depth), writing with its
// full API (text chunks).
#include "io/png/png_io.hpp"

#include <png.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace pf::render {

namespace {

// libpng reports errors by longjmp; the message is kept here for the exception thrown after.
struct PngError {
    char message[256] = "unknown libpng error";
};

void on_png_error(png_structp png, png_const_charp msg) {
    auto* e = static_cast<PngError*>(png_get_error_ptr(png));
    std::snprintf(e->message, sizeof e->message, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

void on_png_warning(png_structp, png_const_charp) {}

void append_to_string(png_structp png, png_bytep data, png_size_t n) {
    static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<const char*>(data), n);
}
void no_flush(png_structp) {}

// Plain C in one frame: setjmp/longjmp must not skip a C++ destructor, so nothing with one is
// created after the setjmp. Returns false with err.message set on failure.
// Into `f`, or into `memory` when it is given.
bool write_rgba(std::FILE* f, std::string* memory, const Image& image, png_text* texts, int n_texts, PngError& err) {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, on_png_error, on_png_warning);
    if (!png) return false;
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    if (memory)
        png_set_write_fn(png, memory, append_to_string, no_flush);
    else
        png_init_io(png, f);
    png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
                 PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (n_texts > 0) png_set_text(png, info, texts, n_texts);
    png_write_info(png, info);
    const std::size_t stride = image.width * 4;
    for (std::size_t y = 0; y < image.height; ++y) png_write_row(png, image.rgba.data() + y * stride);
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return true;
}

bool read_texts(std::FILE* f, std::vector<PngText>& out, PngError& err) {
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, on_png_error, on_png_warning);
    if (!png) return false;
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_read_struct(&png, nullptr, nullptr);
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, nullptr);
        return false;
    }
    png_init_io(png, f);
    png_read_info(png, info);
    png_textp text = nullptr;
    int n = 0;
    png_get_text(png, info, &text, &n);
    // libpng makes no call that can longjmp from here on.
    for (int i = 0; i < n; ++i)
        out.emplace_back(text[i].key ? text[i].key : "",
                         std::string(text[i].text ? text[i].text : "",
                                     text[i].compression >= PNG_ITXT_COMPRESSION_NONE ? text[i].itxt_length
                                                                                       : text[i].text_length));
    png_destroy_read_struct(&png, &info, nullptr);
    return true;
}

}  // namespace

namespace {

void check_image(const Image& image) {
    if (image.width == 0 || image.height == 0 || image.rgba.size() != image.width * image.height * 4)
        throw std::runtime_error("invalid image: " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                                 " with " + std::to_string(image.rgba.size()) + " bytes");
}

// libpng's text records over `texts` (which must outlive them).
std::vector<png_text> text_chunks(const std::vector<PngText>& texts) {
    std::vector<png_text> chunks(texts.size());
    for (std::size_t i = 0; i < texts.size(); ++i) {
        if (texts[i].first.empty() || texts[i].first.size() > 79)
            throw std::runtime_error("PNG text keyword must have 1 to 79 characters: '" + texts[i].first + "'");
        png_text& t = chunks[i];
        std::memset(&t, 0, sizeof t);
        t.compression = PNG_ITXT_COMPRESSION_zTXt;
        t.key = const_cast<char*>(texts[i].first.c_str());
        t.text = const_cast<char*>(texts[i].second.c_str());
        t.itxt_length = texts[i].second.size();
        t.lang = const_cast<char*>("");
        t.lang_key = const_cast<char*>("");
    }
    return chunks;
}

}  // namespace

std::string encode_png(const Image& image, const std::vector<PngText>& texts) {
    check_image(image);
    std::vector<png_text> chunks = text_chunks(texts);
    std::string bytes;
    PngError err;
    if (!write_rgba(nullptr, &bytes, image, chunks.data(), static_cast<int>(chunks.size()), err))
        throw std::runtime_error(std::string("cannot encode PNG: ") + err.message);
    return bytes;
}

void write_png(const std::filesystem::path& path, const Image& image, const std::vector<PngText>& texts) {
    check_image(image);
    std::vector<png_text> chunks = text_chunks(texts);
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) throw std::runtime_error("cannot write PNG: cannot open " + path.string() + ": " + std::strerror(errno));
    PngError err;
    const bool ok = write_rgba(f, nullptr, image, chunks.data(), static_cast<int>(chunks.size()), err);
    const bool closed = std::fclose(f) == 0;
    if (!ok) throw std::runtime_error(std::string("cannot write PNG: ") + err.message);
    if (!closed) throw std::runtime_error("cannot write PNG: " + path.string() + ": " + std::strerror(errno));
}

std::vector<PngText> read_png_texts(const std::filesystem::path& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw std::runtime_error("cannot read PNG " + path.string() + ": " + std::strerror(errno));
    std::vector<PngText> out;
    PngError err;
    const bool ok = read_texts(f, out, err);
    std::fclose(f);
    if (!ok) throw std::runtime_error("cannot read PNG " + path.string() + ": " + err.message);
    return out;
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
