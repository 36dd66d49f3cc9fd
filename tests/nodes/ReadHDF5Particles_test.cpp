#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "io/hdf5/hdf5_file.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace read_hdf5_particles_test {

namespace fs = std::filesystem;

constexpr std::size_t kN = 10;

double xval(std::size_t i, std::size_t axis) { return 1e-3 * static_cast<double>(i) + static_cast<double>(axis); }

void add(hid_t file, const std::string& path, const std::vector<hsize_t>& shape, const std::vector<double>& v) {
    h5::Dataset ds = h5::create_dataset(file, path, H5T_IEEE_F64LE, shape, 0, "test.h5");
    if (!v.empty()) h5::write_all(ds, H5T_NATIVE_DOUBLE, v.data(), path, "test.h5");
}

// A file with /pos (N x 3), /x /y /z (N), /px and /w (N), /short (N - 1) and /pos2 (N x 2).
fs::path make_file(const TempDir& dir) {
    const fs::path file = dir / "p.h5";
    h5::File f = h5::create_file(file);
    std::vector<double> rows(3 * kN), px(kN), w(kN);
    std::array<std::vector<double>, 3> xyz;
    for (std::size_t i = 0; i < kN; ++i) {
        for (std::size_t a = 0; a < 3; ++a) {
            rows[3 * i + a] = xval(i, a);
            xyz[a].push_back(xval(i, a));
        }
        px[i] = -static_cast<double>(i);
        w[i] = 0.5 * static_cast<double>(i);
    }
    add(f, "/pos", {kN, 3}, rows);
    add(f, "/x", {kN}, xyz[0]);
    add(f, "/y", {kN}, xyz[1]);
    add(f, "/z", {kN}, xyz[2]);
    add(f, "/data/px", {kN}, px);
    h5::Dataset pxd = h5::open_dataset(f, "/data/px", file);
    h5::write_string_attribute(pxd, "unit", "kg m/s", file);
    add(f, "/w", {kN}, w);
    add(f, "/short", {kN - 1}, std::vector<double>(kN - 1, 1.0));
    add(f, "/pos2", {kN, 2}, std::vector<double>(2 * kN, 1.0));
    return file;
}

NodeRun read(const fs::path& file, std::map<std::string, Value> params) {
    params["file"] = file.string();
    return run_node("ReadHDF5Particles", {}, std::move(params));
}

TEST(ReadHDF5Particles, ReadsAnNx3DatasetWithAttributes) {
    TempDir dir;
    const auto file = make_file(dir);
    auto run = read(file, {{"positions", std::string("/pos")}, {"attributes", std::string("momentum=/data/px, /w")},
                           {"species", std::string("ions")}, {"charge", 1.6e-19}, {"mass", 1.67e-27}});
    auto p = run.get<Particles>("particles");
    ASSERT_TRUE(p);
    ASSERT_EQ(p->count(), kN);
    for (std::size_t i = 0; i < kN; ++i)
        for (std::size_t a = 0; a < 3; ++a) EXPECT_EQ(p->position[a][i], xval(i, a));
    ASSERT_EQ(p->attributes.size(), 2u);
    EXPECT_EQ(p->attributes.at("momentum").values[3], -3.0);
    EXPECT_EQ(p->attributes.at("momentum").unit, "kg m/s");
    EXPECT_EQ(p->attributes.at("w").values[4], 2.0);
    EXPECT_EQ(p->species, "ions");
    EXPECT_EQ(p->charge, 1.6e-19);
    EXPECT_EQ(p->mass, 1.67e-27);
}

TEST(ReadHDF5Particles, ReadsThreeDatasetsWithStrideAndScale) {
    TempDir dir;
    const auto file = make_file(dir);
    auto p = read(file, {{"x", std::string("/x")}, {"y", std::string("/y")}, {"z", std::string("z")},
                         {"stride", std::int64_t{3}}, {"attributes", std::string("/w")}, {"position_scale", 0.01}})
                 .get<Particles>("particles");
    ASSERT_TRUE(p);
    ASSERT_EQ(p->count(), 4u);  // particles 0, 3, 6, 9
    for (std::size_t i = 0; i < 4; ++i) {
        for (std::size_t a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(p->position[a][i], 0.01 * xval(3 * i, a));
        EXPECT_EQ(p->attributes.at("w").values[i], 0.5 * static_cast<double>(3 * i));
    }
    // The N x 3 layout strides the same way.
    auto q = read(file, {{"positions", std::string("/pos")}, {"stride", std::int64_t{4}}}).get<Particles>("particles");
    ASSERT_EQ(q->count(), 3u);
    EXPECT_EQ(q->position[2][2], xval(8, 2));
}

TEST(ReadHDF5Particles, WriteHDF5GroupRoundTripIsExact) {
    TempDir dir;
    auto in = std::make_shared<Particles>();
    in->species = "electrons";
    in->charge = -1.602176634e-19;
    in->mass = 9.1093837015e-31;
    for (std::size_t i = 0; i < 7; ++i)
        for (std::size_t a = 0; a < 3; ++a) in->position[a].push_back(std::sqrt(2.0) * static_cast<double>(i + a) * 1e-6);
    in->attributes["px"] = {{1e-24, 2e-24, 3e-24, 4e-24, 5e-24, 6e-24, 7e-24}, "kg m/s"};
    in->attributes["weight"] = {{1, 2, 3, 4, 5, 6, 7.5}, ""};
    const fs::path file = dir / "out.h5";
    run_node("WriteHDF5", {{"particles", std::shared_ptr<const Particles>(in)}}, {{"file", file.string()}});
    auto out = read(file, {{"group", std::string("/electrons")}}).get<Particles>("particles");
    ASSERT_TRUE(out);
    EXPECT_EQ(out->species, in->species);
    EXPECT_EQ(out->charge, in->charge);
    EXPECT_EQ(out->mass, in->mass);
    EXPECT_EQ(out->position, in->position);
    ASSERT_EQ(out->attributes.size(), 2u);
    for (const auto& [name, a] : in->attributes) {
        EXPECT_EQ(out->attributes.at(name).values, a.values) << name;
        EXPECT_EQ(out->attributes.at(name).unit, a.unit) << name;
    }
    // Other datasets in the group that are not one number per particle are skipped with a warning.
    {
        h5::File f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
        add(f, "/electrons/grid", {3, 3}, std::vector<double>(9, 0.0));
        h5::Datatype str(H5Tcopy(H5T_C_S1));
        H5Tset_size(str, 4);
        h5::Dataset notes = h5::create_dataset(f, "/electrons/notes", str, {7}, 0, file);
    }
    auto skipped = read(file, {{"group", std::string("/electrons")}});
    EXPECT_EQ(skipped.get<Particles>("particles")->attributes.size(), 2u);
    ASSERT_EQ(skipped.warnings.size(), 2u);
    EXPECT_NE(skipped.warnings[0].find("/electrons/grid"), std::string::npos) << skipped.warnings[0];
    // Parameters override the group's attributes; `attributes` picks datasets of the group.
    auto sel = read(file, {{"group", std::string("electrons")}, {"attributes", std::string("weight")},
                           {"species", std::string("e-")}, {"stride", std::int64_t{2}}})
                   .get<Particles>("particles");
    EXPECT_EQ(sel->species, "e-");
    EXPECT_EQ(sel->attributes.size(), 1u);
    EXPECT_EQ(sel->count(), 4u);
    EXPECT_EQ(sel->attributes.at("weight").values.back(), 7.5);
}

TEST(ReadHDF5Particles, BadLayoutsAreOneLineErrorsNamingParameterAndFile) {
    TempDir dir;
    const auto file = make_file(dir);
    const auto s = [](const char* v) { return Value(std::string(v)); };
    auto text = error_of([&] { read(file, {}); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'positions'"), std::string::npos) << text;
    text = error_of([&] { read(file, {{"positions", s("/pos")}, {"x", s("/x")}}); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("exactly one"), std::string::npos) << text;
    expect_names(error_of([&] { read(file, {{"x", s("/x")}, {"y", s("/y")}}); }, ErrorCode::BadParameter), "z", {});
    expect_names(error_of([&] { read(file, {{"positions", s("/pos2")}}); }, ErrorCode::BadFile), "positions", file);
    expect_names(error_of([&] { read(file, {{"positions", s("/x")}}); }, ErrorCode::BadFile), "positions", file);
    expect_names(error_of([&] { read(file, {{"positions", s("/nope")}}); }, ErrorCode::BadFile), "positions", file);
    expect_names(error_of([&] { read(file, {{"x", s("/x")}, {"y", s("/short")}, {"z", s("/z")}}); }, ErrorCode::BadFile),
                 "y", file);
    text = error_of([&] { read(file, {{"positions", s("/pos")}, {"attributes", s("/short")}}); }, ErrorCode::BadFile);
    expect_names(text, "attributes", file);
    EXPECT_NE(text.find("9 values"), std::string::npos) << text;
    expect_names(error_of([&] { read(file, {{"positions", s("/pos")}, {"attributes", s("a=/w, a=/x")}}); },
                          ErrorCode::BadParameter),
                 "attributes", {});
    expect_names(error_of([&] { read(file, {{"positions", s("/pos")}, {"attributes", s("=/w")}}); }, ErrorCode::BadParameter),
                 "attributes", {});
    expect_names(error_of([&] { read(file, {{"group", s("/pos")}}); }, ErrorCode::BadFile), "group", file);
    expect_names(error_of([&] { read(dir / "missing.h5", {{"positions", s("/pos")}}); }, ErrorCode::FileNotFound), "file",
                 dir / "missing.h5");
}

TEST(ReadHDF5Particles, MemoryLimitIsCheckedBeforeReading) {
    TempDir dir;
    const fs::path file = dir / "huge.h5";
    {
        h5::File f = h5::create_file(file);
        h5::Dataset ds = h5::create_dataset(f, "/pos", H5T_IEEE_F64LE, {hsize_t{1} << 32, 3}, 1, file);  // never written
    }
    auto text = error_of([&] { read(file, {{"positions", std::string("/pos")}}); }, ErrorCode::TooLarge);
    expect_names(text, "max_memory_mb", file);
    auto p = read(file, {{"positions", std::string("/pos")}, {"stride", std::int64_t{1} << 30}}).get<Particles>("particles");
    EXPECT_EQ(p->count(), 4u);
}

// No file: the built-in wakefield's particles, the same as SyntheticWakefield's defaults.
TEST(ReadHDF5Particles, NoFileReadsTheBuiltInWakefieldParticles) {
    const kernels::WakefieldParams defaults;
    for (const char* species : {"", "protons"}) {
        auto p = run_node("ReadHDF5Particles", {}, {{"species", std::string(species)}, {"stride", std::int64_t{3}}})
                     .get<Particles>("particles");
        const auto ref = std::make_shared<const Particles>(*species ? kernels::wakefield_protons(defaults, 200000)
                                                                    : kernels::wakefield_electrons(defaults, 200000));
        ASSERT_TRUE(p);
        ASSERT_EQ(p->count(), (ref->count() + 2) / 3);
        for (std::size_t i = 0; i < p->count(); i += 997)
            for (std::size_t a = 0; a < 3; ++a) EXPECT_EQ(p->position[a][i], ref->position[a][3 * i]);
        EXPECT_EQ(p->attributes.at("weight").values[5], ref->attributes.at("weight").values[15]);
        EXPECT_EQ(p->charge, ref->charge);
    }
    const std::string e = error_of([] { run_node("ReadHDF5Particles", {}, {{"species", std::string("ions")}}); },
                                   ErrorCode::BadParameter);
    EXPECT_NE(e.find("species"), std::string::npos) << e;
    error_of([] { run_node("ReadHDF5Particles", {}, {{"max_memory_mb", 1.0}}); }, ErrorCode::TooLarge);
}

}  // namespace read_hdf5_particles_test
}  // namespace
}  // namespace pf::test
