// The colour parameters VolumeRender and Slice share (colormap, scale, symlog_threshold, range,
// range_lo, range_hi) and their resolution against the defaults the data suggests
// (kernels/volume/volume_defaults.hpp, render/transfer_function_defaults.hpp).
#include "nodes/common/colour_params.hpp"

#include <optional>
#include <string>

#include "core/errors.hpp"
#include "kernels/statistics/field_statistics.hpp"
#include "kernels/volume/volume_defaults.hpp"
#include "render/colormap.hpp"

namespace pf::node {
namespace {

constexpr const char* kColormap = "colour_map";  // formerly "colormap"
constexpr const char* kScale = "scale";
constexpr const char* kSymlogThreshold = "symlog_threshold";
constexpr const char* kRange = "range";
constexpr const char* kRangeLo = "range_lo";
constexpr const char* kRangeHi = "range_hi";
constexpr const char* kAuto = "auto";
// scale: auto (the data's choice) or a scale.
const Choices<std::optional<render::Scale>> kScales{{kAuto, std::nullopt},
                                                    {"linear", render::Scale::Linear},
                                                    {"log", render::Scale::Log},
                                                    {"symlog", render::Scale::Symlog}};
// range: whether it is manual (range_lo..range_hi).
const Choices<bool> kRanges{{kAuto, false}, {"manual", true}};

}  // namespace

std::vector<ParamDecl> colour_params() {
    std::vector<std::string> maps{kAuto};
    for (const auto& n : render::colormap_names()) maps.push_back(n);
    return {
        formerly(enum_param(kColormap, kAuto, maps,
                   "auto: diverging (blue-white-red, 0 in the middle) when the data has both signs, else sequential "
                   "(viridis-like); two_colour is the paper's blue-to-red line"),
                 "colormap"),

        enum_param(kScale, kAuto, kScales,
                   "value scale; auto: log (one sign) or symlog (both signs) when |v| spans over 3 decades, else linear"),
        number_param(kSymlogThreshold, 0.0, 0.0, std::nullopt, "",
                     "symlog: |v| below this is mapped linearly (field's unit); 0 = p25 of the non-zero |v|"),
        enum_param(kRange, kAuto, kRanges,
                   "value range: auto = robust percentiles (p0.5..p99.5; +-p99.5(|v|) for both signs), manual = range_lo..range_hi"),
        number_param(kRangeLo, 0.0, std::nullopt, std::nullopt, "", "lower end of a manual range (field's unit)"),
        number_param(kRangeHi, 1.0, std::nullopt, std::nullopt, "", "upper end of a manual range (field's unit)"),
    };
}

render::TransferSpec colour_spec(ComputeContext& ctx, const ScalarField3D& field) {
    const render::DataSummary s = kernels::summarize_for_rendering(field, [&] { return ctx.cancelled(); });
    ctx.check_cancelled();
    const auto positive = [&] {
        const kernels::Progress ph{[](double) {}, [&] { return ctx.cancelled(); }};
        return kernels::field_percentiles(field, kernels::PercentileOf::Positive, {render::kLowPercentile, render::kHighPercentile}, ph);
    };
    return colour_spec(ctx, s, field.size(), positive, true);
}

render::TransferSpec colour_spec(ComputeContext& ctx, const render::DataSummary& s, std::uint64_t samples,
                                 const std::function<std::vector<double>()>& positive, bool warns) {
    if (s.finite == 0 && warns)
        ctx.warn(samples == 0 ? "the field has no samples" : "the field has no finite sample: nothing to draw");
    render::TransferSpec spec = render::choose_transfer(s);
    const bool manual = ctx.choice(kRange, kRanges);
    if (manual) {
        spec.lo = ctx.number(kRangeLo);
        spec.hi = ctx.number(kRangeHi);
        if (!(spec.hi > spec.lo))
            throw ctx.error(ErrorCode::BadParameter, kRangeHi,
                            "range_hi " + plain_to_string(spec.hi) + " must exceed range_lo " + plain_to_string(spec.lo));
        spec.reason = "manual range [" + plain_to_string(spec.lo) + ", " + plain_to_string(spec.hi) + "]";
    }
    const std::string& map = ctx.string(kColormap);
    if (map != kAuto) spec.colormap = *render::colormap_from_name(map);
    const std::optional<render::Scale> scale = ctx.choice(kScale, kScales);
    if (scale) spec.scale = *scale;
    if (scale && !manual && spec.scale == render::Scale::Log && s.positive_high > 0.0) {
        spec.lo = s.positive_low, spec.hi = s.positive_high;
    }
    if (scale == render::Scale::Log && !manual && !(s.positive_high > 0.0) && s.max > 0.0) {
        // The summary skipped the positive percentiles (no sign of many decades): compute them now.
        const auto p = positive();
        if (p.size() == 2 && p[1] > p[0]) spec.lo = p[0], spec.hi = p[1];
    }
    if (ctx.number(kSymlogThreshold) > 0.0) spec.linear_threshold = ctx.number(kSymlogThreshold);
    if (map != kAuto || manual) spec.ramp = render::default_ramp(spec.colormap, spec.lo, spec.hi);
    spec.reverse_colormap = spec.ramp == render::AlphaRamp::Falling;
    if (auto msg = render::make_valid(spec, s); msg && warns) ctx.warn(*msg);
    return spec;
}

}  // namespace pf::node
