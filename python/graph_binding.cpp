// The engine's graphs, runs and single-node computes for Python (bound in module.cpp).
#include "python/graph_binding.hpp"

#include <oneapi/tbb/info.h>
#include <oneapi/tbb/task_arena.h>
#include <pybind11/stl.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <thread>

#include "core/former_keys.hpp"
#include "core/graph_json.hpp"
#include "core/subgraph.hpp"
#include "core/validate.hpp"
#include "nodes/register_all_nodes.hpp"
#include "nodes/common/process_caches.hpp"
#include "nodes/common/software_versions.hpp"

namespace pf::python {

const NodeRegistry& registry() { return built_in_registry(); }

namespace {

const NodeType& node_type(const std::string& type) {
    const NodeType* t = registry().find(type);
    if (!t) {
        std::string known;
        for (const auto& n : registry().all()) known += (known.empty() ? "" : ", ") + n.decl.type;
        raise_error("unknown node type '" + type + "' (known: " + known + ")");
    }
    return *t;
}

// Progress and warnings from engine threads, handed to Python on the thread that waits.
class EventQueue : public RunObserver, public NodeObserver {
public:
    explicit EventQueue(std::string single_node = {}) : single_(std::move(single_node)) {}
    void node_progress(const std::string& id, double f) override { push(id, f, {}); }
    void node_warning(const std::string& id, const std::string& m) override { push(id, -1.0, m); }
    void node_finished(const NodeRecord& r) override { push(r.id, 1.0, {}); }
    void progress(double f) override { push(single_, f, {}); }
    void warning(const std::string& m) override { push(single_, -1.0, m); }

    struct Event {
        std::string node;
        double fraction;  // < 0: a warning
        std::string message;
    };
    std::vector<Event> take() {
        std::lock_guard lock(mutex_);
        return std::exchange(events_, {});
    }

private:
    void push(const std::string& id, double f, std::string m) {
        std::lock_guard lock(mutex_);
        // Progress events of one node coalesce: Python sees the latest fraction, not thousands.
        if (f >= 0.0 && f < 1.0 && !events_.empty() && events_.back().node == id && events_.back().fraction >= 0.0 &&
            events_.back().fraction < 1.0) {
            events_.back().fraction = f;
            return;
        }
        events_.push_back({id, f, std::move(m)});
    }
    std::string single_;
    std::mutex mutex_;
    std::vector<Event> events_;
};

// Runs `work` on a thread of its own while this (Python) thread waits without the GIL, wakes
// every 50 ms to hand progress to `progress`, and turns Ctrl-C (KeyboardInterrupt) into the
// engine's cancellation: the run stops at its next cancellation point, then the interrupt is
// raised here.
void run_without_gil(const std::function<void()>& work, std::atomic<bool>& cancel, EventQueue& events,
                     const py::object& progress) {
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    std::exception_ptr failure;
    std::thread worker([&] {
        try {
            work();
        } catch (...) {
            failure = std::current_exception();
        }
        std::lock_guard lock(m);
        done = true;
        cv.notify_all();
    });
    std::optional<py::error_already_set> interrupt;
    for (bool finished = false; !finished;) {
        {
            py::gil_scoped_release nogil;
            std::unique_lock lock(m);
            cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; });
            finished = done;
        }
        for (auto& e : events.take()) {
            if (e.fraction < 0.0) {
                PyErr_WarnEx(py::module_::import("plasmaflow").attr("NodeWarning").ptr(),
                             ("node '" + e.node + "': " + e.message).c_str(), 1);
                if (PyErr_Occurred() && !interrupt) {  // warnings turned into errors
                    interrupt.emplace();
                    cancel = true;
                }
            } else if (!progress.is_none() && !interrupt) {
                try {
                    progress(e.node, e.fraction);
                } catch (py::error_already_set& err) {
                    interrupt.emplace(std::move(err));
                    cancel = true;
                }
            }
        }
        if (!interrupt && PyErr_CheckSignals() != 0) {
            interrupt.emplace();  // fetches the KeyboardInterrupt
            cancel = true;
        }
    }
    {
        py::gil_scoped_release nogil;
        worker.join();
    }
    if (interrupt) throw *interrupt;
    if (failure) std::rethrow_exception(failure);
}

[[noreturn]] void raise_user_error(const UserError& e) {
    raise_error(e.message(), e.where().node_id, e.where().key, e.where().file,
                e.code() == ErrorCode::Cancelled ? "Cancelled" : "Error");
}

std::vector<std::string> python_command() {
    std::vector<std::string> cmd = {"python"};
    try {
        for (auto a : py::module_::import("sys").attr("argv")) cmd.push_back(py::str(a));
    } catch (const py::error_already_set&) {
    }
    return cmd;
}

}  // namespace

// A Python warning (warnings.warn), e.g. for a key a graph or a call still uses after a rename.
void warn_python(const std::string& text) { py::module_::import("warnings").attr("warn")(text); }
void warn_former(const std::string& type, const std::string& old_key, const std::string& key) {
    warn_python(type + ": '" + old_key + "' is now '" + key + "'; the old key still works");
}

// -- Graph --

PyGraph::PyGraph() : cache_(std::make_shared<OutputCache>(std::size_t{2048} << 20)) {}

PyGraph PyGraph::load(const std::string& path) {
    LoadResult r = load_graph_file(path);
    if (!r.ok()) raise_error(r.problems.front().format(), r.problems.front().node_id, r.problems.front().key, path);
    for (const std::string& w : rename_former_keys(r.graph, registry())) warn_python(path + ": " + w);
    // Groups are dissolved here, as `plasmaflow run` does: set/get, validation and the run all
    // name the flattened ids ("group__inner").
    Problems flat;
    Graph graph = flatten_subgraphs(r.graph, flat);
    if (!flat.empty()) raise_error(flat.front().format(), flat.front().node_id, flat.front().key, path);
    PyGraph g;
    g.graph_ = std::move(graph);
    g.file_ = std::filesystem::absolute(path).lexically_normal().string();
    return g;
}

void PyGraph::save(const std::string& path) const {
    try {
        save_graph_file(graph_, path);
    } catch (const UserError& e) {
        raise_user_error(e);
    }
}

std::string PyGraph::to_json() const { return graph_to_json_text(graph_); }

void PyGraph::set(const std::string& target, const py::handle& value) {
    auto ep = parse_endpoint(target);
    if (!ep) raise_error("expected \"node.param\", got '" + target + "'");
    NodeInstance* n = graph_.find(ep->node);
    if (!n) raise_error("no node '" + ep->node + "' in the graph", ep->node);
    const NodeType& t = node_type(n->type);
    const ParamDecl* pd = t.decl.find_param_by_any_key(ep->key);
    if (!pd) {
        std::string list;
        for (const auto& p : t.decl.params) list += (list.empty() ? "" : ", ") + p.key;
        raise_error(n->type + " has no parameter '" + ep->key + "' (parameters: " + list + ")", n->id, ep->key);
    }
    if (pd->key != ep->key) warn_former(n->type, ep->key, pd->key);
    Value v = param_from_python(value, *pd, n->id);
    // A relative input path typed in Python is relative to the current folder, as with --set.
    if (pd->file_role == FileRole::Input)
        if (auto* s = std::get_if<std::string>(&v); s && !s->empty() && std::filesystem::path(*s).is_relative())
            v = std::filesystem::absolute(*s).lexically_normal().string();
    n->params[pd->key] = std::move(v);
}

py::object PyGraph::get(const std::string& target) const {
    auto ep = parse_endpoint(target);
    const NodeInstance* n = ep ? graph_.find(ep->node) : nullptr;
    const ParamDecl* pd = n ? node_type(n->type).decl.find_param_by_any_key(ep->key) : nullptr;
    if (!pd) raise_error("no parameter '" + target + "' in the graph");
    return plain_to_python(literal_param_value(*n, *pd));
}

void PyGraph::add(const std::string& type, const std::string& id, const py::dict& params) {
    const NodeType& t = node_type(type);
    if (!is_valid_node_id(id)) raise_error("'" + id + "' is not a valid node id ([A-Za-z_][A-Za-z0-9_-]*)", id);
    if (graph_.find(id)) raise_error("a node '" + id + "' is already in the graph", id);
    NodeInstance n{id, type, {}};
    for (auto [k, v] : params) {
        const std::string key = py::str(k);
        const ParamDecl* pd = t.decl.find_param_by_any_key(key);
        if (!pd) raise_error(type + " has no parameter '" + key + "'", id, key);
        if (pd->key != key) warn_former(type, key, pd->key);
        n.params[pd->key] = param_from_python(v, *pd, id);
    }
    graph_.nodes.push_back(std::move(n));
}

void PyGraph::connect(const std::string& from, const std::string& to) {
    auto a = parse_endpoint(from), b = parse_endpoint(to);
    if (!a || !b) raise_error("links go from \"node.output\" to \"node.input\", got '" + from + "' -> '" + to + "'");
    graph_.links.push_back(Link{*a, *b});
    // Refused at once, with validation's reason, when this link is what is wrong.
    const std::string pointer = "/links/" + std::to_string(graph_.links.size() - 1);
    for (const Problem& p : validate_graph(graph_, registry()))
        if (p.json_pointer.rfind(pointer, 0) == 0 || p.message.find("cycle") != std::string::npos) {
            graph_.links.pop_back();
            raise_error("cannot connect " + from + " -> " + to + ": " + p.message, p.node_id, p.key);
        }
}

std::vector<Problem> PyGraph::validate() const { return validate_graph(graph_, registry()); }

PyResult PyGraph::run(const std::optional<std::vector<std::string>>& outputs, std::optional<int> threads,
                      const std::optional<std::string>& out_dir, const py::object& progress,
                      std::shared_ptr<CancelToken> cancel) {
    if (!cancel) cancel = std::make_shared<CancelToken>();
    RunProvenance prov = describe_run(graph_, registry(), file_, python_command(), threads.value_or(0));
    prov.software_json = software_versions_json;
    EventQueue events;
    RunOptions opt;
    if (outputs) opt.targets = *outputs;
    opt.threads = prov.threads;
    opt.output_dir = std::filesystem::absolute(out_dir.value_or("out"));
    opt.cancel = &cancel->flag;
    opt.observer = &events;
    opt.cache = cache_.get();
    opt.provenance = &prov;
    auto result = std::make_shared<RunResult>();
    const Graph graph = graph_;  // the run sees this graph even if Python edits it meanwhile
    try {
        run_without_gil([&] { *result = Executor(registry()).run(graph, opt); }, cancel->flag, events, progress);
    } catch (const UserError& e) {
        raise_user_error(e);
    }
    for (auto& k : node::process_caches()) result->kept.push_back(std::move(k));
    PyResult r{result};
    for (const auto& n : result->nodes) {
        if (n.status == NodeStatus::Failed) {
            py::object cls = py::module_::import("plasmaflow").attr("Error");
            py::object e = cls(n.error);
            e.attr("node") = n.id;
            e.attr("key") = n.error_where.key;
            e.attr("file") = n.error_where.file;
            e.attr("result") = py::cast(r);
            PyErr_SetObject(cls.ptr(), e.ptr());
            throw py::error_already_set();
        }
    }
    if (result->count(NodeStatus::Cancelled) > 0) raise_error("the run was cancelled", {}, {}, {}, "Cancelled");
    return r;
}

// -- Result --

py::object PyResult::get(const std::string& target) const {
    auto ep = parse_endpoint(target);
    if (!ep) throw py::key_error("expected \"node.output\", got '" + target + "'");
    const NodeRecord* n = result->find(ep->node);
    if (!n) throw py::key_error("node '" + ep->node + "' did not run (not requested, or not in the graph)");
    auto it = n->outputs.find(ep->key);
    if (it == n->outputs.end()) {
        std::string list;
        for (const auto& [k, v] : n->outputs) list += (list.empty() ? "" : ", ") + k;
        throw py::key_error("node '" + ep->node + "' has no output '" + ep->key + "' (outputs: " + list + ")");
    }
    return to_python(it->second);
}

bool PyResult::contains(const std::string& target) const {
    auto ep = parse_endpoint(target);
    const NodeRecord* n = ep ? result->find(ep->node) : nullptr;
    return n && n->outputs.count(ep->key);
}

py::list PyResult::nodes() const {
    py::list out;
    for (const auto& n : result->nodes) {
        py::dict d;
        d["id"] = n.id;
        d["type"] = n.type;
        d["status"] = node_status_name(n.status);
        d["wall_seconds"] = n.wall_seconds;
        d["error"] = n.error;
        out.append(d);
    }
    return out;
}

std::string PyResult::report() const { return run_report_json(*result); }

// -- one node on arrays --

py::dict compute(const std::string& type, const py::dict& arguments, std::optional<int> threads,
                 const py::object& progress, std::shared_ptr<CancelToken> cancel) {
    const NodeType& t = node_type(type);
    const NodeDecl& d = t.decl;
    ValueMap inputs, params;
    for (auto [k, v] : arguments) {
        const std::string key = py::str(k);
        if (const PortDecl* in = d.find_input_by_any_key(key)) {
            if (in->key != key) warn_former(type, key, in->key);
            inputs[in->key] = input_from_python(v, *in, type);
        } else if (const ParamDecl* pd = d.find_param_by_any_key(key)) {
            if (pd->key != key) warn_former(type, key, pd->key);
            params[pd->key] = param_from_python(v, *pd, type);
        } else {
            std::string list;
            for (const auto& p : d.inputs) list += (list.empty() ? "" : ", ") + p.key;
            for (const auto& p : d.params) list += (list.empty() ? "" : ", ") + p.key;
            raise_error(type + " has no input or parameter '" + key + "' (it has: " + list + ")", type, key);
        }
    }
    for (const auto& in : d.inputs)
        if (!in.optional && !inputs.count(in.key)) raise_error("input '" + in.key + "' is required", type, in.key);
    for (const auto& pd : d.params) {
        if (params.count(pd.key)) continue;
        if (pd.required()) raise_error("parameter '" + pd.key + "' is required (no default)", type, pd.key);
        params[pd.key] = *coerce_plain(pd.default_value, pd.type);
    }
    if (!cancel) cancel = std::make_shared<CancelToken>();
    EventQueue events(type);
    ValueMap outputs;
    const int n = threads.value_or(tbb::info::default_concurrency());
    const auto cwd = std::filesystem::current_path();
    try {
        run_without_gil(
            [&] {
                tbb::task_arena arena(n);
                arena.execute([&] {
                    ComputeContext ctx(d, type, inputs, params, outputs, &cancel->flag, &events, cwd, cwd);
                    t.compute(ctx);
                });
            },
            cancel->flag, events, progress);
    } catch (const UserError& e) {
        if (e.where().node_id.empty()) raise_error(e.message(), type, e.where().key, e.where().file);
        raise_user_error(e);
    } catch (const Cancelled&) {
        raise_error("cancelled", type, {}, {}, "Cancelled");
    }
    py::dict out;
    for (const auto& [k, v] : outputs) out[py::str(k)] = to_python(v);
    return out;
}

py::list declarations() {
    const auto port_list = [](const std::vector<PortDecl>& ports) {
        py::list l;
        for (const auto& p : ports) {
            py::dict d;
            d["key"] = p.key;
            d["label"] = p.label;
            d["type"] = std::string(value_type_name(p.type));
            d["optional"] = p.optional;
            d["unit"] = p.unit;
            d["doc"] = p.doc;
            l.append(d);
        }
        return l;
    };
    py::list out;
    for (const auto& t : registry().all()) {
        const NodeDecl& nd = t.decl;
        py::dict d;
        d["type"] = nd.type;
        d["label"] = nd.label;
        d["category"] = nd.category;
        d["doc"] = nd.doc;
        d["inputs"] = port_list(nd.inputs);
        d["outputs"] = port_list(nd.outputs);
        py::list params;
        for (const auto& p : nd.params) {
            py::dict pd;
            pd["key"] = p.key;
            pd["label"] = p.label;
            pd["type"] = std::string(value_type_name(p.type));
            pd["default"] = plain_to_python(p.default_value);
            pd["min"] = p.min ? py::object(py::float_(*p.min)) : py::object(py::none());
            pd["max"] = p.max ? py::object(py::float_(*p.max)) : py::object(py::none());
            pd["options"] = p.options;
            pd["unit"] = p.unit;
            pd["doc"] = p.doc;
            params.append(pd);
        }
        d["params"] = params;
        out.append(d);
    }
    return out;
}

}  // namespace pf::python
