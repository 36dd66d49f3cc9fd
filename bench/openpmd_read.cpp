// ReadOpenPMDMesh against ReadHDF5 on the same samples (the paper's grid, 241 x 401 x 401
// float32, 155 MB), both measured in this run, best of 5 after one warm-up read (so the files
// are in the page cache and the numbers are the readers' own cost): an openPMD file as a C
// writer makes it (labels x, y, z: no reordering, one HDF5 read then the unitSI scaling), the
// same samples as a Fortran writer makes them (dataOrder F: HDF5 dims reversed, our reader
// transposes), and a Smilei-like file (unitSI = 2.79e8, so every sample is multiplied). The
// reference is ReadHDF5 of a plain (nx, ny, nz) dataset. Target: C order within 1.5x of ReadHDF5.
// Run: build/bench/bench_openpmd_read [--quick]   (--quick: 121 x 201 x 201)
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/node_type.hpp"
#include "nodes/register_all_nodes.hpp"
#include "io/hdf5/hdf5_file.hpp"

namespace {

using namespace pf;
namespace fs = std::filesystem;

const NodeRegistry& registry() { return built_in_registry(); }

double run_best(const std::string& type, const std::map<std::string, Value>& params) {
    const NodeType* t = registry().find(type);
    double best = 1e30;
    for (int rep = 0; rep < 6; ++rep) {
        ValueMap in, p, out;
        for (const auto& d : t->decl.params) p[d.key] = d.default_value;
        for (const auto& [k, v] : params) p[k] = *coerce_plain(v, t->decl.find_param(k)->type);
        ComputeContext ctx(t->decl, "bench", in, p, out, nullptr, nullptr, {}, {});
        const auto t0 = std::chrono::steady_clock::now();
        t->compute(ctx);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (rep > 0) best = std::min(best, s);
    }
    return best;
}

void openpmd_file(const fs::path& p, const std::vector<float>& v, std::size_t nx, std::size_t ny, std::size_t nz,
                  bool fortran, double unit_si) {
    h5::File f = h5::create_file(p);
    h5::write_fixed_string_attribute(f, "openPMD", "1.1.0", p);
    h5::write_uint32_attribute(f, "openPMDextension", 0, p);
    h5::write_fixed_string_attribute(f, "basePath", "/data/%T/", p);
    h5::write_fixed_string_attribute(f, "meshesPath", "meshes/", p);
    h5::write_fixed_string_attribute(f, "iterationEncoding", "groupBased", p);
    h5::write_fixed_string_attribute(f, "iterationFormat", "/data/%T/", p);
    std::vector<float> data = v;
    std::vector<hsize_t> dims{nx, ny, nz};
    if (fortran) {  // the same samples, x fastest
        dims = {nz, ny, nx};
        for (std::size_t i = 0; i < nx; ++i)
            for (std::size_t j = 0; j < ny; ++j)
                for (std::size_t k = 0; k < nz; ++k) data[(k * ny + j) * nx + i] = v[(i * ny + j) * nz + k];
    }
    h5::Dataset d = h5::create_dataset(f, "/data/1/meshes/rho", H5T_IEEE_F32LE, dims, 0, p);
    h5::write_all(d, H5T_NATIVE_FLOAT, data.data(), "rho", p);
    h5::write_fixed_string_attribute(d, "geometry", "cartesian", p);
    h5::write_fixed_string_attribute(d, "dataOrder", fortran ? "F" : "C", p);
    h5::write_string_array_attribute(d, "axisLabels", {"x", "y", "z"}, p);
    h5::write_double_array_attribute(d, "gridSpacing", {1, 1, 1}, p);
    h5::write_double_array_attribute(d, "gridGlobalOffset", {0, 0, 0}, p);
    h5::write_double_attribute(d, "gridUnitSI", 1e-7, p);
    h5::write_double_array_attribute(d, "unitDimension", {-3, 0, 1, 1, 0, 0, 0}, p);
    h5::write_double_attribute(d, "unitSI", unit_si, p);
    h5::write_double_array_attribute(d, "position", {0, 0, 0}, p);
    h5::Group g(H5Gopen2(f, "/data/1", H5P_DEFAULT));
    h5::write_double_attribute(g, "time", 0, p);
    h5::write_double_attribute(g, "timeUnitSI", 1, p);
}

}  // namespace

int main(int argc, char** argv) {
    h5::Silence silence;
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    const std::size_t nx = quick ? 121 : 241, ny = quick ? 201 : 401, nz = ny;
    std::vector<float> v(nx * ny * nz);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(std::sin(1e-4 * static_cast<double>(i)));
    const fs::path dir = fs::temp_directory_path() / ("plasmaflow-bench-openpmd-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    {
        h5::File f = h5::create_file(dir / "plain.h5");
        h5::Dataset d = h5::create_dataset(f, "/rho", H5T_IEEE_F32LE, {nx, ny, nz}, 0, dir / "plain.h5");
        h5::write_all(d, H5T_NATIVE_FLOAT, v.data(), "rho", dir / "plain.h5");
    }
    openpmd_file(dir / "c.h5", v, nx, ny, nz, false, 1.0);
    openpmd_file(dir / "f.h5", v, nx, ny, nz, true, 1.0);
    openpmd_file(dir / "smilei.h5", v, nx, ny, nz, false, 2.79e8);
    const double ref = run_best("ReadHDF5", {{"file", (dir / "plain.h5").string()}, {"spacing", Vec3{1e-7, 1e-7, 1e-7}}});
    struct Row {
        const char* what;
        const char* file;
    };
    std::printf("| %zux%zux%zu float32 (%.0f MB) | time (s) | vs ReadHDF5 | target |\n|---|---|---|---|\n", nx, ny, nz,
                static_cast<double>(v.size()) * 4 / 1e6);
    std::printf("| ReadHDF5, plain dataset (reference) | %.4f | 1.00x | - |\n", ref);
    for (Row r : {Row{"ReadOpenPMDMesh, dataOrder C, unitSI 1", "c.h5"},
                  Row{"ReadOpenPMDMesh, dataOrder F (transposed)", "f.h5"},
                  Row{"ReadOpenPMDMesh, unitSI 2.79e8 (Smilei-like)", "smilei.h5"}}) {
        const double t = run_best("ReadOpenPMDMesh", {{"file", (dir / r.file).string()}});
        std::printf("| %s | %.4f | %.2fx | %s |\n", r.what, t, t / ref,
                    std::strcmp(r.file, "c.h5") == 0 ? (t / ref <= 1.5 ? "<= 1.5x: yes" : "<= 1.5x: NO") : "-");
    }
    fs::remove_all(dir);
    return 0;
}
