// libFuzzer target: any bytes as a mesh file (PLY ascii or binary, OBJ, OFF: the format from the
// first bytes, else the extension the first byte picks), through read_mesh and
// read_mesh_provenance under a 64 MiB limit. Besides "no crash, no sanitizer report, nothing
// but a UserError", it checks the readers' promise to the writer: a mesh that reads without
// problem writes to the same format and reads back with the same counts.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/errors.hpp"
#include "io/mesh/mesh_io.hpp"

namespace {

namespace fs = std::filesystem;

fs::path scratch(const char* ext) {
    return fs::temp_directory_path() / ("plasmaflow_fuzz_mesh_" + std::to_string(::getpid()) + ext);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const char* const kExt[] = {".ply", ".obj", ".off"};
    const char* ext = kExt[size ? data[0] % 3 : 0];
    const fs::path in = scratch(ext);
    {
        std::ofstream f(in, std::ios::binary | std::ios::trunc);
        f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    }
    try {
        (void)pf::kernels::read_mesh_provenance(in);
    } catch (const pf::UserError&) {
    }
    pf::TriangleMesh mesh;
    bool ok = false;
    try {
        mesh = pf::kernels::read_mesh(in, std::uint64_t{64} << 20);
        ok = true;
    } catch (const pf::UserError&) {
    }
    if (ok) {
        const auto format = pf::kernels::mesh_format_from_extension(in);
        if (format && pf::kernels::mesh_problem(mesh, *format).empty()) {
            const fs::path out = scratch((std::string(".out") + ext).c_str());
            pf::kernels::write_mesh(out, mesh, *format);
            const pf::TriangleMesh back = pf::kernels::read_mesh(out);
            if (back.vertices.size() != mesh.vertices.size() || back.triangles.size() != mesh.triangles.size()) {
                std::fprintf(stderr, "write -> read changed the counts: %zu/%zu vertices, %zu/%zu triangles\n",
                             mesh.vertices.size(), back.vertices.size(), mesh.triangles.size(), back.triangles.size());
                std::abort();
            }
            fs::remove(out);
        }
    }
    std::error_code ec;
    fs::remove(in, ec);
    return 0;
}
