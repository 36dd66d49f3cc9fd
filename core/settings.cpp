#include "core/settings.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace pf {

const std::vector<EnvSetting>& env_settings() {
    static const std::vector<EnvSetting> table = {
        {"PLASMAFLOW_FFTW_WISDOM", "$XDG_CACHE_HOME/plasmaflow, else ~/.cache/plasmaflow",
         "folder of FFTW's wisdom and of the kept free-space kernel spectra (`plasmaflow wisdom` writes "
         "them, every run reads them)",
         "kernels/fft/fft.cpp", false},
        {"PLASMAFLOW_HDF5_ISOLATION", "check",
         "check: each HDF5 file's metadata and a trial read are checked once in a helper process, samples "
         "read in-process; process: every HDF5 read in the helper; off: all in-process, no crash guard",
         "io/hdf5/hdf5_isolated.cpp", false},
        {"PLASMAFLOW_HDF5_CHECK_SECONDS", "60",
         "seconds the helper may take to check one HDF5 file before the file is refused (0 < s <= 86400)",
         "io/hdf5/hdf5_isolated.cpp", false},
        {"PLASMAFLOW_HDF5_READER", "the plasmaflow-hdf5-reader beside the executable, in ../io/, or the built one",
         "path of the HDF5 helper executable", "io/hdf5/hdf5_isolated.cpp", false},
        {"PLASMAFLOW_OPENCL_DEVICE", "the first GPU, else (backend=opencl) the first device",
         "the OpenCL device of nodes whose `device` parameter is empty: 'P:D' (platform and device index) or "
         "part of the platform or device name (`plasmaflow devices` lists them)",
         "backends/opencl/cl_runtime.cpp", false},
        {"PLASMAFLOW_OPENCL_MAX_ALLOC", "the device's own limit",
         "a smaller largest allocation for OpenCL buffers, in bytes (exercises the TooLarge paths)",
         "backends/opencl/cl_runtime.cpp", true},
        {"PLASMAFLOW_OPENCL_FAIL_BUILD", "unset",
         "the name of an OpenCL program (field_lines, gradient, magnitude, spectral) whose build is made to "
         "fail, to test the error path",
         "backends/opencl/cl_runtime.cpp", true},
        {"PLASMAFLOW_FIELDLINES_FLOAT_KERNEL", "0",
         "1: FieldLines on OpenCL traces float32 fields in float even on a device with double (the path of "
         "a device without double)",
         "backends/opencl/field_lines.cpp", true},
        {"PLASMAFLOW_GL", "auto",
         "the headless OpenGL of VolumeRender's slicer: auto (EGL, else OSMesa), egl or osmesa",
         "render/gl/gl_context.cpp", false},
        {"PLASMAFLOW_GL_TEXTURE_MB", "1024",
         "MiB of 3D textures the GL render thread keeps between pictures (a second picture of the same "
         "field with another camera reuses them); 0 keeps none",
         "render/gl/gl_renderer.cpp", false},
        {"PLASMAFLOW_BUFFER_POOL", "an eighth of physical memory, at most 4 GiB (0 in sanitizer builds)",
         "bytes of freed sample buffers kept for reuse by later nodes (0: none)", "core/sample_memory.cpp",
         false},
    };
    return table;
}

const char* env_setting(std::string_view name) {
    for (const EnvSetting& s : env_settings())
        if (name == s.name) return std::getenv(s.name);
    throw std::logic_error("env_setting: " + std::string(name) + " is not in core/settings.cpp's table");
}

}  // namespace pf
