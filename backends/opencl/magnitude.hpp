// Magnitude on an OpenCL device (the OpenCL C is magnitude.cl beside this file): |v| per sample,
// squares summed in double where the device has it (then a float32 result equals the CPU's).
#pragma once

#include <array>
#include <cstddef>
#include <memory>

#include "backends/opencl/cl_runtime.hpp"

namespace pf::opencl {

// |v| of the three components `v` (n samples each, one precision); the result stays on the device.
std::shared_ptr<const DeviceSamples> magnitude_on_device(const std::shared_ptr<Device>& device,
                                                         const std::array<DeviceArray, 3>& v, std::size_t n);

}  // namespace pf::opencl
