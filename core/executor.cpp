#include "core/executor.hpp"

#include <oneapi/tbb/flow_graph.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <new>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include "core/memory_plan.hpp"
#include "core/slabs.hpp"
#include "core/validate.hpp"

namespace pf {

const char* node_status_name(NodeStatus s) {
    switch (s) {
        case NodeStatus::Computed: return "computed";
        case NodeStatus::Cached: return "cached";
        case NodeStatus::Failed: return "failed";
        case NodeStatus::Skipped: return "skipped";
        case NodeStatus::Cancelled: return "cancelled";
    }
    return "?";
}

bool RunResult::ok() const {
    for (const auto& n : nodes)
        if (n.status != NodeStatus::Computed && n.status != NodeStatus::Cached) return false;
    return true;
}

const NodeRecord* RunResult::find(std::string_view id) const {
    for (const auto& n : nodes)
        if (n.id == id) return &n;
    return nullptr;
}

std::size_t RunResult::count(NodeStatus s) const {
    std::size_t c = 0;
    for (const auto& n : nodes) c += n.status == s;
    return c;
}

namespace {

// 128-bit digest (two FNV-1a variants) of a cache key, as hex; names a node's result compactly
// inside the keys of its dependants.
std::string digest(const std::string& s) {
    std::uint64_t a = 1469598103934665603ull, b = 0x9e3779b97f4a7c15ull;
    for (unsigned char c : s) {
        a = (a ^ c) * 1099511628211ull;
        b = (b ^ c) * 0x100000001b3ull + 0x2545F4914F6CDD1Dull;
        b ^= b >> 29;
    }
    char buf[33];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(a),
                  static_cast<unsigned long long>(b));
    return buf;
}

std::string file_identity(const std::filesystem::path& p) {
    std::error_code ec;
    auto canonical = std::filesystem::weakly_canonical(p, ec);
    auto size = std::filesystem::file_size(p, ec);
    if (ec) return canonical.string() + "|missing";
    auto mtime = std::filesystem::last_write_time(p, ec).time_since_epoch().count();
    return canonical.string() + "|" + std::to_string(size) + "|" + std::to_string(mtime);
}

class NodeEvents : public NodeObserver {
public:
    NodeEvents(const std::string& id, RunObserver* run, NodeRecord& record) : id_(id), run_(run), record_(record) {}
    void progress(double fraction) override {
        if (run_) run_->node_progress(id_, fraction);
    }
    void warning(const std::string& message) override {
        std::lock_guard lock(mutex_);  // nodes may warn from inside parallel loops
        record_.warnings.push_back(message);
        if (run_) run_->node_warning(id_, message);
    }

private:
    const std::string& id_;
    RunObserver* run_;
    NodeRecord& record_;
    std::mutex mutex_;
};

struct Slot {
    const NodeInstance* instance = nullptr;
    const NodeType* type = nullptr;
    std::vector<std::pair<const Link*, std::size_t>> inbound;  // link, upstream slot
    NodeRecord record;
    std::vector<InputFileRecord> files;  // every input file its outputs depend on (for provenance)
    NodeDataFlow flow;                   // the information and request passes
    std::optional<FieldRequest> wanted;  // what its consumers asked, merged (request pass)
    bool target = false;
    bool linked_params = false;  // a parameter comes from a link: the hooks are not asked
    // MPI runs, rank 0: inputs gathered from distributed producers, by input port.
    std::map<std::string, Value, std::less<>> gathered;
};

class Run {
public:
    Run(const Graph& graph, const NodeRegistry& registry, const RunOptions& options, bool describe_only = false,
        bool plan_only = false)
        : graph_(graph), registry_(registry), options_(options),
          comm_(options.communicator ? *options.communicator : serial_communicator()), describe_only_(describe_only),
          plan_only_(plan_only) {}

    // plan_only: the memory plan (execute returns before running anything, and checks nothing).
    MemoryPlan take_plan() { return std::move(plan_); }

    // describe_only: what the information pass found (execute returns before running anything).
    Problems take_described_problems() { return std::move(described_problems_); }

    RunResult execute(const std::vector<std::string>& needed) {
        std::unordered_map<std::string_view, std::size_t> index;
        std::unordered_map<std::string_view, const NodeInstance*> by_id;  // lookups in O(1)
        by_id.reserve(graph_.nodes.size());
        for (const auto& n : graph_.nodes) by_id.emplace(n.id, &n);
        slots_.resize(needed.size());
        for (std::size_t i = 0; i < needed.size(); ++i) {
            index[needed[i]] = i;
            slots_[i].instance = by_id.at(needed[i]);
            slots_[i].type = registry_.find(slots_[i].instance->type);
            slots_[i].record.id = needed[i];
            slots_[i].record.type = slots_[i].instance->type;
        }
        std::set<std::pair<std::size_t, std::size_t>> edges;
        for (const auto& l : graph_.links) {
            auto to = index.find(l.to.node);
            if (to == index.end()) continue;
            std::size_t from = index.at(l.from.node);  // ancestors of a needed node are needed
            slots_[to->second].inbound.emplace_back(&l, from);
            edges.emplace(from, to->second);
            if (!slots_[to->second].type->decl.find_input(l.to.key)) slots_[to->second].linked_params = true;
        }
        const std::vector<std::string> targets = options_.targets.empty() ? graph_.sinks() : options_.targets;
        for (const auto& t : targets)
            if (auto it = index.find(t); it != index.end()) slots_[it->second].target = true;
        const std::vector<std::size_t> order = topological_order(edges);
        Problems problems = describe_pass(order);
        if (describe_only_) {
            described_problems_ = std::move(problems);
            return {};
        }
        if (!problems.empty()) {
            std::string more = problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) + " more)" : "";
            throw UserError(ErrorCode::BadGraph, "invalid graph: " + problems.front().format() + more);
        }
        if (comm_.distributed()) decide_distribution(order);
        request_pass(order);
        const int threads = options_.threads > 0 ? options_.threads : tbb::info::default_concurrency();
        // MPI runs: one node at a time, so no two nodes' working memory coincides.
        MemoryPlan plan = memory_pass(order, comm_.distributed() ? 1 : threads);
        if (plan_only_) {
            plan_ = std::move(plan);
            return {};
        }
        // MPI runs: every rank refuses when one must (the others would wait for it forever).
        const bool over = comm_.allreduce(std::int64_t(plan.over() ? 1 : 0), ReduceOp::Max) != 0;
        if (over && !plan.over()) throw UserError(ErrorCode::TooLarge, "another rank's memory plan exceeds its limit");
        if (over) {
            UserError e(ErrorCode::TooLarge, plan.refusal());
            e.where().node_id = plan.nodes[plan.largest].id;
            e.where().node_type = plan.nodes[plan.largest].type;
            throw e;
        }

        tbb::task_arena arena(threads);
        const auto t0 = std::chrono::steady_clock::now();
        if (comm_.distributed()) {
            // One node at a time, in the same order on every rank (each node still uses its threads).
            arena.execute([&] {
                for (std::size_t i : order) run_on_ranks(i);
            });
        } else arena.execute([&] {
            tbb::flow::graph fg;
            using Node = tbb::flow::continue_node<tbb::flow::continue_msg>;
            // Of the nodes ready at once, those with the longest chain of nodes after them go first:
            // the chain is the run's critical path (the main job: the potential before the
            // statistics, the isosurface and the writers, which can run beside it).
            const std::vector<std::size_t> chain = chain_lengths(order, edges);
            std::vector<std::unique_ptr<Node>> flow;
            flow.reserve(slots_.size());
            for (std::size_t i = 0; i < slots_.size(); ++i)
                flow.push_back(std::make_unique<Node>(fg, [this, i](const tbb::flow::continue_msg&) { run_guarded(i); },
                                                      static_cast<tbb::flow::node_priority_t>(chain[i])));
            std::vector<bool> has_pred(slots_.size(), false);
            for (auto [from, to] : edges) {
                tbb::flow::make_edge(*flow[from], *flow[to]);
                has_pred[to] = true;
            }
            for (std::size_t i = 0; i < slots_.size(); ++i)
                if (!has_pred[i]) flow[i]->try_put(tbb::flow::continue_msg());
            fg.wait_for_all();
        });
        RunResult result;
        result.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        result.memory_plan = std::move(plan);
        for (auto& s : slots_) result.nodes.push_back(std::move(s.record));
        if (options_.cache) {
            const std::uint64_t derived = options_.cache->derived_bytes();
            result.kept.push_back({"run_cache", options_.cache->used_bytes(), options_.cache->budget(),
                                   "node outputs and derived values (kernel spectra: " + std::to_string(derived) +
                                       " bytes) kept for later runs, within --cache-mb"});
        }
        return result;
    }

private:
    // Per slot, the number of nodes on the longest path from it to a sink (itself included).
    std::vector<std::size_t> chain_lengths(const std::vector<std::size_t>& order,
                                           const std::set<std::pair<std::size_t, std::size_t>>& edges) const {
        std::vector<std::vector<std::size_t>> out(slots_.size());
        for (auto [from, to] : edges) out[from].push_back(to);
        std::vector<std::size_t> chain(slots_.size(), 1);
        for (auto it = order.rbegin(); it != order.rend(); ++it)
            for (std::size_t next : out[*it]) chain[*it] = std::max(chain[*it], chain[next] + 1);
        return chain;
    }

    // Kahn's order of the slots (the graph is acyclic: validated).
    std::vector<std::size_t> topological_order(const std::set<std::pair<std::size_t, std::size_t>>& edges) const {
        std::vector<std::vector<std::size_t>> out(slots_.size());
        std::vector<std::size_t> pending(slots_.size(), 0), order;
        for (auto [from, to] : edges) {
            out[from].push_back(to);
            ++pending[to];
        }
        for (std::size_t i = 0; i < slots_.size(); ++i)
            if (!pending[i]) order.push_back(i);
        for (std::size_t k = 0; k < order.size(); ++k)
            for (std::size_t to : out[order[k]])
                if (--pending[to] == 0) order.push_back(to);
        return order;
    }

    ValueMap literal_params(const Slot& s) const {
        ValueMap params;
        for (const auto& pd : s.type->decl.params) params[pd.key] = literal_param_value(*s.instance, pd);
        return params;
    }

    // Calls a describe or request hook; an exception leaves what it set undone ("unknown"). The
    // node itself reports the problem (a missing file, a bad box) when it runs.
    template <class Hook>
    void call_hook(Slot& s, const Hook& hook, bool describing) {
        try {
            with_context(s, s.flow, hook);
        } catch (...) {
            if (describing) s.flow.output_info.clear();
            else s.flow.input_requests.clear();
        }
    }

    // Runs f with a context that holds the node's literal parameters and `flow` as its passes
    // (no inputs' data): the hooks' view of a node before anything runs.
    template <class F>
    void with_context(Slot& s, NodeDataFlow& flow, const F& f) {
        ValueMap inputs, outputs;
        const ValueMap params = literal_params(s);
        ComputeContext ctx(s.type->decl, s.record.id, inputs, params, outputs, options_.cancel, nullptr, graph_.base_dir,
                           options_.output_dir);
        ctx.attach_dataflow(&flow, false);
        f(ctx);
    }

    // Information, downstream: each node's inputs get what their upstream outputs said, and a
    // field whose dimension is known only now (through a Crop, say) is checked against the port
    // here, before anything runs.
    Problems describe_pass(const std::vector<std::size_t>& order) {
        Problems problems;
        for (std::size_t i : order) {
            Slot& s = slots_[i];
            const NodeDecl& decl = s.type->decl;
            for (const auto& [link, up] : s.inbound) {
                const PortDecl* in = decl.find_input(link->to.key);
                if (!in) continue;
                auto it = slots_[up].flow.output_info.find(link->from.key);
                if (it == slots_[up].flow.output_info.end()) continue;
                s.flow.input_info[link->to.key] = it->second;
                const auto* f = std::get_if<FieldInfo>(&it->second);
                if (in->dimension && f && f->dimension && *f->dimension != *in->dimension)
                    problems.push_back(Problem{s.record.id, in->key, {},
                                               "input '" + in->key + "' expects " + dimension_text(*in->dimension) +
                                                   " but " + link->from.node + "." + link->from.key + " will give " +
                                                   dimension_text(*f->dimension) + " (known before running, from what the nodes before it say they will produce)"});
            }
            if (decl.describe && !s.linked_params) call_hook(s, decl.describe, true);
        }
        return problems;
    }

    // The grid of a node's first field output, when its information is known.
    static const Grid3* output_grid(const Slot& s, std::string_view port = {}) {
        for (const auto& [key, info] : s.flow.output_info)
            if (port.empty() || key == port)
                if (const auto* f = std::get_if<FieldInfo>(&info)) return &f->grid;
        return nullptr;
    }

    // This rank's rows of a grid, as a box (core/slabs.hpp).
    Box3 my_slab(const Grid3& g) const { return slab_box(g, comm_.rank(), comm_.size()); }

    // MPI runs: which nodes run on slabs. A node runs distributed when it declares a Distribution,
    // its parameters are its own, every node it reads from is distributed too (else its inputs
    // exist on rank 0 only), and the grids of its field outputs and inputs are known and have at
    // least a row per rank. The others run on rank 0.
    void decide_distribution(const std::vector<std::size_t>& order) {
        const auto enough_rows = [&](const PortInfoMap& m) {
            for (const auto& [key, info] : m)
                if (const auto* f = std::get_if<FieldInfo>(&info))
                    if (f->grid.dims[0] < static_cast<std::size_t>(comm_.size())) return false;
            return true;
        };
        for (std::size_t i : order) {
            Slot& s = slots_[i];
            const NodeDecl& decl = s.type->decl;
            s.flow.communicator = &comm_;
            bool field_outputs = false;
            for (const auto& out : decl.outputs)
                field_outputs = field_outputs || out.type == ValueType::ScalarField3D || out.type == ValueType::VectorField3D;
            bool d = decl.distribution != Distribution::RankZero && !s.linked_params && (decl.describe || !field_outputs);
            for (const auto& [link, up] : s.inbound) d = d && slots_[up].flow.distributed;
            for (const auto& out : decl.outputs)
                if (out.type == ValueType::ScalarField3D || out.type == ValueType::VectorField3D)
                    d = d && std::holds_alternative<FieldInfo>(s.flow.output_info[out.key]);
            for (const auto& in : decl.inputs)
                if (in.type == ValueType::ScalarField3D || in.type == ValueType::VectorField3D) {
                    auto it = s.flow.input_info.find(in.key);
                    if (it != s.flow.input_info.end()) d = d && std::holds_alternative<FieldInfo>(it->second);
                    else if (!in.optional) d = false;
                }
            d = d && enough_rows(s.flow.output_info) && enough_rows(s.flow.input_info);
            // Every rank must decide alike (a file one rank cannot read leaves its information
            // unknown there): distributed only where it is on all of them.
            d = comm_.allreduce(std::int64_t(d ? 1 : 0), ReduceOp::Min) != 0;
            s.flow.distributed = d;
            s.record.distributed = d;
        }
    }

    // MPI runs: one node on every rank. A distributed node runs everywhere and the ranks agree on
    // its outcome; a node on rank 0 gets its inputs gathered there, and the others take its outcome.
    void run_on_ranks(std::size_t i) {
        Slot& s = slots_[i];
        NodeRecord& rec = s.record;
        const int me = comm_.rank();
        agree_on_cancel();
        if (s.flow.distributed) {
            run_guarded(i);
            const bool ok = rec.status == NodeStatus::Computed || rec.status == NodeStatus::Cached;
            if (!ok && rec.status == NodeStatus::Failed && s.type->decl.distribution == Distribution::Collective &&
                !rec.error_code) {
                // Not a UserError (which a collective node raises on every rank alike, after
                // agreeing): the other ranks may be inside a collective step this one never reaches.
                std::fprintf(stderr, "plasmaflow: rank %d of %d: %s; stopping every rank\n", me, comm_.size(),
                             rec.error.c_str());
                std::fflush(stderr);
                comm_.abort(3);
            }
            agree_on_outcome(s);
            if (s.type->decl.distribution == Distribution::Collective &&
                (rec.status == NodeStatus::Computed || rec.status == NodeStatus::Cached))
                complete_ghost_rows(s);
            return;
        }
        // Gather what distributed producers hold (every rank takes part), unless one failed.
        bool ups_ok = true;
        for (const auto& [link, up] : s.inbound) {
            const auto st = slots_[up].record.status;
            ups_ok = ups_ok && (st == NodeStatus::Computed || st == NodeStatus::Cached);
        }
        std::string gather_error;
        if (ups_ok)
            for (const auto& [link, up] : s.inbound) {
                if (!slots_[up].flow.distributed) continue;
                auto out = slots_[up].record.outputs.find(link->from.key);
                const Grid3* whole = output_grid(slots_[up], link->from.key);
                const Value piece = out == slots_[up].record.outputs.end() ? Value{} : out->second;
                try {
                    Value v = whole ? gather_rows(piece, *whole, comm_) : piece;
                    if (me == 0) s.gathered[link->to.key] = std::move(v);
                } catch (const std::exception& e) {
                    gather_error = e.what();
                }
            }
        if (me == 0) {
            if (!gather_error.empty()) {
                rec.status = NodeStatus::Failed;
                rec.error = "node '" + rec.id + "' (" + rec.type + "): its inputs could not be gathered to rank 0: " +
                            gather_error;
                finish(s);
            } else run_guarded(i);
            s.gathered.clear();
        }
        // Rank 0's outcome is the node's outcome (its outputs stay on rank 0).
        nlohmann::json j;
        if (me == 0) j = {{"status", static_cast<int>(rec.status)}, {"error", rec.error}, {"seconds", rec.wall_seconds}};
        j = nlohmann::json::parse(comm_.broadcast(j.dump(), 0));
        if (me != 0) {
            rec.status = static_cast<NodeStatus>(j["status"].get<int>());
            rec.error = j["error"].get<std::string>();
            rec.on_rank_zero = true;
            finish(s);
        }
    }

    // Cancellation on any rank (Ctrl-C reaches them one by one) cancels the node on all of them.
    void agree_on_cancel() {
        const std::int64_t mine = cancelled() ? 1 : 0;
        if (comm_.allreduce(mine, ReduceOp::Max) && !mine) rank_cancel_.store(true);
    }

    // A node that failed on some ranks failed on all, with the first failing rank named.
    void agree_on_outcome(Slot& s) {
        NodeRecord& rec = s.record;
        const bool ok = rec.status == NodeStatus::Computed || rec.status == NodeStatus::Cached;
        const std::int64_t bad = ok ? 0 : 1;
        if (!comm_.allreduce(bad, ReduceOp::Max)) return;
        nlohmann::json mine = {{"status", static_cast<int>(rec.status)}, {"error", rec.error}};
        const std::vector<std::string> all = comm_.allgather(mine.dump());
        for (int r = 0; r < comm_.size(); ++r) {
            const auto j = nlohmann::json::parse(all[r]);
            const auto st = static_cast<NodeStatus>(j["status"].get<int>());
            if (st == NodeStatus::Computed || st == NodeStatus::Cached) continue;
            if (r != comm_.rank() || ok) {
                rec.status = st;
                rec.outputs.clear();
            }
            rec.error = "rank " + std::to_string(r) + " of " + std::to_string(comm_.size()) + ": " +
                        j["error"].get<std::string>();
            break;
        }
    }

    // A collective node computes its own rows; its consumers on slabs may have asked for ghost rows.
    void complete_ghost_rows(Slot& s) {
        for (const auto& out : s.type->decl.outputs) {
            if (out.type != ValueType::ScalarField3D && out.type != ValueType::VectorField3D) continue;
            const Grid3* whole = output_grid(s, out.key);
            auto it = s.record.outputs.find(out.key);
            const Value piece = it == s.record.outputs.end() ? Value{} : it->second;
            if (!whole) continue;
            Value v = complete_rows(piece, s.flow.request.box, *whole, comm_);
            if (it != s.record.outputs.end()) it->second = std::move(v);
        }
    }

    // Requests, upstream: consumers before producers.
    void request_pass(const std::vector<std::size_t>& order) {
        for (auto k = order.rbegin(); k != order.rend(); ++k) {
            Slot& s = slots_[*k];
            const NodeDecl& decl = s.type->decl;
            FieldRequest r = FieldRequest::full();
            if (options_.use_requests) {
                std::optional<FieldRequest> want = s.wanted;
                if (s.target) {
                    auto it = options_.output_requests.find(s.record.id);
                    FieldRequest mine = it == options_.output_requests.end() ? FieldRequest::full() : it->second;
                    if (const Grid3* g = output_grid(s); g && s.flow.distributed) mine.box = mine.box.intersected(my_slab(*g));
                    want = want ? want->merged(mine) : mine;
                }
                r = want.value_or(FieldRequest::full());
                const Grid3* g = output_grid(s);
                if (auto c = options_.output_coarsening.find(s.record.id); g && c != options_.output_coarsening.end()) {
                    // A preview caps the spacing of what everyone downstream gets.
                    for (int a = 0; a < 3; ++a)
                        r.max_spacing[a] = std::max(r.max_spacing[a], c->second * std::abs(g->spacing[a]));
                }
                if (g) r = normalized(r, *g);
                else r = FieldRequest::full();  // nothing known to cut: the whole
            }
            s.flow.request = r;
            s.record.request = r;
            s.record.output_info = s.flow.output_info;
            if (options_.use_requests && decl.request_inputs && !s.linked_params) call_hook(s, decl.request_inputs, false);
            for (const auto& [link, up] : s.inbound) {
                if (!decl.find_input(link->to.key)) continue;
                auto it = s.flow.input_requests.find(link->to.key);
                FieldRequest q = it == s.flow.input_requests.end() ? FieldRequest::full() : it->second;
                if (comm_.distributed() && slots_[up].flow.distributed) {
                    // The slabs are decided here. A node on rank 0, and a collective node, need of a
                    // distributed producer only the rank's own rows (gathered, or exchanged by the
                    // node); a node on slabs asks for its rows and their ghost rows already.
                    const bool own_rows = !s.flow.distributed || decl.distribution == Distribution::Collective;
                    const Grid3* g = output_grid(slots_[up], link->from.key);
                    if (own_rows && g) q.box = q.box.intersected(my_slab(*g));
                }
                auto& w = slots_[up].wanted;
                w = w ? w->merged(q) : q;
            }
        }
    }

    // The memory plan (core/memory_plan.hpp), after the requests: each node's outputs as the
    // requests shape them (a reader's what it will read, and every node after it re-described
    // from those), its hook's working memory, and the run's peak against the budget.
    MemoryPlan memory_pass(const std::vector<std::size_t>& order, int threads) {
        MemoryPlan plan;
        const MemoryLimit limit = options_.memory_limit ? *options_.memory_limit : default_memory_limit();
        plan.limit = limit.bytes;
        plan.limit_source = limit.source;
        std::vector<PortInfoMap> planned(slots_.size());  // each slot's outputs, as they will be
        std::vector<std::uint64_t> working;
        plan.nodes.reserve(order.size());
        for (std::size_t i : order) {
            Slot& s = slots_[i];
            const NodeDecl& decl = s.type->decl;
            NodeDataFlow flow;
            flow.request = s.flow.request;
            flow.communicator = s.flow.communicator;  // MPI runs: the hooks plan this rank's share
            flow.distributed = s.flow.distributed;
            for (const auto& [link, up] : s.inbound) {
                if (!decl.find_input(link->to.key)) continue;
                if (auto it = planned[up].find(link->from.key); it != planned[up].end())
                    flow.input_info[link->to.key] = it->second;
            }
            NodeMemory m{s.record.id, s.record.type, false, 0, 0, {}};
            // MPI runs: a node on rank 0 gets its distributed inputs gathered there, whole (the
            // producers' grids before any request), beside the rank's own pieces; the other ranks
            // do not run it.
            std::uint64_t gathered = 0;
            const bool on_rank_zero = comm_.distributed() && !s.flow.distributed;
            if (on_rank_zero)
                for (const auto& [link, up] : s.inbound) {
                    if (!decl.find_input(link->to.key) || !slots_[up].flow.distributed) continue;
                    auto it = slots_[up].flow.output_info.find(link->from.key);
                    if (it == slots_[up].flow.output_info.end()) continue;
                    flow.input_info[link->to.key] = it->second;
                    if (const auto* f = std::get_if<FieldInfo>(&it->second)) gathered += field_bytes(*f);
                }
            if (s.flow.distributed && decl.distribution == Distribution::Collective) {
                // Its hook plans this rank's share of the whole (a slab of the FFT's arrays), so it
                // sees the whole grids; what it passes on is its piece, as its request shapes it.
                flow.input_info = s.flow.input_info;
                flow.output_info = s.flow.output_info;
                estimate(s, flow, m);
                planned[i] = s.flow.output_info;
                for (auto& [port, info] : planned[i])
                    if (auto* f = std::get_if<FieldInfo>(&info))
                        f->grid = selected_grid(f->grid, select_samples(f->grid, s.flow.request));
            } else if (s.linked_params) {
                m.what = "a parameter comes from a link: sizes known only when it runs";
            } else {
                if (decl.reads_request || s.inbound.empty() || !decl.describe) {
                    flow.output_info = s.flow.output_info;  // a source's, or what the passes said
                    if (decl.reads_request && !s.flow.request.is_full())
                        for (auto& [port, info] : flow.output_info)
                            if (auto* f = std::get_if<FieldInfo>(&info))
                                f->grid = selected_grid(f->grid, select_samples(f->grid, s.flow.request));
                } else {
                    try {
                        with_context(s, flow, decl.describe);
                    } catch (...) {
                        flow.output_info.clear();  // unknown
                    }
                }
                planned[i] = flow.output_info;
                estimate(s, flow, m);
            }
            if (on_rank_zero && comm_.rank() != 0) {
                m = NodeMemory{s.record.id, s.record.type, true, 0, 0, "runs on rank 0"};
            } else if (on_rank_zero && gathered > 0) {
                m.working += gathered;
                m.what += std::string(m.what.empty() ? "" : "; ") + "its inputs gathered on rank 0 (" +
                          std::to_string(gathered >> 20) + " MiB)";
            }
            plan.outputs += m.outputs;
            working.push_back(m.working);
            plan.nodes.push_back(std::move(m));
        }
        // The largest working needs of `threads` nodes may coincide (independent branches).
        std::vector<std::uint64_t> sorted = working;
        const std::size_t k = std::min<std::size_t>(sorted.size(), static_cast<std::size_t>(std::max(1, threads)));
        std::partial_sort(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end(),
                          std::greater<>());
        for (std::size_t j = 0; j < k; ++j) plan.working += sorted[j];
        for (std::size_t j = 0; j < plan.nodes.size(); ++j)
            if (plan.nodes[j].outputs + plan.nodes[j].working >
                plan.nodes[plan.largest].outputs + plan.nodes[plan.largest].working)
                plan.largest = j;
        return plan;
    }

    // A node's need: its memory hook, else the sizes of its field and particle outputs.
    void estimate(Slot& s, NodeDataFlow& flow, NodeMemory& m) {
        const NodeDecl& decl = s.type->decl;
        std::optional<MemoryNeed> need;
        if (decl.memory) {
            try {
                with_context(s, flow, [&](ComputeContext& ctx) { need = decl.memory(ctx); });
            } catch (...) {
                need.reset();
            }
        }
        std::uint64_t described = 0;
        bool all_described = true;
        for (const auto& port : decl.outputs) {
            auto it = flow.output_info.find(port.key);
            const PortInfo* info = it == flow.output_info.end() ? nullptr : &it->second;
            if (const auto* f = info ? std::get_if<FieldInfo>(info) : nullptr) described += field_bytes(*f);
            else if (const auto* p = info ? std::get_if<ParticleInfo>(info) : nullptr) described += particle_bytes(p->count);
            else if (!is_plain_type(port.type) && port.type != ValueType::Histogram) all_described = false;
        }
        if (need) {
            m.known = true;
            m.outputs = need->outputs.value_or(described);
            m.working = need->working;
            m.what = need->what;
        } else {
            m.known = all_described;
            m.outputs = described;
            if (!all_described) m.what = "its outputs' size is known only when it runs";
        }
    }

    bool cancelled() const {
        return (options_.cancel && options_.cancel->load(std::memory_order_relaxed)) || rank_cancel_.load();
    }

    void finish(Slot& s) {
        if (options_.observer) options_.observer->node_finished(s.record);
    }

    // Nothing may escape a flow-graph body: an exception there would cancel every other branch.
    void run_guarded(std::size_t i) {
        try {
            run_slot(i);
        } catch (const std::exception& e) {
            NodeRecord& rec = slots_[i].record;
            rec.status = NodeStatus::Failed;
            rec.error = "node '" + rec.id + "' (" + rec.type + "): internal error: " + e.what();
            finish(slots_[i]);
        }
    }

    void run_slot(std::size_t i) {
        Slot& s = slots_[i];
        NodeRecord& rec = s.record;
        const NodeDecl& decl = s.type->decl;
        if (cancelled()) {
            rec.status = NodeStatus::Cancelled;
            rec.error = "node '" + rec.id + "' (" + rec.type + "): cancelled before it started";
            return finish(s);
        }
        // An upstream failure stops this node; say which node it was.
        for (const auto& [link, up] : s.inbound) {
            const NodeRecord& u = slots_[up].record;
            if (u.status == NodeStatus::Computed || u.status == NodeStatus::Cached) continue;
            rec.status = u.status == NodeStatus::Cancelled ? NodeStatus::Cancelled : NodeStatus::Skipped;
            rec.error = "node '" + rec.id + "' (" + rec.type + "): not run because upstream node '" + u.id + "' " +
                        (u.status == NodeStatus::Failed ? "failed" : "did not run");
            return finish(s);
        }

        ValueMap inputs, params;
        std::string key = decl.type;
        std::string failure;
        for (const auto& [link, up] : s.inbound) {
            const NodeRecord& u = slots_[up].record;
            const Value* out = nullptr;
            if (auto g = s.gathered.find(link->to.key); g != s.gathered.end()) out = &g->second;  // MPI: on rank 0
            else if (auto o = u.outputs.find(link->from.key); o != u.outputs.end()) out = &o->second;
            if (!out || is_empty(*out)) {
                failure = "upstream node '" + u.id + "' produced no output '" + link->from.key + "'";
                continue;
            }
            if (const PortDecl* in = decl.find_input(link->to.key)) {
                // A field whose dimension became known only now (read from a file) must still
                // match what the port expects.
                std::optional<UnitDimension> have;
                if (auto f = value_as<ScalarField3D>(*out)) have = f->dimension();
                if (auto f = value_as<VectorField3D>(*out)) have = f->dimension();
                if (in->dimension && have && *have != *in->dimension) {
                    failure = "input '" + in->key + "' expects " + dimension_text(*in->dimension) + " but " + u.id +
                              "." + link->from.key + " gives " + dimension_text(*have);
                    continue;
                }
                inputs[link->to.key] = *out;
            } else {
                const ParamDecl* pd = decl.find_param(link->to.key);
                std::string why = check_param_value(*pd, *out);
                auto v = coerce_plain(*out, pd->type);
                if (!why.empty()) {
                    failure = "parameter '" + pd->key + "' (linked from " + u.id + "." + link->from.key + "): " + why;
                    continue;
                }
                params[pd->key] = v ? *v : Value{};
            }
            key += "|in:" + link->to.key + "=" + u.cache_key + "." + link->from.key;
        }
        for (const auto& pd : decl.params) {
            if (!params.count(pd.key)) params[pd.key] = literal_param_value(*s.instance, pd);
            const Value& v = params[pd.key];
            key += "|p:" + pd.key + "=" + plain_to_string(v);
            if (pd.file_role == FileRole::Input && !std::get<std::string>(v).empty()) {
                std::filesystem::path p(std::get<std::string>(v));
                if (p.is_relative()) p = graph_.base_dir / p;
                key += "|file:" + file_identity(p);
            } else if (pd.file_role == FileRole::Output) {
                key += "|out:" + options_.output_dir.string();
            }
        }
        if (decl.cache_identity) {
            std::map<std::string, Value, std::less<>> literal(params.begin(), params.end());
            try {
                key += "|id:" + decl.cache_identity(literal, graph_.base_dir);
            } catch (...) {  // a hook must not throw; without it the key is still the parameters
            }
        }
        const std::string base_key = key;
        const bool by_request = decl.reads_request && !s.flow.request.is_full();
        if (by_request) key += "|req:" + s.flow.request.key();
        rec.cache_key = digest(key);
        std::vector<InputFileRecord> upstream_files;
        for (const auto& [link, up] : s.inbound) merge_input_files(upstream_files, slots_[up].files);

        if (options_.observer) options_.observer->node_started(rec.id);
        const auto t0 = std::chrono::steady_clock::now();
        auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
        if (!failure.empty()) {
            rec.status = NodeStatus::Failed;
            rec.error = "node '" + rec.id + "' (" + rec.type + "): " + failure;
            return finish(s);
        }
        // MPI runs keep no cache: a rank's outputs are pieces, which the keys do not say.
        OutputCache* cache = decl.cacheable && !comm_.distributed() ? options_.cache : nullptr;
        if (cache) {
            std::optional<OutputCache::Hit> hit = cache->find_with_files(key);
            if (!hit && by_request)
                if (auto cover = cache->find_covering(base_key, s.flow.request)) {
                    // Computed for more than this request: cut to what a fresh run would give.
                    for (auto& [port, v] : cover->hit.outputs) v = serve_request(v, s.flow.request, output_grid(s, port));
                    hit = std::move(cover->hit);
                }
            if (hit) {
                rec.outputs = std::move(hit->outputs);
                rec.files_read = std::move(hit->files);
                s.files = std::move(upstream_files);
                merge_input_files(s.files, rec.files_read);
                rec.status = NodeStatus::Cached;
                record_sizes(rec);
                rec.wall_seconds = elapsed();
                return finish(s);
            }
        }
        NodeEvents events(rec.id, options_.observer, rec);
        ValueMap outputs;
        InputFileHasher own_files(rec.id, options_.provenance && options_.provenance->hash_inputs, options_.cancel);
        try {
            // A collective node is not cancelled half-way on one rank (the others would wait for it):
            // MPI runs cancel between nodes (agree_on_cancel).
            const bool collective = comm_.distributed() && s.flow.distributed && decl.distribution == Distribution::Collective;
            ComputeContext ctx(decl, rec.id, inputs, params, outputs, collective ? nullptr : options_.cancel, &events,
                               graph_.base_dir, options_.output_dir);
            ctx.attach_provenance(options_.provenance, &upstream_files, &own_files);
            ctx.attach_dataflow(&s.flow, true);
            // Derived values (kernel spectra) go to the run's cache too. On ranks each rank's cache
            // may hold different ones: a collective kernel agrees on a hit before using it
            // (kernels/poisson/poisson_mpi.cpp, kernel_block).
            ctx.attach_derived_store(options_.cache);
            // Hashing starts now, beside the node's own reading of the same files.
            for (const auto& pd : decl.params)
                if (pd.file_role == FileRole::Input) ctx.note_input_file(ctx.path(pd.key));
            s.type->compute(ctx);
            rec.status = NodeStatus::Computed;
        } catch (UserError& e) {
            if (e.where().node_id.empty()) {
                e.where().node_id = rec.id;
                e.where().node_type = rec.type;
            }
            rec.status = e.code() == ErrorCode::Cancelled ? NodeStatus::Cancelled : NodeStatus::Failed;
            rec.error = e.format();
            rec.error_code = e.code();
            rec.error_where = e.where();
        } catch (const Cancelled&) {
            rec.status = NodeStatus::Cancelled;
            rec.error = "node '" + rec.id + "' (" + rec.type + "): cancelled";
        } catch (const std::bad_alloc&) {
            rec.status = NodeStatus::Failed;
            rec.error = "node '" + rec.id + "' (" + rec.type + "): out of memory";
        } catch (const std::exception& e) {
            rec.status = NodeStatus::Failed;
            rec.error = "node '" + rec.id + "' (" + rec.type + "): internal error: " + e.what();
        }
        rec.wall_seconds = elapsed();
        if (rec.status == NodeStatus::Computed) {
            rec.outputs = std::move(outputs);
            rec.files_read = own_files.finish();
            s.files = std::move(upstream_files);
            merge_input_files(s.files, rec.files_read);
            std::size_t bytes = record_sizes(rec);
            if (s.flow.bytes_noted) rec.bytes_read = s.flow.bytes_read;
            rec.transfers = s.flow.transfers;
            if (cache)
                cache->insert(key, rec.outputs, bytes, rec.files_read, decl.reads_request ? base_key : std::string(),
                              decl.reads_request ? s.flow.request : FieldRequest::full());
        }
        finish(s);
    }

    static std::size_t record_sizes(NodeRecord& rec) {
        std::size_t total = 0;
        for (const auto& [port, v] : rec.outputs) {
            std::size_t b = byte_size(v);
            rec.output_bytes[port] = b;
            total += b;
        }
        return total;
    }

    const Graph& graph_;
    const NodeRegistry& registry_;
    const RunOptions& options_;
    const Communicator& comm_;
    std::atomic<bool> rank_cancel_{false};  // MPI runs: another rank was cancelled
    bool describe_only_ = false;
    bool plan_only_ = false;
    MemoryPlan plan_;
    std::vector<Slot> slots_;
    Problems described_problems_;  // describe_only: what the information pass found
};

}  // namespace

RunResult Executor::run(const Graph& graph, const RunOptions& options) const {
    Problems problems = validate_graph(graph, registry_);
    if (!problems.empty()) {
        std::string more = problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) + " more)" : "";
        throw UserError(ErrorCode::BadGraph, "invalid graph: " + problems.front().format() + more);
    }
    std::vector<std::string> targets = options.targets.empty() ? graph.sinks() : options.targets;
    std::unordered_set<std::string_view> ids;
    ids.reserve(graph.nodes.size());
    for (const auto& n : graph.nodes) ids.insert(n.id);
    for (const auto& t : targets)
        if (!ids.count(t)) throw UserError(ErrorCode::BadGraph, "requested output node '" + t + "' is not in the graph");
    const std::vector<std::string> needed = graph.ancestors_of(targets);
    if (!options.writes_anywhere && !options.output_dir.empty()) {
        Problems outside = check_output_paths(graph, registry_, options.output_dir, needed);
        if (!outside.empty())
            throw UserError(ErrorCode::BadGraph, outside.front().format() +
                                                     (outside.size() > 1 ? " (and " + std::to_string(outside.size() - 1) +
                                                                               " more)"
                                                                         : ""));
    }
    return Run(graph, registry_, options).execute(needed);
}

namespace {

// "full", or the box (null for an unbounded side) and the coarsest spacing asked (0 = finest).
nlohmann::ordered_json request_json(const FieldRequest& r) {
    using json = nlohmann::ordered_json;
    if (r.is_full()) return "full";
    auto side = [](const Vec3& v) {
        json a = json::array();
        for (double x : v) a.push_back(std::isfinite(x) ? json(x) : json(nullptr));
        return a;
    };
    return json{{"box_lo", side(r.box.lo)}, {"box_hi", side(r.box.hi)}, {"max_spacing", r.max_spacing}};
}

}  // namespace

Problems describe_graph(const Graph& graph, const NodeRegistry& registry, const std::vector<std::string>& targets) {
    if (Problems invalid = validate_graph(graph, registry); !invalid.empty()) return invalid;
    RunOptions options;
    options.targets = targets;
    Run run(graph, registry, options, true);
    run.execute(graph.ancestors_of(targets.empty() ? graph.sinks() : targets));
    return run.take_described_problems();
}

MemoryPlan plan_memory(const Graph& graph, const NodeRegistry& registry, const RunOptions& options) {
    if (Problems invalid = validate_graph(graph, registry); !invalid.empty())
        throw UserError(ErrorCode::BadGraph, "invalid graph: " + invalid.front().format());
    Run run(graph, registry, options, false, true);
    run.execute(graph.ancestors_of(options.targets.empty() ? graph.sinks() : options.targets));
    return run.take_plan();
}

namespace {

nlohmann::ordered_json memory_plan_json(const MemoryPlan& plan) {
    using json = nlohmann::ordered_json;
    json nodes = json::array();
    for (const auto& n : plan.nodes) {
        json jn = {{"id", n.id}, {"type", n.type}, {"known", n.known}};
        if (n.known) {
            jn["outputs_bytes"] = n.outputs;
            jn["working_bytes"] = n.working;
        }
        if (!n.what.empty()) jn["what"] = n.what;
        nodes.push_back(std::move(jn));
    }
    return json{{"peak_bytes", plan.peak()},   {"outputs_bytes", plan.outputs}, {"working_bytes", plan.working},
                {"limit_bytes", plan.limit},   {"limit", plan.limit_source},   {"nodes", std::move(nodes)}};
}

}  // namespace

std::string run_report_json(const RunResult& result) {
    using json = nlohmann::ordered_json;
    json root;
    root["ok"] = result.ok();
    root["wall_seconds"] = result.wall_seconds;
    root["memory_plan"] = memory_plan_json(result.memory_plan);
    json nodes = json::array();
    for (const auto& n : result.nodes) {
        json jn;
        jn["id"] = n.id;
        jn["type"] = n.type;
        jn["status"] = node_status_name(n.status);
        jn["from_cache"] = n.status == NodeStatus::Cached;
        jn["wall_seconds"] = n.wall_seconds;
        json outs = json::object();
        for (const auto& [port, v] : n.outputs) {
            json o;
            o["bytes"] = n.output_bytes.count(port) ? n.output_bytes.at(port) : 0;
            if (auto d = std::get_if<double>(&v)) o["value"] = *d;
            if (auto i = std::get_if<std::int64_t>(&v)) o["value"] = *i;
            outs[port] = std::move(o);
        }
        jn["outputs"] = std::move(outs);
        jn["request"] = request_json(n.request);
        json grids = json::object();
        for (const auto& [port, v] : n.outputs) {
            const Grid3* g = nullptr;
            if (auto f = value_as<ScalarField3D>(v)) g = &f->grid();
            if (auto f = value_as<VectorField3D>(v)) g = &f->grid();
            if (g) grids[port] = {{"dims", g->dims}, {"spacing", g->spacing}, {"origin", g->origin}};
        }
        if (!grids.empty()) jn["grid"] = std::move(grids);
        if (n.bytes_read) jn["bytes_read"] = *n.bytes_read;
        if (n.distributed) jn["distributed"] = true;  // MPI runs: on every rank's slab
        if (n.transfers.any())
            jn["transfers"] = {{"to_device", {{"copies", n.transfers.to_device}, {"bytes", n.transfers.to_device_bytes}}},
                               {"to_host", {{"copies", n.transfers.to_host}, {"bytes", n.transfers.to_host_bytes}}}};
        if (!n.files_read.empty()) {
            json files = json::array();
            for (const auto& f : n.files_read) {
                json jf = {{"path", f.path}, {"size", f.size}, {"mtime", f.mtime}};
                if (!f.sha256.empty()) jf["sha256"] = f.sha256;
                files.push_back(std::move(jf));
            }
            jn["files_read"] = std::move(files);
        }
        if (!n.error.empty()) jn["error"] = n.error;
        if (!n.warnings.empty()) jn["warnings"] = n.warnings;
        nodes.push_back(std::move(jn));
    }
    root["nodes"] = std::move(nodes);
    json kept = json::array();
    for (const auto& k : result.kept)
        kept.push_back({{"name", k.name}, {"bytes", k.bytes}, {"budget_bytes", k.budget}, {"what", k.what}});
    root["kept"] = std::move(kept);
    return root.dump(2) + "\n";
}

}  // namespace pf
