// libFuzzer target: any bytes as an openPMD HDF5 file, through the openPMD layer the readers,
// `inspect` and `view` use (io/openpmd/openpmd.hpp): the series, every iteration's meshes
// (each component, and vector records whole) and species (particles), within 64 MiB, and the
// inspect text. libhdf5's work on the file runs in the reader process (hdf5_isolated.hpp), so a
// file that crashes libhdf5 is an error naming the file. Anything but a UserError from our code
// is a finding. Seeds: the openPMD files the release build writes (tests/fuzz/seed_hdf5.json).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/errors.hpp"
#include "io/openpmd/openpmd.hpp"

namespace {

namespace fs = std::filesystem;
namespace opmd = pf::opmd;

constexpr double kMaxBytes = 64.0 * (1 << 20);

// An internal error is ours, or a broken setup (no helper): a finding, not a damaged file.
void internal(const pf::UserError& e) {
    if (e.code() != pf::ErrorCode::Internal) return;
    std::fprintf(stderr, "internal error: %s\n", e.format().c_str());
    std::abort();
}

void read_everything(const fs::path& file) {
    const opmd::Series series = opmd::open_series(file);
    std::size_t iterations = 0;
    for (const auto& it : series.iterations) {
        if (++iterations > 4) break;
        std::vector<std::string> warnings;
        for (const auto& mesh : opmd::list_meshes(series, it, warnings)) {
            opmd::MeshRequest request;
            request.max_bytes = kMaxBytes;
            for (const auto& c : mesh.components) {
                try {
                    (void)opmd::mesh_component_grid(mesh, c.name, request);
                    (void)opmd::read_mesh_component(mesh, c.name, request, warnings);
                } catch (const pf::UserError& e) {
                    internal(e);
                }
            }
            if (!mesh.scalar) {
                try {
                    (void)opmd::read_mesh_vector(mesh, request, warnings);
                } catch (const pf::UserError& e) {
                    internal(e);
                }
            }
        }
        for (const auto& species : opmd::list_species(series, it, warnings)) {
            opmd::ParticleRequest request;
            request.max_bytes = kMaxBytes;
            try {
                (void)opmd::read_particles(series, species, request, warnings);
            } catch (const pf::UserError& e) {
                internal(e);
            }
        }
    }
}

}  // namespace

// libhdf5 loops forever on some damaged files; the check then blames the file after this long,
// well inside libFuzzer's -timeout (scripts/test.sh gives 10 s).
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    ::setenv("PLASMAFLOW_HDF5_CHECK_SECONDS", "2", 0);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const fs::path file = fs::temp_directory_path() / ("plasmaflow_fuzz_openpmd_" + std::to_string(::getpid()) + ".h5");
    {
        std::ofstream f(file, std::ios::binary | std::ios::trunc);
        f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    }
    try {
        read_everything(file);
    } catch (const pf::UserError& e) {
        internal(e);
    }
    try {
        (void)opmd::inspect_text(file);
    } catch (const pf::UserError& e) {
        internal(e);
    }
    std::error_code ec;
    fs::remove(file, ec);
    return 0;
}
