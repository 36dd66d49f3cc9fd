#include "backends/opencl/gradient.hpp"

#include <vector>

#include "backends/opencl/gradient.cl.hpp"
#include "kernels/gradient/gradient.hpp"

namespace pf::opencl {

std::array<std::shared_ptr<const DeviceSamples>, 3> gradient_on_device(const std::shared_ptr<Device>& device,
                                                                        const DeviceArray& f, const Grid3& g,
                                                                        int order, double sign) {
    Device& d = *device;
    const Precision p = f.precision;
    d.require(p, "the field's precision");
    std::vector<cl_int> st;
    std::vector<double> w;
    for (std::size_t a = 0; a < 3; ++a) {
        const kernels::GradientAxis ax = kernels::gradient_axis(g.dims[a], g.spacing[a], order, sign);
        for (std::size_t q = 0; q < g.dims[a]; ++q) {
            const kernels::GradientStencil& s = ax.at.empty() ? kernels::GradientStencil{} : ax.at[q];
            st.push_back(s.count);
            for (int t = 0; t < 4; ++t) st.push_back(s.terms[static_cast<std::size_t>(t)].a);
            for (int t = 0; t < 4; ++t) st.push_back(s.terms[static_cast<std::size_t>(t)].b);
            for (int t = 0; t < 4; ++t) w.push_back(s.terms[static_cast<std::size_t>(t)].w);
        }
    }
    auto lock = d.lock();
    Buffer stb(d, st.size() * sizeof(cl_int), "the gradient stencils");
    d.write(stb, st.data(), st.size() * sizeof(cl_int));
    const bool fp64 = d.info().fp64;
    Buffer wb(d, w.size() * (fp64 ? sizeof(double) : sizeof(float)), "the gradient weights");
    if (fp64) {
        d.write(wb, w.data(), w.size() * sizeof(double));
    } else {
        std::vector<float> wf(w.begin(), w.end());
        d.write(wb, wf.data(), wf.size() * sizeof(float));
    }
    const std::size_t n = g.size(), bytes = n * (p == Precision::Float32 ? sizeof(float) : sizeof(double));
    std::array<Buffer, 3> out{Buffer(d, bytes, "a gradient component"),
                                      Buffer(d, bytes, "a gradient component"),
                                      Buffer(d, bytes, "a gradient component")};
    Kernel k(d, d.program("gradient", cl_source::kGradient, d.real_options(p)), "gradient");
    k.arg(*f.buffer).arg(out[0]).arg(out[1]).arg(out[2]).arg(stb).arg(wb);
    k.arg(cl_ulong(g.dims[0])).arg(cl_ulong(g.dims[1])).arg(cl_ulong(g.dims[2]));
    k.enqueue(n);
    d.finish();
    std::array<std::shared_ptr<const DeviceSamples>, 3> comps;
    for (std::size_t c = 0; c < 3; ++c) comps[c] = keep_on_device(device, std::move(out[c]), n, p);
    return comps;
}

}  // namespace pf::opencl
