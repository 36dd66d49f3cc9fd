// `plasmaflow edit` and `plasmaflow view`: the node editor window (viewer/platform) over the
// editing model (viewer/model) with live evaluation (viewer/app/evaluator).
#pragma once

#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "core/graph.hpp"
#include "core/node_type.hpp"

namespace pf::viewer {

struct EditorOptions {
    std::filesystem::path graph_file;     // "" = untitled
    std::optional<Graph> initial_graph;   // instead of loading graph_file (view: the proposed graph)
    std::vector<std::string> shown;       // node ids whose outputs the output view shows first
    std::filesystem::path output_dir = "out";  // where writers write when "run to here" reaches them
    int width = 1400, height = 860;       // window size, px
    // --screenshot FILE --frames N: draw N frames, then wait (at most `settle_timeout_s`) until the
    // evaluation is idle and its pictures are on screen, write the window as PNG and quit.
    std::filesystem::path screenshot;
    int frames = 0;
    double settle_timeout_s = 120.0;
    // --events FILE: a script of input events and checks (see viewer/app/event_script.hpp).
    std::filesystem::path events;
    // --restore yes|no|ask: what to do with a newer autosave (ask = a dialog in the window).
    std::string restore = "ask";
    // --bench-report FILE: frame times and latencies as JSON (bench/bench_editor.sh reads it).
    std::filesystem::path bench_report;
    std::size_t cache_mb = 2048;
    // Shown in the status bar at start (the CLI's: e.g. that backend=auto runs on the CPU here).
    std::string startup_notice;
};

// Opens the window and runs until it is closed. Returns the process exit code (0 ok, 2 when the
// graph cannot be loaded or no window can open, 1 when an event script's check failed).
int run_editor(const NodeRegistry& registry, const EditorOptions& options, std::ostream& out, std::ostream& err);

}  // namespace pf::viewer
