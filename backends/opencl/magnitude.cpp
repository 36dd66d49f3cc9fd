#include "backends/opencl/magnitude.hpp"

#include "backends/opencl/magnitude.cl.hpp"

namespace pf::opencl {

std::shared_ptr<const DeviceSamples> magnitude_on_device(const std::shared_ptr<Device>& device,
                                                         const std::array<DeviceArray, 3>& v, std::size_t n) {
    Device& d = *device;
    const Precision p = v[0].precision;
    d.require(p, "the field's precision");
    auto lock = d.lock();
    Buffer out(d, n * (p == Precision::Float32 ? sizeof(float) : sizeof(double)), "the magnitude");
    Kernel k(d, d.program("magnitude", cl_source::kMagnitude, d.real_options(p)), "magnitude");
    k.arg(*v[0].buffer).arg(*v[1].buffer).arg(*v[2].buffer).arg(out).arg(cl_ulong(n));
    k.enqueue(n);
    d.finish();
    return keep_on_device(device, std::move(out), n, p);
}

}  // namespace pf::opencl
