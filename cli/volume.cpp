// The `volume` subcommand (see cli/volume.hpp).
#include "cli/volume.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <cmath>
#include <map>
#include <optional>

#include "cli/progress.hpp"
#include "cli/run_graph.hpp"
#include "core/executor.hpp"
#include "core/graph.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/openpmd/openpmd.hpp"
#include "io/openpmd/openpmd_picture.hpp"
#include "kernels/volume/volume_defaults.hpp"
#include "render/colormap.hpp"
#include "render/overlay.hpp"
#include "render/transfer_function_defaults.hpp"

namespace pf {

const char* const kVolumeUsage =
    "  plasmaflow volume [FILE.h5] [-o OUT.png] [--dataset D] [--size WxH] [--slices N]\n"
    "                    [--method auto|raycast|slicing] [--azimuth DEG] [--elevation DEG]\n"
    "                    [--colormap NAME] [--scale auto|linear|log|symlog] [--range LO:HI]\n"
    "                    [--precision u8|f16|f32] [--compositing preintegrated|point|jittered]\n"
    "                    [--shading off|on] [--detail auto|full|F] [--threads N]\n"
    "                    [--record NAME[/COMPONENT]] [--iteration N | --iterations A:B:S]\n"
    "      renders FILE (no FILE: the built-in wakefield) to OUT.png. An openPMD file, folder or %T\n"
    "      pattern: the charge density, else |E|, else |B|, else the first record that is not constant,\n"
    "      of the last iteration, in SI on its own grid (--record and --iteration choose). Plain HDF5:\n"
    "      the only or largest 3D dataset (--dataset chooses). --iterations A:B:S -o DIR/ writes\n"
    "      DIR/volume_NNNNNN.png per iteration with one colour range and camera for the series (a movie).\n"
    "      --detail: auto (default) reads about one sample per pixel of the image, full every sample,\n"
    "      F samples about F pixels apart\n";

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
    std::vector<std::int64_t> iterations;    // openPMD: --iterations A:B:S, one image per iteration
    bool out_given = false;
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
            s == "--precision" || s == "--threads" || s == "--record" || s == "--iteration" || s == "--iterations" ||
            s == "--detail") {
            const auto v = value();
            if (!v) return s + " needs a value";
            if (s == "-o" || s == "--output") {
                r.out = *v;
                r.out_given = true;
            } else if (s == "--iterations") {
                const auto its = parse_iterations(*v);
                if (!its) return "--iterations needs A:B:S with 0 <= A <= B and S > 0 (e.g. 100:500:100), got '" + *v + "'";
                r.iterations = *its;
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
                // Enum parameters; VolumeRender checks the option. Two flags keep their short names.
                const std::string flag = s.substr(2);
                const std::string key = flag == "colormap" ? "colour_map" : flag == "precision" ? "texture_precision" : flag;
                r.render[key] = *v;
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

// What an openPMD picture shows: the record (or component), and how it is read.
struct OpenPMDPick {
    std::string record, component;
    bool magnitude = false;  // a vector record through Magnitude
    bool theta = false;      // thetaMode: its Cartesian volume
    std::vector<std::uint64_t> iterations;  // the ones to draw (one, or the --iterations that exist)
};

// Opens the series, picks the iteration(s) and the record, and prints the choice.
std::optional<OpenPMDPick> choose_openpmd(const VolumeArgs& r, std::ostream& out, std::ostream& err) {
    h5::Silence silence;
    try {
        const opmd::Series series = opmd::open_series(r.file);
        OpenPMDPick pick;
        std::string missing;
        for (std::int64_t n : r.iterations) {
            const bool found = std::any_of(series.iterations.begin(), series.iterations.end(),
                                           [&](const opmd::Iteration& i) { return i.number == static_cast<std::uint64_t>(n); });
            if (found) pick.iterations.push_back(static_cast<std::uint64_t>(n));
        }
        if (!r.iterations.empty() && pick.iterations.empty()) {
            std::string have;
            for (const auto& i : series.iterations) have += (have.empty() ? "" : ", ") + std::to_string(i.number);
            err << "error: volume: --iterations: none of the iterations asked for is in " << r.file << " (it has " << have << ")\n";
            return std::nullopt;
        }
        const opmd::Iteration& it =
            !pick.iterations.empty()
                ? opmd::select_iteration(series, opmd::SelectBy::Iteration, static_cast<std::int64_t>(pick.iterations.front()), 0, 0.0)
            : r.iteration ? opmd::select_iteration(series, opmd::SelectBy::Iteration, *r.iteration, 0, 0.0)
                          : series.iterations.back();
        if (pick.iterations.empty()) pick.iterations.push_back(it.number);
        std::vector<std::string> warnings;
        const auto meshes = opmd::list_meshes(series, it, warnings);
        const opmd::PictureChoice choice = opmd::choose_picture_record(meshes, r.record, r.file);
        const auto mesh = std::find_if(meshes.begin(), meshes.end(), [&](const auto& m) { return m.name == choice.record; });
        pick.record = choice.record, pick.component = choice.component, pick.magnitude = choice.magnitude;
        pick.theta = mesh->geometry == "thetaMode";
        if (r.iterations.empty()) {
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
        } else {
            out << "openPMD: " << r.file << ", " << pick.iterations.size() << " of the " << r.iterations.size()
                << " iterations asked for (" << pick.iterations.front() << " to " << pick.iterations.back() << ")\n";
        }
        out << "chose: record " << choice.reason << "\n";
        if (pick.theta) out << "thetaMode: drawn as its Cartesian volume (the modes summed at every angle)\n";
        return pick;
    } catch (const UserError& e) {
        err << "error: volume: " << e.format() << "\n";
        return std::nullopt;
    }
}

// The reader (and, for a vector record, its magnitude) of one iteration; returns the port the
// renderer reads.
Endpoint add_openpmd_reader(const OpenPMDPick& pick, const std::string& file, std::uint64_t iteration, Graph& g) {
    NodeInstance read{"read", "ReadOpenPMDMesh", {}};
    read.params["file"] = fs::absolute(file).string();
    read.params["record"] = pick.record;
    if (!pick.component.empty()) read.params["component"] = pick.component;
    read.params["select_by"] = std::string("iteration");
    read.params["iteration"] = static_cast<std::int64_t>(iteration);
    if (pick.theta) read.params["theta_output"] = std::string("volume");
    g.nodes.push_back(read);
    if (!pick.magnitude) return Endpoint{"read", "field"};
    g.nodes.push_back(NodeInstance{"magnitude", "Magnitude", {}});
    g.links.push_back(Link{{"read", "vector"}, {"magnitude", "field"}});
    return Endpoint{"magnitude", "magnitude"};
}

// "grid: 321 x 49 x 49 samples (x, y, z), box 16.3 x 12.2 x 12.2 um": what the picture's box is
// (the data's grid, from its information when known; `read` the samples read when fewer).
std::string grid_line(const Grid3& g, const Grid3& read) {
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
    s += " " + unit.name;
    if (read.dims != g.dims)
        s += "; read " + std::to_string(read.dims[0]) + " x " + std::to_string(read.dims[1]) + " x " +
             std::to_string(read.dims[2]) + " of them (about one per pixel: --detail full reads all)";
    return s;
}

}  // namespace

// Renders `g` (a reader whose output `shown` is the field) to `png` and prints as `volume` does.
// `render` are VolumeRender's parameters. `cache` keeps the reads of a series between its passes.
int render_one(const std::vector<std::string>& args, const VolumeArgs& r, Graph g, const Endpoint& shown,
               const std::map<std::string, Value>& render, const fs::path& png, const NodeRegistry& registry,
               std::ostream& out, std::ostream& err, const std::atomic<bool>* cancel, OutputCache* cache) {
    g.nodes.push_back(NodeInstance{"render", "VolumeRender", render});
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
        opt.output_dir = png.parent_path();  // -o names the file (or, for a series, the folder) this writes
        opt.cancel = cancel;
        opt.observer = &progress;
        opt.cache = cache;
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
            if (const auto* f = std::get_if<std::shared_ptr<const ScalarField3D>>(&src->outputs.at(shown.key)); f && *f) {
                const Grid3* whole = &(*f)->grid();
                if (auto it = src->output_info.find(shown.key); it != src->output_info.end())
                    if (const auto* info = std::get_if<FieldInfo>(&it->second)) whole = &info->grid;
                out << grid_line(*whole, (*f)->grid()) << "\n" << "value: " << kernels::value_label(**f) << "\n";
            }
        if (choices) out << "chose: " << *choices << "\n";
        for (const auto& w : rec->warnings) out << "warning: " << w << "\n";
    }
    char t[64];
    std::snprintf(t, sizeof t, "%.2f s", result.wall_seconds);
    out << "wrote " << png.string() << " in " << t << "\n";
    return kOk;
}

// --iterations: one picture per iteration into the folder -o names, with the colour range (the
// union of every iteration's default range), colormap, scale and camera (the whole box) held
// fixed across the series so that the frames make a movie. Two passes over the iterations: the
// first reads each and takes its defaults, the second renders; one cache keeps the reads.
int volume_series(const std::vector<std::string>& args, const VolumeArgs& r, const OpenPMDPick& pick,
                  const NodeRegistry& registry, std::ostream& out, std::ostream& err, const std::atomic<bool>* cancel) {
    const fs::path dir = fs::absolute(r.out_given ? r.out : "volume");
    if (r.out_given && dir.extension() == ".png") {
        err << "error: volume: with --iterations, -o names a folder for the frames, not the file " << r.out << "\n";
        return kBadInput;
    }
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) {
        err << "error: volume: cannot make the folder " << dir.string() << ": " << ec.message() << "\n";
        return kBadInput;
    }
    OutputCache cache(std::size_t{8} << 30);
    std::optional<render::TransferSpec> widest;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::uint64_t n : pick.iterations) {
        Graph g;
        const Endpoint shown = add_openpmd_reader(pick, r.file, n, g);
        RunOptions opt;
        opt.targets = {shown.node};
        opt.threads = r.threads;
        opt.cancel = cancel;
        opt.cache = &cache;
        opt.output_dir = dir;
        RunResult result;
        try {
            result = Executor(registry).run(g, opt);
        } catch (const UserError& e) {
            err << "error: volume: " << e.format() << "\n";
            return kBadInput;
        }
        const NodeRecord* rec = result.find(shown.node);
        const auto* f = rec && rec->outputs.count(shown.key)
                            ? std::get_if<std::shared_ptr<const ScalarField3D>>(&rec->outputs.at(shown.key))
                            : nullptr;
        if (!result.ok() || !f || !*f) {
            for (const auto& node : result.nodes)
                if (!node.error.empty()) err << "error: " << node.error << "\n";
            return kNodeFailed;
        }
        const render::TransferSpec spec = render::choose_transfer(kernels::summarize_for_rendering(**f));
        lo = std::min(lo, spec.lo), hi = std::max(hi, spec.hi);
        if (!widest || std::max(std::abs(spec.lo), std::abs(spec.hi)) > std::max(std::abs(widest->lo), std::abs(widest->hi)))
            widest = spec;
        out << "iteration " << n << ": range [" << render::short_number(spec.lo) << ", " << render::short_number(spec.hi) << "]\n";
    }
    std::map<std::string, Value> render = r.render;
    if (!render.count("range")) {
        if (render::is_diverging(widest->colormap)) hi = std::max(std::abs(lo), std::abs(hi)), lo = -hi;
        render["range"] = std::string("manual");
        render["range_lo"] = lo;
        render["range_hi"] = hi;
    }
    if (!render.count("colour_map")) render["colour_map"] = std::string(render::colormap_name(widest->colormap));
    if (!render.count("scale"))
        render["scale"] = std::string(widest->scale == render::Scale::Log      ? "log"
                                      : widest->scale == render::Scale::Symlog ? "symlog"
                                                                               : "linear");
    if (!render.count("fit")) render["fit"] = std::string("box");
    out << "series: colour range [" << render::short_number(std::get<double>(render.at("range_lo"))) << ", "
        << render::short_number(std::get<double>(render.at("range_hi"))) << "], colormap "
        << std::get<std::string>(render.at("colour_map")) << ", scale " << std::get<std::string>(render.at("scale"))
        << ", camera on the whole box, for every frame\n";
    for (std::uint64_t n : pick.iterations) {
        Graph g;
        const Endpoint shown = add_openpmd_reader(pick, r.file, n, g);
        char name[40];
        std::snprintf(name, sizeof name, "volume_%06llu.png", static_cast<unsigned long long>(n));
        out << "iteration " << n << ":\n";
        if (const int code = render_one(args, r, g, shown, render, dir / name, registry, out, err, cancel, &cache); code != kOk)
            return code;
    }
    out << "frames: " << pick.iterations.size() << " in " << dir.string()
        << " (a movie: ffmpeg -framerate 10 -pattern_type glob -i '" << (dir / "volume_*.png").string()
        << "' -pix_fmt yuv420p movie.mp4)\n";
    return kOk;
}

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
        const auto pick = choose_openpmd(r, out, err);
        if (!pick) return kBadInput;
        if (!r.iterations.empty()) return volume_series(args, r, *pick, registry, out, err, cancel);
        shown = add_openpmd_reader(*pick, r.file, pick->iterations.front(), g);
    } else {
        if (!r.record.empty() || r.iteration || !r.iterations.empty()) {
            err << "error: volume: --record, --iteration and --iterations are for openPMD series; "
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
    return render_one(args, r, g, shown, r.render, fs::absolute(r.out), registry, out, err, cancel, nullptr);
}

// The graph `plasmaflow view` proposes for a file: its reader (the record or dataset `volume`
// would choose, said on `out`), then a VolumeRender with the defaults from the data, laid out left
// to right. No file: the built-in wakefield. nullopt (with the error on `err`) when the file
// cannot be read.
std::optional<Graph> propose_view_graph(const std::string& file, std::ostream& out, std::ostream& err) {
    VolumeArgs r;
    r.file = file;
    Graph g;
    Endpoint shown{"read", "field"};
    if (!file.empty() && is_openpmd(file)) {
        const auto pick = choose_openpmd(r, out, err);
        if (!pick) return std::nullopt;
        shown = add_openpmd_reader(*pick, file, pick->iterations.front(), g);
    } else if (!file.empty()) {
        const auto dataset = choose_dataset(r, out, err);
        if (!dataset) return std::nullopt;
        g.nodes.push_back(NodeInstance{"read", "ReadHDF5", {{"file", fs::absolute(file).string()}, {"dataset", *dataset}}});
    } else {
        out << "dataset: the built-in synthetic wakefield (charge density rho, 241 x 401 x 401)\n";
        g.nodes.push_back(NodeInstance{"read", "ReadHDF5", {}});
    }
    g.nodes.push_back(NodeInstance{"render", "VolumeRender", {}});
    g.links.push_back(Link{shown, {"render", "field"}});
    double x = 0.0;
    for (const auto& n : g.nodes) {
        g.layout[n.id] = EditorPosition{x, 0.0};
        x += 260.0;
    }
    g.base_dir = fs::current_path();
    return g;
}

}  // namespace pf
