// The node side of the OpenCL backend (backends/opencl/): the `backend` and `device` parameters
// every device-capable node declares, the choice of a device from them, the count of bytes copied
// to a device for the node's report, and the backend's errors turned into the node's. The backend
// itself never sees a ComputeContext; this file is where the context stops.
#pragma once

#include <memory>

#include "backends/opencl/cl_runtime.hpp"
#include "core/node_decl.hpp"
#include "core/node_type.hpp"

namespace pf::opencl {

inline constexpr const char* kBackendParam = "backend";
inline constexpr const char* kDeviceParam = "device";

// The declarations of the `backend` and `device` parameters shared by the device-capable nodes.
ParamDecl backend_param();
ParamDecl device_param();

// The node's `backend` parameter (three values) and its `device` one, resolved: nullptr
// means the CPU. auto: the named (or first) GPU when there is one, else the CPU (silently here:
// the CLI prints auto_fallback_notice once per run, not once per node). opencl: the named (or
// first) device of any type, or an error naming the `device` parameter.
std::shared_ptr<Device> choose_backend(ComputeContext& ctx);

// backends/opencl's on_device, with the bytes it copied counted as copies to the device for the
// node of ctx (its report's device_copies).
DeviceArray on_device(Device& device, const ScalarField3D& f, const ComputeContext& ctx);
DeviceArray on_device(Device& device, const VectorField3D& f, int component, const ComputeContext& ctx);

// Runs device work for the node of ctx, turning the backend's errors into the node's: TooLarge
// (with its numbers) and any OpenCL or kernel build failure, naming the `backend` parameter.
[[noreturn]] void rethrow_device_error(ComputeContext& ctx);
template <class F>
decltype(auto) run_on_device(ComputeContext& ctx, F&& work) {
    try {
        return work();
    } catch (const Error&) {
        rethrow_device_error(ctx);
    }
}

}  // namespace pf::opencl
