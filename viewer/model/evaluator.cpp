#include "viewer/model/evaluator.hpp"

#include <set>

#include "core/errors.hpp"
#include "core/graph_json.hpp"
#include "core/validate.hpp"

namespace pf::viewer {

namespace {

// The node and everything upstream of it, as text: equal texts, equal inputs and parameters.
std::string upstream_identity(const Graph& g, const std::string& id) {
    const std::vector<std::string> up = g.ancestors_of({id});
    std::set<std::string, std::less<>> keep(up.begin(), up.end());
    Graph part;
    for (const auto& n : g.nodes)
        if (keep.count(n.id)) part.nodes.push_back(n);
    for (const auto& l : g.links)
        if (keep.count(l.to.node)) part.links.push_back(l);
    return graph_to_json_text(part);
}

}  // namespace

const char* run_state_name(NodeRunState::Kind k) {
    switch (k) {
        case NodeRunState::Kind::NotRun: return "not run";
        case NodeRunState::Kind::Queued: return "queued";
        case NodeRunState::Kind::Running: return "running";
        case NodeRunState::Kind::Computed: return "computed";
        case NodeRunState::Kind::Cached: return "cached";
        case NodeRunState::Kind::Failed: return "failed";
        case NodeRunState::Kind::Invalid: return "invalid";
        case NodeRunState::Kind::Cancelled: return "cancelled";
    }
    return "?";
}

Evaluator::Evaluator(const NodeRegistry& registry, std::filesystem::path output_dir, std::size_t cache_bytes,
                     std::function<void()> on_run_finished)
    : registry_(registry), output_dir_(std::move(output_dir)), on_run_finished_(std::move(on_run_finished)),
      cache_(cache_bytes), thread_([this] { loop(); }) {}

Evaluator::~Evaluator() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
        pending_.reset();
    }
    cancel_ = true;
    wake_.notify_all();
    thread_.join();
}

void Evaluator::request(EvaluationRequest r, bool cancel_in_flight) {
    {
        std::lock_guard lock(mutex_);
        pending_ = std::move(r);
    }
    if (cancel_in_flight) cancel_ = true;  // the run in flight (if any) stops at its next cancellation point
    wake_.notify_all();
}

bool Evaluator::busy() const {
    std::lock_guard lock(mutex_);
    return running_ || pending_.has_value();
}

std::uint64_t Evaluator::finished_revision() const {
    std::lock_guard lock(mutex_);
    return finished_revision_;
}

std::map<std::string, NodeRunState> Evaluator::states() const {
    std::lock_guard lock(mutex_);
    return states_;
}

ValueMap Evaluator::outputs(const std::string& node) const {
    std::lock_guard lock(mutex_);
    auto it = outputs_.find(node);
    return it == outputs_.end() ? ValueMap{} : it->second;
}

std::uint64_t Evaluator::results_generation() const {
    std::lock_guard lock(mutex_);
    return generation_;
}

double Evaluator::last_run_seconds() const {
    std::lock_guard lock(mutex_);
    return last_run_seconds_;
}

void Evaluator::loop() {
    for (;;) {
        EvaluationRequest r;
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock, [&] { return stop_ || pending_.has_value(); });
            if (stop_) return;
            r = std::move(*pending_);
            pending_.reset();
            running_ = true;
            cancel_ = false;
        }
        run_one(std::move(r));
        {
            std::lock_guard lock(mutex_);
            running_ = false;
        }
        if (on_run_finished_) on_run_finished_();
    }
}

void Evaluator::run_one(EvaluationRequest r) {
    // Only what the targets need is checked and run: a half-built branch elsewhere in the graph
    // (a node just added, not linked yet) does not stop the picture.
    if (!r.retry_failed) {
        // Targets that depend on a node that failed and has not changed since are left out.
        std::set<std::string, std::less<>> blocked;
        {
            std::lock_guard lock(mutex_);
            for (const auto& [id, identity] : failed_identity_)
                if (r.graph.find(id) && upstream_identity(r.graph, id) == identity) blocked.insert(id);
        }
        if (!blocked.empty())
            std::erase_if(r.targets, [&](const std::string& t) {
                for (const auto& a : r.graph.ancestors_of({t}))
                    if (blocked.count(a)) return true;
                return false;
            });
    }
    std::vector<std::string> needed = r.graph.ancestors_of(r.targets);
    std::set<std::string, std::less<>> keep(needed.begin(), needed.end());
    Graph part = r.graph;
    std::erase_if(part.nodes, [&](const NodeInstance& n) { return !keep.count(n.id); });
    std::erase_if(part.links, [&](const Link& l) { return !keep.count(l.to.node); });
    Problems problems = validate_graph(part, registry_);
    {
        std::lock_guard lock(mutex_);
        // Nodes no longer in the graph lose their state.
        std::set<std::string, std::less<>> present;
        for (const auto& n : r.graph.nodes) present.insert(n.id);
        std::erase_if(states_, [&](const auto& kv) { return !present.count(kv.first); });
        std::erase_if(outputs_, [&](const auto& kv) { return !present.count(kv.first); });
        for (const auto& id : needed) {
            auto& s = states_[id];
            if (s.kind != NodeRunState::Kind::Failed) s.kind = NodeRunState::Kind::Queued;
        }
        if (!problems.empty()) {
            for (const auto& id : needed) states_[id] = NodeRunState{NodeRunState::Kind::NotRun, 0, 0, {}};
            for (const auto& p : problems) {
                auto& s = states_[p.node_id];
                s.kind = NodeRunState::Kind::Invalid;
                if (!s.error.empty()) s.error += "\n";
                s.error += p.format();
            }
            finished_revision_ = r.revision;
            ++generation_;
            return;
        }
    }
    if (needed.empty()) {
        std::lock_guard lock(mutex_);
        finished_revision_ = r.revision;
        return;
    }
    RunOptions opt;
    opt.targets = r.targets;
    opt.threads = 0;
    opt.output_dir = output_dir_;
    opt.cancel = &cancel_;
    opt.observer = this;
    opt.cache = &cache_;
    RunResult result;
    try {
        result = Executor(registry_).run(part, opt);
    } catch (const std::exception& e) {
        std::lock_guard lock(mutex_);
        for (const auto& id : needed) states_[id] = NodeRunState{NodeRunState::Kind::Failed, 0, 0, e.what()};
        finished_revision_ = r.revision;
        ++generation_;
        return;
    }
    std::lock_guard lock(mutex_);
    for (const auto& rec : result.nodes) {
        auto& s = states_[rec.id];
        switch (rec.status) {
            case NodeStatus::Computed: s = {NodeRunState::Kind::Computed, 1, rec.wall_seconds, {}}; break;
            case NodeStatus::Cached: s = {NodeRunState::Kind::Cached, 1, rec.wall_seconds, {}}; break;
            case NodeStatus::Failed: s = {NodeRunState::Kind::Failed, 0, rec.wall_seconds, rec.error}; break;
            case NodeStatus::Skipped: s = {NodeRunState::Kind::NotRun, 0, 0, rec.error}; break;
            case NodeStatus::Cancelled: s = {NodeRunState::Kind::Cancelled, 0, 0, {}}; break;
        }
        if (rec.status == NodeStatus::Computed || rec.status == NodeStatus::Cached) {
            outputs_[rec.id] = rec.outputs;
            failed_identity_.erase(rec.id);
        }
        if (rec.status == NodeStatus::Failed) failed_identity_[rec.id] = upstream_identity(part, rec.id);
    }
    if (!cancel_) {
        finished_revision_ = r.revision;
        last_run_seconds_ = result.wall_seconds;
    }
    ++generation_;
}

void Evaluator::node_started(const std::string& id) {
    std::lock_guard lock(mutex_);
    states_[id] = NodeRunState{NodeRunState::Kind::Running, 0, 0, {}};
}

void Evaluator::node_progress(const std::string& id, double fraction) {
    std::lock_guard lock(mutex_);
    auto& s = states_[id];
    s.kind = NodeRunState::Kind::Running;
    s.progress = fraction;
}

void Evaluator::node_finished(const NodeRecord& record) {
    // Published per node as it finishes, so the canvas shows a long run's progress node by node.
    std::lock_guard lock(mutex_);
    auto& s = states_[record.id];
    if (record.status == NodeStatus::Computed) s = {NodeRunState::Kind::Computed, 1, record.wall_seconds, {}};
    if (record.status == NodeStatus::Cached) s = {NodeRunState::Kind::Cached, 1, record.wall_seconds, {}};
    if (record.status == NodeStatus::Failed) s = {NodeRunState::Kind::Failed, 0, record.wall_seconds, record.error};
}

}  // namespace pf::viewer
