#include "io/provenance/provenance_io.hpp"

#include <fstream>

#include "io/hdf5/hdf5_file.hpp"
#include "io/mesh/mesh_io.hpp"
#include "io/png/png_io.hpp"

namespace pf::kernels {

namespace fs = std::filesystem;

OutputFormat output_format(const fs::path& file) {
    std::error_code ec;
    if (!fs::exists(file, ec)) throw h5::file_error(ErrorCode::FileNotFound, "file not found", file);
    if (fs::is_directory(file, ec)) throw h5::file_error(ErrorCode::BadFile, "is a folder, not a file", file);
    std::ifstream in(file, std::ios::binary);
    char head[8] = {};
    in.read(head, sizeof head);
    const std::string_view h(head, static_cast<std::size_t>(in.gcount()));
    if (h == std::string_view("\x89PNG\r\n\x1a\n", 8)) return OutputFormat::Png;
    // HDF5's signature may also sit at 512, 1024, ... (a user block); the library checks those.
    if (h == std::string_view("\x89HDF\r\n\x1a\n", 8) || H5Fis_hdf5(file.c_str()) > 0) return OutputFormat::Hdf5;
    if (h.starts_with("ply") || h.starts_with("OFF") || h.starts_with("NOFF") || h.starts_with("#") ||
        mesh_format_from_extension(file))
        return OutputFormat::Mesh;
    throw h5::file_error(ErrorCode::BadFile, "not a file plasmaflow writes (PNG, HDF5, PLY, OBJ or OFF)", file);
}

void write_hdf5_provenance(hid_t file, const std::string& record, const fs::path& shown) {
    if (!record.empty()) h5::write_string_attribute(file, kHdf5ProvenanceAttribute, record, shown);
}

std::string read_provenance(const fs::path& file) {
    switch (output_format(file)) {
        case OutputFormat::Png: {
            try {
                for (const auto& [key, text] : render::read_png_texts(file))
                    if (key == kPngProvenanceKeyword) return text;
            } catch (const std::runtime_error& e) {
                throw h5::file_error(ErrorCode::BadFile, e.what(), file);
            }
            return {};
        }
        case OutputFormat::Hdf5: {
            h5::Silence silence;
            h5::File f = h5::open_file(file);
            return h5::read_string_attribute(f, kHdf5ProvenanceAttribute, file).value_or("");
        }
        case OutputFormat::Mesh: return read_mesh_provenance(file);
    }
    return {};
}

}  // namespace pf::kernels
