// The data summary the render defaults are chosen from (render/transfer_function_defaults.hpp),
// computed with FieldStatistics' exact percentiles, and the colour parameters VolumeRender and
// Slice share (colormap, scale, value range), resolved against those defaults.
#pragma once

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
// The box of the samples whose table alpha exceeds `fraction` of the table's largest alpha (what
// the picture shows), grown by one sample; false when no sample qualifies.
bool visible_region(const ScalarField3D& field, const render::TransferFunction& tf, double fraction, Vec3& lo, Vec3& hi);

// "rho [C/m^3]" from the field's name and unit.
std::string value_label(const ScalarField3D& field);

}  // namespace pf::kernels
