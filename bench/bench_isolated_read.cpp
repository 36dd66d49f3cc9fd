// What the HDF5 crash guard costs (io/hdf5/hdf5_isolated.hpp): ReadHDF5 of a 241 x 401 x 401
// float32 dataset (155 MB) through the executor, in-process (PLASMAFLOW_HDF5_ISOLATION=off)
// against the helper process (process: spawn, read into shared memory, map it), interleaved in
// the same run, median of 7 after one warm-up read of each, so the file is in the page cache and
// the figures are CPU cost, not disk. The metadata check runs once per file per process; its
// cost is shown apart (the first read of a file pays it). Target: isolated <= 1.05 x in-process.
// Run: build/bench/bench_isolated_read [FILE.h5 [DATASET]]   (no file: one is written to /tmp)
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "core/executor.hpp"
#include "core/graph_json.hpp"
#include "nodes/register_all_nodes.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/hdf5/hdf5_isolated.hpp"

namespace {

using namespace pf;
namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> t) {
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    constexpr int kReps = 7;
    const fs::path dir = fs::temp_directory_path() / ("pf_bench_isolated_" + std::to_string(::getpid()));
    fs::path file = argc > 1 ? fs::path(argv[1]) : dir / "rho.h5";
    const std::string dataset = argc > 2 ? argv[2] : "/rho";
    if (argc <= 1) {
        fs::create_directories(dir);
        const std::size_t nx = 241, ny = 401, nz = 401;
        std::vector<float> v(nx * ny * nz);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>((i * 2654435761u) % 1000) * 1e-3f;
        h5::File f = h5::create_file(file);
        {
            h5::Dataset d = h5::create_dataset(f, dataset, H5T_IEEE_F32LE, {nx, ny, nz}, 0, file);
            h5::write_all(d, H5T_NATIVE_FLOAT, v.data(), dataset, file);
        }
        h5::close_written(f, file);
    }
    NodeRegistry registry;
    register_all_nodes(registry);
    LoadResult g = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1,
        "nodes": [{"id": "read", "type": "ReadHDF5", "params": {"file": ")" + file.string() +
                                            R"(", "dataset": ")" + dataset + R"("}}], "links": []})",
                                        file.parent_path());
    if (!g.ok()) return 1;
    bool failed = false;
    const auto read = [&](const char* mode) {
        ::setenv("PLASMAFLOW_HDF5_ISOLATION", mode, 1);
        RunOptions o;
        o.threads = 2;
        const auto t0 = std::chrono::steady_clock::now();
        {
            RunResult r = Executor(registry).run(g.graph, o);
            if (!r.ok()) {
                std::fprintf(stderr, "read (%s) failed: %s\n", mode, r.nodes[0].error.c_str());
                failed = true;
            }
        }  // the field is released inside the timing, as a run's last consumer would
        return seconds_since(t0);
    };
    read("off");
    read("check");
    // Interleaved: in-process; the default (check) with the file already checked, and its first
    // read in a process (the check included); every read in the helper (process).
    std::vector<double> off, check, check_first, process, check_alone;
    for (int i = 0; i < kReps; ++i) {
        off.push_back(read("off"));
        check.push_back(read("check"));
        h5::forget_checked_files();
        check_first.push_back(read("check"));
        process.push_back(read("process"));
        h5::forget_checked_files();
        ::setenv("PLASMAFLOW_HDF5_ISOLATION", "check", 1);
        const auto t0 = std::chrono::steady_clock::now();
        h5::check_file(file);
        check_alone.push_back(seconds_since(t0));
    }
    if (failed) return 1;
    const double t_off = median(off), t_check = median(check), t_first = median(check_first), t_process = median(process),
                 t_alone = median(check_alone);
    const double mb = static_cast<double>(fs::file_size(file)) / 1e6;
    std::printf("HDF5 crash guard on a %.0f MB float32 read (%s), 2 threads, median of %d, interleaved, warm page cache\n\n",
                mb, dataset.c_str(), kReps);
    std::printf("| case | time (s) | vs in-process |\n|---|---|---|\n");
    const auto row = [&](const char* what, double t) {
        std::printf("| %s | %.4f | %.3f (%+.1f%%) |\n", what, t, t / t_off, 100.0 * (t / t_off - 1.0));
    };
    std::printf("| ReadHDF5 in-process (PLASMAFLOW_HDF5_ISOLATION=off) | %.4f | 1.000 |\n", t_off);
    row("ReadHDF5, check (the default), file already checked in this process", t_check);
    row("ReadHDF5, check, first read of the file in this process (check included)", t_first);
    row("ReadHDF5, process (every read in the helper), file already checked", t_process);
    row("the check alone (helper start, metadata walk, trial reads; once per file version per process)", t_alone);
    std::printf("\noverhead of the default on the read: %+.1f%% (target <= +5%%): %s; on the first read of a file in a "
                "process: %+.1f%%\n",
                100.0 * (t_check / t_off - 1.0), t_check <= 1.05 * t_off ? "met" : "NOT met",
                100.0 * (t_first / t_off - 1.0));
    if (argc <= 1) fs::remove_all(dir);
    return 0;
}
