#include "core/node_type.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

#include "core/validate.hpp"

namespace pf {

ComputeContext::ComputeContext(const NodeDecl& decl, std::string node_id, const ValueMap& inputs,
                               const ValueMap& params, ValueMap& outputs,
                               const std::atomic<bool>* cancel, NodeObserver* observer,
                               std::filesystem::path graph_dir, std::filesystem::path output_dir)
    : decl_(decl),
      node_id_(std::move(node_id)),
      inputs_(inputs),
      params_(params),
      outputs_(outputs),
      cancel_(cancel),
      observer_(observer),
      graph_dir_(std::move(graph_dir)),
      output_dir_(std::move(output_dir)) {}

void ComputeContext::attach_provenance(const RunProvenance* run, const std::vector<InputFileRecord>* upstream_files,
                                       InputFileHasher* own_files) {
    run_provenance_ = run;
    upstream_files_ = upstream_files;
    own_files_ = own_files;
}

void ComputeContext::note_input_file(const std::filesystem::path& file) {
    if (own_files_) own_files_->note(file);
}

std::string ComputeContext::provenance(const std::filesystem::path& written) const {
    if (!run_provenance_) return {};
    std::vector<InputFileRecord> files;
    if (upstream_files_) files = *upstream_files_;
    if (own_files_) merge_input_files(files, own_files_->finish());
    return provenance_record(*run_provenance_, node_id_, decl_.type, written, output_dir_, files);
}

const FieldInfo* ComputeContext::input_info(std::string_view key) const {
    if (!flow_) return nullptr;
    auto it = flow_->input_info.find(key);
    return it == flow_->input_info.end() ? nullptr : std::get_if<FieldInfo>(&it->second);
}

const Communicator& ComputeContext::communicator() const {
    if (flow_ && flow_->distributed && flow_->communicator) return *flow_->communicator;
    return serial_communicator();
}

const FieldRequest& ComputeContext::request() const {
    static const FieldRequest kFull;  // immutable
    // In compute, only a node that says it reads the request gets it (its cache key holds it).
    if (!flow_ || (computing_ && !decl_.reads_request)) return kFull;
    return flow_->request;
}

void ComputeContext::set_output_info(std::string_view key, PortInfo info) {
    if (!decl_.find_output(key)) throw error(ErrorCode::Internal, key, "node has no such output port");
    if (flow_) flow_->output_info[std::string(key)] = std::move(info);
}

const FieldInfo* ComputeContext::output_info(std::string_view key) const {
    if (!flow_) return nullptr;
    auto it = flow_->output_info.find(key);
    return it == flow_->output_info.end() ? nullptr : std::get_if<FieldInfo>(&it->second);
}

void ComputeContext::request_input(std::string_view key, FieldRequest r) {
    if (!decl_.find_input(key)) throw error(ErrorCode::Internal, key, "node has no such input port");
    if (flow_) flow_->input_requests[std::string(key)] = r;
}

void ComputeContext::note_bytes_read(std::uint64_t bytes) {
    if (!flow_) return;
    flow_->bytes_read += bytes;
    flow_->bytes_noted = true;
}

void ComputeContext::note_copy_to_device(std::uint64_t bytes) const {
    if (!flow_) return;
    ++flow_->transfers.to_device;
    flow_->transfers.to_device_bytes += bytes;
}

void ComputeContext::note_copy_to_host(std::uint64_t bytes) const {
    if (!flow_) return;
    ++flow_->transfers.to_host;
    flow_->transfers.to_host_bytes += bytes;
}

bool ComputeContext::has_input(std::string_view key) const {
    auto it = inputs_.find(key);
    return it != inputs_.end() && !is_empty(it->second);
}

const Value& ComputeContext::input_value(std::string_view key) const {
    static const Value kEmpty;  // immutable: an unconnected optional input
    if (!decl_.find_input(key)) throw error(ErrorCode::Internal, key, "node has no such input port");
    auto it = inputs_.find(key);
    return it == inputs_.end() ? kEmpty : it->second;
}

const Value& ComputeContext::param(std::string_view key) const {
    auto it = params_.find(key);
    if (it == params_.end() || is_empty(it->second))
        throw error(ErrorCode::BadParameter, key, "parameter is not set");
    return it->second;
}

namespace {
template <class T>
const T& get_typed(const Value& v, const ComputeContext& ctx, std::string_view key) {
    if (auto p = std::get_if<T>(&v)) return *p;
    throw ctx.error(ErrorCode::Internal, key, "parameter has an unexpected type");
}
}  // namespace

double ComputeContext::number(std::string_view key) const { return get_typed<double>(param(key), *this, key); }
std::int64_t ComputeContext::integer(std::string_view key) const {
    return get_typed<std::int64_t>(param(key), *this, key);
}
bool ComputeContext::boolean(std::string_view key) const { return get_typed<bool>(param(key), *this, key); }
const std::string& ComputeContext::string(std::string_view key) const {
    return get_typed<std::string>(param(key), *this, key);
}
Vec3 ComputeContext::vec3(std::string_view key) const { return get_typed<Vec3>(param(key), *this, key); }
Int3 ComputeContext::int3(std::string_view key) const { return get_typed<Int3>(param(key), *this, key); }

std::filesystem::path ComputeContext::path(std::string_view key) const {
    const std::string& text = string(key);
    if (text.empty()) return {};
    std::filesystem::path p(text);
    const ParamDecl* d = decl_.find_param(key);
    const bool output = d && d->file_role == FileRole::Output;
    if (p.is_absolute()) return output ? p.lexically_normal() : p;
    const std::filesystem::path& base = output ? output_dir_ : graph_dir_;
    // An output path is normalised ("a/b/../c.h5" -> "a/c.h5"): it names the file the run reports
    // and checks against the output folder, and no folder "a/b" is made on the way.
    if (output) return (base.empty() ? p : base / p).lexically_normal();
    return base.empty() ? p : base / p;
}

void ComputeContext::set_output(std::string_view key, Value v) {
    if (!decl_.find_output(key)) throw error(ErrorCode::Internal, key, "node has no such output port");
    outputs_.insert_or_assign(std::string(key), std::move(v));
}

void ComputeContext::progress(double fraction) {
    check_cancelled();
    if (observer_) observer_->progress(std::clamp(fraction, 0.0, 1.0));
}

void ComputeContext::warn(const std::string& message) {
    if (observer_) observer_->warning(message);
}

UserError ComputeContext::error(ErrorCode code, std::string_view key, std::string message, std::string file,
                                std::string hint) const {
    ErrorContext where;
    where.node_id = node_id_;
    where.node_type = decl_.type;
    where.key = std::string(key);
    if (!where.key.empty()) {
        if (decl_.find_param(key))
            where.key = "parameter '" + where.key + "'";
        else if (decl_.find_input(key))
            where.key = "input '" + where.key + "'";
        else if (decl_.find_output(key))
            where.key = "output '" + where.key + "'";
        else
            where.key = "'" + where.key + "'";
    }
    where.file = std::move(file);
    where.hint = std::move(hint);
    return UserError(code, std::move(message), std::move(where));
}

std::vector<std::string> check_declaration(const NodeDecl& decl) {
    std::vector<std::string> problems;
    auto add = [&](const std::string& m) { problems.push_back(decl.type + ": " + m); };
    if (decl.type.empty()) add("empty type id");
    if (decl.doc.empty()) add("empty doc");
    if (decl.category.empty()) add("empty category");
    std::set<std::string> keys;
    for (const auto& p : decl.inputs) {
        if (!keys.insert(p.key).second) add("duplicate key '" + p.key + "'");
        if (p.doc.empty()) add("input '" + p.key + "' has no doc");
    }
    std::set<std::string> out_keys;
    for (const auto& p : decl.outputs) {
        if (!out_keys.insert(p.key).second) add("duplicate output key '" + p.key + "'");
        if (p.doc.empty()) add("output '" + p.key + "' has no doc");
    }
    // A former key (PortDecl/ParamDecl::former_keys) names one thing only, never a current key.
    std::set<std::string> former;
    auto add_former = [&](const std::vector<std::string>& f, std::set<std::string>& current) {
        for (const auto& k : f)
            if (!former.insert(k).second || current.count(k)) add("former key '" + k + "' is taken");
    };
    for (const auto& p : decl.params) {
        if (!keys.insert(p.key).second) add("duplicate key '" + p.key + "' (inputs and params share keys)");
        if (p.doc.empty()) add("parameter '" + p.key + "' has no doc");
        if (!is_plain_type(p.type)) add("parameter '" + p.key + "' has a data type");
        if (p.type == ValueType::Enum && p.options.empty()) add("enum '" + p.key + "' has no options");
        if (!p.required()) {
            std::string why = check_param_value(p, p.default_value);
            if (!why.empty()) add("default of '" + p.key + "': " + why);
        }
    }
    for (const auto& p : decl.inputs) add_former(p.former_keys, keys);
    for (const auto& p : decl.params) add_former(p.former_keys, keys);
    for (const auto& p : decl.outputs) add_former(p.former_keys, out_keys);
    return problems;
}

void NodeRegistry::add(NodeType type) {
    auto problems = check_declaration(type.decl);
    if (!problems.empty()) throw std::logic_error("bad node declaration: " + problems.front());
    if (find(type.decl.type)) throw std::logic_error("node type registered twice: " + type.decl.type);
    if (!type.compute) throw std::logic_error("node type without compute: " + type.decl.type);
    types_.push_back(std::move(type));
}

const NodeType* NodeRegistry::find(std::string_view type) const {
    for (const auto& t : types_)
        if (t.decl.type == type) return &t;
    return nullptr;
}

}  // namespace pf
