// Triangle-mesh files: PLY (written binary little endian; read ascii or binary of either byte
// order), Wavefront OBJ and OFF. Used by WriteMesh, ReadMesh and the tests.
// Errors are UserErrors with only the file set; nodes attach themselves and the parameter with
// node::for_key() (nodes/common/node_errors.hpp). Layouts written and what each reader accepts are described in mesh_io.cpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/data_types.hpp"
#include "core/errors.hpp"

namespace pf::kernels {

enum class MeshFormat { Ply, Obj, Off };

const char* mesh_format_name(MeshFormat f);  // "ply", "obj", "off"
std::optional<MeshFormat> mesh_format_from_name(std::string_view name);
// From the file's extension (case-insensitive): .ply, .obj, .off; nullopt otherwise.
std::optional<MeshFormat> mesh_format_from_extension(const std::filesystem::path& path);

// The first inconsistency of a mesh (an index out of range, normals or a vertex scalar of the
// wrong length, a scalar name `format` cannot carry), or "" when it is fine.
std::string mesh_problem(const TriangleMesh& mesh, MeshFormat format);

// The vertex scalars `format` cannot store (all of them for OBJ and OFF, none for PLY).
std::vector<std::string> dropped_scalars(const TriangleMesh& mesh, MeshFormat format);

// Writes `mesh` to `path` (the file itself, not atomically: callers wrap it in
// write_file_atomically). Throws BadInput when mesh_problem() is not empty, WriteFailed on I/O errors.
// A non-empty `provenance` (one line of text: provenance.hpp's record) goes in a header comment,
// "comment plasmaflow-provenance ..." in PLY, "# plasmaflow-provenance ..." in OBJ and OFF.
void write_mesh(const std::filesystem::path& path, const TriangleMesh& mesh, MeshFormat format,
                const std::string& provenance = {});
// The provenance comment of a mesh file written by write_mesh; "" when it has none. Reads only
// the header (PLY) or the leading comment lines (OBJ, OFF).
std::string read_mesh_provenance(const std::filesystem::path& path);

// Reads a mesh; the format comes from the file's first bytes ("ply", "OFF"/"NOFF") or else its
// extension (.obj). Polygons are split into triangle fans. Throws FileNotFound, BadFile
// (malformed, truncated, index out of range) or TooLarge (the declared counts need more than
// max_bytes) before allocating.
TriangleMesh read_mesh(const std::filesystem::path& path,
                       std::uint64_t max_bytes = std::numeric_limits<std::uint64_t>::max());

}  // namespace pf::kernels
