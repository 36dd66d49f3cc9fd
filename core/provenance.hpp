// Provenance: what a run knows about itself, and the record each writer embeds in its file, so
// that an output found months later says which graph, parameters, input files (by SHA-256) and
// software made it, and `plasmaflow reproduce` can run it again.
//
// The record (compact JSON, ASCII only, so it fits a PNG iTXt chunk, an HDF5 string attribute
// and a PLY/OBJ/OFF comment line alike):
//   { "format": "plasmaflow-provenance", "version": 1,
//     "written_by": {"node", "type", "file"},            file: relative to the run's output folder
//     "graph": {...},  "graph_file": "...",               the graph as run (see graph_as_run)
//     "inputs": [{"path", "size", "mtime", "sha256", "node"}],   the files the output depends on
//     "software": {"plasmaflow": {"version", "commit"}, "libraries": {...}, "compiler"},
//     "run": {"command": [...], "host", "threads", "start_time", "wall_seconds", "iteration",
//             "output_dir"} }
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace pf {

class Graph;
class NodeRegistry;

inline constexpr const char* kProvenanceFormat = "plasmaflow-provenance";

// One input file an output depends on.
struct InputFileRecord {
    std::string path;       // absolute, normalised
    std::uint64_t size = 0;  // bytes
    std::string mtime;      // ISO 8601, UTC, with nanoseconds
    std::string sha256;     // 64 hex digits; "" when not hashed (hashing off, or cancelled)
    std::string node;       // the node that read it
    bool operator==(const InputFileRecord&) const = default;
};

// What one run knows about itself; shared, read-only, by every writer of the run.
struct RunProvenance {
    std::string graph_json;            // graph_as_run, as JSON text
    std::string graph_file;            // the graph file's path; "" when the graph was built in code
    std::vector<std::string> command;  // the command line that started the run
    std::string host;
    int threads = 0;
    std::string start_time;            // ISO 8601, UTC
    std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
    std::optional<std::int64_t> iteration;  // `--iterations`: the iteration of this run
    bool hash_inputs = true;           // false: input files are listed without their SHA-256
    // plasmaflow's version and commit and the libraries' versions, as a JSON object's text. Called
    // when a file is written: the GL renderer, for one, is known only once something rendered.
    std::function<std::string()> software_json;
};

// The files one node reads. note() starts hashing a file on a thread of its own at once, so
// the hash runs while the node reads the same file (the two share the page cache); finish()
// waits for the hashes. Thread-safe.
class InputFileHasher {
public:
    InputFileHasher(std::string node, bool hash, const std::atomic<bool>* cancel);
    ~InputFileHasher();  // stops the hashes still running (their results are not needed)
    InputFileHasher(const InputFileHasher&) = delete;
    InputFileHasher& operator=(const InputFileHasher&) = delete;

    // A file the node reads; a path already noted (after normalisation) or not a regular file
    // is ignored.
    void note(const std::filesystem::path& file);
    // The records, in the order noted, after every hash has finished. A file that cannot be
    // hashed gets an empty sha256.
    std::vector<InputFileRecord> finish();

private:
    struct Pending {
        InputFileRecord record;
        std::future<std::string> hash;
    };
    std::string node_;
    bool hash_;
    const std::atomic<bool>* cancel_;
    // Made with the first hash: most nodes read no file, and the executor makes one hasher per node.
    std::shared_ptr<std::atomic<bool>> abandoned_;
    std::mutex mutex_;
    std::vector<Pending> pending_;
};

// Appends the records of `more` that `into` does not list yet (same path).
void merge_input_files(std::vector<InputFileRecord>& into, const std::vector<InputFileRecord>& more);

// The graph as it runs: every parameter written out (declared defaults filled in, so a later
// version with other defaults reproduces the same thing) and relative input paths made absolute
// (resolved from the graph's folder, as the executor does), so the graph runs from anywhere.
Graph graph_as_run(const Graph& graph, const NodeRegistry& registry);

// A run's provenance as far as the engine knows it: graph_as_run, the graph file, the command,
// this host, the threads (0 = TBB's default concurrency) and now as the start. The caller adds
// what only it knows (software_json, iteration, hash_inputs).
RunProvenance describe_run(const Graph& graph, const NodeRegistry& registry, std::string graph_file,
                           std::vector<std::string> command, int threads);

// The record a writer embeds (see above); `written` is the file it writes.
std::string provenance_record(const RunProvenance& run, const std::string& node_id, const std::string& node_type,
                              const std::filesystem::path& written, const std::filesystem::path& output_dir,
                              const std::vector<InputFileRecord>& inputs);

std::string iso8601_utc(std::chrono::system_clock::time_point t);

}  // namespace pf
