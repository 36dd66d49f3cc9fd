// Mesh files written and read by hand: the issue suggests CGAL's polygon-soup I/O, but CGAL is not
// in this build and its translation units are slow (~20 s, 1 GB each), while a writer and a
// careful reader of these three small formats are a few hundred lines.
// Written: PLY binary_little_endian 1.0: element vertex (float x y z, float nx ny nz when the mesh
// has normals, one float property per vertex scalar, in name order), element face (list uchar
// uint vertex_indices, always 3). OBJ: "v x y z", "vn nx ny nz" (same order), "f a//a b//b c//c"
// (1-based; "f a b c" without normals). OFF (NOFF with normals: x y z nx ny nz per vertex),
// faces "3 a b c". Floats in text are the shortest text that reads back bit-exactly.
// Read: PLY ascii/binary of either byte order, any scalar types, vertex_indices or vertex_index,
// other elements and properties skipped (extra vertex properties become vertex scalars); OBJ
// v/vn/f (a, a/b, a//c, a/b/c, negative indices; other statements ignored; per-vertex normals
// only when every vertex gets one); OFF/NOFF with '#' comments, colours after faces ignored.
// Polygons become triangle fans. The whole file is read into memory after a size check.
// Each format is a file of its own (ply.cpp, obj.cpp, off.cpp) over the shared helpers of
// text_io.hpp; this file names the formats and dispatches by name, extension or header.
#include "io/mesh/mesh_io.hpp"

#include <cctype>
#include <fstream>
#include <set>
#include <system_error>

#include "io/mesh/text_io.hpp"

namespace pf::kernels {

using namespace mesh_text;

const char* mesh_format_name(MeshFormat f) {
    switch (f) {
        case MeshFormat::Ply: return "ply";
        case MeshFormat::Obj: return "obj";
        case MeshFormat::Off: return "off";
    }
    return "?";
}

std::optional<MeshFormat> mesh_format_from_name(std::string_view name) {
    for (MeshFormat f : {MeshFormat::Ply, MeshFormat::Obj, MeshFormat::Off})
        if (name == mesh_format_name(f)) return f;
    return std::nullopt;
}

std::optional<MeshFormat> mesh_format_from_extension(const fs::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext.size() < 2) return std::nullopt;
    return mesh_format_from_name(std::string_view(ext).substr(1));
}

std::string mesh_problem(const TriangleMesh& m, MeshFormat format) {
    const std::size_t n = m.vertices.size();
    if (n > std::numeric_limits<std::uint32_t>::max()) return "more than 2^32 - 1 vertices";
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
        for (std::uint32_t i : m.triangles[t])
            if (i >= n)
                return "triangle " + std::to_string(t) + " has vertex index " + std::to_string(i) + " out of range (" +
                       std::to_string(n) + " vertices)";
    if (!m.normals.empty() && m.normals.size() != n)
        return std::to_string(m.normals.size()) + " normals for " + std::to_string(n) + " vertices";
    for (const auto& [name, values] : m.vertex_scalars) {
        if (values.size() != n)
            return "vertex scalar '" + name + "' has " + std::to_string(values.size()) + " values for " +
                   std::to_string(n) + " vertices";
        if (format != MeshFormat::Ply) continue;
        const bool printable = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
            return std::isgraph(static_cast<unsigned char>(c)) != 0;
        });
        static const std::set<std::string> reserved{"x", "y", "z", "nx", "ny", "nz"};
        if (!printable || reserved.count(name))
            return "vertex scalar name '" + name + "' cannot be a PLY property (empty, spaces or x/y/z/nx/ny/nz)";
    }
    return {};
}

std::vector<std::string> dropped_scalars(const TriangleMesh& m, MeshFormat format) {
    std::vector<std::string> names;
    if (format == MeshFormat::Ply) return names;
    for (const auto& [name, values] : m.vertex_scalars) names.push_back(name);
    return names;
}

void write_mesh(const fs::path& path, const TriangleMesh& mesh, MeshFormat format, const std::string& provenance) {
    if (std::string p = mesh_problem(mesh, format); !p.empty()) throw file_error(ErrorCode::BadInput, p, path);
    Output out(path);
    switch (format) {
        case MeshFormat::Ply: write_ply(out, mesh, provenance, path); break;
        case MeshFormat::Obj: write_obj(out, mesh, provenance, path); break;
        case MeshFormat::Off: write_off(out, mesh, provenance, path); break;
    }
    out.close();
}

std::string read_mesh_provenance(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw file_error(ErrorCode::FileNotFound, "cannot open the file", path);
    std::string line;
    bool ply = false;
    // The record sits in the first lines: PLY's header, or the comments before OBJ/OFF data.
    for (int n = 0; n < 64 && std::getline(in, line); ++n) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (n == 0 && line == "ply") {
            ply = true;
            continue;
        }
        std::string_view v(line);
        if (ply) {
            if (v == "end_header") break;
            if (v.starts_with("comment ")) v.remove_prefix(8);
        } else {
            if (n == 0 && (v == "OFF" || v == "NOFF")) continue;
            if (!v.starts_with("#")) break;
            v.remove_prefix(1);
            while (v.starts_with(" ")) v.remove_prefix(1);
        }
        if (v.starts_with(kProvenanceTag)) return std::string(v.substr(kProvenanceTag.size()));
    }
    return {};
}

TriangleMesh read_mesh(const fs::path& path, std::uint64_t max_bytes) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw file_error(ErrorCode::FileNotFound, "file not found", path);
    if (fs::is_directory(path, ec)) throw file_error(ErrorCode::BadFile, "is a folder, not a file", path);
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) throw file_error(ErrorCode::BadFile, "cannot read the file size: " + ec.message(), path);
    if (size > max_bytes)
        throw file_error(ErrorCode::TooLarge,
                         "the file has " + std::to_string(size / 1048576) + " MiB, over the limit of " +
                             std::to_string(max_bytes / 1048576) + " MiB",
                         path, "raise max_memory_mb");
    std::string text(static_cast<std::size_t>(size), '\0');
    std::ifstream in(path, std::ios::binary);
    if (!in || !in.read(text.data(), static_cast<std::streamsize>(size)))
        throw file_error(ErrorCode::BadFile, "cannot read the file", path);
    const Reader r{path, max_bytes};
    const std::string_view t(text);
    if (t.starts_with("ply\n") || t.starts_with("ply\r\n")) return read_ply(r, t);
    // OFF files start with the keyword, possibly after comments.
    std::size_t first = 0;
    while (first < t.size()) {
        while (first < t.size() && std::isspace(static_cast<unsigned char>(t[first]))) ++first;
        if (first < t.size() && t[first] == '#') {
            first = t.find('\n', first);
            if (first == std::string_view::npos) first = t.size();
        } else {
            break;
        }
    }
    if (t.substr(first).starts_with("OFF") || t.substr(first).starts_with("NOFF")) return read_off(r, t);
    const auto ext = mesh_format_from_extension(path);
    if (ext == MeshFormat::Obj) return read_obj(r, t);
    if (ext == MeshFormat::Ply) r.bad("malformed PLY header: the file does not start with 'ply'");
    if (ext == MeshFormat::Off) r.bad("malformed OFF header: the file does not start with 'OFF'");
    r.bad("not a PLY, OBJ or OFF file (no 'ply' or 'OFF' header and no .obj extension)");
}

}  // namespace pf::kernels
