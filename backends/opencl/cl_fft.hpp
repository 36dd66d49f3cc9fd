// 3D real<->complex FFTs on an OpenCL device, done by VkFFT (OpenCL backend).
//
// VkFFT is a single 32k-line header that takes ~30 s to compile, so it is kept out of this header:
// only cl_fft.cpp includes it, and the plan lives behind a pointer to an incomplete type.
//
// Layout (the same as FFTW's in-place r2c): an nx x ny x nz real grid in C order (z fastest) whose
// rows are padded to padded_z() = 2*(nz/2+1) reals, i.e. element (i,j,k) is at real index
// (i*ny + j)*padded_z() + k. After forward() the same buffer holds the nx x ny x (nz/2+1) complex
// half spectrum, C order, interleaved (re, im), complex (i,j,k) at complex index
// (i*ny + j)*(nz/2+1) + k. The padding reals (k >= nz) are ignored on input and unspecified on
// output, as with FFTW.
//
// Both directions are unnormalised (FFTW's convention): forward uses exp(-2 pi i k.x/n),
// inverse exp(+2 pi i k.x/n), and inverse(forward(x)) = nx*ny*nz * x.
#pragma once

#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 300
#endif
#include <CL/cl.h>

#include <array>
#include <cstddef>
#include <memory>
#include <stdexcept>

namespace pf::opencl {

// Any failure of plan creation or of a transform. The message names VkFFT's error code (number and
// enumerator, e.g. "VkFFT error 3003 (VKFFT_ERROR_UNSUPPORTED_FFT_LENGTH_R2C)") or the OpenCL
// error code, what was being done, and the transform's sizes and precision.
struct FftError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// A planned 3D real<->complex transform of an nx x ny x nz real grid (dims = {nx, ny, nz}, each
// >= 1), in place in one cl_mem buffer laid out as described above.
//
// Construction generates and builds the OpenCL kernels (tens of ms to seconds, depending on the
// sizes and the OpenCL compiler), so make one per size and reuse it. The context, device and queue
// are retained for the object's lifetime (the caller may release its own references). The plan
// works on any buffer of at least buffer_bytes() in that context, passed per call.
//
// forward()/inverse() enqueue the transform on the queue and clFinish it before returning; calls
// on one object are serialised by an internal mutex (VkFFT keeps per-launch state in the plan), so
// one object may be shared between threads, though calls on it then run one after another.
//
// Any dims >= 1 work: axes of size 1 are dropped from the plan, any size is accepted (2,3,5,7,11,13
// radices directly, other primes through Bluestein's algorithm). One VkFFT limit remains: an odd nz
// too long for one kernel pass (longer than the device's local memory holds, thousands of points)
// is refused with VKFFT_ERROR_UNSUPPORTED_FFT_LENGTH_R2C.
class RealFft3D {
public:
    // double_precision needs the device to support cl_khr_fp64 (FftError otherwise). Throws
    // FftError on any VkFFT or OpenCL failure and for a zero dimension.
    RealFft3D(cl_context context, cl_device_id device, cl_command_queue queue,
              std::array<std::size_t, 3> dims, bool double_precision);
    ~RealFft3D();
    RealFft3D(const RealFft3D&) = delete;
    RealFft3D& operator=(const RealFft3D&) = delete;

    // Real -> half complex spectrum, in place. buffer must belong to the plan's context and hold at
    // least buffer_bytes() (checked; FftError otherwise).
    void forward(cl_mem buffer);
    // Half complex spectrum -> real, in place (unnormalised: multiplies by nx*ny*nz). Like FFTW's
    // c2r, the input spectrum is assumed Hermitian; the buffer's contents are overwritten.
    void inverse(cl_mem buffer);

    std::array<std::size_t, 3> dims() const { return dims_; }
    bool double_precision() const { return double_; }
    // 2*(nz/2+1): reals per padded row.
    std::size_t padded_z() const { return 2 * (dims_[2] / 2 + 1); }
    // nx*ny*padded_z()*sizeof(real): the buffer size the transform needs.
    std::size_t buffer_bytes() const { return buffer_bytes_for(dims_, double_); }
    static std::size_t buffer_bytes_for(std::array<std::size_t, 3> dims, bool double_precision) {
        return dims[0] * dims[1] * 2 * (dims[2] / 2 + 1) *
               (double_precision ? sizeof(double) : sizeof(float));
    }

private:
    struct Impl;  // VkFFTApplication and the handles it points to (cl_fft.cpp)
    void run(cl_mem buffer, bool inverse);

    std::array<std::size_t, 3> dims_;
    bool double_;
    std::unique_ptr<Impl> impl_;
};

}  // namespace pf::opencl
