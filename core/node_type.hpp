// A node type = its declaration + a compute function, and the registry that holds them.
// Compute is a function of the inputs and parameters it receives through ComputeContext;
// it keeps no state between runs and touches nothing global.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "core/data_request.hpp"
#include "core/derived_store.hpp"
#include "core/errors.hpp"
#include "core/node_decl.hpp"
#include "core/provenance.hpp"

namespace pf {

using ValueMap = std::map<std::string, Value, std::less<>>;

// Receives a running node's progress and warnings; called from worker threads.
class NodeObserver {
public:
    virtual ~NodeObserver() = default;
    virtual void progress(double fraction) = 0;
    virtual void warning(const std::string& message) = 0;
};

class ComputeContext {
public:
    ComputeContext(const NodeDecl& decl, std::string node_id, const ValueMap& inputs,
                   const ValueMap& params, ValueMap& outputs, const std::atomic<bool>* cancel,
                   NodeObserver* observer, std::filesystem::path graph_dir,
                   std::filesystem::path output_dir);

    const NodeDecl& decl() const { return decl_; }
    const std::string& node_id() const { return node_id_; }

    // Inputs: empty when an optional port is not linked. A field whose samples are on a device
    // (the OpenCL backend) is copied to the host here, and the copy is counted for this node;
    // device_input gives it as it is (for nodes that run on the device).
    bool has_input(std::string_view key) const;
    template <class T>
    std::shared_ptr<const T> input(std::string_view key) const {
        auto p = device_input<T>(key);
        on_host(*p);
        return p;
    }
    template <class T>
    std::shared_ptr<const T> optional_input(std::string_view key) const {
        auto p = value_as<T>(input_value(key));
        if (p) on_host(*p);
        return p;
    }
    template <class T>
    std::shared_ptr<const T> device_input(std::string_view key) const {
        auto p = value_as<T>(input_value(key));
        if (!p) throw error(ErrorCode::BadInput, key, "input is not connected");
        return p;
    }
    const Value& input_value(std::string_view key) const;

    // Parameters, already converted to their declared type and range-checked.
    double number(std::string_view key) const;
    std::int64_t integer(std::string_view key) const;
    bool boolean(std::string_view key) const;
    const std::string& string(std::string_view key) const;  // string, enum and path params
    // An enum parameter's value as what its option stands for (core/node_decl.hpp, Choices).
    template <class E>
    const E& choice(std::string_view key, const Choices<E>& choices) const {
        return choices.of(string(key), key);
    }
    Vec3 vec3(std::string_view key) const;
    Int3 int3(std::string_view key) const;
    // A FilePath parameter resolved: inputs relative to the graph file's folder, outputs
    // relative to the run's output folder. Empty when the parameter is empty.
    std::filesystem::path path(std::string_view key) const;

    void set_output(std::string_view key, Value v);

    // Progress in [0,1]; also a cancellation point.
    void progress(double fraction);
    bool cancelled() const { return cancel_ && cancel_->load(std::memory_order_relaxed); }
    void check_cancelled() const {
        if (cancelled()) throw Cancelled();
    }
    void warn(const std::string& message);

    // Provenance. The executor attaches the run's record, the input files the node's inputs
    // depend on and a hasher for the files the node reads itself; bare unit tests attach none.
    void attach_provenance(const RunProvenance* run, const std::vector<InputFileRecord>* upstream_files,
                           InputFileHasher* own_files);
    // Readers: a file this node reads (the executor already notes regular files given by an
    // input FilePath parameter; a node resolving a folder or pattern notes the file it opens).
    void note_input_file(const std::filesystem::path& file);
    // Writers: the record to embed in `written`; "" when the run carries no provenance.
    std::string provenance(const std::filesystem::path& written) const;

    // The two passes before compute (core/data_request.hpp). The executor attaches the node's
    // NodeDataFlow; bare unit tests attach none, and then every input is of unknown information
    // and every request is full.
    void attach_dataflow(NodeDataFlow* flow, bool computing) {
        flow_ = flow;
        computing_ = computing;
    }
    // What the upstream output linked to input `key` said it would be, before any request;
    // nullptr when unknown or not a field.
    const FieldInfo* input_info(std::string_view key) const;
    // What the consumers need of this node's field outputs (full when nobody asked for less; in
    // compute, full unless the declaration says reads_request).
    const FieldRequest& request() const;
    // describe hooks: what output `key` will be.
    void set_output_info(std::string_view key, PortInfo info);
    // memory hooks: what field output `key` will be (after the describe hook); nullptr when unknown.
    const FieldInfo* output_info(std::string_view key) const;
    // request hooks: what this node needs of field input `key`.
    void request_input(std::string_view key, FieldRequest r);
    // The ranks of an MPI run when this node runs distributed (Distribution::Slabs or Collective
    // in a run of several ranks); the one-rank communicator otherwise. Hooks may ask it their rank
    // and size (the request and memory passes), never call a collective.
    const Communicator& communicator() const;
    // Readers: bytes of samples read from files (summed; the run report's bytes_read).
    void note_bytes_read(std::uint64_t bytes);
    // Device nodes: a copy of samples from the host to a device (the run report's transfers;
    // copies back to the host are counted by input()).
    void note_copy_to_device(std::uint64_t bytes) const;

    // Where kernels keep what they derive from their inputs for a later compute (kernel spectra):
    // the run's cache, under its budget (core/derived_store.hpp). nullptr when the run keeps
    // nothing (no cache, a distributed run, a bare unit test): then every compute derives anew.
    DerivedStore* derived_store() const { return derived_; }
    void attach_derived_store(DerivedStore* store) { derived_ = store; }

    // A UserError naming this node, the port or parameter `key` and optionally a file.
    UserError error(ErrorCode code, std::string_view key, std::string message,
                    std::string file = {}, std::string hint = {}) const;

private:
    const Value& param(std::string_view key) const;
    template <class T>
    void on_host(const T& v) const {
        if constexpr (std::is_same_v<T, ScalarField3D> || std::is_same_v<T, VectorField3D>)
            if (v.ensure_host()) note_copy_to_host(v.byte_size());
    }
    void note_copy_to_host(std::uint64_t bytes) const;

    const NodeDecl& decl_;
    std::string node_id_;
    const ValueMap& inputs_;
    const ValueMap& params_;
    ValueMap& outputs_;
    const std::atomic<bool>* cancel_;
    NodeObserver* observer_;
    std::filesystem::path graph_dir_;
    std::filesystem::path output_dir_;
    const RunProvenance* run_provenance_ = nullptr;
    const std::vector<InputFileRecord>* upstream_files_ = nullptr;
    InputFileHasher* own_files_ = nullptr;
    NodeDataFlow* flow_ = nullptr;
    bool computing_ = false;
    DerivedStore* derived_ = nullptr;
};

using ComputeFn = std::function<void(ComputeContext&)>;

struct NodeType {
    NodeDecl decl;
    ComputeFn compute;
};

class NodeRegistry {
public:
    // Throws std::logic_error on a duplicate type id or an inconsistent declaration
    // (duplicate keys, default out of range, enum default not among options).
    void add(NodeType type);
    const NodeType* find(std::string_view type) const;
    const std::vector<NodeType>& all() const { return types_; }

private:
    std::vector<NodeType> types_;
};

// Checks a declaration for internal consistency; returns the problems found.
std::vector<std::string> check_declaration(const NodeDecl& decl);

}  // namespace pf

// The one registration line at the end of a node file. CMake collects node files and
// generates the call of every register_node_<Name>() in register_all_nodes().
#define PLASMAFLOW_REGISTER_NODE(Name, declare_fn, compute_fn)                  \
    void register_node_##Name(::pf::NodeRegistry& registry) {                  \
        registry.add(::pf::NodeType{declare_fn(), compute_fn});                \
    }
