// The `volume` subcommand (see cli/volume.hpp).
#include "cli/volume.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <cmath>
#include <map>
#include <optional>

#include "cli/progress.hpp"
#include "cli/run_graph.hpp"
#include "core/executor.hpp"
#include "core/graph.hpp"
#include "nodes/support/hdf5_file.hpp"
#include "nodes/support/openpmd.hpp"
#include "nodes/support/openpmd_picture.hpp"
#include "render/overlay.hpp"

namespace pf {

const char* const kVolumeUsage =
    "  plasmaflow volume [FILE.h5] [-o OUT.png] [--dataset D] [--size WxH] [--slices N]\n"
    "                    [--method auto|raycast|slicing] [--azimuth DEG] [--elevation DEG]\n"
    "                    [--colormap NAME] [--scale auto|linear|log|symlog] [--range LO:HI]\n"
    "                    [--precision u8|f16|f32] [--compositing preintegrated|point|jittered]\n"
    "                    [--shading off|on] [--threads N]\n"
    "                    [--record NAME[/COMPONENT]] [--iteration N]\n"
    "      renders FILE (no FILE: the built-in wakefield) to OUT.png. An openPMD file, folder or %T\n"
    "      pattern: the charge density, else |E|, else |B|, else the first record that is not constant,\n"
    "      of the last iteration, in SI on its own grid (--record and --iteration choose). Plain HDF5:\n"
    "      the only or largest 3D dataset (--dataset chooses)\n";

namespace {

namespace fs = std::filesystem;

constexpr int kOk = 0;
constexpr int kNodeFailed = 1;
constexpr int kBadInput = 2;

struct VolumeArgs {
    std::string file;
    std::string out = "volume.png";
    std::string dataset;
    std::string record;                      // openPMD: NAME or NAME/COMPONENT
    std::optional<std::int64_t> iteration;   // openPMD: the iteration number; default the last
    std::map<std::string, Value> render;  // VolumeRender parameters set on the command line
    int threads = 0;
};

std::optional<double> to_number(const std::string& s) {
    try {
        std::size_t used = 0;
        const double v = std::stod(s, &used);
        if (used != s.size()) return std::nullopt;
        return v;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

std::optional<std::int64_t> to_integer(const std::string& s) {
    const auto v = to_number(s);
    if (!v || *v != std::floor(*v) || std::abs(*v) > 1e15) return std::nullopt;
    return static_cast<std::int64_t>(*v);
}

std::optional<std::string> parse(const std::vector<std::string>& a, VolumeArgs& r) {
    for (std::size_t i = 0; i < a.size(); ++i) {
        const std::string& s = a[i];
        auto value = [&]() -> std::optional<std::string> {
            if (i + 1 >= a.size()) return std::nullopt;
            return a[++i];
        };
        if (s == "-o" || s == "--output" || s == "--dataset" || s == "--size" || s == "--slices" || s == "--method" ||
            s == "--azimuth" || s == "--elevation" || s == "--colormap" || s == "--scale" || s == "--range" || s == "--compositing" || s == "--shading" ||
            s == "--precision" || s == "--threads" || s == "--record" || s == "--iteration") {
            const auto v = value();
            if (!v) return s + " needs a value";
            if (s == "-o" || s == "--output") {
                r.out = *v;
            } else if (s == "--dataset") {
                r.dataset = *v;
            } else if (s == "--record") {
                r.record = *v;
            } else if (s == "--iteration") {
                const auto n = to_integer(*v);
                if (!n || *n < 0) return "--iteration needs an iteration number (0 or more), got '" + *v + "'";
                r.iteration = *n;
            } else if (s == "--size") {
                const auto x = v->find('x');
                const auto w = x == std::string::npos ? std::nullopt : to_integer(v->substr(0, x));
                const auto h = x == std::string::npos ? std::nullopt : to_integer(v->substr(x + 1));
                if (!w || !h) return "--size needs WIDTHxHEIGHT, e.g. 1024x768, got '" + *v + "'";
                r.render["width"] = *w;
                r.render["height"] = *h;
            } else if (s == "--slices" || s == "--threads") {
                const auto n = to_integer(*v);
                if (!n || *n < 1) return s + " needs a positive integer, got '" + *v + "'";
                if (s == "--slices") r.render["slices"] = *n;
                else r.threads = static_cast<int>(std::min<std::int64_t>(*n, 4096));
            } else if (s == "--azimuth" || s == "--elevation") {
                const auto n = to_number(*v);
                if (!n) return s + " needs a number (degrees), got '" + *v + "'";
                r.render[s.substr(2)] = *n;
            } else if (s == "--range") {
                const auto c = v->find(':');
                const auto lo = c == std::string::npos ? std::nullopt : to_number(v->substr(0, c));
                const auto hi = c == std::string::npos ? std::nullopt : to_number(v->substr(c + 1));
                if (!lo || !hi) return "--range needs LO:HI, e.g. -2e6:2e6, got '" + *v + "'";
                r.render["range"] = std::string("manual");
                r.render["range_lo"] = *lo;
                r.render["range_hi"] = *hi;
            } else {
                r.render[s.substr(2)] = *v;  // enum parameters; VolumeRender checks the option
            }
        } else if (!s.empty() && s[0] == '-') {
            return "unknown option '" + s + "'";
        } else if (r.file.empty()) {
            r.file = s;
        } else {
            return "unexpected argument '" + s + "'";
        }
    }
    return std::nullopt;
}

// The dataset to read: the one named, else the file's only or largest 3D dataset.
std::optional<std::string> choose_dataset(const VolumeArgs& r, std::ostream& out, std::ostream& err) {
    h5::Silence silence;  // one line of ours instead of HDF5's error stack
    try {
        h5::File f = h5::open_file(r.file);
        const auto found = h5::list_datasets(f, 3);
        if (!r.dataset.empty()) {
            h5::Dataset d = h5::open_dataset(f, r.dataset, r.file);
            out << "dataset: " << r.dataset << " (" << h5::shape_text(h5::shape_of(d)) << ")\n";
            return r.dataset;
        }
        if (found.empty()) {
            err << "error: volume: " << r.file << " has no 3D dataset\n";
            return std::nullopt;
        }
        std::string best;
        std::vector<hsize_t> best_shape;
        hsize_t best_count = 0;
        for (const auto& path : found) {
            h5::Dataset d = h5::open_dataset(f, path, r.file);
            const auto shape = h5::shape_of(d);
            hsize_t n = 1;
            for (hsize_t s : shape) n *= s;
            if (best.empty() || n > best_count) best = path, best_shape = shape, best_count = n;
        }
        out << "dataset: " << best << " (" << h5::shape_text(best_shape) << ")"
            << (found.size() == 1 ? ", the file's only 3D dataset" : ", the largest of " + std::to_string(found.size()) + " 3D datasets")
            << "\n";
        return best;
    } catch (const UserError& e) {
        err << "error: volume: " << e.format() << "\n";
        return std::nullopt;
    }
}

// An openPMD series: a folder, a %T pattern, or an HDF5 file with the root attribute "openPMD".
bool is_openpmd(const std::string& source) {
    if (source.find("%T") != std::string::npos) return true;
    std::error_code ec;
    if (fs::is_directory(source, ec)) return true;
    if (!fs::is_regular_file(source, ec)) return false;
    h5::Silence silence;
    try {
        h5::File f = h5::open_file(source);
        return h5::has_attribute(f, "openPMD");
    } catch (const UserError&) {
        return false;  // choose_dataset says what is wrong with the file
    }
}

// The reader (and, for a vector record, its magnitude) of the record the picture shows; returns
// the port the renderer reads. Prints what was chosen.
std::optional<Endpoint> add_openpmd_reader(const VolumeArgs& r, Graph& g, std::ostream& out, std::ostream& err) {
    h5::Silence silence;
    try {
        const opmd::Series series = opmd::open_series(r.file);
        const opmd::Iteration& it = r.iteration
                                        ? opmd::select_iteration(series, opmd::SelectBy::Iteration, *r.iteration, 0, 0.0)
                                        : series.iterations.back();
        std::vector<std::string> warnings;
        const auto meshes = opmd::list_meshes(series, it, warnings);
        const opmd::PictureChoice choice = opmd::choose_picture_record(meshes, r.record, r.file);
        const auto mesh = std::find_if(meshes.begin(), meshes.end(), [&](const auto& m) { return m.name == choice.record; });
        std::string when;
        if (std::isfinite(it.time_si)) {
            char t[48];
            std::snprintf(t, sizeof t, ", t = %.4g s", it.time_si);
            when = t;
        }
        out << "openPMD: " << r.file << ", iteration " << it.number << when
            << (r.iteration ? "" : series.iterations.size() == 1 ? " (the only one)"
                                                                  : " (the last of " + std::to_string(series.iterations.size()) + ")")
            << "\n";
        out << "chose: record " << choice.reason << "\n";
        NodeInstance read{"read", "ReadOpenPMDMesh", {}};
        read.params["file"] = fs::absolute(r.file).string();
        read.params["record"] = choice.record;
        if (!choice.component.empty()) read.params["component"] = choice.component;
        read.params["select_by"] = std::string("iteration");
        read.params["iteration"] = static_cast<std::int64_t>(it.number);
        if (mesh->geometry == "thetaMode") {
            read.params["theta_output"] = std::string("volume");
            out << "thetaMode: drawn as its Cartesian volume (the modes summed at every angle)\n";
        }
        g.nodes.push_back(read);
        if (!choice.magnitude) return Endpoint{"read", "field"};
        g.nodes.push_back(NodeInstance{"magnitude", "Magnitude", {}});
        g.links.push_back(Link{{"read", "vector"}, {"magnitude", "field"}});
        return Endpoint{"magnitude", "magnitude"};
    } catch (const UserError& e) {
        err << "error: volume: " << e.format() << "\n";
        return std::nullopt;
    }
}

// "grid: 321 x 49 x 49 samples (x, y, z), box 16.3 x 12.2 x 12.2 um": what the picture's box is.
std::string grid_line(const ScalarField3D& field) {
    const Grid3& g = field.grid();
    double extent[3];
    double largest = 0.0;
    for (std::size_t a = 0; a < 3; ++a) {
        extent[a] = g.dims[a] > 0 ? static_cast<double>(g.dims[a] - 1) * g.spacing[a] : 0.0;
        largest = std::max(largest, std::abs(extent[a]));
    }
    const render::SiUnit unit = render::si_length_unit(largest);
    std::string s = "grid: " + std::to_string(g.dims[0]) + " x " + std::to_string(g.dims[1]) + " x " +
                    std::to_string(g.dims[2]) + " samples (x, y, z), box ";
    for (std::size_t a = 0; a < 3; ++a) s += (a ? " x " : "") + render::short_number(extent[a] / unit.factor);
    return s + " " + unit.name;
}

}  // namespace

int cmd_volume(const std::vector<std::string>& args, const NodeRegistry& registry, std::ostream& out,
               std::ostream& err, const std::atomic<bool>* cancel) {
    VolumeArgs r;
    if (auto e = parse(args, r)) {
        err << "error: volume: " << *e << "\nusage:\n" << kVolumeUsage;
        return kBadInput;
    }
    Graph g;
    Endpoint shown{"read", "field"};
    if (!r.file.empty() && is_openpmd(r.file)) {
        if (!r.dataset.empty()) {
            err << "error: volume: " << r.file << " is an openPMD series: choose with --record NAME[/COMPONENT], not --dataset\n";
            return kBadInput;
        }
        const auto port = add_openpmd_reader(r, g, out, err);
        if (!port) return kBadInput;
        shown = *port;
    } else {
        if (!r.record.empty() || r.iteration) {
            err << "error: volume: --record and --iteration are for openPMD series; "
                << (r.file.empty() ? "the built-in wakefield" : r.file) << " is not one (use --dataset)\n";
            return kBadInput;
        }
        NodeInstance read{"read", "ReadHDF5", {}};
        if (!r.file.empty()) {
            const auto dataset = choose_dataset(r, out, err);
            if (!dataset) return kBadInput;
            read.params["file"] = fs::absolute(r.file).string();
            read.params["dataset"] = *dataset;
        } else {
            out << "dataset: the built-in synthetic wakefield (charge density rho, 241 x 401 x 401)\n";
        }
        g.nodes.push_back(read);
    }
    const fs::path png = fs::absolute(r.out);
    g.nodes.push_back(NodeInstance{"render", "VolumeRender", r.render});
    g.nodes.push_back(NodeInstance{"write", "WritePNG", {{"file", png.filename().string()}}});
    g.links.push_back(Link{shown, {"render", "field"}});
    g.links.push_back(Link{{"render", "image"}, {"write", "image"}});
    RunArgs described;  // for the provenance record the PNG carries
    described.command = args;
    described.command.insert(described.command.begin(), {"plasmaflow", "volume"});
    described.threads = r.threads;
    const RunProvenance provenance = make_run_provenance(g, registry, described);
    RunResult result;
    {
        TerminalProgress progress(err, ::isatty(STDERR_FILENO) && &err == &std::cerr);
        RunOptions opt;
        opt.provenance = &provenance;
        opt.targets = {"write"};
        opt.threads = r.threads;
        opt.output_dir = png.parent_path();  // -o names the one file this command writes
        opt.cancel = cancel;
        opt.observer = &progress;
        try {
            result = Executor(registry).run(g, opt);
        } catch (const UserError& e) {
            err << "error: volume: " << e.format() << "\n";
            return kBadInput;
        }
    }
    if (!result.ok()) {
        for (const auto& n : result.nodes)
            // A failed node's error is printed by the progress log already.
            if (!n.error.empty() && n.status == NodeStatus::Cancelled) err << "error: " << n.error << "\n";
        return kNodeFailed;
    }
    if (const NodeRecord* rec = result.find("render")) {
        auto get = [&](const char* k) {
            const double* v = rec->outputs.count(k) ? std::get_if<double>(&rec->outputs.at(k)) : nullptr;
            if (!v) return std::string("?");
            char b[32];
            std::snprintf(b, sizeof b, "%.4g", *v);
            return std::string(b);
        };
        const auto choices = rec->outputs.count("choices") ? std::get_if<std::string>(&rec->outputs.at("choices")) : nullptr;
        out << "range: [" << get("value_lo") << ", " << get("value_hi") << "]\n";
        if (const NodeRecord* src = result.find(shown.node); src && src->outputs.count(shown.key))
            if (const auto* f = std::get_if<std::shared_ptr<const ScalarField3D>>(&src->outputs.at(shown.key)); f && *f)
                out << grid_line(**f) << "\n";
        if (choices) out << "chose: " << *choices << "\n";
        for (const auto& w : rec->warnings) out << "warning: " << w << "\n";
    }
    char t[64];
    std::snprintf(t, sizeof t, "%.2f s", result.wall_seconds);
    out << "wrote " << png.string() << " in " << t << "\n";
    return kOk;
}

}  // namespace pf
