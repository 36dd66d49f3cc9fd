// Graphs, runs and single-node computes as Python sees them (module.cpp binds these).
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/cache.hpp"
#include "core/executor.hpp"
#include "core/graph.hpp"
#include "core/problems.hpp"
#include "python/convert.hpp"

namespace pf::python {

const NodeRegistry& registry();

// Cancels a run from another Python thread (`token.cancel()`); Ctrl-C uses the same flag. Once
// cancelled it stays so: every run given it stops (one token per run to cancel one run).
struct CancelToken {
    std::atomic<bool> flag{false};
    void cancel() { flag = true; }
};

struct PyResult {
    std::shared_ptr<RunResult> result;  // shared: views of its data outlive this object anyway
    py::object get(const std::string& target) const;
    bool contains(const std::string& target) const;
    py::list nodes() const;
    std::string report() const;
};

// A graph with its own cache: a changed parameter re-runs only its dependants.
class PyGraph {
public:
    PyGraph();
    static PyGraph load(const std::string& path);
    void save(const std::string& path) const;
    std::string to_json() const;
    void set(const std::string& target, const py::handle& value);
    py::object get(const std::string& target) const;
    void add(const std::string& type, const std::string& id, const py::dict& params);
    void connect(const std::string& from, const std::string& to);
    std::vector<Problem> validate() const;
    PyResult run(const std::optional<std::vector<std::string>>& outputs, std::optional<int> threads,
                 const std::optional<std::string>& out_dir, const py::object& progress,
                 std::shared_ptr<CancelToken> cancel);
    std::vector<std::string> node_ids() const {
        std::vector<std::string> ids;
        for (const auto& n : graph_.nodes) ids.push_back(n.id);
        return ids;
    }

private:
    Graph graph_;
    std::string file_;
    std::shared_ptr<OutputCache> cache_;
};

py::dict compute(const std::string& type, const py::dict& arguments, std::optional<int> threads,
                 const py::object& progress, std::shared_ptr<CancelToken> cancel);
py::list declarations();

}  // namespace pf::python
