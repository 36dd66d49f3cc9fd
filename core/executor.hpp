// Runs a validated Graph: demand-driven by node (only the ancestors of the requested nodes) and by
// data (an information pass downstream, then a request pass upstream: each node computes only the
// box and resolution its consumers need, core/data_request.hpp), independent branches in parallel on a TBB flow graph inside a task arena of `threads` workers, outputs from
// and into an OutputCache. A failed node stops only its dependants; cancellation stops work
// between nodes and, through ComputeContext::progress/check_cancelled, inside them.
#pragma once

#include <atomic>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/cache.hpp"
#include "core/communicator.hpp"
#include "core/graph.hpp"
#include "core/memory_plan.hpp"
#include "core/node_type.hpp"
#include "core/problems.hpp"

namespace pf {

enum class NodeStatus { Computed, Cached, Failed, Skipped, Cancelled };
const char* node_status_name(NodeStatus s);

struct NodeRecord {
    std::string id;
    std::string type;
    NodeStatus status = NodeStatus::Skipped;
    double wall_seconds = 0.0;
    std::string error;  // one line, naming the node (and the failed upstream node for Skipped)
    // For a failure the node raised itself: its code and where (port or parameter, file), so
    // that callers (the Python module) can report them as structured data.
    std::optional<ErrorCode> error_code;
    ErrorContext error_where;
    std::vector<std::string> warnings;
    ValueMap outputs;
    std::map<std::string, std::size_t> output_bytes;
    std::string cache_key;  // hash of the node's key
    std::vector<InputFileRecord> files_read;  // the files this node read (or read when cached)
    FieldRequest request;  // what the consumers needed of its field outputs (core/data_request.hpp)
    PortInfoMap output_info;  // what its outputs would be without requests (the information pass)
    std::optional<std::uint64_t> bytes_read;  // readers: bytes of samples read from files
    DeviceTransfers transfers;  // host <-> device copies this node made (OpenCL backend)
    // MPI runs: whether the node ran on every rank's slab; on ranks > 0, true when it ran on rank 0
    // alone (its status is rank 0's, its outputs are there).
    bool distributed = false;
    bool on_rank_zero = false;
};

struct RunResult {
    std::vector<NodeRecord> nodes;  // the nodes that were needed, in graph order
    double wall_seconds = 0.0;
    MemoryPlan memory_plan;  // what the run planned to allocate, checked before it started
    // What stays in memory after the run besides what it returns: the run's cache (node outputs and
    // derived values such as kernel spectra, under --cache-mb) as the executor leaves it, and the
    // process's own caches (GL kept textures: nodes/common/process_caches.hpp), which the caller
    // adds. The run report lists them under "kept".
    struct Kept {
        std::string name;
        std::uint64_t bytes = 0;
        std::uint64_t budget = 0;  // 0: none
        std::string what;
    };
    std::vector<Kept> kept;

    bool ok() const;
    const NodeRecord* find(std::string_view id) const;
    std::size_t count(NodeStatus s) const;
};

// Live events of a run; called from worker threads, possibly concurrently.
class RunObserver {
public:
    virtual ~RunObserver() = default;
    virtual void node_started(const std::string& /*id*/) {}
    virtual void node_progress(const std::string& /*id*/, double /*fraction*/) {}
    virtual void node_warning(const std::string& /*id*/, const std::string& /*message*/) {}
    virtual void node_finished(const NodeRecord& /*record*/) {}
};

struct RunOptions {
    std::vector<std::string> targets;  // node ids; empty = every sink
    int threads = 0;                   // 0 = all hardware threads
    std::filesystem::path output_dir;  // where relative output paths go; empty = current folder
    const std::atomic<bool>* cancel = nullptr;
    RunObserver* observer = nullptr;
    OutputCache* cache = nullptr;      // nullptr = no caching
    // The run's provenance, embedded by writers in their files; nullptr = none (and input files
    // are listed in the report but not hashed).
    const RunProvenance* provenance = nullptr;
    // Writers write only inside output_dir (check_output_paths, before anything runs); true lifts
    // that (`--allow-writes-anywhere`). No check when output_dir is empty.
    bool writes_anywhere = false;
    // The request pass (core/data_request.hpp): false runs every node on the whole of its inputs
    // (`--no-requests`, the reference the benchmarks compare against).
    bool use_requests = true;
    // What the caller needs of a requested node's field outputs (a coarser preview); absent = full.
    std::map<std::string, FieldRequest> output_requests;
    // The same as a factor: node id -> its field outputs' samples about F times their full spacing
    // apart (`--preview NODE=F`). Applies to any node of the run, not only targets.
    std::map<std::string, double> output_coarsening;
    // The memory budget the plan must fit before anything runs (core/memory_plan.hpp); unset =
    // default_memory_limit() (a fraction of physical memory), bytes 0 = no check.
    std::optional<MemoryLimit> memory_limit;
    // The ranks of an MPI run (core/communicator.hpp); nullptr or one rank = a serial run. With
    // several ranks every rank runs the same graph (SPMD): nodes that declare a Distribution run
    // on x-slabs, the others on rank 0 with their inputs gathered, one node at a time in the same
    // order on all ranks (so that their collective steps meet), and a failure on any rank is the
    // node's failure on all of them (docs/mpi.md).
    const Communicator* communicator = nullptr;
};

class Executor {
public:
    explicit Executor(const NodeRegistry& registry) : registry_(registry) {}
    // The graph must be valid (validate_graph empty); throws UserError(BadGraph) otherwise.
    RunResult run(const Graph& graph, const RunOptions& options) const;

private:
    const NodeRegistry& registry_;
};

// The information pass alone (what a run does before any node computes): each node's outputs'
// information, and the problems it finds (a physical dimension known only from the files'
// metadata that an input refuses). Reads file metadata only. `targets` empty = every sink.
Problems describe_graph(const Graph& graph, const NodeRegistry& registry, const std::vector<std::string>& targets = {});

// The memory plan a run with these options would check (core/memory_plan.hpp), without running:
// the information, request and memory passes only. Throws UserError(BadGraph) on an invalid graph.
MemoryPlan plan_memory(const Graph& graph, const NodeRegistry& registry, const RunOptions& options);

// The run report as JSON text: per node its status, wall time, cache use and output sizes.
std::string run_report_json(const RunResult& result);

}  // namespace pf
