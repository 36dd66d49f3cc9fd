#include "core/provenance.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <ctime>
#include <oneapi/tbb/info.h>
#include <nlohmann/json.hpp>

#include "core/graph.hpp"
#include "core/graph_json.hpp"
#include "core/node_type.hpp"
#include "core/sha256.hpp"
#include "core/validate.hpp"

namespace pf {

namespace fs = std::filesystem;

namespace {

std::string iso8601(std::time_t seconds, long nanoseconds) {
    std::tm tm{};
    ::gmtime_r(&seconds, &tm);
    char buf[64];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
    std::string out = buf;
    if (nanoseconds >= 0) {
        char ns[32];
        std::snprintf(ns, sizeof ns, ".%09ld", nanoseconds);
        out += ns;
    }
    return out + "Z";
}

}  // namespace

std::string iso8601_utc(std::chrono::system_clock::time_point t) {
    return iso8601(std::chrono::system_clock::to_time_t(t), -1);
}

InputFileHasher::InputFileHasher(std::string node, bool hash, const std::atomic<bool>* cancel)
    : node_(std::move(node)), hash_(hash), cancel_(cancel) {}

InputFileHasher::~InputFileHasher() {
    if (abandoned_) abandoned_->store(true);
    for (auto& p : pending_)
        if (p.hash.valid()) p.hash.wait();
}

void InputFileHasher::note(const fs::path& file) {
    std::error_code ec;
    const fs::path path = fs::absolute(file, ec).lexically_normal();
    struct stat st {};
    if (ec || ::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return;
    std::lock_guard lock(mutex_);
    for (const auto& p : pending_)
        if (p.record.path == path.string()) return;
    Pending p;
    p.record.path = path.string();
    p.record.size = static_cast<std::uint64_t>(st.st_size);
    p.record.mtime = iso8601(st.st_mtim.tv_sec, st.st_mtim.tv_nsec);
    p.record.node = node_;
    if (hash_) {
        if (!abandoned_) abandoned_ = std::make_shared<std::atomic<bool>>(false);
        // A thread of its own, not a TBB task: the node may occupy every worker of its arena,
        // and the hash must run beside it, not after it.
        p.hash = std::async(std::launch::async, [path, cancel = cancel_, abandoned = abandoned_] {
            try {
                return sha256_of_file(path, [&] {
                    return abandoned->load(std::memory_order_relaxed) ||
                           (cancel && cancel->load(std::memory_order_relaxed));
                });
            } catch (const std::exception&) {
                return std::string();  // unreadable now: the record says "not hashed"
            }
        });
    }
    pending_.push_back(std::move(p));
}

std::vector<InputFileRecord> InputFileHasher::finish() {
    std::lock_guard lock(mutex_);
    std::vector<InputFileRecord> out;
    for (auto& p : pending_) {
        if (p.hash.valid()) p.record.sha256 = p.hash.get();
        out.push_back(p.record);
    }
    return out;
}

void merge_input_files(std::vector<InputFileRecord>& into, const std::vector<InputFileRecord>& more) {
    for (const auto& r : more) {
        bool known = false;
        for (const auto& have : into) known = known || have.path == r.path;
        if (!known) into.push_back(r);
    }
}

Graph graph_as_run(const Graph& graph, const NodeRegistry& registry) {
    Graph g = graph;
    for (auto& n : g.nodes) {
        const NodeType* t = registry.find(n.type);
        if (!t) continue;
        for (const auto& pd : t->decl.params) {
            Value v = literal_param_value(n, pd);
            if (is_empty(v)) continue;
            if (pd.file_role == FileRole::Input) {
                if (const auto* s = std::get_if<std::string>(&v); s && !s->empty() && fs::path(*s).is_relative())
                    v = (fs::absolute(graph.base_dir) / *s).lexically_normal().string();
            }
            n.params[pd.key] = std::move(v);
        }
    }
    return g;
}

RunProvenance describe_run(const Graph& graph, const NodeRegistry& registry, std::string graph_file,
                           std::vector<std::string> command, int threads) {
    RunProvenance p;
    p.graph_json = graph_to_json_text(graph_as_run(graph, registry));
    p.graph_file = std::move(graph_file);
    p.command = std::move(command);
    char host[256] = {};
    if (::gethostname(host, sizeof host - 1) == 0) p.host = host;
    p.threads = threads > 0 ? threads : tbb::info::default_concurrency();
    p.start_time = iso8601_utc(std::chrono::system_clock::now());
    return p;
}

std::string provenance_record(const RunProvenance& run, const std::string& node_id, const std::string& node_type,
                              const fs::path& written, const fs::path& output_dir,
                              const std::vector<InputFileRecord>& inputs) {
    using json = nlohmann::ordered_json;
    json r;
    r["format"] = kProvenanceFormat;
    r["version"] = 1;
    std::string file = written.lexically_normal().string();
    if (!output_dir.empty()) {
        const fs::path rel = written.lexically_normal().lexically_relative(fs::absolute(output_dir).lexically_normal());
        if (!rel.empty() && *rel.begin() != "..") file = rel.string();
    }
    r["written_by"] = {{"node", node_id}, {"type", node_type}, {"file", file}};
    r["graph"] = run.graph_json.empty() ? json::object() : json::parse(run.graph_json);
    r["graph_file"] = run.graph_file;
    json in = json::array();
    for (const auto& f : inputs) {
        json j = {{"path", f.path}, {"size", f.size}, {"mtime", f.mtime}, {"node", f.node}};
        j["sha256"] = f.sha256.empty() ? json() : json(f.sha256);
        in.push_back(std::move(j));
    }
    r["inputs"] = std::move(in);
    json software = json::object();
    if (run.software_json) {
        try {
            software = json::parse(run.software_json());
        } catch (const std::exception&) {  // versions are informative; the record stays valid
        }
    }
    r["software"] = std::move(software);
    json jr;
    jr["command"] = run.command;
    jr["host"] = run.host;
    jr["threads"] = run.threads;
    jr["start_time"] = run.start_time;
    jr["wall_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.started).count();
    jr["iteration"] = run.iteration ? json(*run.iteration) : json();
    jr["output_dir"] = output_dir.string();
    jr["inputs_hashed"] = run.hash_inputs;
    r["run"] = std::move(jr);
    // ensure_ascii: \uXXXX for anything beyond ASCII, and compact: no newline anywhere, so the
    // record is one line of plain text in every format.
    return r.dump(-1, ' ', true);
}

}  // namespace pf
