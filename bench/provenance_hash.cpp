// What provenance costs on the paper-size read: ReadHDF5 of a 241 x 401 x 401 float32 dataset
// (155 MB) through the executor, with the input file hashed (SHA-256 on a thread of its own,
// while the node reads) against the same read without provenance, in the same run; and the hash
// alone. Median of 7 after one warm-up read, so the file is in the page cache and the figures
// are CPU cost, not disk. Also the cost of writing the record into an HDF5 output.
// Run: build/bench/bench_provenance [--quick]   (--quick: 121 x 201 x 201)
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "core/executor.hpp"
#include "core/graph_json.hpp"
#include "core/sha256.hpp"
#include "nodes/register_all_nodes.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "nodes/common/software_versions.hpp"

namespace {

using namespace pf;
namespace fs = std::filesystem;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class F>
double median_of(int reps, F f) {
    f();  // warm-up: page cache, FFTW-free, first allocation
    std::vector<double> t;
    for (int i = 0; i < reps; ++i) t.push_back(f());
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    const std::size_t nx = quick ? 121 : 241, ny = quick ? 201 : 401, nz = ny;
    const fs::path dir = fs::temp_directory_path() / ("pf_bench_prov_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path file = dir / "rho.h5";
    {
        std::vector<float> v(nx * ny * nz);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>((i * 2654435761u) % 1000) * 1e-3f;
        h5::File f = h5::create_file(file);
        {
            h5::Dataset d = h5::create_dataset(f, "/rho", H5T_IEEE_F32LE, {nx, ny, nz}, 0, file);
            h5::write_all(d, H5T_NATIVE_FLOAT, v.data(), "/rho", file);
        }
        h5::close_written(f, file);
    }
    NodeRegistry registry;
    register_all_nodes(registry);
    LoadResult g = graph_from_json_text(R"({"format": "plasmaflow-graph", "version": 1,
        "nodes": [{"id": "read", "type": "ReadHDF5", "params": {"file": ")" + file.string() +
                                            R"(", "dataset": "/rho"}}], "links": []})",
                                        dir);
    if (!g.ok()) return 1;
    RunProvenance prov;
    prov.graph_json = graph_to_json_text(g.graph);
    prov.software_json = software_versions_json;
    const auto read = [&](const RunProvenance* p) {
        return [&, p] {
            RunOptions o;
            o.threads = 2;
            o.provenance = p;
            const auto t0 = std::chrono::steady_clock::now();
            RunResult r = Executor(registry).run(g.graph, o);
            const double s = seconds_since(t0);
            if (!r.ok()) std::fprintf(stderr, "read failed: %s\n", r.nodes[0].error.c_str());
            return s;
        };
    };
    const double plain = median_of(7, read(nullptr));
    const double hashed = median_of(7, read(&prov));
    const double hash_alone = median_of(7, [&] {
        const auto t0 = std::chrono::steady_clock::now();
        sha256_of_file(file);
        return seconds_since(t0);
    });
    const double record = median_of(7, [&] {
        const auto t0 = std::chrono::steady_clock::now();
        const std::string r = provenance_record(prov, "write", "WriteHDF5", dir / "o.h5", dir, {});
        return seconds_since(t0) + (r.empty() ? 1.0 : 0.0);
    });
    const double mb = static_cast<double>(fs::file_size(file)) / 1e6;
    std::printf("provenance cost on a %zu x %zu x %zu float32 read (%.0f MB), 2 threads, median of 7, warm page cache\n\n",
                nx, ny, nz, mb);
    std::printf("| case | time (s) | ratio |\n|---|---|---|\n");
    std::printf("| ReadHDF5, no provenance (reference) | %.3f | 1.00 |\n", plain);
    std::printf("| ReadHDF5 with the file's SHA-256 on its own thread | %.3f | %.2f |\n", hashed, hashed / plain);
    std::printf("| SHA-256 of the file alone (%.2f GB/s) | %.3f | %.2f |\n", mb / 1e3 / hash_alone, hash_alone,
                hash_alone / plain);
    std::printf("| one provenance record (graph, software versions) | %.6f | %.4f |\n", record, record / plain);
    fs::remove_all(dir);
    return 0;
}
