// WriteHDF5 on 1-4 ranks: fields computed on slabs are written by every rank into one file with
// parallel HDF5, and that file holds what the serial writer's file holds for the same graph
// (datasets, shapes, types, samples, attributes; the provenance record differs only in the run's
// output folder and wall time). A failed write fails the node on every rank and leaves the old
// file in place. The parallel helpers are also checked on their own (several calls per rank,
// both transfer modes), and a disabled test times collective against independent transfers.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/executor.hpp"
#include "core/provenance.hpp"
#include "core/slabs.hpp"
#include "nodes/register_all_nodes.hpp"
#include "io/hdf5/hdf5_parallel.hpp"
#include "tests/mpi/mpi_test_support.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;
using test::SharedDir;
using test::world;


// 23 rows: uneven on 2, 3 and 4 ranks.
constexpr Dims3 kDims{23, 13, 11};

// Rank 0 writes two float64 fields with structure along every axis to dir/in.h5 (/rho, /phi).
void write_inputs(const SharedDir& dir) {
    if (world().rank() == 0) {
        const Vec3 spacing{2e-7, 3e-7, 2.5e-7}, origin{-1e-6, 0, 5e-7};
        auto rho = test::make_field(kDims, [](std::size_t i, std::size_t j, std::size_t k) {
            return std::sin(0.3 * static_cast<double>(i)) * std::cos(0.2 * static_cast<double>(j * k)) + 1e-3 * static_cast<double>(i);
        }, spacing, origin);
        auto phi = test::make_field(kDims, [](std::size_t i, std::size_t j, std::size_t k) {
            const double x = static_cast<double>(i) - 11.3, y = static_cast<double>(j) - 6.1, z = static_cast<double>(k) - 4.7;
            return std::exp(-(x * x / 30 + y * y / 12 + z * z / 9));
        }, spacing, origin);
        test::run_node("WriteHDF5", {{"field", Value{rho}}, {"field2", Value{phi}}},
                       {{"file", std::string("in.h5")}, {"field_name", std::string("/rho")},
                        {"field2_name", std::string("/phi")}, {"xdmf", false}},
                       {}, dir.path());
    }
    world().barrier();
}

// The same on every rank and in both runs, so that only the output folder and the wall time
// differ between the records.
const RunProvenance& provenance() {
    static const RunProvenance p = [] {
        RunProvenance r;
        r.command = {"write_hdf5_mpi_test"};
        r.host = "test-host";
        r.threads = 1;
        r.start_time = "2024-01-01T00:00:00Z";
        return r;
    }();
    return p;
}

RunResult run_graph(const Graph& g, const fs::path& out, bool distributed) {
    RunOptions o;
    o.output_dir = out;
    o.threads = 1;
    o.provenance = &provenance();
    if (distributed) o.communicator = &world();
    return Executor(test::registry()).run(g, o);
}

// A float32 field, a float64 field (with ghost rows: the gradient asks for them too) and a
// gradient of either precision, written with `write_params` (JSON members).
Graph fields_graph(const SharedDir& dir, bool f32_vector, const std::string& write_params) {
    const std::string grad_from = f32_vector ? "read32" : "read64";
    return test::graph_from(R"("nodes": [
        {"id": "read32", "type": "ReadHDF5", "params": {"file": "in.h5", "dataset": "/rho"}},
        {"id": "read64", "type": "ReadHDF5", "params": {"file": "in.h5", "dataset": "/phi", "precision": "float64"}},
        {"id": "grad", "type": "Gradient", "params": {"order": "4"}},
        {"id": "write", "type": "WriteHDF5", "params": {)" + write_params + R"(}}],
      "links": [{"from": "read32.field", "to": "write.field"}, {"from": "read64.field", "to": "write.field2"},
                {"from": ")" + grad_from + R"(.field", "to": "grad.field"}, {"from": "grad.gradient", "to": "write.vector"}])",
                            dir.path());
}

// --- Comparing two HDF5 files through the C API ---

herr_t note_object(hid_t, const char* name, const H5O_info_t* info, void* data) noexcept {
    static_cast<std::map<std::string, H5O_type_t>*>(data)->emplace(name, info->type);
    return 0;
}

std::map<std::string, H5O_type_t> objects(hid_t file) {
    std::map<std::string, H5O_type_t> out;
    H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, note_object, &out, H5O_INFO_BASIC);
    return out;
}

herr_t note_attribute(hid_t, const char* name, const H5A_info_t*, void* data) noexcept {
    static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
}

std::vector<std::string> attribute_names(hid_t obj) {
    std::vector<std::string> out;
    H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, nullptr, note_attribute, &out);
    return out;
}

std::vector<hsize_t> dims_of(hid_t space) {
    std::vector<hsize_t> d(static_cast<std::size_t>(std::max(0, H5Sget_simple_extent_ndims(space))));
    if (!d.empty()) H5Sget_simple_extent_dims(space, d.data(), nullptr);
    return d;
}

// An attribute's value: its text for a variable-length string, else its bytes as stored.
std::string attribute_value(hid_t attr) {
    const hid_t type = H5Aget_type(attr), space = H5Aget_space(attr);
    std::string out;
    if (H5Tis_variable_str(type) > 0) {
        char* text = nullptr;
        if (H5Aread(attr, type, &text) >= 0 && text) out = text;
        H5Dvlen_reclaim(type, space, H5P_DEFAULT, &text);
    } else {
        out.resize(H5Tget_size(type) * static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
        if (H5Aread(attr, type, out.data()) < 0) out = "<unreadable>";
    }
    H5Sclose(space);
    H5Tclose(type);
    return out;
}

// The provenance record without what differs between two runs of one graph.
nlohmann::json comparable_record(const std::string& text) {
    nlohmann::json j = nlohmann::json::parse(text);
    j["run"].erase("wall_seconds");
    j["run"].erase("output_dir");
    return j;
}

void expect_same_attributes(hid_t a, hid_t b, const std::string& where) {
    const std::vector<std::string> names = attribute_names(a);
    ASSERT_EQ(names, attribute_names(b)) << where;
    for (const std::string& n : names) {
        const hid_t x = H5Aopen(a, n.c_str(), H5P_DEFAULT), y = H5Aopen(b, n.c_str(), H5P_DEFAULT);
        const hid_t tx = H5Aget_type(x), ty = H5Aget_type(y), sx = H5Aget_space(x), sy = H5Aget_space(y);
        EXPECT_GT(H5Tequal(tx, ty), 0) << where << " @" << n;
        EXPECT_EQ(H5Sget_simple_extent_type(sx), H5Sget_simple_extent_type(sy)) << where << " @" << n;
        EXPECT_EQ(dims_of(sx), dims_of(sy)) << where << " @" << n;
        const std::string vx = attribute_value(x), vy = attribute_value(y);
        if (where == "/" && n == "plasmaflow_provenance")
            EXPECT_EQ(comparable_record(vx), comparable_record(vy));
        else
            EXPECT_EQ(vx, vy) << where << " @" << n;
        for (hid_t h : {sx, sy}) H5Sclose(h);
        for (hid_t h : {tx, ty}) H5Tclose(h);
        for (hid_t h : {x, y}) H5Aclose(h);
    }
}

// A dataset's samples as stored (read with its own type: no conversion).
std::vector<char> dataset_bytes(hid_t d) {
    const hid_t type = H5Dget_type(d), space = H5Dget_space(d);
    std::vector<char> out(H5Tget_size(type) * static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    if (!out.empty() && H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) out.assign(1, '!');
    H5Sclose(space);
    H5Tclose(type);
    return out;
}

// Every group and dataset of `got` is in `want` and the other way round, with the same type,
// shape, samples and attributes.
void expect_same_file(const fs::path& want, const fs::path& got) {
    const hid_t a = H5Fopen(want.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), b = H5Fopen(got.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(a, 0) << want;
    ASSERT_GE(b, 0) << got;
    const auto names = objects(a);
    EXPECT_EQ(names, objects(b));
    EXPECT_GE(names.size(), 4u);  // the root and three datasets at least
    for (const auto& [name, type] : names) {
        const hid_t x = H5Oopen(a, name.c_str(), H5P_DEFAULT), y = H5Oopen(b, name.c_str(), H5P_DEFAULT);
        ASSERT_GE(y, 0) << name;
        expect_same_attributes(x, y, name == "." ? "/" : name);
        if (type == H5O_TYPE_DATASET) {
            const hid_t tx = H5Dget_type(x), ty = H5Dget_type(y), sx = H5Dget_space(x), sy = H5Dget_space(y);
            EXPECT_GT(H5Tequal(tx, ty), 0) << name;
            EXPECT_EQ(dims_of(sx), dims_of(sy)) << name;
            const std::vector<char> bx = dataset_bytes(x), by = dataset_bytes(y);
            EXPECT_EQ(bx.size(), by.size()) << name;
            EXPECT_TRUE(bx == by) << name << ": the samples differ";
            for (hid_t h : {sx, sy}) H5Sclose(h);
            for (hid_t h : {tx, ty}) H5Tclose(h);
        }
        H5Oclose(x);
        H5Oclose(y);
    }
    H5Fclose(a);
    H5Fclose(b);
}

std::string file_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

std::vector<std::string> temporaries(const fs::path& folder) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(folder))
        if (e.path().filename().string().find(".tmp-") != std::string::npos) out.push_back(e.path().filename().string());
    return out;
}

// Runs `g` on every rank into dir/dist and on rank 0 alone into dir/serial; rank 0 then compares
// the two out.h5 (and out.xdmf) files.
void expect_the_serial_file(const SharedDir& dir, const Graph& g) {
    if (world().rank() == 0) fs::create_directories(dir / "dist");
    world().barrier();
    const RunResult dist = run_graph(g, dir / "dist", true);
    ASSERT_TRUE(dist.ok()) << dist.find("write")->error;
    EXPECT_EQ(dist.find("write")->distributed, world().size() > 1);
    EXPECT_EQ(std::get<std::string>(dist.find("write")->outputs.at("file")), (dir / "dist/out.h5").string());
    if (world().rank() != 0) return;
    EXPECT_TRUE(temporaries(dir / "dist").empty());
    fs::create_directories(dir / "serial");
    const RunResult serial = run_graph(g, dir / "serial", false);
    ASSERT_TRUE(serial.ok()) << serial.find("write")->error;
    expect_same_file(dir / "serial/out.h5", dir / "dist/out.h5");
    EXPECT_EQ(file_text(dir / "serial/out.xdmf"), file_text(dir / "dist/out.xdmf"));
    EXPECT_FALSE(file_text(dir / "dist/out.xdmf").empty());
}

TEST(WriteHDF5Mpi, WritesTheSerialFile) {
    SharedDir dir;
    write_inputs(dir);
    expect_the_serial_file(dir, fields_graph(dir, false, R"("file": "out.h5")"));
}

// Particles and a histogram from distributed nodes (the synthetic wakefield makes its rows on each
// rank and the same particles on all; the statistics give every rank the histogram) go into the
// file the ranks write their rows of the fields to: rank 0 adds them.
TEST(WriteHDF5Mpi, ParticlesAndAHistogramFromDistributedNodesGoInTheSameFile) {
    SharedDir dir;
    const Graph g = test::graph_from(R"("nodes": [
        {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [23, 17, 15], "particles_per_species": 500}},
        {"id": "stats", "type": "FieldStatistics", "params": {"bins": 31}},
        {"id": "grad", "type": "Gradient", "params": {}},
        {"id": "write", "type": "WriteHDF5", "params": {"file": "out.h5", "field_name": "/rho", "particles_name": "/electrons",
                                                        "histogram_name": "/rho_histogram", "vector_name": "/grad_rho"}}],
      "links": [{"from": "wake.rho", "to": "write.field"}, {"from": "wake.rho", "to": "stats.field"},
                {"from": "wake.rho", "to": "grad.field"}, {"from": "grad.gradient", "to": "write.vector"},
                {"from": "wake.electrons", "to": "write.particles"}, {"from": "stats.histogram", "to": "write.histogram"}])",
                                     dir.path());
    expect_the_serial_file(dir, g);
}

TEST(WriteHDF5Mpi, CompressedWritesTheSerialSamples) {
    SharedDir dir;
    write_inputs(dir);
    expect_the_serial_file(dir, fields_graph(dir, true, R"("file": "out.h5", "compression": 4)"));
    if (world().rank() != 0) return;
    // Written through shuffle and gzip, as the serial writer does.
    const hid_t f = H5Fopen((dir / "dist/out.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    int datasets = 0;
    for (const auto& [name, type] : objects(f)) {
        if (type != H5O_TYPE_DATASET) continue;
        ++datasets;
        const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT), dcpl = H5Dget_create_plist(d);
        ASSERT_EQ(H5Pget_nfilters(dcpl), 2) << name;
        unsigned flags = 0, values[4] = {};
        std::size_t n = 4;
        char text[32];
        unsigned config = 0;
        EXPECT_EQ(H5Pget_filter2(dcpl, 0, &flags, &n, values, sizeof text, text, &config), H5Z_FILTER_SHUFFLE) << name;
        n = 4;
        EXPECT_EQ(H5Pget_filter2(dcpl, 1, &flags, &n, values, sizeof text, text, &config), H5Z_FILTER_DEFLATE) << name;
        EXPECT_EQ(values[0], 4u) << name;
        H5Pclose(dcpl);
        H5Dclose(d);
    }
    EXPECT_EQ(datasets, 3);
    H5Fclose(f);
}

TEST(WriteHDF5Mpi, TheRunReportSaysTheWriteRanOnEveryRank) {
    SharedDir dir;
    write_inputs(dir);
    const RunResult r = run_graph(fields_graph(dir, false, R"("file": "out.h5", "xdmf": false)"), dir.path(), true);
    ASSERT_TRUE(r.ok()) << r.find("write")->error;
    const auto report = nlohmann::json::parse(run_report_json(r));
    const nlohmann::json* write = nullptr;
    for (const auto& n : report["nodes"])
        if (n["id"] == "write") write = &n;
    ASSERT_TRUE(write);
    EXPECT_EQ((*write)["status"], "computed");
    EXPECT_EQ(write->value("distributed", false), world().size() > 1);
    EXPECT_TRUE((*write)["outputs"].contains("file"));
    EXPECT_TRUE((*write)["outputs"].contains("xdmf_file"));
    EXPECT_FALSE(write->contains("error"));
}

// A write that fails part-way (HDF5 refuses the dataset name "/."): every rank reports it, the
// existing file keeps its contents and no temporary file stays behind.
TEST(WriteHDF5Mpi, AFailedWriteFailsEveryRankAndKeepsTheOldFile) {
    SharedDir dir;
    write_inputs(dir);
    const std::string old = "the previous out.h5, kept";
    if (world().rank() == 0) std::ofstream(dir / "out.h5", std::ios::binary) << old;
    world().barrier();
    const RunResult r = run_graph(fields_graph(dir, false, R"("file": "out.h5", "field2_name": ".")"), dir.path(), true);
    EXPECT_FALSE(r.ok());
    const NodeRecord* w = r.find("write");
    ASSERT_TRUE(w);
    EXPECT_EQ(w->status, NodeStatus::Failed);
    EXPECT_NE(w->error.find("cannot create dataset '/.'"), std::string::npos) << w->error;
    EXPECT_NE(w->error.find("field2"), std::string::npos) << w->error;
    // The same error, whichever rank found it.
    const std::vector<std::string> all = world().allgather(w->error);
    for (const std::string& e : all) EXPECT_EQ(e, all[0]);
    world().barrier();
    if (world().rank() != 0) return;
    EXPECT_EQ(file_text(dir / "out.h5"), old);
    EXPECT_TRUE(temporaries(dir.path()).empty());
}

// The rename fails (the destination is a folder, which stays as it was): every rank reports it.
TEST(WriteHDF5Mpi, AFailedRenameFailsEveryRank) {
    SharedDir dir;
    write_inputs(dir);
    if (world().rank() == 0) {
        fs::create_directories(dir / "out.h5");
        std::ofstream(dir / "out.h5/inside", std::ios::binary) << "x";
    }
    world().barrier();
    const RunResult r = run_graph(fields_graph(dir, false, R"("file": "out.h5", "xdmf": false)"), dir.path(), true);
    const NodeRecord* w = r.find("write");
    ASSERT_TRUE(w);
    EXPECT_EQ(w->status, NodeStatus::Failed);
    EXPECT_NE(w->error.find("rename"), std::string::npos) << w->error;
    const std::vector<std::string> all = world().allgather(w->error);
    for (const std::string& e : all) EXPECT_EQ(e, all[0]);
    world().barrier();
    if (world().rank() != 0) return;
    EXPECT_TRUE(fs::is_directory(dir / "out.h5"));
    EXPECT_EQ(file_text(dir / "out.h5/inside"), "x");
    EXPECT_TRUE(temporaries(dir.path()).empty());
}

// The output folder cannot be made (a file is in the way): rank 0 finds it, every rank reports it.
TEST(WriteHDF5Mpi, AnOutputFolderThatCannotBeMadeFailsEveryRank) {
    SharedDir dir;
    write_inputs(dir);
    if (world().rank() == 0) std::ofstream(dir / "blocker", std::ios::binary) << "a file, not a folder";
    world().barrier();
    const RunResult r = run_graph(fields_graph(dir, false, R"("file": "blocker/out.h5")"), dir.path(), true);
    const NodeRecord* w = r.find("write");
    ASSERT_TRUE(w);
    EXPECT_EQ(w->status, NodeStatus::Failed);
    EXPECT_NE(w->error.find("cannot create folder"), std::string::npos) << w->error;
    const std::vector<std::string> all = world().allgather(w->error);
    for (const std::string& e : all) EXPECT_EQ(e, all[0]);
}

// A folder no file can be made in, not even by root (tests run as root, so permissions would not
// do): rank 0 finds it before any rank opens the file, every rank reports it.
TEST(WriteHDF5Mpi, AnOutputFolderWithoutRoomForAFileFailsEveryRank) {
    SharedDir dir;
    write_inputs(dir);
    const fs::path folder = "/proc";
    const bool closed = world().broadcast(world().rank() == 0 && !std::ofstream(folder / "plasmaflow-probe") ? "1" : "0", 0) == "1";
    if (!closed) GTEST_SKIP() << folder << " takes files here";
    RunOptions o;
    o.output_dir = folder;
    o.threads = 1;
    o.communicator = &world();
    const RunResult r = Executor(test::registry()).run(fields_graph(dir, false, R"("file": "out.h5")"), o);
    const NodeRecord* w = r.find("write");
    ASSERT_TRUE(w);
    EXPECT_EQ(w->status, NodeStatus::Failed);
    EXPECT_NE(w->error.find(world().size() > 1 ? "cannot create a file in the output folder" : "cannot create the file"),
              std::string::npos)
        << w->error;
    const std::vector<std::string> all = world().allgather(w->error);
    for (const std::string& e : all) EXPECT_EQ(e, all[0]);
}

// --- The parallel helpers on their own ---

// Rank r's rows of a 23 x 5 x 4 float64 field whose sample (i, j, k) is i * 100 + j * 10 + k.
std::vector<double> my_rows(RowRange rows) {
    std::vector<double> v;
    for (std::size_t i = rows.begin; i < rows.end(); ++i)
        for (std::size_t j = 0; j < 5; ++j)
            for (std::size_t k = 0; k < 4; ++k) v.push_back(static_cast<double>(i * 100 + j * 10 + k));
    return v;
}

TEST(WriteHDF5Mpi, RowsGoInSeveralCallsWithEitherTransferAndThroughFilters) {
    SharedDir dir;
    const int P = world().size();
    const RowRange rows = slab_rows(23, world().rank(), P);
    const std::vector<double> mine = my_rows(rows);
    hsize_t most = 0;
    for (int r = 0; r < P; ++r) most = std::max<hsize_t>(most, slab_rows(23, r, P).count);
    const fs::path file = dir / "rows.h5";
    {
        h5::Silence quiet;
        h5::File f = h5::create_file_on_ranks(file, world(), file);
        const std::vector<hsize_t> shape{23, 5, 4};
        const std::size_t two_rows = 2 * 5 * 4 * sizeof(double);  // several calls; ranks with fewer rows sit some out
        for (auto [name, transfer] : {std::pair{"/collective", h5::Transfer::Collective}, std::pair{"/independent", h5::Transfer::Independent}}) {
            h5::Dataset d = h5::create_dataset_on_ranks(f, name, H5T_IEEE_F64LE, shape, {}, 0, file);
            h5::write_rows(d, H5T_NATIVE_DOUBLE, {rows.begin, 0, 0}, {rows.count, 5, 4}, 0, most, mine.data(), transfer,
                           name, file, two_rows);
        }
        // Chunks of 3 rows: most are some rank's alone, some are shared.
        h5::Dataset z = h5::create_dataset_on_ranks(f, "/gzip", H5T_IEEE_F64LE, shape, {3, 5, 4}, 6, file);
        h5::write_rows(z, H5T_NATIVE_DOUBLE, {rows.begin, 0, 0}, {rows.count, 5, 4}, 0, most, mine.data(),
                       h5::Transfer::Independent, "/gzip", file, two_rows);
        z.reset();
        h5::close_written(f, file);
    }
    world().barrier();
    if (world().rank() != 0) return;
    const std::vector<double> want = my_rows({0, 23});
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    for (const char* name : {"/collective", "/independent", "/gzip"}) {
        std::vector<double> got(want.size(), -1);
        const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
        ASSERT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, got.data()), 0) << name;
        EXPECT_EQ(got, want) << name;
        H5Dclose(d);
    }
    H5Fclose(f);
}

TEST(WriteHDF5Mpi, CompressedChunksKeepToOneRankWhereThatKeepsThemLarge) {
    // The serial chunks of a 241 x 401 x 401 float32 field are 61 x 51 x 51.
    EXPECT_EQ(h5::chunk_shape({241, 401, 401}, 4), (std::vector<hsize_t>{61, 51, 51}));
    EXPECT_EQ(h5::rank_aligned_chunk({241, 401, 401}, 4, 0, {0, 120}), (std::vector<hsize_t>{60, 51, 51}));
    EXPECT_EQ(h5::rank_aligned_chunk({241, 401, 401}, 4, 0, {160, 0, 80}), (std::vector<hsize_t>{40, 51, 51}));
    EXPECT_EQ(h5::rank_aligned_chunk({241, 401, 401}, 4, 0, {0, 60, 120, 180}), (std::vector<hsize_t>{60, 51, 51}));
    EXPECT_EQ(h5::rank_aligned_chunk({241, 401, 401}, 4, 0, {0}), (std::vector<hsize_t>{61, 51, 51}));
    // Only 1 row per chunk would keep to the ranks (starts 7 and 15): the serial chunks stay.
    EXPECT_EQ(h5::rank_aligned_chunk({23, 5, 4}, 8, 0, {0, 7, 15}), (std::vector<hsize_t>{23, 5, 4}));
    // A vector: one component per chunk, its rows on axis 1.
    EXPECT_EQ(h5::rank_aligned_chunk({3, 241, 401, 401}, 4, 1, {0, 120}, 1), (std::vector<hsize_t>{1, 30, 51, 51}));
}

// The measurement behind h5::kDefaultTransfer: run it with
//   mpirun ... -np 2 plasmaflow_mpi_tests --gtest_also_run_disabled_tests
//       --gtest_filter='WriteHDF5Mpi.DISABLED_CollectiveAgainstIndependentTransfers'
// (PLASMAFLOW_TIMING_DIR: the folder to write in; default the system's temporary folder).
TEST(WriteHDF5Mpi, DISABLED_CollectiveAgainstIndependentTransfers) {
    const Dims3 n{241, 401, 401};
    const RowRange rows = slab_rows(n[0], world().rank(), world().size());
    hsize_t most = 0;
    for (int r = 0; r < world().size(); ++r) most = std::max<hsize_t>(most, slab_rows(n[0], r, world().size()).count);
    std::vector<float> mine(rows.count * n[1] * n[2]);
    for (std::size_t i = 0; i < mine.size(); ++i) mine[i] = static_cast<float>(std::sin(0.001 * static_cast<double>(i)));
    const char* env = std::getenv("PLASMAFLOW_TIMING_DIR");
    const fs::path folder = env ? fs::path(env) : fs::temp_directory_path();
    const fs::path file = folder / ("transfer-timing-" + world().broadcast(std::to_string(::getpid()), 0) + ".h5");
    constexpr int kRuns = 10;
    for (auto [label, transfer] : {std::pair{"collective", h5::Transfer::Collective}, std::pair{"independent", h5::Transfer::Independent},
                                   std::pair{"collective", h5::Transfer::Collective}, std::pair{"independent", h5::Transfer::Independent}}) {
        std::vector<double> seconds;
        for (int run = 0; run < kRuns; ++run) {
            world().barrier();
            const auto t0 = std::chrono::steady_clock::now();
            {
                h5::File f = h5::create_file_on_ranks(file, world(), file);
                h5::Dataset d = h5::create_dataset_on_ranks(f, "/rho", H5T_IEEE_F32LE, {n[0], n[1], n[2]}, {}, 0, file);
                h5::write_rows(d, H5T_NATIVE_FLOAT, {rows.begin, 0, 0}, {rows.count, n[1], n[2]}, 0, most, mine.data(),
                               transfer, "/rho", file);
                d.reset();
                h5::close_written(f, file);
            }
            world().barrier();
            seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::sort(seconds.begin(), seconds.end());
        if (world().rank() == 0)
            std::printf("%s: best %.3f s, median %.3f s of %d (%d ranks, %.0f MB)\n", label, seconds.front(),
                        seconds[kRuns / 2], kRuns, world().size(), static_cast<double>(n[0] * n[1] * n[2] * 4) / 1e6);
    }
    world().barrier();
    if (world().rank() == 0) fs::remove(file);
}

}  // namespace
}  // namespace pf
