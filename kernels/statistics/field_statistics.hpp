// Exact statistics of a scalar field's finite samples, shared by FieldStatistics and the render
// defaults (value range from robust percentiles). Method and cost: see nodes/FieldStatistics.cpp.
// Percentiles are exact, numpy's default 'linear' method.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "core/data_types.hpp"
#include "kernels/common/progress.hpp"

namespace pf::kernels {

struct StatsOptions {
    double low_percentile = 1.0;
    double high_percentile = 99.0;
    std::size_t bins = 256;
    bool minmax_range = false;
};

struct FieldStats {
    double min = 0, max = 0, mean = 0, std = 0, median = 0, low = 0, high = 0, abs_high = 0;
    std::uint64_t count = 0, nan_count = 0, inf_count = 0;
    std::size_t first_nonfinite = 0;  // linear index; meaningful when nan_count + inf_count > 0
    Histogram histogram;
};

// Called from the calling thread between phases with the fraction done; may throw to stop.
// `cancelled` is polled from worker threads to skip remaining work early.
FieldStats field_statistics(const ScalarField3D& field, const StatsOptions& opt, const Progress& ph);

// What field_percentiles() ranks: the finite values, their |v|, |v| of the finite non-zero values,
// or the finite positive values.
enum class PercentileOf { Value, Magnitude, NonzeroMagnitude, Positive };
// Exact percentiles (numpy 'linear', p in [0,100]) of one kind of the finite samples; one entry
// per p; empty when no sample qualifies. The samples are read in place (no copy of them).
std::vector<double> field_percentiles(const ScalarField3D& field, PercentileOf what, const std::vector<double>& ps,
                                      const Progress& ph);

struct PercentileQuery {
    PercentileOf of;
    std::vector<double> ps;
};
// Several queries at once, in two passes over the samples for all of them: one result per query,
// as field_percentiles(field, of, ps, ph) would give it.
std::vector<std::vector<double>> field_percentiles(const ScalarField3D& field, const std::vector<PercentileQuery>& queries,
                                                   const Progress& ph);

// ---- The steps field_statistics() is made of, shared with field_statistics_on_ranks()
// (field_statistics_ranks.hpp) so that a field cut into pieces gets the same arithmetic.

// Counts, min, max and max|v| of the finite samples.
struct SampleScan {
    std::uint64_t count = 0, nan_count = 0, inf_count = 0;
    std::size_t first_nonfinite = std::numeric_limits<std::size_t>::max();  // linear index; max: none
    double min = std::numeric_limits<double>::infinity(), max = -std::numeric_limits<double>::infinity(), max_abs = 0;
};
SampleScan scan_samples(const ScalarField3D& field, const Progress& ph);

// Count, mean and sum of squared deviations of the finite values v * scale - shift (scale: a power
// of two near 1 / max|v| from moment_scale(); shift: min * scale), so that 1e-300..1e300 neither
// overflow nor underflow.
struct Moments {
    double count = 0, mean = 0, m2 = 0;
};
double moment_scale(double max_abs);
// Adds a set of `count` values of that mean and m2 to `m` (Chan et al.); nothing when count is 0.
void merge_moments(Moments& m, double count, double mean, double m2);
// Per 64 Ki-sample chunk of the field's storage, merged in chunk order: field_statistics()'s sums.
Moments finite_moments(const ScalarField3D& field, double scale, double shift, const Progress& ph);
// st.mean (clamped to [st.min, st.max]) and st.std (population) from the moments of all samples.
void set_mean_and_std(FieldStats& st, const Moments& m, double scale, double shift);

// numpy 'linear' percentiles from order statistics: the ranks (sorted, unique, 0-based) that the
// percentiles ps of n values need, and the percentiles from the values at those ranks (in the same order).
std::vector<std::size_t> percentile_ranks(const std::vector<double>& ps, std::size_t n);
std::vector<double> percentiles_from_ranks(const std::vector<double>& ps, std::size_t n,
                                           const std::vector<std::size_t>& ranks, const std::vector<double>& values);

// The histogram field_statistics() makes over [lo, hi] (widened when empty), of the field's finite
// samples only (NaN and Inf skipped).
Histogram finite_histogram(const ScalarField3D& field, double lo, double hi, std::size_t bins, const Progress& ph);

namespace detail {
// The key a PercentileOf ranks, with every sample it leaves out mapped to -inf (below every kept
// key). f(key) gets a functor T -> T.
template <class T, class F>
decltype(auto) with_key(PercentileOf of, F&& f) {
    constexpr T out = -std::numeric_limits<T>::infinity(), big = std::numeric_limits<T>::max();
    switch (of) {
    case PercentileOf::Value: return f([](T x) { return std::abs(x) <= big ? x : out; });
    case PercentileOf::Magnitude: return f([](T x) { return std::abs(x) <= big ? std::abs(x) : out; });
    case PercentileOf::NonzeroMagnitude:
        return f([](T x) { return std::abs(x) <= big && x != T(0) ? std::abs(x) : out; });
    case PercentileOf::Positive: return f([](T x) { return x > T(0) && x <= big ? x : out; });
    }
    return f([](T x) { return x; });
}
}  // namespace detail

}  // namespace pf::kernels
