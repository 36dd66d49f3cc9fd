// Summary of a field for the render defaults: four exact percentile passes (values, |v|,
// non-zero |v|, and the positive values only when the data is positive and may need log scale).
#include "nodes/support/volume_defaults.hpp"

#include "nodes/support/field_statistics.hpp"
#include "nodes/support/marching_cubes.hpp"

namespace pf::kernels {

render::DataSummary summarize_for_rendering(const ScalarField3D& field, const std::function<bool()>& cancelled) {
    const Phases ph{[](double) {}, [&] { return cancelled && cancelled(); }};
    render::DataSummary s;
    const FieldRange r = field_range(field);
    s.finite = r.finite;
    s.nonfinite = r.nonfinite;
    if (r.finite == 0) return s;
    s.min = r.min;
    s.max = r.max;
    const auto v = field_percentiles(field, PercentileOf::Value, {render::kLowPercentile, render::kHighPercentile}, ph);
    s.low = v[0];
    s.high = v[1];
    s.abs_high = field_percentiles(field, PercentileOf::Magnitude, {render::kHighPercentile}, ph)[0];
    const auto small = field_percentiles(field, PercentileOf::NonzeroMagnitude, {render::kSmallMagnitudePercentile}, ph);
    s.nonzero_abs_small = small.empty() ? 0.0 : small[0];
    const bool may_need_log = s.low >= 0.0 && s.nonzero_abs_small > 0.0 &&
                              s.abs_high / s.nonzero_abs_small > render::kManyDecades;
    if (may_need_log && r.max > 0.0) {
        const auto p = field_percentiles(field, PercentileOf::Positive,
                                         {render::kLowPercentile, render::kHighPercentile}, ph);
        s.positive_low = p[0];
        s.positive_high = p[1];
    }
    return s;
}

}  // namespace pf::kernels
