// libFuzzer target: any bytes as an HDF5 file, through the ReadHDF5 and ReadHDF5Particles nodes,
// run by the executor as `plasmaflow run` runs them, with libhdf5's work on the file in the
// reader process (io/hdf5/hdf5_isolated.hpp): a file that crashes libhdf5 must come back as
// a node error naming the file. Our own code must not crash, leak, trip a sanitizer, or fail
// with anything but a user error (an internal error is ours, or a broken setup such as a missing
// helper: it aborts). Seeds: the HDF5 files the
// release build writes (tests/fuzz/seed_hdf5.json: contiguous, chunked + gzip, particles).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/executor.hpp"
#include "core/graph_json.hpp"

void register_node_ReadHDF5(pf::NodeRegistry& registry);
void register_node_ReadHDF5Particles(pf::NodeRegistry& registry);

namespace {

namespace fs = std::filesystem;

const pf::NodeRegistry& registry() {
    static const pf::NodeRegistry r = [] {
        pf::NodeRegistry reg;
        register_node_ReadHDF5(reg);
        register_node_ReadHDF5Particles(reg);
        return reg;
    }();
    return r;
}

// The field reader picks the only 3D dataset; the particle reader the WriteHDF5 layout's group.
std::string graph_text(const fs::path& file) {
    return R"({"format": "plasmaflow-graph", "version": 1, "nodes": [
      {"id": "read", "type": "ReadHDF5", "params": {"file": ")" + file.string() + R"(", "max_memory_mb": 64}},
      {"id": "strided", "type": "ReadHDF5", "params": {"file": ")" + file.string() + R"(", "max_memory_mb": 64,
       "stride": [2, 3, 1], "precision": "float64"}},
      {"id": "parts", "type": "ReadHDF5Particles", "params": {"file": ")" + file.string() + R"(", "group": "/electrons",
       "max_memory_mb": 64}}], "links": []})";
}

}  // namespace

// libhdf5 loops forever on some damaged files; the check then blames the file after this long,
// well inside libFuzzer's -timeout (scripts/test.sh gives 10 s).
extern "C" int LLVMFuzzerInitialize(int*, char***) {
    ::setenv("PLASMAFLOW_HDF5_CHECK_SECONDS", "2", 0);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const fs::path file = fs::temp_directory_path() / ("plasmaflow_fuzz_hdf5_" + std::to_string(::getpid()) + ".h5");
    {
        std::ofstream f(file, std::ios::binary | std::ios::trunc);
        f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    }
    pf::LoadResult loaded = pf::graph_from_json_text(graph_text(file), {});
    if (!loaded.ok()) {
        std::fprintf(stderr, "the fuzz graph does not load: %s\n", loaded.problems.front().format().c_str());
        std::abort();
    }
    pf::RunOptions options;
    options.threads = 1;
    options.memory_limit = pf::MemoryLimit{std::uint64_t{1} << 30, "the fuzz target's 1 GiB"};
    try {
        const pf::RunResult result = pf::Executor(registry()).run(loaded.graph, options);
        for (const auto& n : result.nodes)
            if (n.status == pf::NodeStatus::Failed &&
                (n.error.find("internal error") != std::string::npos || n.error_code == pf::ErrorCode::Internal)) {
                std::fprintf(stderr, "not a user error: %s\n", n.error.c_str());
                std::abort();
            }
    } catch (const pf::UserError&) {
        // refused before running (the plan, a dimension): fine
    }
    std::error_code ec;
    fs::remove(file, ec);
    return 0;
}
