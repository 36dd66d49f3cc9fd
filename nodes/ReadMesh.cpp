// ReadMesh: reads a triangle mesh from a PLY (ascii or binary), OBJ or OFF file.
// Why: to bring meshes from elsewhere (MeshLab, Blender, CGAL) into a graph, and to check what
// WriteMesh wrote. Format from the file's first bytes ("ply", "OFF"/"NOFF"), else .obj.
// Reads: vertices (m), per-vertex normals (PLY nx ny nz, NOFF, OBJ vn when every vertex has one),
// extra PLY vertex properties as vertex scalars; polygons are split into triangle fans.
// Knobs: file (relative paths: next to the graph file), max_memory_mb (the declared counts are
// checked against it before anything is allocated).
// Limits: OBJ materials, texture coordinates, groups and lines are ignored; coordinates are float32.
// Errors (missing file, malformed header, index out of range, truncated data) are one line
// naming the parameter and the file.
#include <algorithm>
#include <filesystem>

#include "core/node_type.hpp"
#include "io/mesh/mesh_io.hpp"
#include "nodes/common/node_errors.hpp"

namespace pf {
namespace {

constexpr const char* kMesh = "mesh";
constexpr const char* kFile = "file";
constexpr const char* kMaxMemory = "max_memory_mb";

NodeDecl declare() {
    NodeDecl d;
    d.type = "ReadMesh";
    d.label = "Read mesh";
    d.category = "Readers";
    d.doc = "Reads a triangle mesh from a PLY, OBJ or OFF file.";
    d.outputs = {port(kMesh, ValueType::TriangleMesh, "the mesh read (vertices in m)", "m")};
    d.params = {
        path_param(kFile, "", FileRole::Input, "mesh file (.ply, .obj, .off; relative paths: next to the graph)"),
        number_param(kMaxMemory, 8192, 1, std::nullopt, "MiB",
                     "refuse files (or declared vertex/face counts) needing more memory than this"),
    };
    return d;
}

void compute(ComputeContext& ctx) {
    if (ctx.string(kFile).empty()) throw ctx.error(ErrorCode::BadParameter, kFile, "no file set");
    const std::filesystem::path file = ctx.path(kFile);
    // Clamped below 2^64 so that the conversion is defined for any limit.
    const auto max_bytes = static_cast<std::uint64_t>(std::min(ctx.number(kMaxMemory) * 1048576.0, 1.8e19));
    ctx.progress(0.0);
    // A size over the limit is the max_memory parameter's business; anything else the file's.
    const auto key = [](const UserError& e) { return e.code() == ErrorCode::TooLarge ? kMaxMemory : kFile; };
    TriangleMesh mesh = node::for_key(ctx, key, [&] { return kernels::read_mesh(file, max_bytes); });
    ctx.set_output(kMesh, std::make_shared<const TriangleMesh>(std::move(mesh)));
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(ReadMesh, pf::declare, pf::compute)
