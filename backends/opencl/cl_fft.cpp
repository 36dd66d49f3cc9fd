// RealFft3D on VkFFT's OpenCL backend (see cl_fft.hpp). The only translation unit that includes
// vkFFT.h (a 32k-line header, ~30 s to compile).
//
// How the transform maps onto VkFFT 1.2.26:
//  - VkFFT's axis 0 is the fastest one, so the plan's size is {nz, ny, nx} with the axes of size 1
//    dropped (FFTdim lowered to match): with performR2C, initializeVkFFT refuses any axis of size 1
//    (VKFFT_ERROR_UNSUPPORTED_RADIX, even {16,1,1} for a 1x1x16 grid). With ny == 1 the x axis
//    becomes VkFFT's axis 1; its stride is the same either way.
//  - performR2C = 1 does the real<->half-complex transform along axis 0. In place (isInputFormatted
//    and isOutputFormatted left 0), bufferStride[] is counted in complex elements: {nz/2+1,
//    (nz/2+1)*size[1], ...}, and VkFFT reads/writes the real side with twice those strides, i.e.
//    rows of 2*(nz/2+1) reals: exactly FFTW's padded in-place layout. (inputBufferStride, counted
//    in reals, is used only with isInputFormatted, for a separate unpadded real buffer.)
//  - nz == 1 cannot go through R2C (same error: the R2C axis must be >= 2 long). The padded row is
//    then one complex (x, pad) per (i,j), and the r2c result is the complex DFT of (x, 0) over the
//    remaining axes: forward zeroes the imaginary slots with a small kernel of ours, then runs a
//    C2C plan of {ny, nx} (without size-1 axes; none at all for 1x1x1); inverse is the C2C inverse
//    (the imaginary slots are padding, left as they come out, ~0 for a Hermitian spectrum).
//  - normalize = 0 (VkFFT's default): both directions unnormalised, as FFTW.
//  - bufferSize is given so that VkFFT switches to 64-bit indexing for buffers >= 16 GiB.
//  - The buffer is bound per call: VkFFT keeps a cl_mem* and dereferences it at every
//    clSetKernelArg of every launch, so Impl::buffer (whose address the plan holds) is set to the
//    caller's cl_mem before each VkFFTAppend. VkFFT allocates its own temporary buffer
//    (four-step/Bluestein axes), LUTs and Bluestein buffers; deleteVkFFT releases all of them with
//    the kernels and programs.
//  - Known VkFFT 1.2.26 leak, not ours to fix: when nz is too long for one kernel (the
//    "multi-upload" R2C, nz > local memory / complex size: 65536 float / 32768 double on PoCL's
//    512 KiB) and LUTs are on (always on Intel/PoCL, double only on NVIDIA/AMD), each plan creation
//    leaks a host array of nz * sizeof(real) bytes (VkFFTPlanR2CMultiUploadDecomposition's tempLUT,
//    never freed when the forward plan borrows the inverse plan's LUT buffer).

// VkFFT's OpenCL backend calls clCreateCommandQueue (OpenCL 1.2, deprecated since 2.0): declare it
// without the deprecation attribute. Must precede the first <CL/cl.h>, which cl_fft.hpp includes.
#ifndef CL_USE_DEPRECATED_OPENCL_1_2_APIS
#define CL_USE_DEPRECATED_OPENCL_1_2_APIS
#endif
#include "backends/opencl/cl_fft.hpp"
#include "backends/opencl/zero_imag.cl.hpp"

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#define VKFFT_BACKEND 3  // OpenCL
// VkFFT's own code is not held to our warning flags. Installed in /usr/include it is a system
// header and GCC/clang are silent about it anyway; these cover a copy found through -I. The list is
// what -Wall -Wextra -Wpedantic -Wshadow=local report in such a copy (GCC 12, clang 15).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-variable"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#pragma GCC diagnostic ignored "-Wshadow"
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wshadow=local"
#pragma GCC diagnostic ignored "-Wshadow=compatible-local"
#pragma GCC diagnostic ignored "-Wformat-overflow"
#endif
#include <vkFFT.h>
#pragma GCC diagnostic pop

namespace pf::opencl {

namespace {

// VkFFT 1.2.26 has no error-string function: the enumerator's name, which says what failed.
const char* vkfft_result_name(VkFFTResult r) {
    switch (r) {
#define PF_VKFFT_CASE(name) \
    case name:              \
        return #name
        PF_VKFFT_CASE(VKFFT_SUCCESS);
        PF_VKFFT_CASE(VKFFT_ERROR_MALLOC_FAILED);
        PF_VKFFT_CASE(VKFFT_ERROR_INSUFFICIENT_CODE_BUFFER);
        PF_VKFFT_CASE(VKFFT_ERROR_INSUFFICIENT_TEMP_BUFFER);
        PF_VKFFT_CASE(VKFFT_ERROR_PLAN_NOT_INITIALIZED);
        PF_VKFFT_CASE(VKFFT_ERROR_NULL_TEMP_PASSED);
        PF_VKFFT_CASE(VKFFT_ERROR_INVALID_PHYSICAL_DEVICE);
        PF_VKFFT_CASE(VKFFT_ERROR_INVALID_DEVICE);
        PF_VKFFT_CASE(VKFFT_ERROR_INVALID_QUEUE);
        PF_VKFFT_CASE(VKFFT_ERROR_INVALID_COMMAND_POOL);
        PF_VKFFT_CASE(VKFFT_ERROR_INVALID_FENCE);
        PF_VKFFT_CASE(VKFFT_ERROR_ONLY_FORWARD_FFT_INITIALIZED);
        PF_VKFFT_CASE(VKFFT_ERROR_ONLY_INVERSE_FFT_INITIALIZED);
        PF_VKFFT_CASE(VKFFT_ERROR_INVALID_CONTEXT);
        PF_VKFFT_CASE(VKFFT_ERROR_INVALID_PLATFORM);
        PF_VKFFT_CASE(VKFFT_ERROR_ENABLED_saveApplicationToString);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_FILE);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_FFTdim);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_size);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_bufferSize);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_buffer);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_tempBufferSize);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_tempBuffer);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_inputBufferSize);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_inputBuffer);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_outputBufferSize);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_outputBuffer);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_kernelSize);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_kernel);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPTY_applicationString);
        PF_VKFFT_CASE(VKFFT_ERROR_EMPRY_useCustomBluesteinPaddingPattern_arrays);
        PF_VKFFT_CASE(VKFFT_ERROR_UNSUPPORTED_RADIX);
        PF_VKFFT_CASE(VKFFT_ERROR_UNSUPPORTED_FFT_LENGTH);
        PF_VKFFT_CASE(VKFFT_ERROR_UNSUPPORTED_FFT_LENGTH_R2C);
        PF_VKFFT_CASE(VKFFT_ERROR_UNSUPPORTED_FFT_LENGTH_DCT);
        PF_VKFFT_CASE(VKFFT_ERROR_UNSUPPORTED_FFT_OMIT);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_ALLOCATE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_MAP_MEMORY);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_ALLOCATE_COMMAND_BUFFERS);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_BEGIN_COMMAND_BUFFER);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_END_COMMAND_BUFFER);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_SUBMIT_QUEUE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_WAIT_FOR_FENCES);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_RESET_FENCES);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_DESCRIPTOR_POOL);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_DESCRIPTOR_SET_LAYOUT);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_ALLOCATE_DESCRIPTOR_SETS);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_PIPELINE_LAYOUT);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_SHADER_PREPROCESS);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_SHADER_PARSE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_SHADER_LINK);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_SPIRV_GENERATE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_SHADER_MODULE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_INSTANCE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_SETUP_DEBUG_MESSENGER);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_FIND_PHYSICAL_DEVICE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_DEVICE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_FENCE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_COMMAND_POOL);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_BUFFER);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_ALLOCATE_MEMORY);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_BIND_BUFFER_MEMORY);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_FIND_MEMORY);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_SYNCHRONIZE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_COPY);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_PROGRAM);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_COMPILE_PROGRAM);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_GET_CODE_SIZE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_GET_CODE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_DESTROY_PROGRAM);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_LOAD_MODULE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_GET_FUNCTION);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_SET_DYNAMIC_SHARED_MEMORY);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_MODULE_GET_GLOBAL);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_LAUNCH_KERNEL);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_EVENT_RECORD);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_ADD_NAME_EXPRESSION);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_INITIALIZE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_SET_DEVICE_ID);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_GET_DEVICE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_CONTEXT);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_PIPELINE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_SET_KERNEL_ARG);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_COMMAND_QUEUE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_RELEASE_COMMAND_QUEUE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_ENUMERATE_DEVICES);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_GET_ATTRIBUTE);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_EVENT);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_CREATE_COMMAND_LIST);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_DESTROY_COMMAND_LIST);
        PF_VKFFT_CASE(VKFFT_ERROR_FAILED_TO_SUBMIT_BARRIER);
#undef PF_VKFFT_CASE
    }
    return "unknown VkFFT error";
}

// A plain-words hint for the errors a caller can act on.
const char* vkfft_result_hint(VkFFTResult r) {
    switch (r) {
    case VKFFT_ERROR_UNSUPPORTED_FFT_LENGTH_R2C:
        return "VkFFT cannot do an R2C along an odd fastest axis that needs more than one kernel "
               "pass; make nz even";
    case VKFFT_ERROR_UNSUPPORTED_FFT_LENGTH:
    case VKFFT_ERROR_UNSUPPORTED_RADIX:
        return "size not supported by VkFFT on this device";
    case VKFFT_ERROR_FAILED_TO_ALLOCATE:
    case VKFFT_ERROR_MALLOC_FAILED:
        return "out of device or host memory for VkFFT's temporary/LUT buffers";
    case VKFFT_ERROR_FAILED_TO_COMPILE_PROGRAM:
    case VKFFT_ERROR_FAILED_TO_CREATE_PROGRAM:
        return "the OpenCL compiler rejected VkFFT's generated kernel (VkFFT printed it to stdout)";
    default:
        return nullptr;
    }
}

std::string describe(std::array<std::size_t, 3> dims, bool dbl) {
    return std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
           (dbl ? " double" : " float");
}

[[noreturn]] void throw_vkfft(VkFFTResult r, const char* what, std::array<std::size_t, 3> dims,
                              bool dbl) {
    std::string msg = std::string("RealFft3D ") + describe(dims, dbl) + ": " + what +
                      " failed: VkFFT error " + std::to_string(static_cast<int>(r)) + " (" +
                      vkfft_result_name(r) + ")";
    if (const char* hint = vkfft_result_hint(r)) msg += std::string(": ") + hint;
    throw FftError(msg);
}

[[noreturn]] void throw_cl(cl_int err, const char* what, std::array<std::size_t, 3> dims,
                           bool dbl) {
    throw FftError(std::string("RealFft3D ") + describe(dims, dbl) + ": " + what +
                   " failed: OpenCL error " + std::to_string(err));
}

bool device_has_fp64(cl_device_id device) {
    std::size_t n = 0;
    if (clGetDeviceInfo(device, CL_DEVICE_EXTENSIONS, 0, nullptr, &n) != CL_SUCCESS) return false;
    std::string ext(n, '\0');
    if (clGetDeviceInfo(device, CL_DEVICE_EXTENSIONS, n, ext.data(), nullptr) != CL_SUCCESS)
        return false;
    return ext.find("cl_khr_fp64") != std::string::npos;
}

// VkFFT's kernel generation does setlocale(LC_ALL, "C") and restores the old locale afterwards:
// process-global state, so plan creations are serialised.
std::mutex& plan_mutex() {
    static std::mutex m;
    return m;
}

}  // namespace

struct RealFft3D::Impl {
    // The handles VkFFT's configuration points to (configuration.device = &device etc.): they live
    // in this heap object, at fixed addresses, for as long as the VkFFTApplication.
    cl_context context = nullptr;
    cl_device_id device = nullptr;
    cl_command_queue queue = nullptr;
    cl_mem buffer = nullptr;     // the current call's buffer; VkFFT holds &buffer
    std::uint64_t buffer_size = 0;  // bytes; VkFFT holds &buffer_size

    VkFFTApplication app{};  // zero-initialised, as VkFFT requires
    bool have_app = false;   // false for 1x1x1 (nothing for VkFFT to do)

    // nz == 1 only: our kernel zeroing the imaginary slots before the C2C forward transform.
    bool zero_imag = false;
    cl_program program = nullptr;
    cl_kernel kernel = nullptr;
    std::uint64_t complex_count = 0;

    std::mutex mutex;  // VkFFTAppend writes per-launch state into app.configuration

    ~Impl() {
        if (have_app) deleteVkFFT(&app);
        if (kernel) clReleaseKernel(kernel);
        if (program) clReleaseProgram(program);
        if (queue) clReleaseCommandQueue(queue);
        if (context) clReleaseContext(context);
        if (device) clReleaseDevice(device);
    }
};

RealFft3D::RealFft3D(cl_context context, cl_device_id device, cl_command_queue queue,
                     std::array<std::size_t, 3> dims, bool double_precision)
    : dims_(dims), double_(double_precision), impl_(std::make_unique<Impl>()) {
    if (dims[0] == 0 || dims[1] == 0 || dims[2] == 0)
        throw FftError("RealFft3D: every dimension must be >= 1, got " +
                       describe(dims, double_precision));
    if (!context || !device || !queue)
        throw FftError("RealFft3D " + describe(dims, double_precision) +
                       ": null OpenCL context, device or queue");
    if (double_precision && !device_has_fp64(device))
        throw FftError("RealFft3D " + describe(dims, double_precision) +
                       ": double precision requested but the device lacks cl_khr_fp64");

    Impl& m = *impl_;
    // Retained so that the plan outlives the caller's references; released by ~Impl (each set only
    // once its retain succeeded).
    if (cl_int e = clRetainContext(context); e != CL_SUCCESS)
        throw_cl(e, "clRetainContext", dims, double_precision);
    m.context = context;
    if (cl_int e = clRetainCommandQueue(queue); e != CL_SUCCESS)
        throw_cl(e, "clRetainCommandQueue", dims, double_precision);
    m.queue = queue;
    if (cl_int e = clRetainDevice(device); e != CL_SUCCESS)
        throw_cl(e, "clRetainDevice", dims, double_precision);
    m.device = device;
    m.buffer_size = buffer_bytes();

    const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
    const bool r2c = nz >= 2;

    // VkFFT axes, fastest first, without the size-1 ones.
    std::vector<std::uint64_t> axes;
    if (r2c) axes.push_back(nz);
    if (ny > 1) axes.push_back(ny);
    if (nx > 1) axes.push_back(nx);

    if (!r2c) {
        // nz == 1: complex (x, pad) per (i,j), see the top of the file.
        m.zero_imag = true;
        m.complex_count = nx * ny;
        cl_int e = CL_SUCCESS;
        const char* source = cl_source::kZeroImag;  // the API takes const char** (not ...const*)
        m.program = clCreateProgramWithSource(context, 1, &source, nullptr, &e);
        if (e != CL_SUCCESS) throw_cl(e, "clCreateProgramWithSource (zero-imag kernel)", dims,
                                      double_precision);
        e = clBuildProgram(m.program, 1, &device, double_precision ? "-DPF_DOUBLE" : "", nullptr,
                           nullptr);
        if (e != CL_SUCCESS) throw_cl(e, "clBuildProgram (zero-imag kernel)", dims,
                                      double_precision);
        m.kernel = clCreateKernel(m.program, "pf_zero_imag", &e);
        if (e != CL_SUCCESS) throw_cl(e, "clCreateKernel (zero-imag kernel)", dims,
                                      double_precision);
    }
    if (axes.empty()) return;  // 1x1x1: forward only zeroes the imaginary slot

    VkFFTConfiguration c{};  // every field 0 = VkFFT's default
    c.FFTdim = axes.size();
    // bufferStride[a] is the stride, in complex elements, of the axis after axis a (the real side
    // of an in-place R2C uses twice these): {nz/2+1, (nz/2+1)*size[1], ...}, or for C2C {size[0],
    // size[0]*size[1], ...}.
    std::uint64_t stride = r2c ? nz / 2 + 1 : axes[0];
    for (std::size_t a = 0; a < axes.size(); ++a) {
        c.size[a] = axes[a];
        if (a > 0) stride *= axes[a];
        c.bufferStride[a] = stride;
    }
    c.performR2C = r2c ? 1 : 0;
    c.doublePrecision = double_precision ? 1 : 0;
    c.normalize = 0;
    c.device = &m.device;
    c.context = &m.context;
    c.commandQueue = &m.queue;
    c.buffer = &m.buffer;  // bound per call; the value is read at each launch
    c.bufferSize = &m.buffer_size;

    VkFFTResult r;
    {
        std::lock_guard<std::mutex> lock(plan_mutex());
        r = initializeVkFFT(&m.app, c);
    }
    if (r != VKFFT_SUCCESS) {
        deleteVkFFT(&m.app);  // VkFFT cleans up on most failure paths itself; this is idempotent
        throw_vkfft(r, "plan creation (initializeVkFFT)", dims, double_precision);
    }
    m.have_app = true;
}

RealFft3D::~RealFft3D() = default;

void RealFft3D::forward(cl_mem buffer) { run(buffer, false); }
void RealFft3D::inverse(cl_mem buffer) { run(buffer, true); }

void RealFft3D::run(cl_mem buffer, bool inverse) {
    Impl& m = *impl_;
    const char* what = inverse ? "inverse transform" : "forward transform";
    if (!buffer) throw FftError("RealFft3D " + describe(dims_, double_) + ": null buffer");
    std::size_t size = 0;
    if (cl_int e = clGetMemObjectInfo(buffer, CL_MEM_SIZE, sizeof size, &size, nullptr);
        e != CL_SUCCESS)
        throw_cl(e, "clGetMemObjectInfo(CL_MEM_SIZE)", dims_, double_);
    if (size < m.buffer_size)
        throw FftError("RealFft3D " + describe(dims_, double_) + ": buffer of " +
                       std::to_string(size) + " bytes, the transform needs " +
                       std::to_string(m.buffer_size));

    std::lock_guard<std::mutex> lock(m.mutex);
    if (m.zero_imag && !inverse) {
        cl_ulong count = m.complex_count;
        cl_int e = clSetKernelArg(m.kernel, 0, sizeof(cl_mem), &buffer);
        if (e == CL_SUCCESS) e = clSetKernelArg(m.kernel, 1, sizeof count, &count);
        if (e != CL_SUCCESS) throw_cl(e, "clSetKernelArg (zero-imag kernel)", dims_, double_);
        const std::size_t global = count;
        e = clEnqueueNDRangeKernel(m.queue, m.kernel, 1, nullptr, &global, nullptr, 0, nullptr,
                                   nullptr);
        if (e != CL_SUCCESS) throw_cl(e, "clEnqueueNDRangeKernel (zero-imag kernel)", dims_,
                                      double_);
    }
    if (m.have_app) {
        m.buffer = buffer;
        VkFFTLaunchParams lp{};
        lp.commandQueue = &m.queue;
        lp.buffer = &m.buffer;
        // VkFFT's direction argument: -1 forward (exp(-i...)), 1 inverse.
        if (VkFFTResult r = VkFFTAppend(&m.app, inverse ? 1 : -1, &lp); r != VKFFT_SUCCESS) {
            clFinish(m.queue);  // whatever was enqueued before the failure
            throw_vkfft(r, what, dims_, double_);
        }
    }
    if (cl_int e = clFinish(m.queue); e != CL_SUCCESS) throw_cl(e, "clFinish", dims_, double_);
}

}  // namespace pf::opencl
