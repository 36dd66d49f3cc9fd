// WritePNG: writes an Image (RGBA8) as a PNG file with libpng. Why PNG: lossless, read by every
// viewer and by the golden-image tests. The run's provenance record (graph, parameters, input
// files with SHA-256, software) goes in an iTXt chunk: `plasmaflow provenance F.png` prints it. The file is written to a temporary file in the
// destination's folder and renamed over it only on success (never a half-written PNG). Knobs: file
// (relative paths: in the output folder). Not cached: it has an effect outside the graph.
#include <filesystem>
#include <stdexcept>

#include "core/atomic_file.hpp"
#include "core/node_type.hpp"
#include "io/provenance/provenance_io.hpp"
#include "io/png/png_io.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kImage = "image";
constexpr const char* kFile = "file";

NodeDecl declare() {
    NodeDecl d;
    d.type = "WritePNG";
    d.label = "Write PNG";
    d.category = "Writers";
    d.doc = "Writes an image as a PNG file (RGBA, 8 bits per channel; replaced atomically).";
    d.inputs = {port(kImage, ValueType::Image, "the image to write")};
    d.outputs = {port(kFile, ValueType::String, "absolute path of the file written")};
    d.params = {path_param(kFile, "image.png", FileRole::Output, "file to write (relative paths: in the output folder)")};
    d.cacheable = false;
    return d;
}

void compute(ComputeContext& ctx) {
    auto image = ctx.input<Image>(kImage);
    if (image->width == 0 || image->height == 0 || image->rgba.size() != image->width * image->height * 4)
        throw ctx.error(ErrorCode::BadInput, kImage,
                        "not a valid image: " + std::to_string(image->width) + " x " + std::to_string(image->height) +
                            " px with " + std::to_string(image->rgba.size()) + " bytes");
    if (image->width > 0x7FFFFFFF || image->height > 0x7FFFFFFF)
        throw ctx.error(ErrorCode::BadInput, kImage, "image too large for PNG");
    if (ctx.string(kFile).empty()) throw ctx.error(ErrorCode::BadParameter, kFile, "no file set");
    const fs::path dest = fs::absolute(ctx.path(kFile));
    if (fs::is_directory(dest))
        throw ctx.error(ErrorCode::WriteFailed, kFile, "is a folder", dest.string(), "name a .png file");
    // The graph, parameters and input files that made the picture travel inside it (iTXt).
    std::vector<render::PngText> texts;
    if (std::string record = ctx.provenance(dest); !record.empty())
        texts.emplace_back(kernels::kPngProvenanceKeyword, std::move(record));
    try {
        write_file_atomically(dest, [&](const fs::path& tmp) { render::write_png(tmp, *image, texts); });
    } catch (const UserError& e) {
        throw ctx.error(e.code(), kFile, e.message(), dest.string(), e.where().hint);
    } catch (const std::runtime_error& e) {
        throw ctx.error(ErrorCode::WriteFailed, kFile, e.what(), dest.string());
    }
    ctx.set_output(kFile, dest.string());
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(WritePNG, pf::declare, pf::compute)
