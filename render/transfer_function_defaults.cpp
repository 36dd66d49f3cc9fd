// Transfer-function defaults from the data (rules in render/transfer_function_defaults.hpp).
#include "render/transfer_function_defaults.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pf::render {
namespace {

std::string num(double v) {
    std::ostringstream o;
    o.precision(3);
    o << v;
    return o.str();
}

void widen_if_degenerate(double& lo, double& hi) {
    if (hi > lo) return;
    const double v = lo;
    const double w = v == 0.0 ? 0.5 : std::abs(v) * 0.5;
    lo = v - w;
    hi = v + w;
}

}  // namespace

AlphaRamp default_ramp(Colormap map, double lo, double hi) {
    if (is_diverging(map)) return AlphaRamp::FromCentre;
    return (hi <= 0.0 && lo < 0.0) ? AlphaRamp::Falling : AlphaRamp::Rising;
}

TransferSpec choose_transfer(const DataSummary& s) {
    TransferSpec t;
    if (s.finite == 0) {
        t.reason = "no finite sample: range [0, 1]";
        return t;
    }
    const bool both_signs = s.low < 0.0 && s.high > 0.0;
    const bool many_decades =
        s.nonzero_abs_small > 0.0 && s.abs_high / s.nonzero_abs_small > kManyDecades;
    if (both_signs) {
        t.colormap = Colormap::Diverging;
        const double m = s.abs_high > 0.0 ? s.abs_high : std::max(std::abs(s.min), std::abs(s.max));
        t.lo = -m;
        t.hi = m;
        t.ramp = AlphaRamp::FromCentre;
        t.reason = "both signs: diverging map, symmetric range +-p99.5(|v|) = +-" + num(m);
        if (many_decades) {
            t.scale = Scale::Symlog;
            t.linear_threshold = s.nonzero_abs_small;
            t.reason += "; |v| spans many decades: symlog, linear below p25(|v|) = " + num(s.nonzero_abs_small);
        }
    } else {
        t.colormap = Colormap::Sequential;
        t.lo = s.low;
        t.hi = s.high;
        const bool negative = s.high <= 0.0 && s.low < 0.0;
        t.ramp = negative ? AlphaRamp::Falling : AlphaRamp::Rising;
        t.reverse_colormap = negative;
        t.reason = std::string(negative ? "negative" : "one-signed") + " data: sequential map, range [p0.5, p99.5] = [" +
                   num(t.lo) + ", " + num(t.hi) + "]";
        if (many_decades && !negative && s.positive_low > 0.0 && s.positive_high > s.positive_low) {
            t.scale = Scale::Log;
            t.lo = s.positive_low;
            t.hi = s.positive_high;
            t.reason += "; spans " + num(std::log10(t.hi / t.lo)) + " decades: log scale over [" + num(t.lo) + ", " +
                        num(t.hi) + "]";
        } else if (many_decades) {
            t.scale = Scale::Symlog;
            t.linear_threshold = s.nonzero_abs_small;
            t.reason += "; spans many decades: symlog, linear below " + num(s.nonzero_abs_small);
        }
    }
    if (!(t.hi > t.lo)) {
        widen_if_degenerate(t.lo, t.hi);
        t.reason += "; constant data: range widened to [" + num(t.lo) + ", " + num(t.hi) + "]";
    }
    if (t.scale == Scale::Linear && !both_signs) t.ramp = default_ramp(t.colormap, t.lo, t.hi);
    return t;
}

std::optional<std::string> make_valid(TransferSpec& spec, const DataSummary& s) {
    std::string msg;
    if (!std::isfinite(spec.lo) || !std::isfinite(spec.hi)) {
        spec.lo = 0.0;
        spec.hi = 1.0;
        msg = "non-finite value range replaced by [0, 1]";
    }
    if (!(spec.hi > spec.lo)) widen_if_degenerate(spec.lo, spec.hi);
    if (spec.scale == Scale::Log && !(spec.lo > 0.0)) {
        if (spec.hi > 0.0) {
            const double floor_lo = s.positive_low > 0.0 && s.positive_low < spec.hi ? s.positive_low : spec.hi * 1e-6;
            msg += std::string(msg.empty() ? "" : "; ") + "log scale needs a positive lower end: lo " + num(spec.lo) +
                   " raised to " + num(floor_lo);
            spec.lo = floor_lo;
        } else {
            spec.scale = Scale::Symlog;
            msg += std::string(msg.empty() ? "" : "; ") + "log scale of non-positive data: symlog used instead";
        }
    }
    if (spec.scale == Scale::Symlog && !(spec.linear_threshold > 0.0)) {
        const double m = std::max(std::abs(spec.lo), std::abs(spec.hi));
        spec.linear_threshold = s.nonzero_abs_small > 0.0 ? s.nonzero_abs_small : m * 1e-3;
    }
    if (msg.empty()) return std::nullopt;
    return msg;
}

TransferFunction build_transfer_function(const TransferSpec& spec) {
    TransferFunction tf;
    tf.lo = spec.lo;
    tf.hi = spec.hi;
    tf.scale = spec.scale;
    tf.linear_threshold = spec.linear_threshold;
    tf.opacity_reference_length_m = spec.opacity_reference_length_m;
    const std::size_t n = std::max<std::size_t>(spec.entries, 256);
    const std::vector<Rgb> colours = colormap_table(spec.colormap, n);
    tf.lut.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const float t = (static_cast<float>(i) + 0.5f) / static_cast<float>(n);
        float ramp = 0.0f;
        switch (spec.ramp) {
        case AlphaRamp::Rising: ramp = t; break;
        case AlphaRamp::Falling: ramp = 1.0f - t; break;
        case AlphaRamp::FromCentre: ramp = std::abs(2.0f * t - 1.0f); break;
        }
        const double a = spec.opacity_scale * std::pow(static_cast<double>(ramp), spec.opacity_exponent);
        const Rgb& c = colours[spec.reverse_colormap ? n - 1 - i : i];
        tf.lut[i] = {c[0], c[1], c[2], static_cast<float>(std::clamp(a, 0.0, 1.0))};
    }
    return tf;
}

}  // namespace pf::render
