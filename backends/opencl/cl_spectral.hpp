// FFT methods on an OpenCL device: the potential of a charge density (all three boundaries, both
// Green's functions, as kernels/poisson/poisson.hpp does on the CPU) and the linear convolution of
// two fields (as FFTConvolve does on the CPU). VkFFT transforms (cl_fft.hpp); our own OpenCL C
// kernels for padding, building the Green's function, the pointwise spectrum multiply and the
// extraction of the result, which stays on the device.
//
// The same scaling as the CPU path, so float32 never overflows inside: the density is scaled by
// 2^-e (max |rho| in [1, 2)), the stored kernel is L <1/r> (L the largest spacing), the spectral
// multipliers are normalised to O(1), and the physical factor is applied once, as a mantissa and a
// power of two, when the result is extracted.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "core/data_types.hpp"
#include "backends/opencl/cl_runtime.hpp"
#include "kernels/poisson/poisson.hpp"

namespace pf::opencl {

// What a device solve copied and how long the parts took, for the run report and benchmarks.
struct SpectralStats {
    std::vector<std::size_t> uploads;  // bytes of each host -> device copy (the density, the fields)
    double upload_seconds = 0;         // of those copies
    double kernel_seconds = 0;         // building the Green's function spectrum (0 when cached)
};

// V in volts of rho on `device`, storage in opt.precision, on the device. Method fft only.
// Throws poisson::NotRepresentable on overflow, TooLarge when a buffer would exceed the device's
// largest allocation, Error / BuildError on an OpenCL failure, Cancelled when hooks say so.
std::shared_ptr<const DeviceSamples> potential(const std::shared_ptr<Device>& device, const ScalarField3D& rho,
                                               const poisson::Options& opt, const kernels::Progress& hooks,
                                               SpectralStats* stats = nullptr);

// sum_j f(j) g(i - j + c), c = floor(N_g / 2), on f's grid, on the device (see FFTConvolve).
std::shared_ptr<const DeviceSamples> convolve(const std::shared_ptr<Device>& device, const ScalarField3D& f,
                                              const ScalarField3D& g, Precision precision,
                                              const std::function<void()>& check, SpectralStats* stats = nullptr);

}  // namespace pf::opencl
