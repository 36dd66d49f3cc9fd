#include "nodes/common/openpmd_node.hpp"

#include <set>

#include "io/hdf5/hdf5_file.hpp"

namespace pf::opmd::node {

std::vector<ParamDecl> series_params() {
    return {
        path_param(kFile, "", FileRole::Input,
                   "openPMD series: an HDF5 file, a folder of them (iterations merged by number), or a fileBased "
                   "pattern such as data%T.h5 (%T = iteration number, zero-padded names match)"),
        enum_param(kSelectBy, "index", {"index", "iteration", "time"},
                   "how the iteration is chosen: by position in the sorted list (iteration_index), by number "
                   "(iteration) or nearest in time (time); `plasmaflow run --iterations` sets iteration"),
        integer_param(kIteration, 0, 0, std::nullopt, "iteration number (select_by = iteration)"),
        integer_param(kIterationIndex, -1, -1e9, 1e9,
                      "position in the sorted iterations (select_by = index); negative counts from the end, -1 = last"),
        number_param(kTime, 0.0, std::nullopt, std::nullopt, "s", "time of the iteration (select_by = time): the nearest"),
    };
}

std::vector<PortDecl> iteration_outputs() {
    return {port(kOutIteration, ValueType::Integer, "number of the iteration read"),
            port(kOutTime, ValueType::Number, "time of the iteration read (NaN when the file has none)", "s")};
}

namespace {

SelectBy select_by_of(const std::string& s) {
    return s == "iteration" ? SelectBy::Iteration : s == "time" ? SelectBy::Time : SelectBy::Index;
}

template <class T>
T get(const std::map<std::string, Value, std::less<>>& p, const char* key, T fallback) {
    auto it = p.find(key);
    if (it == p.end()) return fallback;
    if (auto v = std::get_if<T>(&it->second)) return *v;
    return fallback;
}

}  // namespace

Selected open_selected(ComputeContext& ctx) {
    h5::Silence silence;
    const auto file = ctx.path(kFile);
    if (file.empty()) throw ctx.error(ErrorCode::BadParameter, kFile, "no openPMD series set (a file, a folder or a pattern)");
    Selected s;
    s.series = for_key(ctx, kFile, [&] { return open_series(file); });
    warn_unique(ctx, s.series.warnings);
    const SelectBy by = select_by_of(ctx.string(kSelectBy));
    const char* key = by == SelectBy::Iteration ? kIteration : by == SelectBy::Time ? kTime : kIterationIndex;
    s.iteration = &for_key(ctx, key, [&]() -> const Iteration& {
        return select_iteration(s.series, by, ctx.integer(kIteration), ctx.integer(kIterationIndex), ctx.number(kTime));
    });
    // A folder or a pattern resolves to the files of this iteration: those are the inputs.
    for (const auto& loc : s.iteration->locations) ctx.note_input_file(loc.file);
    return s;
}

void warn_unique(ComputeContext& ctx, const std::vector<std::string>& warnings) {
    std::set<std::string> seen;
    for (const auto& w : warnings)
        if (seen.insert(w).second) ctx.warn(w);
}

void set_iteration_outputs(ComputeContext& ctx, const Iteration& it) {
    ctx.set_output(kOutIteration, static_cast<std::int64_t>(it.number));
    ctx.set_output(kOutTime, it.time_si);
}

Selected open_selected(const std::map<std::string, Value, std::less<>>& params, const std::filesystem::path& graph_dir) {
    h5::Silence silence;
    std::filesystem::path file = get<std::string>(params, kFile, "");
    if (file.empty()) throw UserError(ErrorCode::BadParameter, "no file");
    if (file.is_relative()) file = graph_dir / file;
    Selected s;
    s.series = open_series(file);
    s.iteration = &select_iteration(s.series, select_by_of(get<std::string>(params, kSelectBy, "index")),
                                    get<std::int64_t>(params, kIteration, 0),
                                    get<std::int64_t>(params, kIterationIndex, -1), get<double>(params, kTime, 0.0));
    return s;
}

std::string selected_identity(const std::map<std::string, Value, std::less<>>& params,
                              const std::filesystem::path& graph_dir) {
    const Selected s = open_selected(params, graph_dir);
    std::string id = "it" + std::to_string(s.iteration->number);
    for (const auto& loc : s.iteration->locations) {
        std::error_code ec;
        id += "|" + loc.file.string() + ":" + std::to_string(std::filesystem::file_size(loc.file, ec)) + ":" +
              std::to_string(std::filesystem::last_write_time(loc.file, ec).time_since_epoch().count());
    }
    return id;
}

}  // namespace pf::opmd::node
