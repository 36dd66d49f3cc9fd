// Gradient on an OpenCL device (the OpenCL C is gradient.cl beside this file): one work-item per
// sample, from the stencil tables of kernels/gradient (the same weights in the same order as the
// CPU; sums in double where the device has it).
#pragma once

#include <array>
#include <memory>

#include "backends/opencl/cl_runtime.hpp"

namespace pf::opencl {

// -grad (sign -1) or grad of a field on `device`; the components stay there.
std::array<std::shared_ptr<const DeviceSamples>, 3> gradient_on_device(const std::shared_ptr<Device>& device,
                                                                        const DeviceArray& f, const Grid3& g,
                                                                        int order, double sign);

}  // namespace pf::opencl
