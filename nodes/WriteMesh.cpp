// WriteMesh: writes a triangle mesh as PLY (binary little endian), OBJ or OFF.
// Why: the formats ParaView, Blender, MeshLab and CGAL read; ReadMesh reads them back (PLY
// bit-exactly, OBJ/OFF exactly too: floats are written as their shortest exact text).
// Layout (details in io/mesh/mesh_io.cpp): PLY vertex x y z [nx ny nz] + one float property
// per vertex scalar, faces as uchar/uint lists; OBJ v, vn, f a//a (1-based); OFF or NOFF (normals).
// Knobs: file (relative paths: in the output folder), format (auto = from the file's extension).
// The run's provenance record goes in a header comment (all three formats).
// Limits: OBJ and OFF cannot hold vertex scalars: they are dropped with one warning naming them.
// The mesh is checked first (indices in range, normals/scalars one per vertex); the file is
// written to a temporary file renamed over the destination only on success. Not cached.
#include <filesystem>

#include "core/atomic_file.hpp"
#include "core/node_type.hpp"
#include "io/mesh/mesh_io.hpp"
#include "nodes/common/node_errors.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kMesh = "mesh";
constexpr const char* kFile = "file";
constexpr const char* kFormat = "format";
constexpr const char* kAuto = "auto";

NodeDecl declare() {
    NodeDecl d;
    d.type = "WriteMesh";
    d.label = "Write mesh";
    d.category = "Writers";
    d.doc = "Writes a triangle mesh as binary PLY, OBJ or OFF (replaced atomically).";
    d.inputs = {port(kMesh, ValueType::TriangleMesh, "the mesh to write (vertices in m)", "m")};
    d.outputs = {port(kFile, ValueType::String, "absolute path of the file written")};
    d.params = {
        path_param(kFile, "mesh.ply", FileRole::Output, "file to write (relative paths: in the output folder)"),
        enum_param(kFormat, kAuto, {kAuto, "ply", "obj", "off"},
                   "file format; auto = from the extension of file (.ply, .obj, .off)"),
    };
    d.cacheable = false;
    return d;
}

void compute(ComputeContext& ctx) {
    auto mesh = ctx.input<TriangleMesh>(kMesh);
    if (ctx.string(kFile).empty()) throw ctx.error(ErrorCode::BadParameter, kFile, "no file set");
    const fs::path dest = fs::absolute(ctx.path(kFile));
    const std::string& name = ctx.string(kFormat);
    const auto format = name == kAuto ? kernels::mesh_format_from_extension(dest) : kernels::mesh_format_from_name(name);
    if (!format)
        throw ctx.error(ErrorCode::BadParameter, kFile,
                        "cannot tell the mesh format from the extension '" + dest.extension().string() + "'",
                        dest.string(), "use .ply, .obj or .off, or set format");
    if (std::string problem = kernels::mesh_problem(*mesh, *format); !problem.empty())
        throw ctx.error(ErrorCode::BadInput, kMesh, problem);
    if (const auto dropped = kernels::dropped_scalars(*mesh, *format); !dropped.empty()) {
        std::string list;
        for (const auto& s : dropped) list += (list.empty() ? "" : ", ") + s;
        ctx.warn(std::string(kernels::mesh_format_name(*format)) + " cannot store vertex scalars; not written: " + list);
    }
    ctx.progress(0.0);
    node::for_key(ctx, kFile, [&] {
        const std::string record = ctx.provenance(dest);
        write_file_atomically(dest, [&](const fs::path& tmp) { kernels::write_mesh(tmp, *mesh, *format, record); });
    });
    ctx.set_output(kFile, dest.string());
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(WriteMesh, pf::declare, pf::compute)
