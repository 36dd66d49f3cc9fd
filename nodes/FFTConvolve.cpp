// FFTConvolve: the linear (non-periodic) convolution of a field f with a kernel g by FFT,
// result(i) = sum_j f(j) g(i - j + c), c = floor(N_g / 2) per axis: the kernel's centre is its
// sample floor(N_g/2), so an odd symmetric kernel leaves features in place. Discrete sum: no
// cell-volume factor (multiply the kernel by dV for an integral). The result is on f's grid.
// Algorithm: zero padding per axis to the smallest 7-smooth size >= N_f + N_g - 1 (so no wrap-
// around), real-to-complex FFTW transforms (plans cached, FFTW threads on TBB), both inputs
// scaled by powers of two so float32 never overflows. The kernel's spectrum is kept in the run's
// cache (under --cache-mb, keyed by its samples' hash, dims and padded size) while kernel and grid
// stay the same.
// Accuracy: float64 ~1e-15, float32 ~1e-6 relative to max |result| (tests, vs a direct sum).
// Cost: ~2 (3 without the cached kernel) real 3D FFTs of the padded size. Related:
// PotentialFromDensity (the Coulomb kernel, pruned transforms). backend=opencl: VkFFT transforms and
// our complex multiply on an OpenCL device (backends/opencl/cl_spectral.cpp), the result left
// there; equal to the CPU to 2e-5 (float32) / 1e-12 (float64) of max |result|.
#include <cmath>
#include <complex>
#include <cstring>
#include <stdexcept>
#include <string>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include "core/node_type.hpp"
#include "kernels/fft/fft.hpp"
#include "backends/opencl/cl_spectral.hpp"
#include "nodes/common/opencl_node.hpp"
#include "kernels/poisson/poisson.hpp"
#include "nodes/common/sample_precision.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kKernel = "kernel";
constexpr const char* kResult = "result";
constexpr const char* kPrecision = "precision";
constexpr const char* kFftEffort = "fft_effort";

// The result is on the field's grid, in the transform's precision.
void describe(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldInfo out = *in;
    out.precision = ctx.choice(kPrecision, node::kSamplePrecisions);
    out.dimension.reset();  // the kernel's dimension multiplies it, unknown here
    ctx.set_output_info(kResult, out);
}

// The field's and the kernel's padded spectra (the kernel's is cached afterwards), the result.
MemoryNeed memory_need(ComputeContext& ctx) {
    const FieldInfo* f = ctx.input_info(kField);
    const FieldInfo* g = ctx.input_info(kKernel);
    if (!f || !g) throw std::runtime_error("an input's grid is unknown");
    const std::uint64_t t = ctx.choice(kPrecision, node::kSamplePrecisions) == Precision::Float32 ? 4 : 8;
    Dims3 m;
    for (std::size_t a = 0; a < 3; ++a) m[a] = fft::good_size(f->grid.dims[a] + g->grid.dims[a] - 1);
    MemoryNeed need;
    need.outputs = f->grid.size() * t;
    need.working = 2 * (m[0] * m[1] * (m[2] / 2 + 1)) * 2 * t;
    need.what = "two padded spectra " + std::to_string(m[0]) + " x " + std::to_string(m[1]) + " x " +
                std::to_string(m[2] / 2 + 1) + " (complex)";
    return need;
}

NodeDecl declare() {
    NodeDecl d;
    d.type = "FFTConvolve";
    d.label = "FFT convolve";
    d.category = "Filters";
    d.doc = "Linear (zero-padded, non-periodic) convolution of a scalar field with a kernel field by FFT.";
    d.inputs = {port(kField, ValueType::ScalarField3D, "field to convolve"),
                port(kKernel, ValueType::ScalarField3D, "kernel, centred at its sample floor(n/2) per axis")};
    d.outputs = {port(kResult, ValueType::ScalarField3D, "sum_j field(j) kernel(i - j + centre), on the field's grid")};
    d.params = {
        enum_param(kPrecision, "float64", node::kSamplePrecisions,
                   "transform precision and output storage: float32 ~2x faster, relative error ~1e-6"),
        enum_param(kFftEffort, "estimate", {"estimate", "measure"},
                   "FFTW planning: estimate (instant) or measure (faster transforms, slow first plan, kept as wisdom)"),
        opencl::backend_param(),
        opencl::device_param(),
    };
    d.describe = describe;
    d.memory = memory_need;
    return d;
}

}  // namespace

namespace {  // the kernel, file-local: nothing outside this node uses it

using std::size_t;

struct Padded {
    Dims3 m;
    size_t hh;
    size_t complex_size() const { return m[0] * m[1] * hh; }
};

// Loads f * 2^-e into the real view of an in-place r2c array (zero padded) and transforms it.
template <class T>
fft::Buffer<std::complex<T>> forward(const ScalarField3D& f, const Padded& p, double scale, fft::Effort effort) {
    using C = std::complex<T>;
    fft::Buffer<C> buf(p.complex_size());
    T* R = reinterpret_cast<T*>(buf.data());
    const auto P = [](size_t v) { return static_cast<std::ptrdiff_t>(v); };
    const Dims3& m = p.m;
    auto plan = fft::plan<T>({fft::Kind::R2C,
                              {{P(m[0]), P(m[1] * 2 * p.hh), P(m[1] * p.hh)}, {P(m[1]), P(2 * p.hh), P(p.hh)}, {P(m[2]), 1, 1}},
                              {}, effort, 0},
                             R, buf.data());
    const Grid3& g = f.grid();
    f.visit([&](const auto& src) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, m[0]), [&](const auto& r) {
            for (size_t i = r.begin(); i != r.end(); ++i)
                for (size_t j = 0; j < m[1]; ++j) {
                    T* row = R + (i * m[1] + j) * 2 * p.hh;
                    size_t k = 0;
                    if (i < g.dims[0] && j < g.dims[1])
                        for (const auto* in = &src[g.index(i, j, 0)]; k < g.dims[2]; ++k)
                            row[k] = std::isfinite(in[k]) ? static_cast<T>(static_cast<double>(in[k]) * scale) : T(0);
                    std::fill(row + k, row + 2 * p.hh, T(0));
                }
        });
    });
    plan.r2c(R, buf.data());
    return buf;
}

// The kernel's spectrum, kept in the run's cache (under --cache-mb; core/derived_store.hpp) under
// a key of its samples' FNV-1a hash, its dims, the padded size, the scale and the precision, so an
// unchanged kernel is transformed once however often the signal changes.
template <class T>
std::shared_ptr<const fft::Buffer<std::complex<T>>> kernel_spectrum(const ScalarField3D& g, const Padded& p,
                                                                     double scale, fft::Effort effort,
                                                                     DerivedStore* store) {
    using Spectrum = fft::Buffer<std::complex<T>>;
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the samples
    g.visit([&](const auto& v) {
        const auto* b = reinterpret_cast<const unsigned char*>(v.data());
        for (size_t i = 0, n = v.size() * sizeof(v[0]); i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    });
    std::uint64_t scale_bits = 0;
    std::memcpy(&scale_bits, &scale, sizeof scale_bits);
    std::string key = "fft-convolve-spectrum:" + std::to_string(sizeof(T)) + ":" + std::to_string(h) + ":" +
                      std::to_string(scale_bits);
    for (size_t a = 0; a < 3; ++a) key += ":" + std::to_string(g.grid().dims[a]) + "/" + std::to_string(p.m[a]);
    if (store)
        if (auto found = store->find<Spectrum>(key)) return found;
    auto spec = std::make_shared<const Spectrum>(forward<T>(g, p, scale, effort));
    if (store) store->keep_derived(key, spec, spec->size() * sizeof(std::complex<T>));
    return spec;
}

template <class T>
std::vector<T> fft_convolve(const ScalarField3D& f, const ScalarField3D& g, fft::Effort effort,
                            const std::function<void()>& check, DerivedStore* store) {
    const Dims3 nf = f.grid().dims, ng = g.grid().dims;
    Padded p;
    for (size_t a = 0; a < 3; ++a) p.m[a] = fft::good_size(nf[a] + ng[a] - 1);
    p.hh = p.m[2] / 2 + 1;
    const double mf = poisson::scan_samples(f).max_abs, mg = poisson::scan_samples(g).max_abs;
    std::vector<T> out(f.size(), T(0));
    if (mf == 0 || mg == 0) return out;
    const int ef = std::ilogb(mf), eg = std::ilogb(mg);
    auto F = forward<T>(f, p, std::ldexp(1.0, -ef), effort);
    check();
    auto G = kernel_spectrum<T>(g, p, std::ldexp(1.0, -eg), effort, store);
    check();
    std::complex<T>* A = F.data();
    const std::complex<T>* B = G->data();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, p.complex_size()), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) A[i] *= B[i];
    });
    const auto P = [](size_t v) { return static_cast<std::ptrdiff_t>(v); };
    const Dims3& m = p.m;
    T* R = reinterpret_cast<T*>(A);
    auto plan = fft::plan<T>({fft::Kind::C2R,
                              {{P(m[0]), P(m[1] * p.hh), P(m[1] * 2 * p.hh)}, {P(m[1]), P(p.hh), P(2 * p.hh)}, {P(m[2]), 1, 1}},
                              {}, fft::Effort::Estimate, 0},
                             A, R);  // estimate: a measure plan would overwrite the data
    plan.c2r(A, R);
    check();
    const double factor = std::ldexp(1.0, ef + eg) / (static_cast<double>(m[0]) * static_cast<double>(m[1]) * static_cast<double>(m[2]));
    const Grid3& fg = f.grid();
    const Dims3 c{ng[0] / 2, ng[1] / 2, ng[2] / 2};
    for (size_t i = 0; i < nf[0]; ++i)
        for (size_t j = 0; j < nf[1]; ++j) {
            const T* row = R + ((i + c[0]) * m[1] + j + c[1]) * 2 * p.hh + c[2];
            for (size_t k = 0; k < nf[2]; ++k) out[fg.index(i, j, k)] = static_cast<T>(static_cast<double>(row[k]) * factor);
        }
    return out;
}

}  // namespace

namespace {

void compute(ComputeContext& ctx) {
    auto f = ctx.input<ScalarField3D>(kField);
    auto g = ctx.input<ScalarField3D>(kKernel);
    for (const auto& [key, field] : {std::pair{kField, f.get()}, std::pair{kKernel, g.get()}})
        if (const auto s = poisson::scan_samples(*field); s.bad) {
            const Dims3& n = field->grid().dims;
            const size_t i = s.first_bad / (n[1] * n[2]), j = s.first_bad / n[2] % n[1], k = s.first_bad % n[2];
            throw ctx.error(ErrorCode::BadInput, key,
                            "non-finite sample (NaN or Inf) at voxel (" + std::to_string(i) + ", " + std::to_string(j) +
                                ", " + std::to_string(k) + ")");
        }
    const fft::Effort effort = fft::effort_from_name(ctx.string(kFftEffort));
    const auto check = [&] { ctx.check_cancelled(); };
    std::string unit = f->unit();
    if (!g->unit().empty()) unit = unit.empty() ? g->unit() : unit + " " + g->unit();
    if (auto device = opencl::choose_backend(ctx)) {
        const Precision p = ctx.choice(kPrecision, node::kSamplePrecisions);
        opencl::SpectralStats stats;
        auto samples = opencl::run_on_device(ctx, [&] { return opencl::convolve(device, *f, *g, p, check, &stats); });
        for (const std::size_t b : stats.uploads) ctx.note_copy_to_device(b);
        ctx.progress(1.0);
        ctx.set_output(kResult, std::make_shared<const ScalarField3D>(f->grid(), std::move(samples), f->name(), unit));
        return;
    }
    SampleBuffer out;
    if (ctx.choice(kPrecision, node::kSamplePrecisions) == Precision::Float32)
        out = fft_convolve<float>(*f, *g, effort, check, ctx.derived_store());
    else
        out = fft_convolve<double>(*f, *g, effort, check, ctx.derived_store());
    ctx.progress(1.0);
    ctx.set_output(kResult, std::make_shared<const ScalarField3D>(f->grid(), std::move(out), f->name(), unit));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(FFTConvolve, pf::declare, pf::compute)
