// Exact statistics of a scalar field's finite samples, shared by FieldStatistics and the render
// defaults (value range from robust percentiles). Method and cost: see nodes/FieldStatistics.cpp.
// Percentiles are exact, numpy's default 'linear' method.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "core/data_types.hpp"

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
struct Phases {
    std::function<void(double)> progress;
    std::function<bool()> cancelled;
};

FieldStats field_statistics(const ScalarField3D& field, const StatsOptions& opt, const Phases& ph);

// What field_percentiles() ranks: the finite values, their |v|, |v| of the finite non-zero values,
// or the finite positive values.
enum class PercentileOf { Value, Magnitude, NonzeroMagnitude, Positive };
// Exact percentiles (numpy 'linear', p in [0,100]) of one kind of the finite samples; one entry
// per p; empty when no sample qualifies. The samples are read in place (no copy of them).
std::vector<double> field_percentiles(const ScalarField3D& field, PercentileOf what, const std::vector<double>& ps,
                                      const Phases& ph);

struct PercentileQuery {
    PercentileOf of;
    std::vector<double> ps;
};
// Several queries at once, in two passes over the samples for all of them: one result per query,
// as field_percentiles(field, of, ps, ph) would give it.
std::vector<std::vector<double>> field_percentiles(const ScalarField3D& field, const std::vector<PercentileQuery>& queries,
                                                   const Phases& ph);

}  // namespace pf::kernels
