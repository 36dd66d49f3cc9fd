// Autosave: the editor writes its graph beside the graph file every few seconds while it has
// unsaved changes, so a crash loses at most that much work; on start it offers the newer autosave.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>

#include "core/graph.hpp"

namespace pf::editor {

class GraphDocument;

// "run/lwfa.json" -> "run/lwfa.json.autosave"; an untitled graph autosaves to
// "untitled.plasmaflow.json.autosave" in the current folder.
std::filesystem::path autosave_path(const std::filesystem::path& graph_file);

// The autosaved graph when there is one worth offering: the autosave exists, loads, and differs
// from the graph file (or the graph file is gone). nullopt otherwise (an unreadable autosave
// included: it is then left alone for the user to look at).
std::optional<Graph> restorable_autosave(const std::filesystem::path& graph_file);

class Autosaver {
public:
    using Clock = std::chrono::steady_clock;
    Autosaver(std::filesystem::path graph_file, std::chrono::milliseconds interval = std::chrono::seconds(3));

    // Writes the graph (atomically) when the document has unsaved changes not yet autosaved and
    // `interval` has passed since the last autosave. Returns true when it wrote. Write errors are
    // kept in last_error() and never thrown: autosave must not stop the editor.
    bool tick(const GraphDocument& doc, Clock::time_point now = Clock::now());
    // The same without waiting for the interval (the editor quits with unsaved work).
    bool flush(const GraphDocument& doc) { return tick(doc, Clock::now() + interval_ + interval_ + std::chrono::hours(1)); }
    // Removes the autosave file (after a save, or a clean quit with nothing unsaved).
    void discard();
    void set_graph_file(std::filesystem::path graph_file);
    const std::filesystem::path& path() const { return path_; }
    const std::string& last_error() const { return last_error_; }

private:
    std::filesystem::path path_;
    std::chrono::milliseconds interval_;
    Clock::time_point last_write_{};
    std::uint64_t written_revision_ = 0;
    bool wrote_ = false;
    std::string last_error_;
};

}  // namespace pf::editor
