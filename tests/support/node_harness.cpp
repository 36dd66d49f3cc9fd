#include "tests/support/node_harness.hpp"

#include <atomic>
#include <mutex>
#include <random>

#include "core/validate.hpp"
#include "nodes/register_all_nodes.hpp"

namespace pf::test {

const NodeRegistry& registry() { return built_in_registry(); }

double NodeRun::number(const std::string& port) const {
    auto it = outputs.find(port);
    if (it == outputs.end()) throw std::runtime_error("no output " + port);
    auto v = coerce_plain(it->second, ValueType::Number);
    if (!v) throw std::runtime_error("output " + port + " is not a number");
    return std::get<double>(*v);
}

namespace {
namespace node_harness_impl {
class CollectWarnings : public NodeObserver {
public:
    void progress(double) override {}
    void warning(const std::string& m) override {
        std::lock_guard lock(mutex);
        warnings.push_back(m);
    }
    std::mutex mutex;
    std::vector<std::string> warnings;
};
}  // namespace node_harness_impl
}  // namespace

namespace {
namespace node_harness_impl {
class CancelAt : public NodeObserver {
public:
    CancelAt(std::atomic<bool>& flag, double at) : flag_(flag), at_(at) {}
    void progress(double f) override {
        if (f >= at_) flag_ = true;
    }
    void warning(const std::string&) override {}

private:
    std::atomic<bool>& flag_;
    double at_;
};

ValueMap resolve_params(const NodeType& t, std::map<std::string, Value> params);
}  // namespace node_harness_impl
}  // namespace

bool stops_when_cancelled(const std::string& type, ValueMap inputs, std::map<std::string, Value> params,
                          double fraction) {
    const NodeType* t = registry().find(type);
    if (!t) throw std::runtime_error("no node type " + type);
    ValueMap resolved = node_harness_impl::resolve_params(*t, std::move(params));
    std::atomic<bool> cancel{false};
    node_harness_impl::CancelAt observer(cancel, fraction);
    ValueMap outputs;
    ComputeContext ctx(t->decl, "test", inputs, resolved, outputs, &cancel, &observer, {}, {});
    try {
        t->compute(ctx);
    } catch (const Cancelled&) {
        return true;
    }
    return false;
}

namespace {
namespace node_harness_impl {
ValueMap resolve_params(const NodeType& t, std::map<std::string, Value> params) {
    NodeInstance inst{"test", t.decl.type, std::move(params)};
    ValueMap resolved;
    for (const auto& [key, v] : inst.params)
        if (!t.decl.find_param(key)) throw std::runtime_error("test sets unknown parameter " + key);
    for (const auto& pd : t.decl.params) {
        auto it = inst.params.find(pd.key);
        if (it != inst.params.end()) {
            std::string why = check_param_value(pd, it->second);
            if (!why.empty())
                throw UserError(ErrorCode::BadParameter, why,
                                ErrorContext{"test", t.decl.type, "parameter '" + pd.key + "'", {}, {}});
        }
        resolved[pd.key] = literal_param_value(inst, pd);
    }
    return resolved;
}
}  // namespace node_harness_impl
}  // namespace

NodeRun run_node(const std::string& type, ValueMap inputs, std::map<std::string, Value> params,
                 const std::filesystem::path& graph_dir, const std::filesystem::path& output_dir) {
    const NodeType* t = registry().find(type);
    if (!t) throw std::runtime_error("no node type " + type);
    ValueMap resolved = node_harness_impl::resolve_params(*t, std::move(params));
    node_harness_impl::CollectWarnings observer;
    std::atomic<bool> cancel{false};
    NodeRun run;
    ComputeContext ctx(t->decl, "test", inputs, resolved, run.outputs, &cancel, &observer, graph_dir, output_dir);
    t->compute(ctx);
    run.warnings = observer.warnings;
    return run;
}

TempDir::TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("plasmaflow-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
}

}  // namespace pf::test
