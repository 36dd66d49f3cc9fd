// Data requests (core/data_request.hpp): the same graphs run with the request pass and without it
// (RunOptions::use_requests = false, `plasmaflow run --no-requests`), in this process, on one file:
// the built-in wakefield's rho written as a 241 x 401 x 401 float32 HDF5 file (155 MB). Each case
// is timed as the best of 3 runs after a warm-up (the file in the page cache for both, so the
// figures are the engine's and the nodes' own cost), with no output cache.
//   1. Slice of the middle z-plane. Target: >= 20x faster with requests.
//   2. VolumeRender at 256 x 256 and 512 x 512, detail auto against full: time, bytes read, and
//      the RMS and largest difference of the image against the full-detail one (8-bit channels).
//   3. ReadHDF5 -> Crop (the middle half of each axis: 1/8 of the volume) -> Isosurface.
// Run: build/bench/bench_requests [--quick]   (--quick: 121 x 201 x 201)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unistd.h>
#include <string>

#include "core/executor.hpp"
#include "core/graph_json.hpp"
#include "nodes/register_all_nodes.hpp"

namespace {

using namespace pf;
namespace fs = std::filesystem;

Graph graph_of(const std::string& nodes_and_links) {
    LoadResult r = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1, )" + nodes_and_links + "}", {});
    if (!r.problems.empty()) {
        std::fprintf(stderr, "bench graph: %s\n", r.problems.front().format().c_str());
        std::exit(2);
    }
    return r.graph;
}

struct Measured {
    double seconds = 1e30;
    std::uint64_t bytes_read = 0;
    RunResult last;
};

Measured measure(const Graph& g, bool requests, const char* reader = "read") {
    Measured m;
    for (int rep = 0; rep < 4; ++rep) {
        RunOptions o;
        o.use_requests = requests;
        const auto t0 = std::chrono::steady_clock::now();
        RunResult r = Executor(built_in_registry()).run(g, o);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!r.ok()) {
            for (const auto& n : r.nodes)
                if (!n.error.empty()) std::fprintf(stderr, "%s\n", n.error.c_str());
            std::exit(1);
        }
        if (rep > 0) m.seconds = std::min(m.seconds, s);
        m.bytes_read = r.find(reader)->bytes_read.value_or(0);
        m.last = std::move(r);
    }
    return m;
}

std::string mb(std::uint64_t b) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", static_cast<double>(b) / 1e6);
    return buf;
}

void row(const char* what, const Measured& with, const Measured& without, const std::string& extra = {}) {
    std::printf("| %-44s | %8.3f | %8.3f | %6.1fx | %9s | %9s | %s\n", what, with.seconds, without.seconds,
                without.seconds / with.seconds, mb(with.bytes_read).c_str(), mb(without.bytes_read).c_str(),
                extra.c_str());
}

std::shared_ptr<const Image> image_of(const Measured& m) {
    return value_as<Image>(m.last.find("render")->outputs.at("image"));
}

}  // namespace

int main(int argc, char** argv) {
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    const std::string dims = quick ? "[121, 201, 201]" : "[241, 401, 401]";
    const fs::path dir = fs::temp_directory_path() / ("plasmaflow_bench_requests_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path file = dir / "rho.h5";
    {
        const Graph write = graph_of(R"("nodes": [
            {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": )" + dims +
                                     R"(, "box_size": [24.1e-6, 40.1e-6, 40.1e-6], "particles_per_species": 10}},
            {"id": "write", "type": "WriteHDF5", "params": {"file": ")" + file.string() + R"(", "xdmf": false}}],
            "links": [{"from": "wake.rho", "to": "write.field"}])");
        RunOptions o;
        o.writes_anywhere = true;
        if (!Executor(built_in_registry()).run(write, o).ok()) {
            std::fprintf(stderr, "cannot write %s\n", file.string().c_str());
            return 1;
        }
    }
    const std::string read = R"({"id": "read", "type": "ReadHDF5", "params": {"file": ")" + file.string() + R"("}})";
    std::printf("Data requests: %s float32 (%s MB), best of 3 warm runs, with and without the request pass\n\n",
                dims.c_str(), mb(fs::file_size(file)).c_str());
    std::printf("| %-44s | %8s | %8s | %7s | %9s | %9s | %s\n", "case", "with (s)", "without", "speedup", "read (MB)",
                "without", "image vs full detail");
    std::printf("|%s|%s|%s|%s|%s|%s|---\n", std::string(46, '-').c_str(), std::string(10, '-').c_str(),
                std::string(10, '-').c_str(), std::string(9, '-').c_str(), std::string(11, '-').c_str(),
                std::string(11, '-').c_str());

    {
        const Graph g = graph_of(R"("nodes": [)" + read + R"(,
            {"id": "slice", "type": "Slice", "params": {"axis": "z"}}],
            "links": [{"from": "read.field", "to": "slice.field"}])");
        row("Slice, middle z-plane", measure(g, true), measure(g, false));
    }
    for (int size : {256, 512}) {
        auto render = [&](const std::string& detail) {
            return graph_of(R"("nodes": [)" + read + R"(,
                {"id": "render", "type": "VolumeRender", "params": {"width": )" + std::to_string(size) +
                            R"(, "height": )" + std::to_string(size) + R"(, "detail": ")" + detail + R"("}}],
                "links": [{"from": "read.field", "to": "render.field"}])");
        };
        const Measured full = measure(render("full"), true);
        for (const char* detail : {"auto", "2"}) {
            const Measured m = measure(render(detail), true);
            auto a = image_of(m), b = image_of(full);
            double sum = 0, worst = 0;
            for (std::size_t i = 0; i < a->rgba.size(); ++i) {
                const double e = std::abs(static_cast<double>(a->rgba[i]) - static_cast<double>(b->rgba[i]));
                sum += e * e;
                worst = std::max(worst, e);
            }
            char extra[96];
            std::snprintf(extra, sizeof extra, "RMS %.2f, max %.0f (of 255)", std::sqrt(sum / static_cast<double>(a->rgba.size())),
                          worst);
            const std::string what = "VolumeRender " + std::to_string(size) + "^2, detail " + detail + " vs full";
            row(what.c_str(), m, full, extra);
        }
    }
    {
        const Graph g = graph_of(R"("nodes": [)" + read + R"(,
            {"id": "crop", "type": "Crop", "params": {"begin": )" +
                                 std::string(quick ? "[30, 50, 50], \"end\": [90, 150, 150]"
                                                   : "[60, 100, 100], \"end\": [180, 300, 300]") + R"(}},
            {"id": "iso", "type": "Isosurface"}],
            "links": [{"from": "read.field", "to": "crop.field"}, {"from": "crop.field", "to": "iso.field"}])");
        row("ReadHDF5 -> Crop (1/8) -> Isosurface", measure(g, true), measure(g, false));
    }
    std::printf("\n'without' = RunOptions::use_requests false (plasmaflow run --no-requests): every node reads and\n"
                "computes the whole of its inputs, as before the request pass. Target: Slice >= 20x.\n");
    fs::remove_all(dir);
    return 0;
}
