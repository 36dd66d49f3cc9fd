// Live evaluation for the editor: one background thread runs the graph through the engine's
// Executor and OutputCache, so a change re-runs only what depends on it, the UI never waits, and a
// newer request cancels the run in flight (the executor's cancellation, between and inside nodes).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/cache.hpp"
#include "core/executor.hpp"
#include "core/graph.hpp"
#include "core/node_type.hpp"

namespace pf::viewer {

// What the canvas shows on a node.
struct NodeRunState {
    enum class Kind { NotRun, Queued, Running, Computed, Cached, Failed, Invalid, Cancelled } kind = Kind::NotRun;
    double progress = 0.0;  // Running: 0..1
    double seconds = 0.0;   // Computed: the node's wall time
    std::string error;      // Failed / Invalid: the message
};
const char* run_state_name(NodeRunState::Kind k);

struct EvaluationRequest {
    Graph graph;                       // subgraphs already flattened
    std::vector<std::string> targets;  // the nodes whose outputs are wanted (shown, "run to here")
    std::uint64_t revision = 0;        // of the document (and view) this graph is
    bool retry_failed = false;         // "run to here": run nodes that failed again even if unchanged
};

class Evaluator : private RunObserver {
public:
    // `on_run_finished` (optional) is called on the evaluation thread after each run has published
    // its results, without any lock held: the window uses it to draw a new picture at once.
    Evaluator(const NodeRegistry& registry, std::filesystem::path output_dir, std::size_t cache_bytes,
              std::function<void()> on_run_finished = {});
    ~Evaluator() override;

    // Replaces any pending request and (when `cancel_in_flight`) cancels the run in flight. Targets
    // whose needed nodes do not validate are not run: their nodes get Invalid with the problem.
    // A camera that keeps moving does not cancel: each picture finishes and the newest camera is
    // drawn next, so an orbit shows pictures instead of a run restarted at every mouse move.
    void request(EvaluationRequest r, bool cancel_in_flight = true);
    // True while a request is pending or running.
    bool busy() const;
    // The revision of the last finished run (0 before any).
    std::uint64_t finished_revision() const;
    std::map<std::string, NodeRunState> states() const;
    // The last outputs of a node (from its last successful run), empty when none.
    ValueMap outputs(const std::string& node) const;
    // Grows each time a run finishes: the output view re-uploads when it changes.
    std::uint64_t results_generation() const;
    double last_run_seconds() const;

private:
    void loop();
    void run_one(EvaluationRequest r);
    void node_started(const std::string& id) override;
    void node_progress(const std::string& id, double fraction) override;
    void node_finished(const NodeRecord& record) override;

    const NodeRegistry& registry_;
    std::filesystem::path output_dir_;
    std::function<void()> on_run_finished_;
    OutputCache cache_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    std::optional<EvaluationRequest> pending_;
    bool running_ = false;
    bool stop_ = false;
    std::atomic<bool> cancel_{false};
    std::map<std::string, NodeRunState> states_;
    std::map<std::string, ValueMap> outputs_;
    // A failed node is not retried until it or something upstream changes: what it and its
    // ancestors were (their graph JSON) when it failed.
    std::map<std::string, std::string> failed_identity_;
    std::uint64_t finished_revision_ = 0;
    std::uint64_t generation_ = 0;
    double last_run_seconds_ = 0.0;
    std::thread thread_;
};

}  // namespace pf::viewer
