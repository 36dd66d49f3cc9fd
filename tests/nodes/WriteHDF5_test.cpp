#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <sstream>

#include "io/hdf5/hdf5_file.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace write_hdf5_test {

namespace fs = std::filesystem;

auto field(const std::string& name, Vec3 origin = {0, 0, 0}) {
    auto f = make_field({3, 4, 5}, [](auto i, auto j, auto k) { return 1.0 * i - 2.0 * j + 0.5 * k; }, {1e-6, 2e-6, 3e-6}, origin);
    return std::make_shared<const ScalarField3D>(f->grid(), f->samples(), name, "V");
}

auto field32(const std::string& name) {
    Grid3 g{{2, 3, 4}, {1, 1, 1}, {0, 0, 0}};
    std::vector<float> v(g.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = 0.5f * static_cast<float>(i);
    return std::make_shared<const ScalarField3D>(g, std::move(v), name, "C/m^3");
}

auto vector_field() {
    Grid3 g{{2, 2, 3}, {0.1, 0.2, 0.3}, {1, 1, 1}};
    std::array<SampleBuffer, 3> c;
    for (std::size_t a = 0; a < 3; ++a) {
        std::vector<float> v(g.size());
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(100 * a + i);
        c[a] = std::move(v);
    }
    return std::make_shared<const VectorField3D>(g, std::move(c), "E", "V/m");
}

auto particles(std::size_t n = 5) {
    auto p = std::make_shared<Particles>();
    p->species = "ions";
    p->charge = 3.2e-19;
    p->mass = 6.6e-27;
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t a = 0; a < 3; ++a) p->position[a].push_back(static_cast<double>(i * 3 + a));
    p->attributes["weight"] = {std::vector<double>(n, 2.0), ""};
    return p;
}

auto histogram() {
    auto h = std::make_shared<Histogram>();
    h->edges = {0, 1, 2, 3};
    h->counts = {5, 7, 9};
    h->unit = "eV";
    h->below = 1;
    h->above = 2;
    return h;
}

bool type_is(hid_t ds, hid_t type) {
    h5::Datatype t(H5Dget_type(ds));
    return H5Tequal(t, type) > 0;
}

TEST(WriteHDF5, WritesTheDocumentedLayout) {
    TempDir dir;
    const fs::path file = dir / "all.h5";
    auto run = run_node("WriteHDF5",
                        {{"field", field("rho", {1, 2, 3})}, {"field2", field32("phi")}, {"vector", vector_field()},
                         {"particles", std::shared_ptr<const Particles>(particles())},
                         {"histogram", std::shared_ptr<const Histogram>(histogram())}},
                        {{"file", file.string()}, {"field2_name", std::string("potentials/phi")}, {"compression", std::int64_t{4}}});
    EXPECT_EQ(std::get<std::string>(run.outputs.at("file")), fs::absolute(file).string());
    h5::File f = h5::open_file(file);

    h5::Dataset rho = h5::open_dataset(f, "/rho", file);
    EXPECT_EQ(h5::shape_of(rho), (std::vector<hsize_t>{3, 4, 5}));
    EXPECT_TRUE(type_is(rho, H5T_IEEE_F64LE));
    EXPECT_EQ(h5::read_vec3_attribute(rho, "spacing", file), (Vec3{1e-6, 2e-6, 3e-6}));
    EXPECT_EQ(h5::read_vec3_attribute(rho, "origin", file), (Vec3{1, 2, 3}));
    EXPECT_EQ(h5::read_string_attribute(rho, "unit", file), "V");
    EXPECT_EQ(h5::read_string_attribute(rho, "name", file), "rho");
    h5::PropList dcpl(H5Dget_create_plist(rho));
    EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
    EXPECT_EQ(H5Pget_nfilters(dcpl), 2);  // shuffle + deflate

    h5::Dataset phi = h5::open_dataset(f, "/potentials/phi", file);
    EXPECT_TRUE(type_is(phi, H5T_IEEE_F32LE));
    std::vector<float> v(24);
    H5Dread(phi, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    EXPECT_EQ(v, std::get<SampleArray<float>>(field32("phi")->samples()));

    h5::Dataset e = h5::open_dataset(f, "/E", file);
    EXPECT_EQ(h5::shape_of(e), (std::vector<hsize_t>{3, 2, 2, 3}));
    EXPECT_TRUE(type_is(e, H5T_IEEE_F32LE));
    EXPECT_EQ(h5::read_string_attribute(e, "components", file), "x,y,z");
    EXPECT_EQ(h5::read_vec3_attribute(e, "spacing", file), (Vec3{0.1, 0.2, 0.3}));
    std::vector<float> ev(36);
    H5Dread(e, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, ev.data());
    EXPECT_EQ(ev[12 * 2 + 5], 205.0f);  // component z, sample 5

    h5::Group ions(H5Gopen2(f, "/ions", H5P_DEFAULT));
    ASSERT_TRUE(ions.valid());
    EXPECT_EQ(h5::child_datasets(ions), (std::vector<std::string>{"weight", "x", "y", "z"}));
    EXPECT_EQ(h5::read_string_attribute(ions, "species", file), "ions");
    EXPECT_EQ(h5::read_double_attribute(ions, "charge", file), 3.2e-19);
    EXPECT_EQ(h5::read_double_attribute(ions, "mass", file), 6.6e-27);
    h5::Dataset x = h5::open_dataset(ions, "x", file);
    EXPECT_TRUE(type_is(x, H5T_IEEE_F64LE));
    EXPECT_EQ(h5::read_string_attribute(x, "unit", file), "m");

    h5::Dataset counts = h5::open_dataset(f, "/histogram/counts", file);
    EXPECT_TRUE(type_is(counts, H5T_STD_U64LE));
    std::vector<std::uint64_t> c(3);
    H5Dread(counts, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.data());
    EXPECT_EQ(c, histogram()->counts);
    h5::Group hist(H5Gopen2(f, "/histogram", H5P_DEFAULT));
    EXPECT_EQ(h5::read_string_attribute(hist, "unit", file), "eV");
    EXPECT_EQ(h5::read_double_attribute(hist, "above", file), 2.0);
    EXPECT_EQ(h5::shape_of(h5::open_dataset(hist, "edges", file)), (std::vector<hsize_t>{4}));
}

TEST(WriteHDF5, RelativePathsGoToTheOutputFolderAndWritersAreNotCached) {
    TempDir dir;
    auto run = run_node("WriteHDF5", {{"field", field("rho")}}, {{"file", std::string("sub/out.h5")}}, {}, dir.path());
    EXPECT_TRUE(fs::exists(dir / "sub/out.h5"));
    EXPECT_EQ(std::get<std::string>(run.outputs.at("file")), fs::absolute(dir / "sub/out.h5").string());
    EXPECT_EQ(folder(dir / "sub"), (std::vector<std::string>{"out.h5", "out.xdmf"}));
    EXPECT_FALSE(registry().find("WriteHDF5")->decl.cacheable);
}

TEST(WriteHDF5, NothingConnectedOrCollidingNamesAreErrors) {
    TempDir dir;
    const auto file = Value((dir / "x.h5").string());
    auto text = error_of([&] { run_node("WriteHDF5", {}, {{"file", file}}); }, ErrorCode::BadInput);
    EXPECT_NE(text.find("nothing to write"), std::string::npos) << text;
    text = error_of([&] {
        run_node("WriteHDF5", {{"field", field("rho")}, {"field2", field("phi")}},
                 {{"file", file}, {"field2_name", std::string("rho")}});
    }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'field2_name'"), std::string::npos) << text;
    text = error_of([&] {
        run_node("WriteHDF5", {{"field", field("rho")}, {"particles", std::shared_ptr<const Particles>(particles())}},
                 {{"file", file}, {"particles_name", std::string("/rho/ions")}});
    }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'particles_name'"), std::string::npos) << text;
    EXPECT_TRUE(folder(dir.path()).empty());
    // Two fields of one name: the second default name falls back to the input key.
    run_node("WriteHDF5", {{"field", field("rho")}, {"field2", field("rho")}}, {{"file", file}});
    h5::File f = h5::open_file(dir / "x.h5");
    EXPECT_EQ(h5::list_datasets(f, 3), (std::vector<std::string>{"/field2", "/rho"}));
}

TEST(WriteHDF5, AFailedWriteLeavesTheExistingFileAndNoTemporary) {
    TempDir dir;
    const fs::path file = dir / "keep.h5";
    run_node("WriteHDF5", {{"field", field("old")}}, {{"file", file.string()}});
    const std::string before = file_text(file);
    auto bad = particles();
    bad->attributes["px"] = {{1.0, 2.0}, "kg m/s"};  // 2 values for 5 particles: found while writing
    const auto text = error_of([&] {
        run_node("WriteHDF5", {{"field", field("new")}, {"particles", std::shared_ptr<const Particles>(bad)}},
                 {{"file", file.string()}});
    }, ErrorCode::BadInput);
    EXPECT_NE(text.find("input 'particles'"), std::string::npos) << text;
    EXPECT_NE(text.find("'px'"), std::string::npos) << text;
    EXPECT_EQ(file_text(file), before);
    EXPECT_EQ(folder(dir.path()), (std::vector<std::string>{"keep.h5", "keep.xdmf"}));
    // A successful write replaces it.
    run_node("WriteHDF5", {{"field", field("new")}}, {{"file", file.string()}});
    EXPECT_NE(file_text(file), before);
    EXPECT_EQ(folder(dir.path()), (std::vector<std::string>{"keep.h5", "keep.xdmf"}));
}

TEST(WriteHDF5, AnHDF5FailureMidWriteIsOneLineAndLeavesNothingBehind) {
    TempDir dir;
    const fs::path file = dir / "x.h5";
    // "/a/." names the group created for it: HDF5 refuses, after /a exists in the temporary file.
    const auto text = error_of([&] {
        run_node("WriteHDF5", {{"field", field("rho")}}, {{"file", file.string()}, {"field_name", std::string("/a/.")}});
    }, ErrorCode::WriteFailed);
    EXPECT_NE(text.find("input 'field'"), std::string::npos) << text;
    EXPECT_NE(text.find(file.string()), std::string::npos) << text;
    EXPECT_NE(text.find("already exists"), std::string::npos) << "innermost HDF5 message: " << text;
    EXPECT_TRUE(folder(dir.path()).empty());
}

TEST(WriteHDF5, AnUnwritableDestinationIsAnErrorNamingTheFileParameter) {
    TempDir dir;
    std::ofstream(dir / "plain") << "a file, not a folder";
    const fs::path file = dir / "plain" / "out.h5";
    const auto text = error_of([&] { run_node("WriteHDF5", {{"field", field("rho")}}, {{"file", file.string()}}); },
                               ErrorCode::WriteFailed);
    EXPECT_NE(text.find("parameter 'file'"), std::string::npos) << text;
    EXPECT_NE(text.find((dir / "plain").string()), std::string::npos) << text;
}

TEST(WriteHDF5, EmptyParticlesRoundTrip) {
    TempDir dir;
    const fs::path file = dir / "e.h5";
    auto none = particles(0);
    run_node("WriteHDF5", {{"particles", std::shared_ptr<const Particles>(none)}},
             {{"file", file.string()}, {"compression", std::int64_t{9}}});
    auto back = run_node("ReadHDF5Particles", {}, {{"file", file.string()}, {"group", std::string("/ions")}})
                    .get<Particles>("particles");
    ASSERT_TRUE(back);
    EXPECT_EQ(back->count(), 0u);
    EXPECT_EQ(back->attributes.at("weight").values.size(), 0u);
}

}  // namespace write_hdf5_test
}  // namespace
}  // namespace pf::test

namespace pf::test {
namespace {
namespace write_hdf5_test {

TEST(WriteHDF5, WritesPolylinesAsVerticesOffsetsAndScalars) {
    TempDir dir;
    const fs::path file = dir / "lines.h5";
    auto lines = std::make_shared<Polylines>();
    lines->vertices = {{0, 0, 0}, {1e-6f, 0, 0}, {2e-6f, 0, 0}, {0, 1e-6f, 0}, {0, 2e-6f, 0}};
    lines->offsets = {0, 3, 5};
    lines->vertex_scalars["magnitude"] = {5, 4, 3, 2, 1};
    run_node("WriteHDF5", {{"lines", std::shared_ptr<const Polylines>(lines)}},
             {{"file", file.string()}, {"lines_name", std::string("/field_lines")}});
    h5::Silence silence;
    h5::File f = h5::open_file(file);
    h5::Dataset v = h5::open_dataset(f, "/field_lines/vertices", file);
    EXPECT_EQ(h5::shape_of(v), (std::vector<hsize_t>{5, 3}));
    std::vector<float> xyz(15);
    H5Dread(v, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, xyz.data());
    EXPECT_EQ(xyz[3], 1e-6f);
    EXPECT_EQ(xyz[13], 2e-6f);
    std::vector<std::uint32_t> off(3);
    H5Dread(h5::open_dataset(f, "/field_lines/offsets", file), H5T_NATIVE_UINT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, off.data());
    EXPECT_EQ(off, lines->offsets);
    std::vector<float> m(5);
    H5Dread(h5::open_dataset(f, "/field_lines/magnitude", file), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data());
    EXPECT_EQ(m, lines->vertex_scalars["magnitude"]);
    // Inconsistent lines are refused before anything replaces the file.
    lines->offsets = {0, 3, 9};
    const std::string text =
        error_of([&] { run_node("WriteHDF5", {{"lines", std::shared_ptr<const Polylines>(lines)}}, {{"file", file.string()}}); },
                 ErrorCode::BadInput);
    EXPECT_NE(text.find("offsets"), std::string::npos) << text;
    EXPECT_TRUE(fs::exists(file));
}

}  // namespace write_hdf5_test
}  // namespace
}  // namespace pf::test
