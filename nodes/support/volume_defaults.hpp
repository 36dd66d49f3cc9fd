// The data summary the render defaults are chosen from (render/transfer_function_defaults.hpp),
// computed with FieldStatistics' exact percentiles. Shared by VolumeRender, Slice and the CLI.
#pragma once

#include <functional>

#include "core/data_types.hpp"
#include "render/transfer_function_defaults.hpp"

namespace pf::kernels {

// cancelled() is polled between the passes (may be empty).
render::DataSummary summarize_for_rendering(const ScalarField3D& field, const std::function<bool()>& cancelled = {});

}  // namespace pf::kernels
