// The colour parameters VolumeRender and Slice share (colormap, scale, value range), resolved
// against the defaults the data suggests (kernels/volume/volume_defaults.hpp).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "core/data_types.hpp"
#include "core/node_type.hpp"
#include "render/transfer_function_defaults.hpp"

namespace pf::node {

// colormap (auto|names), scale (auto|linear|log|symlog), symlog_threshold, range (auto|manual),
// range_lo, range_hi.
std::vector<ParamDecl> colour_params();
// The defaults from the data with the user's overrides applied and made valid (warnings through ctx).
render::TransferSpec colour_spec(ComputeContext& ctx, const ScalarField3D& field);
// The same from a summary made elsewhere (the ranks of an MPI run, kernels/volume/volume_ranks.hpp):
// `samples` is the field's sample count, positive() gives the p0.5 and p99.5 of its positive
// values when the log scale asks for them (on every rank alike: it depends on the parameters and
// the summary only), and only a process that `warns` warns.
render::TransferSpec colour_spec(ComputeContext& ctx, const render::DataSummary& s, std::uint64_t samples,
                                 const std::function<std::vector<double>()>& positive, bool warns);
}  // namespace pf::node
