#include "nodes/common/opencl_node.hpp"

namespace pf::opencl {

DeviceArray on_device(Device& device, const ScalarField3D& f, const ComputeContext& ctx) {
    DeviceArray a = on_device(device, f);
    if (a.copied) ctx.note_copy_to_device(a.copied);
    return a;
}

DeviceArray on_device(Device& device, const VectorField3D& f, int component, const ComputeContext& ctx) {
    DeviceArray a = on_device(device, f, component);
    if (a.copied) ctx.note_copy_to_device(a.copied);
    return a;
}

std::shared_ptr<Device> choose_backend(ComputeContext& ctx) {
    const std::string& backend = ctx.string(kBackendParam);
    const std::string& device_spec = ctx.string(kDeviceParam);
    if (backend == "cpu") return nullptr;
    try {
        if (backend == "auto") {
            auto gpu = find_device(device_spec, true);
            if (!gpu) return nullptr;  // the CLI and the editor say so (auto_fallback_notice)
            return Device::open(*gpu);
        }
        return Device::open(*find_device(device_spec, false));
    } catch (const NoDevice& e) {
        throw ctx.error(ErrorCode::BadParameter, device_spec.empty() ? kBackendParam : kDeviceParam, e.what(), {},
                        "`plasmaflow devices` lists the OpenCL devices; backend=cpu runs without one");
    } catch (const Error& e) {
        throw ctx.error(ErrorCode::BadParameter, kBackendParam, e.what());
    }
}

void rethrow_device_error(ComputeContext& ctx) {
    try {
        throw;
    } catch (const TooLarge& e) {
        throw ctx.error(ErrorCode::TooLarge, kBackendParam, e.what(), {}, "backend=cpu has no such limit");
    } catch (const Error& e) {
        throw ctx.error(ErrorCode::BadParameter, kBackendParam, e.what(), {}, "backend=cpu runs without OpenCL");
    }
}

ParamDecl backend_param() {
    return enum_param(kBackendParam, "auto", {"auto", "cpu", "opencl"},
                      "where it runs: cpu (FFTW + TBB), opencl (the device named by `device`, e.g. PoCL on a CPU), or "
                      "auto: an OpenCL GPU when there is one, else the CPU (a CPU OpenCL device is never picked by "
                      "auto). A result computed on a device stays there for the next device node");
}

ParamDecl device_param() {
    return string_param(kDeviceParam, "",
                        "OpenCL device: 'P:D' (platform and device index), or part of the platform or device name; "
                        "empty: $PLASMAFLOW_OPENCL_DEVICE, else the first GPU, else the first device. `plasmaflow "
                        "devices` lists them");
}

}  // namespace pf::opencl
