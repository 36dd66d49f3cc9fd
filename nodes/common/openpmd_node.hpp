// What the openPMD reader nodes share: the series and iteration-selection parameters, opening
// and selecting with errors that name the node's parameter, and the declaration hooks (output
// dimensions for validation, the selected iteration's files for the cache key).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/node_type.hpp"
#include "nodes/common/node_errors.hpp"
#include "io/openpmd/openpmd.hpp"

namespace pf::opmd::node {

inline constexpr const char* kFile = "file";
inline constexpr const char* kSelectBy = "select_by";
inline constexpr const char* kIteration = "iteration";
inline constexpr const char* kIterationIndex = "iteration_index";
inline constexpr const char* kTime = "time";
inline constexpr const char* kOutIteration = "iteration";
inline constexpr const char* kOutTime = "time";

// file, select_by, iteration, iteration_index, time.
std::vector<ParamDecl> series_params();
// The iteration and time outputs.
std::vector<PortDecl> iteration_outputs();

// The one error helper (nodes/common/node_errors.hpp), as on::for_key for the openPMD nodes.
using pf::node::for_key;

struct Selected {
    Series series;
    const Iteration* iteration = nullptr;
};
// Opens the series of the `file` parameter and selects the iteration; warnings go to ctx.
Selected open_selected(ComputeContext& ctx);
void set_iteration_outputs(ComputeContext& ctx, const Iteration& it);
// Passes warnings to ctx once each (the same quirk is often seen on every record of a file).
void warn_unique(ComputeContext& ctx, const std::vector<std::string>& warnings);

// The same from a parameter map (declaration hooks); throws UserError.
Selected open_selected(const std::map<std::string, Value, std::less<>>& params, const std::filesystem::path& graph_dir);
// Path, size and modification time of each file holding the selected iteration.
std::string selected_identity(const std::map<std::string, Value, std::less<>>& params,
                              const std::filesystem::path& graph_dir);

}  // namespace pf::opmd::node
