// Gradient: -grad f (negate, default: E = -grad V of a potential in V gives V/m) or grad f of a
// scalar field as a VectorField3D on the same grid, for field lines and |E| of a potential.
// Finite differences per axis with that axis's spacing: central of order 2 or 4 inside; at the
// edges one-sided of the same order (order 2: the 3-point formula; order 4: 5-point formulas on the
// first and last two samples). An axis too short for the stencil uses the highest order that
// fits (order 4 needs 5 samples, order 2 3; 2 samples: first-order difference; 1: derivative 0).
// Every stencil is a sum of w * (f[a] - f[b]): constants give exactly 0, linear fields are exact
// to round-off, order 2 is exact for quadratics and order 4 for quartics (edges included).
// Sums in double, rounded once to the input's precision. NaN/Inf propagate to the derivatives
// whose stencils hold them (not an error here). Knob: order; on 241 x 401 x 401 float32, 2 threads,
// order 2 takes 0.057 s and order 4 0.075 s, of which ~0.04 s is faulting in the 465 MB of output
// (bench/README.md "Gradient"). Parallel over x-slabs in 8 passes (progress, cancellation between).
// backend=opencl: the same stencil tables on an OpenCL device (kGradientSource), a field already on
// the device taken where it is and the result left there; equal to the CPU to 1e-14 relative.
#include <algorithm>
#include <cmath>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_invoke.h>

#include "core/node_type.hpp"
#include "core/sample_memory.hpp"
#include "nodes/support/opencl/cl_runtime.hpp"

namespace pf {
namespace {

void describe(ComputeContext& ctx);
void request_inputs(ComputeContext& ctx);

constexpr const char* kField = "field";
constexpr const char* kGradient = "gradient";
constexpr const char* kOrder = "order";
constexpr const char* kNegate = "negate";
constexpr const char* kOrder2 = "2";
constexpr const char* kOrder4 = "4";

NodeDecl declare() {
    NodeDecl d;
    d.type = "Gradient";
    d.label = "Gradient";
    d.category = "Analysis";
    d.doc = "-grad (or grad) of a scalar field by finite differences of order 2 or 4, e.g. E = -grad V.";
    d.inputs = {port(kField, ValueType::ScalarField3D, "scalar field, e.g. the potential V", "V")};
    d.outputs = {port(kGradient, ValueType::VectorField3D,
                      "-grad field (named E) or grad field (named grad_<name>), unit <unit>/m, same precision",
                      "V/m")};
    d.params = {
        enum_param(kOrder, kOrder2, {kOrder2, kOrder4},
                   "accuracy order of the differences: central inside, one-sided of the same order at the edges"),
        bool_param(kNegate, true, "output -grad field (the electric field of a potential) instead of grad field"),
        opencl::backend_param(),
        opencl::device_param(),
    };
    d.describe = [](ComputeContext& ctx) { describe(ctx); };
    d.request_inputs = [](ComputeContext& ctx) { request_inputs(ctx); };
    d.distribution = Distribution::Slabs;  // MPI runs: the ghost rows come with the request (request_inputs)
    return d;
}

}  // namespace

namespace kernels {

// One derivative at one position: sum over terms of w * (f[p + a] - f[p + b]) (offsets in samples).
struct GradientStencil {
    struct Term {
        int a = 0;
        int b = 0;
        double w = 0;
    };
    std::array<Term, 4> terms{};
    int count = 0;
};

// The stencil of every position along an axis of n samples, spacing h; weights include 1/h and sign.
struct GradientAxis {
    std::vector<GradientStencil> at;  // at[p], p in [0, n)
    int reach = 0;            // positions [reach, n - reach) use the interior stencil at[reach]
};

GradientAxis gradient_axis(std::size_t n, double h, int order, double sign) {
    GradientAxis s;
    s.at.resize(n);
    auto set = [&](std::size_t p, std::initializer_list<GradientStencil::Term> terms, double scale) {
        GradientStencil& st = s.at[p];
        for (const auto& t : terms) st.terms[static_cast<std::size_t>(st.count++)] = {t.a, t.b, sign * t.w / (scale * h)};
    };
    if (n < 2) return s;  // one sample: derivative 0
    if (n == 2) {
        set(0, {{1, 0, 1}}, 1);
        set(1, {{0, -1, 1}}, 1);
        s.reach = 1;
        return s;
    }
    if (order == 4 && n >= 5) {
        s.reach = 2;
        for (std::size_t p = 2; p + 2 < n; ++p) set(p, {{1, -1, 8}, {2, -2, -1}}, 12);
        set(0, {{1, 0, 48}, {2, 0, -36}, {3, 0, 16}, {4, 0, -3}}, 12);
        set(1, {{-1, 0, -3}, {1, 0, 18}, {2, 0, -6}, {3, 0, 1}}, 12);
        set(n - 2, {{1, 0, 3}, {-1, 0, -18}, {-2, 0, 6}, {-3, 0, -1}}, 12);
        set(n - 1, {{-1, 0, -48}, {-2, 0, 36}, {-3, 0, -16}, {-4, 0, 3}}, 12);
        return s;
    }
    s.reach = 1;
    for (std::size_t p = 1; p + 1 < n; ++p) set(p, {{1, -1, 1}}, 2);
    set(0, {{1, 0, 4}, {2, 0, -1}}, 2);
    set(n - 1, {{-1, 0, -4}, {-2, 0, 1}}, 2);
    return s;
}

// out[k] = sum_t w_t (f[k + a_t * stride] - f[k + b_t * stride]) for k in [0, len); N terms.
template <int N, class T>
void apply_stencil(const T* f, std::ptrdiff_t stride, const GradientStencil& s, T* __restrict out, std::size_t len) {
    const T* pa[N > 0 ? N : 1];
    const T* pb[N > 0 ? N : 1];
    double w[N > 0 ? N : 1];
    for (int t = 0; t < N; ++t) {
        pa[t] = f + s.terms[static_cast<std::size_t>(t)].a * stride;
        pb[t] = f + s.terms[static_cast<std::size_t>(t)].b * stride;
        w[t] = s.terms[static_cast<std::size_t>(t)].w;
    }
    for (std::size_t k = 0; k < len; ++k) {
        double acc = 0;
        for (int t = 0; t < N; ++t) acc += w[t] * (static_cast<double>(pa[t][k]) - static_cast<double>(pb[t][k]));
        out[k] = static_cast<T>(acc);
    }
}

template <class T>
void apply_stencil(const T* f, std::ptrdiff_t stride, const GradientStencil& s, T* __restrict out, std::size_t len) {
    switch (s.count) {
        case 0: std::fill(out, out + len, T(0)); break;
        case 1: apply_stencil<1>(f, stride, s, out, len); break;
        case 2: apply_stencil<2>(f, stride, s, out, len); break;
        case 3: apply_stencil<3>(f, stride, s, out, len); break;
        default: apply_stencil<4>(f, stride, s, out, len); break;
    }
}

// The three derivatives of the x-slabs [i0, i1), rows [j0, j1) into gx, gy, gz.
template <class T>
void gradient_block(const T* f, const Grid3& g, const std::array<GradientAxis, 3>& st, std::size_t i0,
                    std::size_t i1, std::size_t j0, std::size_t j1, std::array<T*, 3> out) {
    const std::size_t ny = g.dims[1], nz = g.dims[2];
    const auto sx = static_cast<std::ptrdiff_t>(ny * nz), sy = static_cast<std::ptrdiff_t>(nz);
    const auto rz = std::min<std::size_t>(static_cast<std::size_t>(st[2].reach), nz);
    for (std::size_t i = i0; i < i1; ++i)
        for (std::size_t j = j0; j < j1; ++j) {
            const std::size_t row = g.index(i, j, 0);
            apply_stencil(f + row, sx, st[0].at[i], out[0] + row, nz);
            apply_stencil(f + row, sy, st[1].at[j], out[1] + row, nz);
            for (std::size_t k = 0; k < rz; ++k) apply_stencil(f + row + k, 1, st[2].at[k], out[2] + row + k, 1);
            if (nz > 2 * rz) apply_stencil(f + row + rz, 1, st[2].at[rz], out[2] + row + rz, nz - 2 * rz);
            for (std::size_t k = std::max(nz - rz, rz); k < nz; ++k)
                apply_stencil(f + row + k, 1, st[2].at[k], out[2] + row + k, 1);
        }
}

// grad f (sign +1) or -grad f (sign -1) of `src` on grid g. Runs the slabs in `chunks` parallel
// passes; between passes, on the calling thread, calls between(fraction done), which may throw.
template <class T, class Between>
std::array<SampleArray<T>, 3> gradient(const SampleArray<T>& src, const Grid3& g, int order, double sign,
                                       std::size_t chunks, const Between& between) {
    between(0.0);
    std::array<GradientAxis, 3> st;
    for (std::size_t a = 0; a < 3; ++a) st[a] = gradient_axis(g.dims[a], g.spacing[a], order, sign);
    std::array<SampleArray<T>, 3> out;  // every sample is written below: no zero fill
    tbb::parallel_invoke([&] { out[0] = uninitialised_samples<T>(src.size()); },
                         [&] { out[1] = uninitialised_samples<T>(src.size()); },
                         [&] { out[2] = uninitialised_samples<T>(src.size()); });
    const std::size_t nx = g.dims[0], ny = g.dims[1];
    chunks = std::clamp<std::size_t>(chunks, 1, std::max<std::size_t>(nx, 1));
    for (std::size_t c = 0; c < chunks; ++c) {
        if (c > 0) between(static_cast<double>(c) / static_cast<double>(chunks));
        const std::size_t i0 = nx * c / chunks, i1 = nx * (c + 1) / chunks;
        tbb::parallel_for(tbb::blocked_range2d<std::size_t>(i0, i1, 1, 0, ny, 16), [&](const auto& r) {
            gradient_block(src.data(), g, st, r.rows().begin(), r.rows().end(), r.cols().begin(), r.cols().end(),
                           {out[0].data(), out[1].data(), out[2].data()});
        });
    }
    between(1.0);
    return out;
}

// The same stencils on an OpenCL device: one work-item per sample, the three derivatives from
// per-position stencil tables built on the host by gradient_axis (so both backends apply the same
// weights in the same order; sums in double where the device has it).
constexpr const char* kGradientSource = R"CLC(
#ifdef HAVE_FP64
typedef double acc_t;
#else
typedef float acc_t;
#endif
// st: per position of every axis (x positions, then y, then z) 9 ints: count, a[4], b[4]; w: 4 weights.
inline REAL derivative(__global const REAL* f, long at, long stride, __global const int* st, __global const acc_t* w,
                       ulong pos) {
    __global const int* s = st + 9 * pos;
    acc_t acc = 0;
    for (int t = 0; t < s[0]; ++t)
        acc += w[4 * pos + t] * ((acc_t)f[at + s[1 + t] * stride] - (acc_t)f[at + s[5 + t] * stride]);
    return (REAL)acc;
}
__kernel void gradient(__global const REAL* f, __global REAL* gx, __global REAL* gy, __global REAL* gz,
                       __global const int* st, __global const acc_t* w, ulong nx, ulong ny, ulong nz) {
    const ulong id = get_global_id(0);
    if (id >= nx * ny * nz) return;
    const ulong k = id % nz, j = (id / nz) % ny, i = id / (ny * nz);
    const long at = (long)id;
    gx[id] = derivative(f, at, (long)(ny * nz), st, w, i);
    gy[id] = derivative(f, at, (long)nz, st, w, nx + j);
    gz[id] = derivative(f, at, 1, st, w, nx + ny + k);
}
)CLC";

// -grad (sign -1) or grad of a field on `device`; the components stay there.
std::array<std::shared_ptr<const DeviceSamples>, 3> gradient_on_device(const std::shared_ptr<opencl::Device>& device,
                                                                        const opencl::DeviceArray& f, const Grid3& g,
                                                                        int order, double sign) {
    opencl::Device& d = *device;
    const Precision p = f.precision;
    d.require(p, "the field's precision");
    std::vector<cl_int> st;
    std::vector<double> w;
    for (std::size_t a = 0; a < 3; ++a) {
        const GradientAxis ax = gradient_axis(g.dims[a], g.spacing[a], order, sign);
        for (std::size_t q = 0; q < g.dims[a]; ++q) {
            const GradientStencil& s = ax.at.empty() ? GradientStencil{} : ax.at[q];
            st.push_back(s.count);
            for (int t = 0; t < 4; ++t) st.push_back(s.terms[static_cast<std::size_t>(t)].a);
            for (int t = 0; t < 4; ++t) st.push_back(s.terms[static_cast<std::size_t>(t)].b);
            for (int t = 0; t < 4; ++t) w.push_back(s.terms[static_cast<std::size_t>(t)].w);
        }
    }
    auto lock = d.lock();
    opencl::Buffer stb(d, st.size() * sizeof(cl_int), "the gradient stencils");
    d.write(stb, st.data(), st.size() * sizeof(cl_int));
    const bool fp64 = d.info().fp64;
    opencl::Buffer wb(d, w.size() * (fp64 ? sizeof(double) : sizeof(float)), "the gradient weights");
    if (fp64) {
        d.write(wb, w.data(), w.size() * sizeof(double));
    } else {
        std::vector<float> wf(w.begin(), w.end());
        d.write(wb, wf.data(), wf.size() * sizeof(float));
    }
    const std::size_t n = g.size(), bytes = n * (p == Precision::Float32 ? sizeof(float) : sizeof(double));
    std::array<opencl::Buffer, 3> out{opencl::Buffer(d, bytes, "a gradient component"),
                                      opencl::Buffer(d, bytes, "a gradient component"),
                                      opencl::Buffer(d, bytes, "a gradient component")};
    opencl::Kernel k(d, d.program("gradient", kGradientSource, d.real_options(p)), "gradient");
    k.arg(*f.buffer).arg(out[0]).arg(out[1]).arg(out[2]).arg(stb).arg(wb);
    k.arg(cl_ulong(g.dims[0])).arg(cl_ulong(g.dims[1])).arg(cl_ulong(g.dims[2]));
    k.enqueue(n);
    d.finish();
    std::array<std::shared_ptr<const DeviceSamples>, 3> comps;
    for (std::size_t c = 0; c < 3; ++c) comps[c] = opencl::keep_on_device(device, std::move(out[c]), n, p);
    return comps;
}

// "V" -> "V/m", "" -> "1/m", "C/m^3" -> "C/m^3/m".
std::string gradient_unit(const std::string& unit) { return (unit.empty() ? std::string("1") : unit) + "/m"; }

}  // namespace kernels

namespace {

// The same grid, three components.
void describe(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldInfo out = *in;
    out.vector = true;
    out.name = ctx.boolean(kNegate) ? "E" : "grad_" + in->name;
    out.unit = kernels::gradient_unit(in->unit);
    if (out.dimension) out.dimension = out.dimension->over(dimension::length());
    ctx.set_output_info(kGradient, out);
}

// The box asked for plus the stencil's reach (ghost cells: order / 2 samples at the spacing it
// will be read at), so that every sample asked for gets the interior stencil it gets on the whole
// field and the same value; the resolution passes through.
void request_inputs(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldRequest r = ctx.request();
    const double reach = ctx.string(kOrder) == kOrder4 ? 2.0 : 1.0;
    Vec3 margin{};
    for (std::size_t a = 0; a < 3; ++a) {
        const double h = std::abs(in->grid.spacing[a]);
        margin[a] = reach * std::max(h, h * std::floor(r.max_spacing[a] / h + 1e-6));
    }
    r.box = r.box.grown(margin);
    ctx.request_input(kField, r);
}

void compute(ComputeContext& ctx) {
    const int order = ctx.string(kOrder) == kOrder4 ? 4 : 2;
    const bool negate = ctx.boolean(kNegate);
    const std::string name = negate ? "E" : "grad_" + ctx.device_input<ScalarField3D>(kField)->name();
    if (auto device = opencl::choose_backend(ctx)) {
        auto field = ctx.device_input<ScalarField3D>(kField);  // where it is: on_device reuses or uploads
        auto comps = opencl::run_on_device(ctx, [&] {
            return kernels::gradient_on_device(device, opencl::on_device(*device, *field, ctx), field->grid(), order,
                                               negate ? -1.0 : 1.0);
        });
        auto gradient = std::make_shared<VectorField3D>(field->grid(), std::move(comps), name,
                                                        kernels::gradient_unit(field->unit()));
        FieldMetadata meta = field->metadata();
        if (meta.dimension) meta.dimension = meta.dimension->over(dimension::length());
        gradient->set_metadata(std::move(meta));
        ctx.progress(1.0);
        ctx.set_output(kGradient, std::shared_ptr<const VectorField3D>(std::move(gradient)));
        return;
    }
    auto field = ctx.input<ScalarField3D>(kField);
    auto between = [&](double done) {
        ctx.check_cancelled();
        ctx.progress(done);
    };
    std::array<SampleBuffer, 3> comps = field->visit([&](const auto& src) {
        auto g = kernels::gradient(src, field->grid(), order, negate ? -1.0 : 1.0, 8, between);
        return std::array<SampleBuffer, 3>{std::move(g[0]), std::move(g[1]), std::move(g[2])};
    });
    auto gradient = std::make_shared<VectorField3D>(field->grid(), std::move(comps), name,
                                                    kernels::gradient_unit(field->unit()));
    FieldMetadata meta = field->metadata();  // keeps e.g. the openPMD iteration it came from
    if (meta.dimension) meta.dimension = meta.dimension->over(dimension::length());
    gradient->set_metadata(std::move(meta));
    ctx.set_output(kGradient, std::shared_ptr<const VectorField3D>(std::move(gradient)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(Gradient, pf::declare, pf::compute)
