// FieldLines on an OpenCL device (the OpenCL C is field_lines.cl beside this file): the tracer of
// kernels/field_lines/field_lines.cpp, one work-item per seed, with the same line assembly.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "backends/opencl/cl_runtime.hpp"
#include "kernels/field_lines/field_lines.hpp"

namespace pf::opencl {

// The same lines traced on an OpenCL device, one work-item per seed, from the components `c`
// (device arrays of the samples of grid `g`, one precision): the same vertices, magnitudes,
// seeds and stats as kernels::trace_field_lines (nodes/FieldLines.cpp states the agreement). Cancellation
// and progress between batches of seeds. Throws opencl::Error (TooLarge when one line's vertices
// exceed the device's largest allocation) on a device failure.
Polylines trace_field_lines_on_device(Device& device, const std::array<DeviceArray, 3>& c,
                                      const Grid3& g, const std::vector<Vec3>& seeds, const kernels::FieldLineOptions& opt,
                                      const kernels::Progress& ph, kernels::FieldLineStats* stats = nullptr);
// kernels::field_line_max_magnitude of `n` samples on a device.
double field_line_max_magnitude_on_device(Device& device, const std::array<DeviceArray, 3>& c,
                                          std::size_t n);

}  // namespace pf::opencl
