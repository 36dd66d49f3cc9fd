# The OpenCL backend: the runtime (devices, programs, buffers, fields kept on a device), VkFFT's
# FFTs and the spectral kernels. cl_fft.cpp alone includes VkFFT's 32k-line header (~30 s to
# compile), so it is a library of its own.
file(GLOB opencl_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(plasmaflow_opencl STATIC ${opencl_sources})
target_include_directories(plasmaflow_opencl PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(plasmaflow_opencl PUBLIC CL_TARGET_OPENCL_VERSION=300)
target_link_libraries(plasmaflow_opencl PUBLIC plasmaflow_core plasmaflow_kernels OpenCL::OpenCL
  PRIVATE plasmaflow_fftw plasmaflow_warnings)

# Each OpenCL C kernel is a .cl file beside the host code that runs it, embedded at build time.
include(${PROJECT_SOURCE_DIR}/cmake/embed_cl.cmake)
plasmaflow_embed_cl(plasmaflow_opencl field_lines.cl kFieldLines)
plasmaflow_embed_cl(plasmaflow_opencl gradient.cl kGradient)
plasmaflow_embed_cl(plasmaflow_opencl magnitude.cl kMagnitude)
plasmaflow_embed_cl(plasmaflow_opencl spectral.cl kSpectral)
plasmaflow_embed_cl(plasmaflow_opencl zero_imag.cl kZeroImag)
