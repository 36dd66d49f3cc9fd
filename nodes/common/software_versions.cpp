#include "nodes/common/software_versions.hpp"

#include <fftw3.h>
#include <hdf5.h>
#include <oneapi/tbb/version.h>
#include <png.h>

#include <nlohmann/json.hpp>

#include "core/version.hpp"
#if PLASMAFLOW_HAVE_GL_RENDERER
#include "render/gl/render_thread.hpp"
#endif

namespace pf {

std::string software_versions_json() {
    nlohmann::ordered_json j;
    j["plasmaflow"] = {{"version", plasmaflow_version()}, {"commit", plasmaflow_commit()}};
    nlohmann::ordered_json libs;
    unsigned major = 0, minor = 0, release = 0;
    H5get_libversion(&major, &minor, &release);
    libs["HDF5"] = std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release);
    libs["FFTW"] = std::string(fftw_version);
    libs["CGAL"] = kernels::cgal_version();
    libs["TBB"] = TBB_runtime_version();
    libs["libpng"] = png_get_libpng_ver(nullptr);
    libs["nlohmann_json"] = std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." +
                            std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
                            std::to_string(NLOHMANN_JSON_VERSION_PATCH);
#if PLASMAFLOW_HAVE_GL_RENDERER
    if (std::string gl = render::gl::RenderThread::running_description(); !gl.empty()) libs["GL"] = gl;
#endif
    j["libraries"] = std::move(libs);
#if defined(__clang__)
    j["compiler"] = "clang " __clang_version__;
#elif defined(__GNUC__)
    j["compiler"] = "gcc " __VERSION__;
#endif
    return j.dump();
}

}  // namespace pf
