#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <thread>

#include "io/hdf5/hdf5_file.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/field_math.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace read_hdf5_test {

namespace fs = std::filesystem;

auto ramp(Vec3 spacing = {0.5, 1, 2}, Vec3 origin = {1, 2, 3}) {
    return make_field({4, 5, 6}, [](auto i, auto j, auto k) { return 100.0 * i + 10.0 * j + k + 0.25; }, spacing, origin);
}

void write_fields(const fs::path& file, ValueMap inputs, std::map<std::string, Value> params = {}) {
    params["file"] = file.string();
    run_node("WriteHDF5", std::move(inputs), std::move(params));
}

// Adds a dataset to an HDF5 file with the C API (through the shared RAII handles).
template <class T>
void add_dataset(hid_t file, const std::string& path, hid_t file_type, hid_t mem_type, const std::vector<hsize_t>& shape,
                 const std::vector<T>& data) {
    h5::Dataset ds = h5::create_dataset(file, path, file_type, shape, 0, "test.h5");
    if (!data.empty()) h5::write_all(ds, mem_type, data.data(), path, "test.h5");
}

NodeRun read(const fs::path& file, std::map<std::string, Value> params = {}) {
    params["file"] = file.string();
    return run_node("ReadHDF5", {}, std::move(params));
}

TEST(ReadHDF5, RoundTripFloat64IsExact) {
    TempDir dir;
    auto in = ramp();
    write_fields(dir / "f.h5", {{"field", in}});
    auto run = read(dir / "f.h5");
    auto f = run.get<ScalarField3D>("field");
    ASSERT_TRUE(f);
    EXPECT_TRUE(run.warnings.empty());
    EXPECT_EQ(f->grid(), in->grid());
    EXPECT_EQ(f->precision(), Precision::Float64);
    EXPECT_EQ(f->samples(), in->samples());
    EXPECT_EQ(f->name(), "test");
    EXPECT_EQ(f->unit(), "C/m^3");
    auto shape = run.outputs.at("shape");
    EXPECT_EQ(std::get<Int3>(shape), (Int3{4, 5, 6}));
}

TEST(ReadHDF5, RoundTripFloat32IsExact) {
    TempDir dir;
    auto in = to_float32(*ramp({1e-6, 2e-6, 3e-6}, {-1e-3, 0, 5e-4}));
    write_fields(dir / "f.h5", {{"field", in}}, {{"compression", std::int64_t{3}}});
    auto f = read(dir / "f.h5", {{"dataset", std::string("/test")}}).get<ScalarField3D>("field");
    ASSERT_TRUE(f);
    EXPECT_EQ(f->precision(), Precision::Float32);
    EXPECT_EQ(f->grid(), in->grid());
    EXPECT_EQ(f->samples(), in->samples());
    // Explicit precision converts on read.
    auto g = read(dir / "f.h5", {{"precision", std::string("float64")}}).get<ScalarField3D>("field");
    EXPECT_EQ(g->precision(), Precision::Float64);
    EXPECT_EQ(g->value(3, 4, 5), in->value(3, 4, 5));
}

TEST(ReadHDF5, HyperslabReadsTheStridedBoxAndAdjustsSpacingAndOrigin) {
    TempDir dir;
    auto in = ramp();
    write_fields(dir / "f.h5", {{"field", in}});
    auto f = read(dir / "f.h5", {{"offset", Int3{1, 0, 2}}, {"count", Int3{2, 0, 2}}, {"stride", Int3{2, 2, 1}}})
                 .get<ScalarField3D>("field");
    ASSERT_TRUE(f);
    EXPECT_EQ(f->grid().dims, (Dims3{2, 3, 2}));  // y: samples 0, 2, 4 (count 0 = to the end)
    EXPECT_EQ(f->grid().spacing, (Vec3{1.0, 2.0, 2.0}));
    EXPECT_EQ(f->grid().origin, (Vec3{1.5, 2.0, 7.0}));
    for (std::size_t i = 0; i < 2; ++i)
        for (std::size_t j = 0; j < 3; ++j)
            for (std::size_t k = 0; k < 2; ++k) EXPECT_EQ(f->value(i, j, k), in->value(1 + 2 * i, 2 * j, 2 + k));
}

TEST(ReadHDF5, IntegerDatasetIsConvertedWithAWarning) {
    TempDir dir;
    const fs::path file = dir / "i.h5";
    {
        h5::File f = h5::create_file(file);
        std::vector<std::int16_t> v(2 * 3 * 4);
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::int16_t>(1000 - 100 * static_cast<int>(i));
        add_dataset(f, "/grp/counts", H5T_STD_I16LE, H5T_NATIVE_INT16, {2, 3, 4}, v);
    }
    auto run = read(file);
    auto f = run.get<ScalarField3D>("field");
    ASSERT_TRUE(f);
    EXPECT_EQ(f->precision(), Precision::Float64);
    EXPECT_EQ(f->value(0, 0, 0), 1000.0);
    EXPECT_EQ(f->value(1, 2, 3), 1000.0 - 100.0 * 23);
    EXPECT_EQ(f->name(), "counts");
    EXPECT_EQ(f->unit(), "");
    EXPECT_EQ(f->grid().spacing, (Vec3{1, 1, 1}));
    std::string all;
    for (const auto& w : run.warnings) all += w + "\n";
    EXPECT_NE(all.find("int16 dataset converted to float64"), std::string::npos) << all;
    EXPECT_NE(all.find("spacing set to 1 m"), std::string::npos) << all;
}

TEST(ReadHDF5, SpacingAndOriginParametersOverrideTheAttributes) {
    TempDir dir;
    write_fields(dir / "f.h5", {{"field", ramp()}});
    auto f = read(dir / "f.h5", {{"spacing", Vec3{3, 3, 3}}, {"origin", Vec3{-1, -1, -1}}, {"origin_from_file", false},
                                 {"offset", Int3{1, 1, 1}}})
                 .get<ScalarField3D>("field");
    EXPECT_EQ(f->grid().spacing, (Vec3{3, 3, 3}));
    EXPECT_EQ(f->grid().origin, (Vec3{2, 2, 2}));
    const fs::path file = dir / "f.h5";
    expect_names(error_of([&] { read(file, {{"spacing", Vec3{1, 0, 1}}}); }, ErrorCode::BadParameter), "spacing", {});
    expect_names(error_of([&] { read(file, {{"spacing_attribute", std::string("name")}}); }, ErrorCode::BadFile),
                 "spacing_attribute", file);
}

TEST(ReadHDF5, FixedLengthStringAttributesAreRead) {
    TempDir dir;
    const fs::path file = dir / "s.h5";
    {
        h5::File f = h5::create_file(file);
        add_dataset(f, "/e", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {1, 1, 2}, std::vector<double>{1, 2});
        h5::Dataset ds = h5::open_dataset(f, "/e", file);
        h5::Datatype t(H5Tcopy(H5T_C_S1));
        H5Tset_size(t, 8);
        h5::Dataspace s(H5Screate(H5S_SCALAR));
        h5::Attribute a(H5Acreate2(ds, "unit", t, s, H5P_DEFAULT, H5P_DEFAULT));
        const char text[8] = {'V', '/', 'm', 0, 0, 0, 0, 0};
        H5Awrite(a, t, text);
    }
    EXPECT_EQ(read(file).get<ScalarField3D>("field")->unit(), "V/m");
}

TEST(ReadHDF5, ChoosesTheOnly3DDatasetOrListsThem) {
    TempDir dir;
    const fs::path file = dir / "m.h5";
    write_fields(file, {{"field", ramp()}, {"field2", ramp()}}, {{"field2_name", std::string("/other/rho")}});
    const auto text = error_of([&] { read(file); }, ErrorCode::BadParameter);
    expect_names(text, "dataset", file);
    EXPECT_NE(text.find("/other/rho"), std::string::npos) << text;
    EXPECT_NE(text.find("/test"), std::string::npos) << text;
    EXPECT_TRUE(read(file, {{"dataset", std::string("other/rho")}}).get<ScalarField3D>("field"));
}

TEST(ReadHDF5, MissingOrUnreadableFilesAreOneLineErrors) {
    TempDir dir;
    expect_names(error_of([&] { read(dir / "nope.h5"); }, ErrorCode::FileNotFound), "file", dir / "nope.h5");
    const fs::path garbage = dir / "garbage.h5";
    std::ofstream(garbage) << "this is not an HDF5 file, just some bytes\n";
    expect_names(error_of([&] { read(garbage); }, ErrorCode::BadFile), "file", garbage);
    // A real HDF5 file cut in half: HDF5's innermost message becomes part of the one line.
    write_fields(dir / "whole.h5", {{"field", ramp()}});
    const fs::path cut = dir / "cut.h5";
    fs::copy_file(dir / "whole.h5", cut);
    fs::resize_file(cut, fs::file_size(cut) / 2);
    auto cut_text = error_of([&] { read(cut); }, ErrorCode::BadFile);
    expect_names(cut_text, "file", cut);
    EXPECT_NE(cut_text.find("truncated"), std::string::npos) << cut_text;
}

TEST(ReadHDF5, BadDatasetsAreOneLineErrorsNamingParameterAndFile) {
    TempDir dir;
    const fs::path file = dir / "bad.h5";
    write_fields(file, {{"field", ramp()}});
    {
        h5::File f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
        add_dataset(f, "/flat", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {2, 3}, std::vector<double>(6, 1.0));
        h5::Datatype str(H5Tcopy(H5T_C_S1));
        H5Tset_size(str, 4);
        h5::Dataset s = h5::create_dataset(f, "/words", str, {2, 2, 2}, 0, file);
    }
    write_fields(dir / "vec.h5", {{"vector", std::make_shared<const VectorField3D>(
                                                 Grid3{{1, 1, 2}, {1, 1, 1}, {0, 0, 0}},
                                                 std::array<SampleBuffer, 3>{std::vector<double>{1, 2},
                                                                             std::vector<double>{3, 4},
                                                                             std::vector<double>{5, 6}},
                                                 "E", "V/m")}});
    const auto ds = [](const char* p) { return std::map<std::string, Value>{{"dataset", std::string(p)}}; };

    auto text = error_of([&] { read(file, ds("/missing")); }, ErrorCode::BadFile);
    expect_names(text, "dataset", file);
    EXPECT_NE(text.find("/test"), std::string::npos) << "lists the 3D datasets: " << text;
    text = error_of([&] { read(file, ds("/flat")); }, ErrorCode::BadFile);
    expect_names(text, "dataset", file);
    EXPECT_NE(text.find("rank 2"), std::string::npos) << text;
    text = error_of([&] { read(dir / "vec.h5", ds("/E")); }, ErrorCode::BadFile);
    expect_names(text, "dataset", dir / "vec.h5");
    EXPECT_NE(text.find("rank 4"), std::string::npos) << text;
    text = error_of([&] { read(file, ds("/words")); }, ErrorCode::BadFile);
    expect_names(text, "dataset", file);
    EXPECT_NE(text.find("string"), std::string::npos) << text;
}

TEST(ReadHDF5, ErrorsOnOtherThreadsPrintNothingEither) {
    // HDF5's error printing is set per thread: each compute silences its own thread.
    TempDir dir;
    write_fields(dir / "f.h5", {{"field", ramp()}});
    testing::internal::CaptureStderr();
    std::vector<std::thread> threads;
    std::atomic<int> errors{0};
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&] {
            try {
                read(dir / "f.h5", {{"dataset", std::string("/missing/deep/path")}});
            } catch (const UserError&) {
                ++errors;
            }
        });
    for (auto& t : threads) t.join();
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
    EXPECT_EQ(errors.load(), 4);
}

TEST(ReadHDF5, HyperslabOutOfBoundsNamesTheAxisAndShape) {
    TempDir dir;
    const fs::path file = dir / "f.h5";
    write_fields(file, {{"field", ramp()}});
    auto text = error_of([&] { read(file, {{"offset", Int3{0, 5, 0}}}); }, ErrorCode::BadParameter);
    expect_names(text, "offset", file);
    EXPECT_NE(text.find("axis 1"), std::string::npos) << text;
    EXPECT_NE(text.find("4 x 5 x 6"), std::string::npos) << text;
    text = error_of([&] { read(file, {{"offset", Int3{0, 0, 1}}, {"count", Int3{0, 0, 4}}, {"stride", Int3{1, 1, 2}}}); },
                    ErrorCode::BadParameter);
    expect_names(text, "count", file);
    EXPECT_NE(text.find("axis 2"), std::string::npos) << text;
    EXPECT_NE(text.find("4 x 5 x 6"), std::string::npos) << text;
    // The largest box that fits is fine.
    auto f = read(file, {{"offset", Int3{0, 0, 1}}, {"count", Int3{4, 5, 3}}, {"stride", Int3{1, 1, 2}}});
    EXPECT_EQ(f.get<ScalarField3D>("field")->grid().dims, (Dims3{4, 5, 3}));
}

TEST(ReadHDF5, AbsurdDeclaredSizeIsRefusedBeforeReading) {
    TempDir dir;
    const fs::path file = dir / "huge.h5";
    {
        h5::File f = h5::create_file(file);
        // Chunked and never written: the file is tiny, the declared dataset is 8 PB.
        h5::Dataset ds = h5::create_dataset(f, "/huge", H5T_IEEE_F64LE, {100000, 100000, 100000}, 1, file);
    }
    auto text = error_of([&] { read(file); }, ErrorCode::TooLarge);
    expect_names(text, "max_memory_mb", file);
    text = error_of([&] { read(file, {{"count", Int3{100, 100, 100}}, {"max_memory_mb", 1.0}}); }, ErrorCode::TooLarge);
    expect_names(text, "max_memory_mb", file);
    // A small box of it reads (unwritten chunks hold the fill value 0).
    auto f = read(file, {{"count", Int3{2, 2, 2}}, {"stride", Int3{1000, 1000, 1000}}}).get<ScalarField3D>("field");
    EXPECT_EQ(f->value(1, 1, 1), 0.0);
}

}  // namespace read_hdf5_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace read_hdf5_test {

// No file: the built-in wakefield, so saved graphs run with nothing to download; the hyperslab
// still applies, picking the same samples a file read would.
TEST(ReadHDF5, WithoutAFileReadsTheBuiltInWakefield) {
    NodeRun run = run_node("ReadHDF5", {}, {{"offset", Int3{10, 100, 150}}, {"count", Int3{5, 6, 7}}, {"stride", Int3{3, 2, 4}}});
    auto f = run.get<ScalarField3D>("field");
    ASSERT_TRUE(f);
    EXPECT_TRUE(run.warnings.empty());
    EXPECT_EQ(f->grid().dims, (Dims3{5, 6, 7}));
    EXPECT_EQ(f->unit(), "C/m^3");
    EXPECT_EQ(std::get<Int3>(run.outputs.at("shape")), (Int3{241, 401, 401}));
    const ScalarField3D full = kernels::wakefield_rho(kernels::WakefieldParams{}, Precision::Float32);
    EXPECT_NEAR(f->grid().spacing[2], 4 * full.grid().spacing[2], 1e-20);
    EXPECT_NEAR(f->grid().origin[1], full.grid().origin[1] + 100 * full.grid().spacing[1], 1e-18);
    for (std::size_t i = 0; i < 5; ++i)
        for (std::size_t k = 0; k < 7; ++k)
            EXPECT_EQ(f->value(i, 5, k), full.value(10 + 3 * i, 100 + 2 * 5, 150 + 4 * k));
    EXPECT_THROW(run_node("ReadHDF5", {}, {{"offset", Int3{241, 0, 0}}}), UserError);
}

}  // namespace read_hdf5_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace read_hdf5_test {

TEST(ReadHDF5, AnEmptyDatasetIsBlamedOnTheDatasetNotTheOffset) {
    TempDir dir;
    const std::filesystem::path file = dir / "empty.h5";
    {
        h5::Silence silence;
        h5::File f = h5::create_file(file);
        { h5::Dataset d = h5::create_dataset(f, "/rho", H5T_IEEE_F32LE, {0, 4, 4}, 0, file); }
        h5::close_written(f, file);
    }
    const std::string text = error_of([&] { run_node("ReadHDF5", {}, {{"file", file.string()}, {"dataset", std::string("/rho")}}); },
                                      ErrorCode::BadFile);
    expect_names(text, "dataset", file);
    EXPECT_NE(text.find("the dataset is empty (shape 0 x 4 x 4)"), std::string::npos) << text;
    EXPECT_EQ(text.find("offset"), std::string::npos) << text;
}

}  // namespace read_hdf5_test
}  // namespace
}  // namespace pf::test
