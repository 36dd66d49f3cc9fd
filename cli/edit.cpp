#include "cli/edit.hpp"

#include <cstdlib>
#include <iostream>
#include <optional>

#include "cli/volume.hpp"
#include "backends/opencl/cl_runtime.hpp"
#include "viewer/app/editor.hpp"

namespace pf {

const char* const kEditUsage =
    "  plasmaflow edit [GRAPH.json] [--out DIR] [--size WxH] [--screenshot FILE.png --frames N]\n"
    "                  [--events SCRIPT] [--restore yes|no|ask] [--bench-report FILE.json]\n"
    "      the node editor (a window: X or xvfb-run). GRAPH.json need not exist yet (Ctrl+S creates it).\n"
    "  plasmaflow view [FILE.h5|SERIES] [same options]\n"
    "      the editor with a proposed graph for the file (its reader, then a volume render), the\n"
    "      volume on screen. No FILE: the built-in wakefield.\n"
    "      --screenshot FILE --frames N: draw N frames, wait until the pictures are on screen, write\n"
    "      the window to FILE and quit (tests, docs)\n";

namespace {

// Parses the options both commands share; returns an error message or "".
std::string parse_editor_args(const std::vector<std::string>& args, viewer::EditorOptions& o, std::string& positional) {
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        auto value = [&](const char* what) -> std::optional<std::string> {
            if (i + 1 >= args.size()) return std::nullopt;
            (void)what;
            return args[++i];
        };
        if (a == "--out" || a == "--screenshot" || a == "--frames" || a == "--events" || a == "--restore" ||
            a == "--bench-report" || a == "--size" || a == "--cache-mb") {
            auto v = value(a.c_str());
            if (!v) return a + " needs a value";
            try {
                if (a == "--out") o.output_dir = *v;
                if (a == "--screenshot") o.screenshot = *v;
                if (a == "--events") o.events = *v;
                if (a == "--bench-report") o.bench_report = *v;
                if (a == "--frames") {
                    o.frames = std::stoi(*v);
                    if (o.frames < 0 || o.frames > 1000000) return "--frames must be 0..1000000";
                }
                if (a == "--cache-mb") o.cache_mb = static_cast<std::size_t>(std::stoul(*v));
                if (a == "--restore") {
                    if (*v != "yes" && *v != "no" && *v != "ask") return "--restore takes yes, no or ask";
                    o.restore = *v;
                }
                if (a == "--size") {
                    auto x = v->find('x');
                    if (x == std::string::npos) return "--size takes WxH";
                    o.width = std::stoi(v->substr(0, x));
                    o.height = std::stoi(v->substr(x + 1));
                    if (o.width < 320 || o.height < 240 || o.width > 8192 || o.height > 8192)
                        return "--size must be between 320x240 and 8192x8192";
                }
            } catch (const std::exception&) {
                return a + ": not a number: " + *v;
            }
        } else if (!a.empty() && a[0] == '-') {
            return "unknown option " + a;
        } else if (positional.empty()) {
            positional = a;
        } else {
            return "one file only (got " + positional + " and " + a + ")";
        }
    }
    if (!o.screenshot.empty() && o.screenshot.extension() != ".png") return "--screenshot writes a .png file";
    return {};
}

// --help, or the options parsed; an exit code when the command stops here.
std::optional<int> parse_or_usage(const char* cmd, const std::vector<std::string>& args, viewer::EditorOptions& o,
                                  std::string& file, std::ostream& out, std::ostream& err) {
    if (!args.empty() && (args[0] == "-h" || args[0] == "--help")) {
        out << "usage:\n" << kEditUsage;
        return 0;
    }
    if (std::string e = parse_editor_args(args, o, file); !e.empty()) {
        err << "error: " << cmd << ": " << e << "\nusage:\n" << kEditUsage;
        return 2;
    }
    return std::nullopt;
}

}  // namespace

namespace {
// The editor's nodes default to backend=auto: on a machine without an OpenCL GPU, say where they run.
std::string backend_notice() {
    return opencl::find_device("", true) ? std::string() : opencl::auto_fallback_notice();
}
}  // namespace

int cmd_edit(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out, std::ostream& err) {
    viewer::EditorOptions o;
    std::string file;
    if (auto stop = parse_or_usage("edit", args, o, file, out, err)) return *stop;
    o.graph_file = file;
    o.startup_notice = backend_notice();
    return viewer::run_editor(registry, o, out, err);
}

int cmd_view(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out, std::ostream& err) {
    viewer::EditorOptions o;
    std::string file;
    if (auto stop = parse_or_usage("view", args, o, file, out, err)) return *stop;
    o.initial_graph = propose_view_graph(file, out, err);
    if (!o.initial_graph) return 2;
    o.shown = {"render"};
    o.startup_notice = backend_notice();
    return viewer::run_editor(registry, o, out, err);
}

}  // namespace pf
