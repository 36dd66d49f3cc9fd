// Downsample: a coarser copy of a scalar field, k = factor per axis, e.g. for a quick preview or
// to fit a memory budget. Output dims are ceil(n / k); spacing becomes spacing * k; precision,
// name and unit are kept. A factor larger than an axis acts as the axis length (one sample).
// method=stride keeps samples 0, k, 2k, ... (origin unchanged). method=average averages each
// k0 x k1 x k2 block (sums in double); output sample i sits at origin + ((k-1)/2 + i*k) * spacing,
// the centre of a full block. A partial block at the upper end averages the m < k samples it has,
// and its position is then (k-m)/2 input spacings above their centre (kept on the uniform lattice).
// NaN/Inf: a block's average follows IEEE arithmetic (any NaN gives NaN, Inf gives +-Inf) unless
// ignore_nonfinite, which averages the finite samples only (a block with none gives NaN).
// Cost: one parallel pass over the input (average) or over the output (stride).
// Related: Crop (a box at full resolution).
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>

#include "core/node_type.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kFactor = "factor";
constexpr const char* kMethod = "method";
constexpr const char* kStride = "stride";
constexpr const char* kAverage = "average";
// Whether each option averages the block (true) or keeps its first sample.
const Choices<bool> kMethods{{kStride, false}, {kAverage, true}};
constexpr const char* kIgnoreNonfinite = "ignore_nonfinite";

void describe(ComputeContext& ctx);

NodeDecl declare() {
    NodeDecl d;
    d.type = "Downsample";
    d.label = "Downsample";
    d.category = "Filters";
    d.doc = "Coarser sampling of a scalar field by an integer factor per axis, by striding or block averages.";
    d.inputs = {port(kField, ValueType::ScalarField3D, "field to downsample")};
    d.outputs = {port(kField, ValueType::ScalarField3D, "the downsampled field, same precision")};
    d.params = {
        int3_param(kFactor, {2, 2, 2}, 1, std::nullopt, "samples per output sample along x, y, z"),
        enum_param(kMethod, kAverage, kMethods,
                   "stride: every k-th sample; average: mean of each block (partial blocks at the end too)"),
        bool_param(kIgnoreNonfinite, false,
                   "average: leave NaN/Inf samples out of a block's mean (a block with none gives NaN)"),
    };
    // No request hook: blocks are anchored at the input's first sample, so it asks for all of it.
    d.describe = describe;
    return d;
}

}  // namespace

namespace {  // the kernel, file-local: nothing outside this node uses it

// The output lattice; factors are clamped to [1, n] per axis.
Grid3 downsampled_grid(const Grid3& g, Dims3& k, bool average) {
    Grid3 out;
    for (std::size_t a = 0; a < 3; ++a) {
        k[a] = std::clamp<std::size_t>(k[a], 1, std::max<std::size_t>(g.dims[a], 1));
        out.dims[a] = (g.dims[a] + k[a] - 1) / k[a];
        out.spacing[a] = g.spacing[a] * static_cast<double>(k[a]);
        out.origin[a] = g.origin[a] + (average ? 0.5 * static_cast<double>(k[a] - 1) * g.spacing[a] : 0.0);
    }
    return out;
}

// Mean of the block [lo, hi) (per axis); over its finite samples only when ignore_nonfinite.
template <class T>
double block_mean(const SampleArray<T>& src, const Grid3& g, const Dims3& lo, const Dims3& hi, bool ignore_nonfinite) {
    double sum = 0, cnt = 0;
    for (std::size_t i = lo[0]; i < hi[0]; ++i)
        for (std::size_t j = lo[1]; j < hi[1]; ++j)
            for (const T* p = &src[g.index(i, j, lo[2])], *e = p + (hi[2] - lo[2]); p != e; ++p)
                if (!ignore_nonfinite || std::isfinite(*p)) sum += static_cast<double>(*p), cnt += 1;
    if (cnt == 0) return std::numeric_limits<double>::quiet_NaN();
    if (std::isfinite(sum)) return sum / cnt;
    double scaled = 0;  // the sum overflowed (float64 near its limit) or holds Inf/NaN: sum v / cnt
    for (std::size_t i = lo[0]; i < hi[0]; ++i)
        for (std::size_t j = lo[1]; j < hi[1]; ++j)
            for (const T* p = &src[g.index(i, j, lo[2])], *e = p + (hi[2] - lo[2]); p != e; ++p)
                if (!ignore_nonfinite || std::isfinite(*p)) scaled += static_cast<double>(*p) / cnt;
    return scaled;
}

template <class T>
std::vector<T> downsample(const SampleArray<T>& src, const Grid3& g, const Grid3& out, const Dims3& k, bool average,
                          bool ignore_nonfinite, const std::function<bool()>& cancelled) {
    std::vector<T> dst(out.size());
    tbb::parallel_for(tbb::blocked_range2d<std::size_t>(0, out.dims[0], 0, out.dims[1]), [&](const auto& r) {
        for (std::size_t i = r.rows().begin(); i != r.rows().end() && !cancelled(); ++i)
            for (std::size_t j = r.cols().begin(); j != r.cols().end(); ++j)
                for (std::size_t l = 0; l < out.dims[2]; ++l) {
                    const Dims3 lo{i * k[0], j * k[1], l * k[2]};
                    if (!average) {
                        dst[out.index(i, j, l)] = src[g.index(lo[0], lo[1], lo[2])];
                        continue;
                    }
                    const Dims3 hi{std::min(lo[0] + k[0], g.dims[0]), std::min(lo[1] + k[1], g.dims[1]),
                                   std::min(lo[2] + k[2], g.dims[2])};
                    dst[out.index(i, j, l)] = static_cast<T>(block_mean(src, g, lo, hi, ignore_nonfinite));
                }
    });
    return dst;
}

}  // namespace

namespace {

Dims3 factors(const ComputeContext& ctx) {
    const Int3 f = ctx.int3(kFactor);
    return {static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]), static_cast<std::size_t>(f[2])};
}

void describe(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldInfo out = *in;
    Dims3 k = factors(ctx);
    out.grid = downsampled_grid(in->grid, k, ctx.choice(kMethod, kMethods));
    ctx.set_output_info(kField, out);
}

void compute(ComputeContext& ctx) {
    auto field = ctx.input<ScalarField3D>(kField);
    const Int3 f = ctx.int3(kFactor);
    Dims3 k{static_cast<std::size_t>(f[0]), static_cast<std::size_t>(f[1]), static_cast<std::size_t>(f[2])};
    const bool average = ctx.choice(kMethod, kMethods);
    const Grid3 out = downsampled_grid(field->grid(), k, average);
    SampleBuffer samples = field->visit([&](const auto& src) -> SampleBuffer {
        return downsample(src, field->grid(), out, k, average, ctx.boolean(kIgnoreNonfinite),
                                   [&] { return ctx.cancelled(); });
    });
    ctx.check_cancelled();
    auto result = std::make_shared<ScalarField3D>(out, std::move(samples), field->name(), field->unit());
    result->set_metadata(field->metadata());  // same quantity: keeps its dimension
    ctx.set_output(kField, std::shared_ptr<const ScalarField3D>(std::move(result)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(Downsample, pf::declare, pf::compute)
