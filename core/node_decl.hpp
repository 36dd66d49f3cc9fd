// A node type's declaration, as data: the one place ports and parameters are described.
// The JSON loader, validation, `plasmaflow nodes`, the cache key and the editor all read it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "core/value.hpp"

namespace pf {

class ComputeContext;

struct PortDecl {
    std::string key;    // stable, used in saved graphs
    std::string label;  // display text; may change freely
    ValueType type = ValueType::Number;
    bool optional = false;
    std::string unit;   // SI unit of the data, if it has one ("C/m^3"); informative
    std::string doc;
    // Physical dimension: on an input, the one it expects (links from outputs of another
    // dimension are refused); on an output, the one it always produces. nullopt = any / unknown.
    std::optional<UnitDimension> dimension;
    // Keys this port had before it was renamed: graphs saved with one still load, renamed to
    // `key` with a warning (core/former_keys.hpp). Never reused for another port.
    std::vector<std::string> former_keys;
};

// How a FilePath parameter is used: the executor resolves the path and, for inputs,
// puts the file's identity (path, size, modification time) in the cache key.
enum class FileRole { None, Input, Output };

struct ParamDecl {
    std::string key;
    std::string label;
    ValueType type = ValueType::Number;
    Value default_value;               // monostate = no default: the graph must set it
    std::optional<double> min;         // inclusive; for vec3/int3 applies to each component
    std::optional<double> max;
    std::vector<std::string> options;  // enum option keys
    std::string unit;                  // SI unit, "" for dimensionless
    std::string doc;
    FileRole file_role = FileRole::None;
    // Keys this parameter had before it was renamed (as for ports): still accepted, with a warning.
    std::vector<std::string> former_keys;

    bool required() const { return is_empty(default_value); }
};

// What a node allocates while it computes, for the memory plan (core/memory_plan.hpp): the bytes
// of its outputs (kept while the run lasts) and of its working memory (freed when it returns),
// and a few words on what dominates them ("padded grid 486 x 810 x 810, complex float32").
// outputs unset: the size of its field and particle outputs from their information.
struct MemoryNeed {
    std::optional<std::uint64_t> outputs;
    std::uint64_t working = 0;
    std::string what;
};

// How a node runs when the graph runs on several MPI ranks (core/communicator.hpp, docs/mpi.md).
enum class Distribution {
    // Its inputs are gathered to rank 0, which runs it alone (what no distributed code exists for:
    // alpha shapes, field lines, renderers, the particle readers, the mesh, PNG and openPMD
    // writers for now). The default.
    RankZero,
    // Every rank runs it on its x-slab (core/slabs.hpp) without talking to the others: readers
    // read their rows, stencils get ghost rows through their requests, pointwise nodes are local.
    Slabs,
    // Every rank runs it on its slab and compute talks to the other ranks (ctx.communicator()):
    // FFT transposes, reductions. Its UserErrors must be raised on all ranks alike (decided with
    // the communicator first); any other failure ends the run on every rank, since the others
    // could be waiting for this one inside a collective step.
    Collective,
};
const char* distribution_name(Distribution d);

struct NodeDecl {
    std::string type;      // stable type id used in saved graphs, e.g. "SomeReader"
    std::string label;
    std::string category;  // "Sources", "Readers", "Filters", "Analysis", "Writers", ...
    std::string doc;       // one line
    std::vector<PortDecl> inputs;
    std::vector<PortDecl> outputs;
    std::vector<ParamDecl> params;
    // Writers have effects outside the graph; they run every time instead of coming from the cache.
    bool cacheable = true;
    // Optional hooks, for nodes whose outputs depend on files (readers). Both get the parameter
    // values as written in the graph (defaults applied, links not) and the graph's folder, must
    // not throw, and should only read metadata.
    // output_dimensions: the dimension of outputs known from the parameters (e.g. a reader
    // reading the file's unit attributes); validation checks links with them.
    std::function<std::map<std::string, UnitDimension>(const std::map<std::string, Value, std::less<>>& params,
                                                       const std::filesystem::path& graph_dir)>
        output_dimensions;
    // cache_identity: extra text for the cache key, e.g. the identity (path, size, time) of the
    // file a pattern or a folder resolves to for the selected iteration.
    std::function<std::string(const std::map<std::string, Value, std::less<>>& params,
                              const std::filesystem::path& graph_dir)>
        cache_identity;
    // Data-driven hooks (core/data_request.hpp), both optional. The executor calls them before any
    // node computes, with a ComputeContext that holds the parameters and the inputs' information
    // (ctx.input_info), never the inputs' data. A node with a parameter linked from another
    // node's output is not asked (its parameters are not known yet). An exception means "unknown".
    // describe: sets what the outputs will be (ctx.set_output_info); readers read metadata only.
    // Absent: the outputs' information is unknown.
    std::function<void(ComputeContext&)> describe;
    // request_inputs: given ctx.request() (what the consumers need of this node's field outputs),
    // says what the node needs of each field input (ctx.request_input). Absent, or an input left
    // unset: the whole field at full resolution.
    std::function<void(ComputeContext&)> request_inputs;
    // Compute reads ctx.request() and produces only what it asks (a reader): the cache key then
    // includes the request, and a cached result for a covering request serves it. Other nodes
    // see a full request in compute; their outputs follow from their inputs, whose keys already
    // say what was asked of them (so a potential is not recomputed when a Crop after it moves).
    bool reads_request = false;
    // Memory plan, optional: called before anything runs (after the two passes) with the
    // parameters, the inputs' and outputs' information as the requests shape them
    // (ctx.input_info, ctx.output_info) and ctx.request(). Coarse is fine: it must not be below
    // what compute allocates by more than small buffers. An exception means "unknown". Absent:
    // the outputs' size from their information and no working memory.
    std::function<MemoryNeed(ComputeContext&)> memory;
    // MPI runs: see Distribution. A Slabs or Collective node with field outputs must have a
    // describe hook (the slabs are rows of its outputs' grids); one whose information is unknown
    // runs on rank 0.
    Distribution distribution = Distribution::RankZero;

    const PortDecl* find_input(std::string_view key) const;
    const PortDecl* find_output(std::string_view key) const;
    const ParamDecl* find_param(std::string_view key) const;
    // The port or parameter whose key or one of whose former keys is `key` (nullptr: none).
    const PortDecl* find_input_by_any_key(std::string_view key) const;
    const PortDecl* find_output_by_any_key(std::string_view key) const;
    const ParamDecl* find_param_by_any_key(std::string_view key) const;
};

// Small helpers so declarations read as tables.
PortDecl port(std::string key, ValueType type, std::string doc, std::string unit = {});
PortDecl optional_port(std::string key, ValueType type, std::string doc, std::string unit = {});
// The same port with a declared physical dimension.
PortDecl with_dimension(PortDecl p, UnitDimension d);
// The same port or parameter, also known under `former`, the key it had before a rename.
PortDecl formerly(PortDecl p, std::string former);
ParamDecl formerly(ParamDecl p, std::string former);

ParamDecl number_param(std::string key, double def, std::optional<double> min,
                       std::optional<double> max, std::string unit, std::string doc);
ParamDecl integer_param(std::string key, std::int64_t def, std::optional<double> min,
                        std::optional<double> max, std::string doc);
ParamDecl bool_param(std::string key, bool def, std::string doc);
ParamDecl string_param(std::string key, std::string def, std::string doc);
ParamDecl enum_param(std::string key, std::string def, std::vector<std::string> options,
                     std::string doc);
// An enum parameter's options and the value each one stands for, declared once beside the
// parameter: the declaration takes its keys (enum_param(key, def, choices, doc)) and compute its
// value (ctx.choice(key, choices)), so no option is compared as a string at its point of use.
template <class E>
class Choices {
public:
    Choices(std::initializer_list<std::pair<std::string, E>> options) : options_(options) {}
    std::vector<std::string> keys() const {
        std::vector<std::string> k;
        for (const auto& o : options_) k.push_back(o.first);
        return k;
    }
    // The value of option `key` of parameter `param`; std::logic_error for an option that is not
    // one (validation has refused such a graph before any compute, so this is a programming error).
    const E& of(std::string_view key, std::string_view param) const {
        for (const auto& o : options_)
            if (o.first == key) return o.second;
        throw std::logic_error("parameter '" + std::string(param) + "' has no option '" + std::string(key) + "'");
    }

private:
    std::vector<std::pair<std::string, E>> options_;
};
template <class E>
ParamDecl enum_param(std::string key, std::string def, const Choices<E>& choices, std::string doc) {
    return enum_param(std::move(key), std::move(def), choices.keys(), std::move(doc));
}
ParamDecl vec3_param(std::string key, Vec3 def, std::optional<double> min,
                     std::optional<double> max, std::string unit, std::string doc);
ParamDecl int3_param(std::string key, Int3 def, std::optional<double> min,
                     std::optional<double> max, std::string doc);
ParamDecl path_param(std::string key, std::string def, FileRole role, std::string doc);

// A label made from a key: "max_memory_mb" -> "Max memory mb".
std::string label_from_key(const std::string& key);

}  // namespace pf
