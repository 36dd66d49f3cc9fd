// Summary of a field for the render defaults: exact percentiles of the values, |v| and non-zero |v|
// (two passes over the samples for the three), and of the positive values only when the data is
// positive and may need log scale.
#include "kernels/volume/volume_defaults.hpp"

#include <algorithm>
#include <cstdint>
#include <string>

#include <oneapi/tbb/parallel_for.h>

#include "core/errors.hpp"
#include "kernels/statistics/field_statistics.hpp"
#include "kernels/isosurface/marching_cubes.hpp"

namespace pf::kernels {

namespace {

render::DataSummary compute_summary(const ScalarField3D& field, const std::function<bool()>& cancelled) {
    const Progress ph{[](double) {}, [&] { return cancelled && cancelled(); }};
    render::DataSummary s;
    const FieldRange r = field_range(field);
    s.finite = r.finite;
    s.nonfinite = r.nonfinite;
    if (r.finite == 0) return s;
    s.min = r.min;
    s.max = r.max;
    const auto p3 = field_percentiles(field,
                                      {{PercentileOf::Value, {render::kLowPercentile, render::kHighPercentile}},
                                       {PercentileOf::Magnitude, {render::kHighPercentile}},
                                       {PercentileOf::NonzeroMagnitude, {render::kSmallMagnitudePercentile}}},
                                      ph);
    if (p3[0].size() != 2 || p3[1].size() != 1) return s;  // cancelled (the caller throws)
    s.low = p3[0][0];
    s.high = p3[0][1];
    s.abs_high = p3[1][0];
    s.nonzero_abs_small = p3[2].empty() ? 0.0 : p3[2][0];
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

}  // namespace

render::DataSummary summarize_for_rendering(const ScalarField3D& field, const std::function<bool()>& cancelled) {
    // Kept with the field: the percentile passes are most of a re-render's CPU time (an orbit).
    return *field.derived().get_or_compute<render::DataSummary>("render-summary", [&] {
        render::DataSummary s = compute_summary(field, cancelled);
        if (cancelled && cancelled()) throw Cancelled();  // a cut-short summary is not kept
        return s;
    });
}

namespace {

struct VisibleBox {
    bool any = false;
    Vec3 lo{}, hi{};
};

// What the box depends on: the table's alphas, its value mapping and the threshold.
std::string visible_key(const render::TransferFunction& tf, double fraction) {
    std::uint64_t h = 1469598103934665603ull;
    auto mix = [&](const void* p, std::size_t n) {
        for (std::size_t i = 0; i < n; ++i) {
            h ^= static_cast<const unsigned char*>(p)[i];
            h *= 1099511628211ull;
        }
    };
    for (const auto& c : tf.lut) mix(&c[3], sizeof(float));
    mix(&tf.lo, sizeof tf.lo);
    mix(&tf.hi, sizeof tf.hi);
    mix(&tf.scale, sizeof tf.scale);
    mix(&tf.linear_threshold, sizeof tf.linear_threshold);
    mix(&fraction, sizeof fraction);
    return "visible-region:" + std::to_string(h) + ":" + std::to_string(tf.lut.size());
}

bool compute_visible_region(const ScalarField3D& field, const render::TransferFunction& tf, double fraction, Vec3& lo, Vec3& hi) {
    const VisibleSamples v = visible_samples(field, tf, fraction, 0, field.grid().dims[0]);
    if (!v.any) return false;
    visible_box(v, field.grid(), lo, hi);
    return true;
}

}  // namespace

VisibleSamples visible_samples(const ScalarField3D& field, const render::TransferFunction& tf, double fraction,
                               std::size_t row_begin, std::size_t row_end) {
    VisibleSamples all;
    float peak = 0.0f;
    for (const auto& c : tf.lut) peak = std::max(peak, c[3]);
    if (!(peak > 0.0f)) return all;
    const auto threshold = static_cast<float>(fraction) * peak;
    const Grid3& g = field.grid();
    row_end = std::min(row_end, g.dims[0]);
    if (row_begin >= row_end) return all;
    struct Box {
        std::size_t lo[3] = {SIZE_MAX, SIZE_MAX, SIZE_MAX}, hi[3] = {0, 0, 0};
        bool any = false;
    };
    // Per x-plane boxes, merged: parallel and deterministic.
    std::vector<Box> planes(row_end - row_begin);
    field.visit([&](const auto& v) {
        tbb::parallel_for(row_begin, row_end, [&](std::size_t i) {
            Box b;
            for (std::size_t j = 0; j < g.dims[1]; ++j) {
                const auto* row = &v[g.index(i, j, 0)];
                std::size_t first = SIZE_MAX, last = 0;
                for (std::size_t k = 0; k < g.dims[2]; ++k)
                    if (tf.alpha_normalized(tf.normalized(static_cast<double>(row[k]))) > threshold) {
                        first = std::min(first, k);
                        last = k;
                    }
                if (first == SIZE_MAX) continue;
                b.lo[0] = b.hi[0] = i;
                b.lo[1] = std::min(b.lo[1], j), b.hi[1] = std::max(b.hi[1], j);
                b.lo[2] = std::min(b.lo[2], first), b.hi[2] = std::max(b.hi[2], last);
                b.any = true;
            }
            planes[i - row_begin] = b;
        });
    });
    for (const Box& b : planes) {
        if (!b.any) continue;
        for (std::size_t a = 0; a < 3; ++a) {
            all.lo[a] = all.any ? std::min(all.lo[a], b.lo[a]) : b.lo[a];
            all.hi[a] = all.any ? std::max(all.hi[a], b.hi[a]) : b.hi[a];
        }
        all.any = true;
    }
    return all;
}

void visible_box(const VisibleSamples& v, const Grid3& g, Vec3& lo, Vec3& hi) {
    for (std::size_t a = 0; a < 3; ++a) {
        const std::size_t l = v.lo[a] > 0 ? v.lo[a] - 1 : 0, h = std::min(v.hi[a] + 1, g.dims[a] - 1);
        lo[a] = g.origin[a] + static_cast<double>(l) * g.spacing[a];
        hi[a] = g.origin[a] + static_cast<double>(h) * g.spacing[a];
    }
}

bool visible_region(const ScalarField3D& field, const render::TransferFunction& tf, double fraction, Vec3& lo, Vec3& hi) {
    const auto box = field.derived().get_or_compute<VisibleBox>(visible_key(tf, fraction), [&] {
        VisibleBox b;
        b.any = compute_visible_region(field, tf, fraction, b.lo, b.hi);
        return b;
    });
    if (!box->any) return false;
    lo = box->lo;
    hi = box->hi;
    return true;
}

std::string value_label(const ScalarField3D& field) {
    std::string label = field.name().empty() ? "value" : field.name();
    if (!field.unit().empty()) label += " [" + field.unit() + "]";
    return label;
}

}  // namespace pf::kernels
