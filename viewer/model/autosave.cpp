#include "viewer/model/autosave.hpp"

#include <fstream>
#include <system_error>

#include "core/atomic_file.hpp"
#include "core/graph_json.hpp"
#include "viewer/model/graph_document.hpp"

namespace pf::editor {

namespace fs = std::filesystem;

fs::path autosave_path(const fs::path& graph_file) {
    if (graph_file.empty()) return fs::current_path() / "untitled.plasmaflow.json.autosave";
    fs::path p = graph_file;
    p += ".autosave";
    return p;
}

std::optional<Graph> restorable_autosave(const fs::path& graph_file) {
    fs::path a = autosave_path(graph_file);
    std::error_code ec;
    if (!fs::is_regular_file(a, ec)) return std::nullopt;
    std::ifstream in(a, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // Relative input paths of the autosave are those of the graph file: same folder.
    fs::path base = graph_file.empty() ? fs::current_path() : fs::absolute(graph_file).parent_path();
    LoadResult saved = graph_from_json_text(text, base);
    if (!saved.ok()) return std::nullopt;
    if (!graph_file.empty() && fs::is_regular_file(graph_file, ec)) {
        LoadResult current = load_graph_file(graph_file);
        if (current.ok() && current.graph == saved.graph) return std::nullopt;
    }
    return std::move(saved.graph);
}

Autosaver::Autosaver(fs::path graph_file, std::chrono::milliseconds interval)
    : path_(autosave_path(graph_file)), interval_(interval) {}

void Autosaver::set_graph_file(fs::path graph_file) {
    discard();
    path_ = autosave_path(graph_file);
}

bool Autosaver::tick(const GraphDocument& doc, Clock::time_point now) {
    if (!doc.modified()) return false;
    if (wrote_ && doc.revision() == written_revision_) return false;
    if (wrote_ && now - last_write_ < interval_) return false;
    try {
        save_graph_file(doc.graph(), path_);
        last_error_.clear();
    } catch (const std::exception& e) {
        last_error_ = e.what();
    }
    wrote_ = true;
    written_revision_ = doc.revision();
    last_write_ = now;
    return last_error_.empty();
}

void Autosaver::discard() {
    std::error_code ec;
    fs::remove(path_, ec);
    wrote_ = false;
}

}  // namespace pf::editor
