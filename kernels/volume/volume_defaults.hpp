// The data summary the render defaults are chosen from (render/transfer_function_defaults.hpp),
// computed with FieldStatistics' exact percentiles; the box of what a transfer function shows; a
// field's value label. The colour parameters that resolve these against a node's choices are in
// nodes/common/colour_params.hpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/data_types.hpp"
#include "render/transfer_function_defaults.hpp"

namespace pf::kernels {

// cancelled() is polled between the passes (may be empty).
render::DataSummary summarize_for_rendering(const ScalarField3D& field, const std::function<bool()>& cancelled = {});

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
