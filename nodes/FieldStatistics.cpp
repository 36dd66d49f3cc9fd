// FieldStatistics: summary numbers of a scalar field (min, max, mean, population std, median,
// two percentiles, a robust magnitude |v| percentile, counts) and a histogram, e.g. to pick an
// iso-value or a colour range. NaN/Inf samples are left out of every statistic, counted and
// reported in one warning; a field without a finite sample is an error.
// Percentiles are exact, numpy's default 'linear' method: with the n finite values sorted,
// p% is a[h] interpolated linearly between a[floor(h)] and a[floor(h)+1], h = p/100 * (n-1).
// Mean/std: per-chunk two-pass sums in double of values scaled by a power of two near 1/max|v|
// and shifted by min, merged in chunk order (Chan et al.): 1e-300..1e300 neither overflow nor
// underflow, and the results do not depend on the thread count.
// Cost: two parallel passes over the field, a copy of the finite samples (4 or 8 bytes each), and
// per percentile set two parallel passes over the copy plus std::nth_element on the few % of it
// that a sample brackets around each rank (on the whole copy if the sample misleads).
// Knobs: low/high_percentile; bins (1..1e6, at most 64 MiB of partial counts); histogram_range:
// percentiles = [low, high], values outside counted in below/above, or minmax = [min, max].
// A zero-width range is widened to v +- |v|/2 (+-0.5 when v = 0): the values land mid-range.
// MPI runs: every rank summarises the rows it owns and the ranks combine their counts, sums and
// percentile brackets into the whole field's exact statistics (field_statistics_ranks.hpp), the
// same numbers on every rank; no rank gathers the field.
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "core/memory_plan.hpp"
#include "core/node_type.hpp"
#include "core/slabs.hpp"
#include "kernels/statistics/field_statistics.hpp"
#include "kernels/statistics/field_statistics_ranks.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kMin = "min";
constexpr const char* kMax = "max";
constexpr const char* kMean = "mean";
constexpr const char* kStd = "std";
constexpr const char* kMedian = "median";
constexpr const char* kLow = "low";
constexpr const char* kHigh = "high";
constexpr const char* kAbsHigh = "abs_high";
constexpr const char* kCount = "count";
constexpr const char* kNonfinite = "nonfinite_count";
constexpr const char* kHistogram = "histogram";
constexpr const char* kLowPercentile = "low_percentile";
constexpr const char* kHighPercentile = "high_percentile";
constexpr const char* kBins = "bins";
constexpr const char* kHistogramRange = "histogram_range";
constexpr const char* kRangePercentiles = "percentiles";
constexpr const char* kRangeMinMax = "minmax";
// Whether the histogram spans the finite min..max (true) or the percentiles.
const Choices<bool> kHistogramRanges{{kRangePercentiles, false}, {kRangeMinMax, true}};

// A copy of the samples when some are not finite (errs high: all finite are read in place). On
// several ranks no copy: the passes read the rank's own rows in place.
MemoryNeed memory_need(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) throw std::runtime_error("the field's grid is unknown");
    MemoryNeed need;
    need.outputs = std::uint64_t{0};
    if (ctx.communicator().distributed()) {
        need.what = "the rank's own rows are read in place";
        return need;
    }
    need.working = field_bytes(*in);
    need.what = "a copy of the finite samples when some are not finite";
    return need;
}

NodeDecl declare() {
    NodeDecl d;
    d.type = "FieldStatistics";
    d.label = "Field statistics";
    d.category = "Analysis";
    d.doc = "Min, max, mean, std, median, percentiles, counts and a histogram of a scalar field's finite samples.";
    d.inputs = {port(kField, ValueType::ScalarField3D, "field to summarise")};
    d.outputs = {
        port(kMin, ValueType::Number, "smallest finite sample (field's unit)"),
        port(kMax, ValueType::Number, "largest finite sample (field's unit)"),
        port(kMean, ValueType::Number, "mean of the finite samples (field's unit)"),
        port(kStd, ValueType::Number, "population standard deviation of the finite samples (field's unit)"),
        port(kMedian, ValueType::Number, "50th percentile (numpy 'linear')"),
        port(kLow, ValueType::Number, "low_percentile percentile of the values"),
        port(kHigh, ValueType::Number, "high_percentile percentile of the values"),
        port(kAbsHigh, ValueType::Number, "high_percentile percentile of |value|: a robust magnitude scale"),
        port(kCount, ValueType::Integer, "number of finite samples"),
        port(kNonfinite, ValueType::Integer, "number of NaN or Inf samples (left out of everything)"),
        port(kHistogram, ValueType::Histogram, "counts of the finite samples in equal bins"),
    };
    d.params = {
        number_param(kLowPercentile, 1.0, 0.0, 100.0, "%",
                     "percentile reported as 'low' (and the histogram's lower end)"),
        number_param(kHighPercentile, 99.0, 0.0, 100.0, "%",
                     "percentile reported as 'high' and 'abs_high' (and the histogram's upper end)"),
        integer_param(kBins, 256, 1, 1e6, "number of histogram bins"),
        enum_param(kHistogramRange, kRangePercentiles, kHistogramRanges,
                   "histogram range: [low, high] (outliers in below/above) or [min, max]"),
    };
    d.memory = memory_need;
    d.distribution = Distribution::Collective;
    return d;
}

}  // namespace

namespace {

// Rows r of a field as a field that views its samples: the statistics only read them, and a
// rank's rows are most of its piece (a copy would double the node's memory).
std::shared_ptr<const ScalarField3D> row_view(const std::shared_ptr<const ScalarField3D>& f, RowRange r) {
    if (r.begin == 0 && r.count == f->grid().dims[0]) return f;
    Grid3 g = f->grid();
    const std::size_t plane = g.dims[1] * g.dims[2];
    g.dims[0] = r.count;
    g.origin[0] += static_cast<double>(r.begin) * g.spacing[0];
    SampleBuffer rows = f->visit([&](const auto& all) -> SampleBuffer {
        using T = typename std::decay_t<decltype(all)>::value_type;
        // Never written: the view lives inside a const field. The owner handle keeps f alive.
        T* first = const_cast<T*>(all.data()) + r.begin * plane;
        return SampleArray<T>::external(first, r.count * plane, std::shared_ptr<void>(f, first));
    });
    return std::make_shared<const ScalarField3D>(g, std::move(rows), f->name(), f->unit());
}

std::string voxel_text(const Grid3& g, std::size_t index) {
    const std::size_t i = index / (g.dims[1] * g.dims[2]), j = index / g.dims[2] % g.dims[1], k = index % g.dims[2];
    return "(" + std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) + ")";
}

void compute(ComputeContext& ctx) {
    auto field = ctx.input<ScalarField3D>(kField);
    const kernels::StatsOptions opt{ctx.number(kLowPercentile), ctx.number(kHighPercentile),
                                    static_cast<std::size_t>(ctx.integer(kBins)),
                                    ctx.choice(kHistogramRange, kHistogramRanges)};
    if (opt.low_percentile > opt.high_percentile)
        throw ctx.error(ErrorCode::BadParameter, kLowPercentile,
                        "low_percentile " + plain_to_string(opt.low_percentile) + " exceeds high_percentile " +
                            plain_to_string(opt.high_percentile));
    const Communicator& comm = ctx.communicator();
    kernels::FieldStats st;
    Grid3 whole = field->grid();
    if (comm.distributed()) {
        // Each sample counted once: the piece may hold ghost rows another consumer asked for.
        const FieldInfo* info = ctx.input_info(kField);
        if (!info) throw std::logic_error("a distributed FieldStatistics without the field's grid");
        whole = info->grid;
        const auto own = row_view(field, owned_rows(field->grid(), whole, comm.rank(), comm.size()));
        // Progress only: a cancel must not stop one rank inside a collective step (the executor
        // cancels MPI runs between nodes).
        st = kernels::field_statistics_on_ranks(*own, opt, comm, {[&](double f) { ctx.progress(f); }, {}});
    } else {
        const kernels::Progress ph{[&](double f) { ctx.progress(f); }, [&] { return ctx.cancelled(); }};
        st = kernels::field_statistics(*field, opt, ph);
        ctx.check_cancelled();
    }
    // From here on every rank has the same numbers, so the same error or outputs.
    const std::uint64_t bad = st.nan_count + st.inf_count;
    if (st.count == 0)
        throw ctx.error(ErrorCode::BadInput, kField,
                        bad ? "no finite sample: all " + std::to_string(bad) + " are NaN or Inf"
                            : "the field has no samples");
    if (bad > 0 && comm.rank() == 0)
        ctx.warn(std::to_string(bad) + " of " + std::to_string(whole.size()) + " samples are NaN or Inf (" +
                 std::to_string(st.nan_count) + " NaN, " + std::to_string(st.inf_count) +
                 " Inf) and left out of every statistic; first at voxel " + voxel_text(whole, st.first_nonfinite));
    st.histogram.unit = field->unit();
    using Out = std::pair<const char*, double>;
    for (auto [key, x] : {Out{kMin, st.min}, Out{kMax, st.max}, Out{kMean, st.mean}, Out{kStd, st.std},
                          Out{kMedian, st.median}, Out{kLow, st.low}, Out{kHigh, st.high}, Out{kAbsHigh, st.abs_high}})
        ctx.set_output(key, x);
    ctx.set_output(kCount, static_cast<std::int64_t>(st.count));
    ctx.set_output(kNonfinite, static_cast<std::int64_t>(bad));
    ctx.set_output(kHistogram, std::make_shared<const Histogram>(std::move(st.histogram)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(FieldStatistics, pf::declare, pf::compute)
