// HDF5 reads in the helper process (io/hdf5/hdf5_isolated.hpp): a file that crashes libhdf5
// fails the node with a BadFile error and the test process lives on; the samples are the same as
// in-process, bit for bit; cancellation kills and reaps the helper; errors are one line.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <thread>

#include "core/executor.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/hdf5/hdf5_isolated.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/scoped_env.hpp"

namespace pf::test {
namespace {
namespace hdf5_isolation_test {

namespace fs = std::filesystem;

// A shell script standing in for the helper.
fs::path fake_helper(const TempDir& dir, const std::string& body) {
    const fs::path p = dir / "fake-reader.sh";
    std::ofstream(p) << "#!/bin/sh\n" << body << "\n";
    ::chmod(p.c_str(), 0755);
    return p;
}

std::vector<unsigned char> bytes_of(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::vector<unsigned char>& b) {
    std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

float sample(std::size_t i) { return static_cast<float>(i) * 0.25f; }

// /rho: 8 x 8 x 8 float32 in chunks of 4 x 4 x 4, shuffled and gzipped (the h5 C API, so the
// bytes do not depend on the project's writer), with a spacing attribute.
fs::path chunked_file(const fs::path& p) {
    h5::File f(H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT));
    const hsize_t dims[3] = {8, 8, 8}, chunk[3] = {4, 4, 4};
    h5::Dataspace space(H5Screate_simple(3, dims, nullptr));
    h5::PropList dcpl(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_chunk(dcpl, 3, chunk);
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 6);
    h5::Dataset d(H5Dcreate2(f, "/rho", H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT));
    std::vector<float> v(512);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = sample(i);
    H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    h5::write_vec3_attribute(d, "spacing", {1e-7, 1e-7, 1e-7}, p);
    return p;
}

// The deterministic damage: the third chunk dimension in the dataset's layout message (version
// 3, class chunked, 4 dimensions: chunk 4 x 4 x 4, element size 4), 4 -> 65284. libhdf5 1.10.8
// takes it without complaint in every metadata call (open, layout, chunk index, storage size)
// and segfaults in H5Dread; found by flipping every byte of this file in a scratch program.
fs::path damaged_chunked_file(const TempDir& dir) {
    const fs::path p = chunked_file(dir / "damaged.h5");
    std::vector<unsigned char> b = bytes_of(p);
    const unsigned char dims[16] = {4, 0, 0, 0, 4, 0, 0, 0, 4, 0, 0, 0, 4, 0, 0, 0};
    std::size_t found = 0, at = 0;
    for (std::size_t i = 0; i + 27 <= b.size(); ++i)
        if (b[i] == 3 && b[i + 1] == 2 && b[i + 2] == 4 && std::memcmp(&b[i + 11], dims, 16) == 0) ++found, at = i;
    EXPECT_EQ(found, 1u) << "the layout message was not found once";
    b[at + 11 + 8 + 1] = 0xff;  // chunk dimension 2, second byte (little-endian)
    write_bytes(p, b);
    return p;
}

// Damage in the metadata: /rho's variable-length string attribute `unit`, whose datatype message
// (class 9, variable-length, version 1) says in its first class bits byte that it is a string
// (0x01). Set to 0xff, libhdf5 1.10.8 segfaults reading the attribute, which ReadHDF5 does
// in-process for the field's unit; the helper's metadata walk reads every attribute and crashes
// first. Found the same way as the layout damage above.
fs::path damaged_attribute_file(const TempDir& dir) {
    const fs::path p = chunked_file(dir / "damaged_attribute.h5");
    {
        h5::File f(H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
        h5::Dataset d(H5Dopen2(f, "/rho", H5P_DEFAULT));
        h5::write_string_attribute(d, "unit", "C/m^3", p);
    }
    std::vector<unsigned char> b = bytes_of(p);
    const unsigned char name[5] = {'u', 'n', 'i', 't', 0};
    std::size_t found = 0, at = 0;
    for (std::size_t i = 0; i + 16 <= b.size(); ++i)
        if (std::memcmp(&b[i], name, 5) == 0 && b[i + 8] == 0x19 && b[i + 9] == 0x01) ++found, at = i + 9;
    EXPECT_EQ(found, 1u) << "the attribute's datatype message was not found once";
    b[at] = 0xff;
    write_bytes(p, b);
    return p;
}

NodeRun read(const fs::path& file, std::map<std::string, Value> params = {}) {
    params["file"] = file.string();
    return run_node("ReadHDF5", {}, std::move(params));
}

template <class T>
bool bit_identical(const ScalarField3D& a, const ScalarField3D& b) {
    const auto& x = std::get<SampleArray<T>>(a.samples());
    const auto& y = std::get<SampleArray<T>>(b.samples());
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(T)) == 0;
}

// A 20 x 30 x 40 file of /f32 and /f64 with distinct values everywhere.
fs::path two_precision_file(const TempDir& dir) {
    const fs::path p = dir / "fields.h5";
    h5::File f = h5::create_file(p);
    const std::vector<hsize_t> shape{20, 30, 40};
    std::vector<float> a(20 * 30 * 40);
    std::vector<double> b(a.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        a[i] = static_cast<float>(std::sin(0.001 * static_cast<double>(i)) * 1e3);
        b[i] = std::cos(0.001 * static_cast<double>(i)) * 1e-3 + static_cast<double>(i);
    }
    {
        h5::Dataset d = h5::create_dataset(f, "/f32", H5T_IEEE_F32LE, shape, 0, p);
        h5::write_all(d, H5T_NATIVE_FLOAT, a.data(), "/f32", p);
        h5::Dataset e = h5::create_dataset(f, "/f64", H5T_IEEE_F64LE, shape, 4, p);  // chunked + gzip
        h5::write_all(e, H5T_NATIVE_DOUBLE, b.data(), "/f64", p);
    }
    h5::close_written(f, p);
    return p;
}

// The damage H5Dread crashes in passes every metadata call; the check's trial read of the first
// chunk meets it, in the helper, in both modes that check.
TEST(HDF5Isolation, ACrashInsideH5DreadFailsTheNodeAndTheProcessLivesOn) {
    for (const char* m : {"check", "process"}) {
        ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", std::string(m));
        TempDir dir;
        const fs::path intact = chunked_file(dir / "intact.h5");
        auto good = read(intact).get<ScalarField3D>("field");
        ASSERT_TRUE(good);
        EXPECT_EQ(good->value(1, 2, 3), sample(64 + 16 + 3));
        const fs::path damaged = damaged_chunked_file(dir);
        const std::string text = error_of([&] { read(damaged); }, ErrorCode::BadFile);
        EXPECT_NE(text.find("the HDF5 library crashed (signal"), std::string::npos) << m << ": " << text;
        EXPECT_NE(text.find("checking the file (its metadata and a trial read of each chunked dataset): the file is "
                            "damaged"),
                  std::string::npos)
            << m << ": " << text;
        expect_names(text, "file", damaged);
        // Still here, and still reading.
        auto again = read(intact).get<ScalarField3D>("field");
        ASSERT_TRUE(again);
        EXPECT_TRUE(bit_identical<float>(*good, *again));
    }
}

// The default checks each file in the helper and reads the samples here: a helper that answers
// only checks (and fails any read) reads the file, and one that crashes in the check stops it.
TEST(HDF5Isolation, TheDefaultChecksInTheHelperAndReadsTheSamplesHere) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", std::nullopt);
    ASSERT_EQ(h5::isolation_mode(), h5::Isolation::Check);
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    const fs::path real = h5::reader_executable(file);
    {
        ScopedEnv helper("PLASMAFLOW_HDF5_READER",
                         fake_helper(dir, "[ \"$1\" = check ] && exec " + real.string() + " \"$@\"\nexit 7").string());
        h5::forget_checked_files();
        auto f = read(file).get<ScalarField3D>("field");
        ASSERT_TRUE(f);
        EXPECT_EQ(f->value(1, 2, 3), sample(64 + 16 + 3));
    }
    ScopedEnv helper("PLASMAFLOW_HDF5_READER", fake_helper(dir, "kill -SEGV $$").string());
    h5::forget_checked_files();
    const std::string text = error_of([&] { read(file); }, ErrorCode::BadFile);
    EXPECT_NE(text.find("crashed (signal 11, Segmentation fault) checking the file"), std::string::npos) << text;
    h5::forget_checked_files();
}

TEST(HDF5Isolation, ACrashInTheMetadataIsCaughtByTheCheckBeforeHDF5OpensTheFileHere) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "process");
    TempDir dir;
    const fs::path damaged = damaged_attribute_file(dir);
    const std::string text = error_of([&] { read(damaged); }, ErrorCode::BadFile);
    EXPECT_NE(text.find("the HDF5 library crashed (signal"), std::string::npos) << text;
    EXPECT_NE(text.find("checking the file (its metadata and a trial read of each chunked dataset): the file is damaged"),
              std::string::npos)
        << text;
    expect_names(text, "file", damaged);
    // The openPMD and particle readers open files the same way.
    const std::string opmd = error_of([&] { run_node("ReadOpenPMDMesh", {}, {{"file", damaged.string()}}); },
                                      ErrorCode::BadFile);
    EXPECT_NE(opmd.find("crashed"), std::string::npos) << opmd;
    auto good = read(chunked_file(dir / "intact.h5")).get<ScalarField3D>("field");
    EXPECT_TRUE(good);
}

TEST(HDF5Isolation, ACrashWhileCheckingTheMetadataIsReportedAsSuch) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "process");
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    ScopedEnv helper("PLASMAFLOW_HDF5_READER", fake_helper(dir, "kill -SEGV $$").string());
    h5::forget_checked_files();
    const std::string text = error_of([&] { read(file); }, ErrorCode::BadFile);
    EXPECT_NE(text.find("the HDF5 library crashed (signal 11, Segmentation fault) checking the file (its metadata and "
                        "a trial read of each chunked dataset): the file is damaged"),
              std::string::npos)
        << text;
    expect_names(text, "file", file);
}

// libhdf5 loops forever on some damaged files: a check that does not end blames the file, and a
// file that failed its check fails again without another check.
TEST(HDF5Isolation, ACheckThatNeverEndsIsStoppedAndAFailureIsRemembered) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", std::string("check"));
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    {
        ScopedEnv limit("PLASMAFLOW_HDF5_CHECK_SECONDS", std::string("0.3"));
        ScopedEnv helper("PLASMAFLOW_HDF5_READER", fake_helper(dir, "exec sleep 30").string());
        h5::forget_checked_files();
        const auto t0 = std::chrono::steady_clock::now();
        const std::string text = error_of([&] { read(file); }, ErrorCode::BadFile);
        EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 20.0);
        EXPECT_NE(text.find("did not finish checking the file"), std::string::npos) << text;
        EXPECT_NE(text.find("PLASMAFLOW_HDF5_CHECK_SECONDS"), std::string::npos) << text;
        expect_names(text, "file", file);
    }
    const fs::path count = dir / "checks.txt";
    ScopedEnv helper("PLASMAFLOW_HDF5_READER", fake_helper(dir, "echo x >> " + count.string() + "\nkill -SEGV $$").string());
    h5::forget_checked_files();
    const std::string first = error_of([&] { read(file); }, ErrorCode::BadFile);
    const std::string second = error_of([&] { read(file); }, ErrorCode::BadFile);
    EXPECT_EQ(first, second);
    std::ifstream in(count);
    std::string line;
    int lines = 0;
    while (std::getline(in, line)) ++lines;
    EXPECT_EQ(lines, 1) << "the failed check ran again";
    h5::forget_checked_files();
}

TEST(HDF5Isolation, AHelperKilledByASignalWhileReadingIsACrashOfThatRead) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "process");
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    ScopedEnv helper("PLASMAFLOW_HDF5_READER",
                     fake_helper(dir, "[ \"$1\" = check ] && exit 0\nkill -ABRT $$").string());
    const std::string text = error_of([&] { read(file); }, ErrorCode::BadFile);
    EXPECT_NE(text.find("the HDF5 library crashed (signal 6, Aborted) reading /rho of " + file.string() +
                        ": the file is damaged"),
              std::string::npos)
        << text;
}

TEST(HDF5Isolation, AnHDF5ErrorInTheHelperIsItsOneLine) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "process");
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    ScopedEnv helper("PLASMAFLOW_HDF5_READER",
                     fake_helper(dir, "[ \"$1\" = check ] && exit 0\necho 'reading the dataset failed: "
                                      "cannot read data' >&2\necho 'second line' >&2\nexit 3")
                         .string());
    const std::string text = error_of([&] { read(file); }, ErrorCode::BadFile);
    EXPECT_NE(text.find("reading the dataset failed: cannot read data"), std::string::npos) << text;
    EXPECT_EQ(text.find("second line"), std::string::npos) << text;
    expect_names(text, "dataset", file);
}

TEST(HDF5Isolation, AMissingHelperIsAClearErrorNotASilentFallback) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "process");
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    h5::forget_checked_files();
    ScopedEnv helper("PLASMAFLOW_HDF5_READER", (dir / "no-such-reader").string());
    const std::string text = error_of([&] { read(file); }, ErrorCode::Internal);
    EXPECT_NE(text.find("PLASMAFLOW_HDF5_READER is " + (dir / "no-such-reader").string()), std::string::npos) << text;
    EXPECT_NE(text.find("PLASMAFLOW_HDF5_ISOLATION=off"), std::string::npos) << text;
    expect_names(text, "file", file);
    // With isolation off the same read works in-process.
    ScopedEnv off("PLASMAFLOW_HDF5_ISOLATION", "off");
    EXPECT_TRUE(read(file).get<ScalarField3D>("field"));
}

TEST(HDF5Isolation, AnUnknownIsolationModeIsRefused) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "thread");
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    const std::string text = error_of([&] { read(file); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("PLASMAFLOW_HDF5_ISOLATION is 'thread'"), std::string::npos) << text;
}

TEST(HDF5Isolation, SameSamplesBothWaysFloat32Float64AndStrided) {
    TempDir dir;
    const fs::path file = two_precision_file(dir);
    const std::vector<std::map<std::string, Value>> cases = {
        {{"dataset", std::string("/f32")}},
        {{"dataset", std::string("/f64")}},
        {{"dataset", std::string("/f32")}, {"offset", Int3{1, 2, 3}}, {"count", Int3{5, 6, 7}}, {"stride", Int3{2, 3, 4}}},
        {{"dataset", std::string("/f64")}, {"offset", Int3{3, 0, 1}}, {"stride", Int3{3, 1, 2}}},
        {{"dataset", std::string("/f64")}, {"precision", std::string("float32")}},
    };
    for (const auto& params : cases) {
        std::shared_ptr<const ScalarField3D> in, out;
        {
            ScopedEnv off("PLASMAFLOW_HDF5_ISOLATION", "off");
            in = read(file, params).get<ScalarField3D>("field");
        }
        {
            ScopedEnv on("PLASMAFLOW_HDF5_ISOLATION", "process");
            out = read(file, params).get<ScalarField3D>("field");
        }
        ASSERT_TRUE(in && out);
        EXPECT_EQ(in->grid(), out->grid());
        ASSERT_EQ(in->precision(), out->precision());
        if (in->precision() == Precision::Float32) {
            EXPECT_TRUE(bit_identical<float>(*in, *out));
            // Samples taken uninitialised (no zero fill), owned by the field.
            EXPECT_TRUE(std::get<SampleArray<float>>(out->samples()).is_external());
        } else {
            EXPECT_TRUE(bit_identical<double>(*in, *out));
        }
    }
}

TEST(HDF5Isolation, OpenPMDMeshesAndParticlesReadTheSameBothWays) {
    TempDir dir;
    auto field = make_field({6, 5, 7}, [](auto i, auto j, auto k) { return 1.5 * i - 0.25 * j + 1e-3 * k; },
                            {1e-6, 2e-6, 3e-6});
    const fs::path opmd = dir / "mesh.h5";
    run_node("WriteOpenPMD", {{"field", field}}, {{"file", opmd.string()}});
    const fs::path parts = dir / "parts.h5";
    {
        h5::File f = h5::create_file(parts);
        std::vector<double> rows(3 * 50), w(50);
        for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = 0.5 * static_cast<double>(i) - 3;
        for (std::size_t i = 0; i < w.size(); ++i) w[i] = static_cast<double>(i * i);
        h5::Dataset pos = h5::create_dataset(f, "/pos", H5T_IEEE_F64LE, {50, 3}, 0, parts);
        h5::write_all(pos, H5T_NATIVE_DOUBLE, rows.data(), "/pos", parts);
        h5::Dataset wd = h5::create_dataset(f, "/w", H5T_IEEE_F64LE, {50}, 0, parts);
        h5::write_all(wd, H5T_NATIVE_DOUBLE, w.data(), "/w", parts);
    }
    const std::map<std::string, Value> pparams{{"file", parts.string()}, {"positions", std::string("/pos")},
                                               {"attributes", std::string("/w")}, {"stride", std::int64_t{3}}};
    std::shared_ptr<const ScalarField3D> mesh[2], strided[2];
    std::shared_ptr<const Particles> p[2];
    for (int on = 0; on < 2; ++on) {
        ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", on ? "process" : "off");
        mesh[on] = run_node("ReadOpenPMDMesh", {}, {{"file", opmd.string()}}).get<ScalarField3D>("field");
        strided[on] = run_node("ReadOpenPMDMesh", {}, {{"file", opmd.string()}, {"offset", Int3{1, 0, 2}},
                                                       {"stride", Int3{2, 2, 2}}})
                          .get<ScalarField3D>("field");
        p[on] = run_node("ReadHDF5Particles", {}, pparams).get<Particles>("particles");
    }
    ASSERT_TRUE(mesh[0] && mesh[1] && strided[0] && strided[1] && p[0] && p[1]);
    EXPECT_EQ(mesh[0]->grid(), mesh[1]->grid());
    EXPECT_EQ(mesh[0]->samples(), mesh[1]->samples());
    EXPECT_DOUBLE_EQ(mesh[1]->value(5, 4, 6), field->value(5, 4, 6));
    EXPECT_EQ(strided[0]->grid(), strided[1]->grid());
    EXPECT_EQ(strided[0]->samples(), strided[1]->samples());
    ASSERT_EQ(p[0]->count(), 17u);
    ASSERT_EQ(p[1]->count(), 17u);
    for (std::size_t a = 0; a < 3; ++a) EXPECT_EQ(p[0]->position[a], p[1]->position[a]);
    EXPECT_EQ(p[0]->attributes.at("w").values, p[1]->attributes.at("w").values);
    EXPECT_EQ(p[1]->attributes.at("w").values[2], 36.0);
}

TEST(HDF5Isolation, EachFileVersionIsCheckedOncePerProcess) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "process");
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    const fs::path real = h5::reader_executable(file);
    const fs::path log = dir / "log";
    ScopedEnv helper("PLASMAFLOW_HDF5_READER",
                     fake_helper(dir, "echo \"$1\" >> " + log.string() + "\nexec " + real.string() + " \"$@\"").string());
    h5::forget_checked_files();
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(read(file).get<ScalarField3D>("field"));
    const auto count = [&](const std::string& word) {
        std::ifstream in(log);
        std::size_t n = 0;
        for (std::string line; std::getline(in, line);) n += line == word;
        return n;
    };
    EXPECT_EQ(count("check"), 1u);
    EXPECT_EQ(count("read"), 3u);
    // A new version of the file (rewritten) is checked again.
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    chunked_file(file);
    ASSERT_TRUE(read(file).get<ScalarField3D>("field"));
    EXPECT_EQ(count("check"), 2u);
}

TEST(HDF5Isolation, CancellingKillsTheHelperAndLeavesNoZombie) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "process");
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    const fs::path pid_file = dir / "pid";
    // Passes the check, then hangs in the "read" as a helper stuck in a damaged file would.
    ScopedEnv helper("PLASMAFLOW_HDF5_READER",
                     fake_helper(dir, "[ \"$1\" = check ] && exit 0\necho $$ > " + pid_file.string() +
                                          ".tmp\nmv " + pid_file.string() + ".tmp " + pid_file.string() +
                                          "\nexec sleep 60")
                         .string());
    Graph g;
    g.nodes.push_back({"read", "ReadHDF5", {{"file", file.string()}}});
    std::atomic<bool> cancel{false};
    RunOptions opt;
    opt.cancel = &cancel;
    opt.threads = 2;
    RunResult result;
    std::thread run([&] { result = Executor(registry()).run(g, opt); });
    const auto t0 = std::chrono::steady_clock::now();
    while (!fs::exists(pid_file) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20))
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ASSERT_TRUE(fs::exists(pid_file));
    pid_t pid = 0;
    std::ifstream(pid_file) >> pid;
    ASSERT_GT(pid, 0);
    EXPECT_EQ(::kill(pid, 0), 0) << "the helper runs";
    const auto t1 = std::chrono::steady_clock::now();
    cancel = true;
    run.join();
    EXPECT_LT(std::chrono::steady_clock::now() - t1, std::chrono::seconds(2));
    ASSERT_EQ(result.nodes.size(), 1u);
    EXPECT_EQ(result.nodes[0].status, NodeStatus::Cancelled) << result.nodes[0].error;
    // Killed and reaped: a zombie would still answer kill(pid, 0).
    errno = 0;
    EXPECT_EQ(::kill(pid, 0), -1);
    EXPECT_EQ(errno, ESRCH);
}

TEST(HDF5Isolation, OffReadsInProcessWithoutTheHelper) {
    ScopedEnv mode("PLASMAFLOW_HDF5_ISOLATION", "off");
    TempDir dir;
    const fs::path file = chunked_file(dir / "f.h5");
    h5::forget_checked_files();
    ScopedEnv helper("PLASMAFLOW_HDF5_READER", fake_helper(dir, "kill -SEGV $$").string());  // never run
    auto f = read(file).get<ScalarField3D>("field");
    ASSERT_TRUE(f);
    EXPECT_EQ(f->value(7, 7, 7), sample(511));
}

}  // namespace hdf5_isolation_test
}  // namespace
}  // namespace pf::test
