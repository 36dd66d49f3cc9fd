// The data summary the render defaults are chosen from (render/transfer_function_defaults.hpp),
// computed with FieldStatistics' exact percentiles, and the colour parameters VolumeRender and
// Slice share (colormap, scale, value range), resolved against those defaults.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/data_types.hpp"
#include "core/node_type.hpp"
#include "render/transfer_function_defaults.hpp"

namespace pf::kernels {

// cancelled() is polled between the passes (may be empty).
render::DataSummary summarize_for_rendering(const ScalarField3D& field, const std::function<bool()>& cancelled = {});

// colormap (auto|names), scale (auto|linear|log|symlog), symlog_threshold, range (auto|manual),
// range_lo, range_hi.
std::vector<ParamDecl> colour_params();
// The defaults from the data with the user's overrides applied and made valid (warnings through ctx).
render::TransferSpec colour_spec(ComputeContext& ctx, const ScalarField3D& field);
// The same from a summary made elsewhere (the ranks of an MPI run, nodes/support/volume_ranks.hpp):
// `samples` is the field's sample count, positive() gives the p0.5 and p99.5 of its positive
// values when the log scale asks for them (on every rank alike: it depends on the parameters and
// the summary only), and only a process that `warns` warns.
render::TransferSpec colour_spec(ComputeContext& ctx, const render::DataSummary& s, std::uint64_t samples,
                                 const std::function<std::vector<double>()>& positive, bool warns);
// The box of the samples whose table alpha exceeds `fraction` of the table's largest alpha (what
// the picture shows), grown by one sample; false when no sample qualifies.
bool visible_region(const ScalarField3D& field, const render::TransferFunction& tf, double fraction, Vec3& lo, Vec3& hi);
// Its steps, for a field in pieces: the sample indices (x from the field's row 0) of rows
// [row_begin, row_end) whose table alpha exceeds the fraction, and the grown box of such indices
// on grid g in metres.
struct VisibleSamples {
    bool any = false;
    std::size_t lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  // inclusive
};
VisibleSamples visible_samples(const ScalarField3D& field, const render::TransferFunction& tf, double fraction,
                               std::size_t row_begin, std::size_t row_end);
void visible_box(const VisibleSamples& v, const Grid3& g, Vec3& lo, Vec3& hi);

// "rho [C/m^3]" from the field's name and unit.
std::string value_label(const ScalarField3D& field);

}  // namespace pf::kernels
