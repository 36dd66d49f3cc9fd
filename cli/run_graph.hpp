// One headless run of a loaded graph, shared by `run`, `reproduce` and `volume`: the executor
// with progress on stderr, the run report, the summary, and the run's provenance record that
// every writer embeds in its file.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <map>
#include <string>
#include <vector>

#include "core/cache.hpp"
#include "core/graph.hpp"
#include "core/memory_plan.hpp"
#include "core/provenance.hpp"

namespace pf {

inline constexpr int kExitOk = 0;
inline constexpr int kExitNodeFailed = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitCancelled = 130;  // as a shell reports a process ended by SIGINT

struct RunArgs {
    std::string graph;                 // the graph file ("" = built by the command, e.g. volume)
    std::vector<std::string> sets;
    std::string out_dir = "out";
    std::string report;
    std::vector<std::string> targets;
    int threads = 0;
    std::size_t cache_mb = 2048;
    std::vector<std::int64_t> iterations;  // empty = one plain run
    bool hash_inputs = true;               // --no-hash: list input files without their SHA-256
    bool writes_anywhere = false;          // --allow-writes-anywhere: writers may leave --out
    bool requests = true;                  // --no-requests: every node on the whole of its inputs
    std::map<std::string, double> previews;  // --preview NODE=F: NODE's fields F times coarser
    std::vector<std::string> command;      // the command line, for the provenance record
    std::optional<std::int64_t> iteration; // the iteration of this run (--iterations)
    std::optional<MemoryLimit> memory_limit;  // --memory-limit; unset = the default fraction of memory
    const Communicator* communicator = nullptr;  // the ranks of an MPI run (mpirun); nullptr = serial
};

// "A:B:S" (or "A:B", step 1, or "A") -> A, A+S, ... <= B; nullopt when malformed (--iterations).
std::optional<std::vector<std::int64_t>> parse_iterations(const std::string& text);

// The provenance of a run of `graph` as `r` describes it (graph_as_run, host, threads, time).
RunProvenance make_run_provenance(const Graph& graph, const NodeRegistry& registry, const RunArgs& r);

// Runs `graph` (valid) and prints as `plasmaflow run` does; returns the exit code.
int run_once(const RunArgs& r, const Graph& graph, const NodeRegistry& registry, std::ostream& out,
             std::ostream& err, const std::atomic<bool>* cancel, OutputCache& cache);

}  // namespace pf
