// ReadOpenPMDMesh: every layout case on small files written here (C and F order, 2D, hyperslabs,
// vector records with constant components, iterations by number, index and time, file-based
// series, thetaMode, draft-2 attributes) and the problems that are errors or warnings.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/executor.hpp"
#include "core/validate.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/openpmd/openpmd.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/openpmd_files.hpp"

namespace pf::test {
namespace {
namespace read_openpmd_mesh_test {

namespace fs = std::filesystem;
using namespace openpmd_files;

TEST(ReadOpenPMDMesh, COrder3DWithUnitsSpacingAndStaggering) {
    TempDir dir;
    MeshSpec m;
    NodeRun r = read_mesh(mesh_file(dir, m));
    auto f = r.get<ScalarField3D>("field");
    ASSERT_TRUE(f);
    expect_canonical(*f, m, {4, 3, 5});
    EXPECT_DOUBLE_EQ(f->grid().spacing[1], 2e-6);
    EXPECT_DOUBLE_EQ(f->grid().origin[0], (10 + 0.5 * 1) * 1e-6);  // position 0.5 of a cell along x
    EXPECT_DOUBLE_EQ(f->grid().origin[2], 30e-6);
    ASSERT_TRUE(f->dimension());
    EXPECT_EQ(*f->dimension(), dimension::charge_density());
    EXPECT_EQ(f->unit(), "C/m^3");
    EXPECT_EQ(f->metadata().attributes.at("openpmd.axisLabels"), "x,y,z");
    EXPECT_DOUBLE_EQ(r.number("time"), 5e-15);
    EXPECT_EQ(std::get<std::int64_t>(r.outputs.at("iteration")), 100);
}

TEST(ReadOpenPMDMesh, FortranOrderAndReversedCLabelsGiveTheSameField) {
    TempDir dir;
    MeshSpec fortran;  // Fortran writer A(x,y,z): HDF5 shows dims (z, y, x)
    fortran.order = "F";
    fortran.dims = {5, 3, 4};
    fortran.position = {0.5, 0, 0};  // in Fortran (x, y, z) order
    auto f = read_mesh(mesh_file(dir, fortran)).get<ScalarField3D>("field");
    expect_canonical(*f, fortran, {4, 3, 5});
    EXPECT_DOUBLE_EQ(f->grid().origin[0], 10.5e-6);
    EXPECT_DOUBLE_EQ(f->grid().spacing[2], 3e-6);
    EXPECT_EQ(f->metadata().attributes.at("openpmd.dataOrder"), "F");

    TempDir dir2;
    MeshSpec czyx;  // C writer A[z][y][x]
    czyx.labels = {"z", "y", "x"};
    czyx.dims = {5, 3, 4};
    czyx.spacing = {3, 2, 1};
    czyx.offset = {30, 20, 10};
    czyx.position = {0, 0, 0.5};
    auto g = read_mesh(mesh_file(dir2, czyx)).get<ScalarField3D>("field");
    expect_canonical(*g, czyx, {4, 3, 5});
    EXPECT_EQ(g->grid(), f->grid());
}

TEST(ReadOpenPMDMesh, TwoDimensionalMeshHasAnAxisOfSizeOne) {
    TempDir dir;
    MeshSpec m;
    m.labels = {"x", "z"};
    m.dims = {4, 5};
    m.spacing = {1, 3};
    m.offset = {0, 0};
    m.position = {0, 0};
    auto f = read_mesh(mesh_file(dir, m)).get<ScalarField3D>("field");
    expect_canonical(*f, m, {4, 1, 5});
    // Fortran 2D: labels (x, z) as listed, HDF5 dims reversed.
    TempDir dir2;
    m.order = "F";
    m.dims = {5, 4};
    auto g = read_mesh(mesh_file(dir2, m)).get<ScalarField3D>("field");
    expect_canonical(*g, m, {4, 1, 5});
}

TEST(ReadOpenPMDMesh, HyperslabInCanonicalAxes) {
    TempDir dir;
    MeshSpec m;
    m.order = "F";
    m.dims = {5, 3, 4};
    auto f = read_mesh(mesh_file(dir, m), {{"offset", Int3{1, 0, 1}}, {"stride", Int3{2, 1, 2}}}).get<ScalarField3D>("field");
    ASSERT_EQ(f->grid().dims, (Dims3{2, 3, 2}));
    EXPECT_EQ(f->value(1, 2, 1), 2.0 * fxyz(3, 2, 3));
    EXPECT_DOUBLE_EQ(f->grid().spacing[0], 2e-6);
}

TEST(ReadOpenPMDMesh, VectorRecordWithConstantComponent) {
    TempDir dir;
    const fs::path p = vector_file(dir);
    auto v = read_mesh(p).get<VectorField3D>("vector");
    ASSERT_TRUE(v);
    EXPECT_EQ(v->grid().dims, (Dims3{4, 3, 5}));
    EXPECT_EQ(v->value(v->grid().index(1, 2, 3))[0], 21.0);
    EXPECT_EQ(v->value(v->grid().index(1, 2, 3))[1], fxyz(1, 2, 3));
    EXPECT_EQ(*v->dimension(), dimension::electric_field());
    auto x = read_mesh(p, {{"component", std::string("x")}}).get<ScalarField3D>("field");
    EXPECT_EQ(x->value(0), 21.0);
    EXPECT_EQ(x->name(), "E_x");
    const std::string e = error_of([&] { read_mesh(p, {{"component", std::string("q")}}); }, ErrorCode::BadParameter);
    EXPECT_NE(e.find("components: x,y,z"), std::string::npos) << e;
}

TEST(ReadOpenPMDMesh, IterationsByNumberIndexAndTime) {
    TempDir dir;
    const fs::path p = series_file(dir);
    auto value = [&](std::map<std::string, Value> params) {
        return read_mesh(p, params).get<ScalarField3D>("field")->value(1, 0, 0);
    };
    EXPECT_EQ(value({}), 300.0);  // default: the last
    EXPECT_EQ(value({{"select_by", std::string("iteration")}, {"iteration", std::int64_t{200}}}), 200.0);
    EXPECT_EQ(value({{"iteration_index", std::int64_t{0}}}), 100.0);
    EXPECT_EQ(value({{"select_by", std::string("time")}, {"time", 1.9e-14}}), 200.0);
    const std::string e = error_of([&] { value({{"select_by", std::string("iteration")}, {"iteration", std::int64_t{7}}}); },
                                   ErrorCode::BadParameter);
    EXPECT_NE(e.find("iterations: 100, 200, 300"), std::string::npos) << e;
    expect_names(e, "iteration", p);
}

TEST(ReadOpenPMDMesh, FileBasedPatternWithZeroPaddedNames) {
    TempDir dir;
    MeshSpec m;
    for (int it : {100, 200}) {
        char name[32];
        std::snprintf(name, sizeof name, "data%08d.h5", it);
        h5::File f = h5::create_file(dir / name);
        root_attributes(f, "1.1.0", "fileBased");
        iteration_group(f, std::to_string(it), it);
        m.unit_si = it;
        write_scalar_mesh(f, std::to_string(it), m);
    }
    const std::string pattern = (dir / "data%T.h5").string();
    auto f = read_mesh(pattern, {{"select_by", std::string("iteration")}, {"iteration", std::int64_t{100}}});
    EXPECT_EQ(f.get<ScalarField3D>("field")->value(1, 0, 0), 100.0 * 100.0);
    auto s = opmd::open_series(pattern);
    ASSERT_EQ(s.iterations.size(), 2u);
    EXPECT_EQ(s.iterations[1].number, 200u);
    auto folder = opmd::open_series(dir.path());
    EXPECT_EQ(folder.iterations.size(), 2u);
}

TEST(ReadOpenPMDMesh, ProblemsAreErrorsOrWarnings) {
    TempDir dir;
    MeshSpec m;
    const std::string bad = error_of([&] { read_mesh(mesh_file(dir, m, "3.0.0")); }, ErrorCode::BadFile);
    EXPECT_NE(bad.find("unknown openPMD major version '3.0.0'"), std::string::npos) << bad;

    TempDir d2;  // missing axisLabels
    const fs::path p2 = mesh_file(d2, m);
    {
        h5::File f(H5Fopen(p2.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
        H5Adelete_by_name(f, "/data/100/meshes/rho", "axisLabels", H5P_DEFAULT);
    }
    const std::string miss = error_of([&] { read_mesh(p2); }, ErrorCode::BadFile);
    EXPECT_NE(miss.find("lacks the required attribute 'axisLabels'"), std::string::npos) << miss;

    TempDir d3;  // shape inconsistent with the labels
    MeshSpec wrong = m;
    wrong.labels = {"x", "y"};
    wrong.spacing = {1, 2};
    wrong.offset = {0, 0};
    const std::string shape = error_of([&] { read_mesh(mesh_file(d3, wrong)); }, ErrorCode::BadFile);
    EXPECT_NE(shape.find("has shape 4 x 3 x 5 but 2 axisLabels"), std::string::npos) << shape;

    TempDir d4;  // meshesPath names a group that is absent: a warning, no meshes
    const fs::path p4 = d4 / "nomesh.h5";
    {
        h5::File f = h5::create_file(p4);
        root_attributes(f, "1.1.0", "groupBased", "fields/");
        iteration_group(f, "1", 0);
    }
    std::vector<std::string> warnings;
    auto s = opmd::open_series(p4);
    EXPECT_TRUE(opmd::list_meshes(s, s.iterations[0], warnings).empty());
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("meshesPath \"fields/\" names no group"), std::string::npos);
}

TEST(ReadOpenPMDMesh, ThetaModeSumsModesWithTheStandardsSign) {
    TempDir dir;
    const fs::path plus = theta_file(dir, "+");
    auto slice = read_mesh(plus, {{"record", std::string("rho")}}).get<ScalarField3D>("field");
    ASSERT_EQ(slice->grid().dims, (Dims3{9, 1, 4}));
    EXPECT_DOUBLE_EQ(slice->grid().origin[0], -4e-6);
    EXPECT_DOUBLE_EQ(slice->value(8, 0, 2), 1.0 + 2.0);   // theta = 0: Re0 + Re1
    EXPECT_NEAR(slice->value(0, 0, 2), 1.0 - 2.0, 1e-12);  // theta = pi: Re0 - Re1
    EXPECT_DOUBLE_EQ(slice->grid().spacing[2], 2e-6);
    auto vol = read_mesh(plus, {{"record", std::string("rho")}, {"theta_output", std::string("volume")}})
                   .get<ScalarField3D>("field");
    ASSERT_EQ(vol->grid().dims, (Dims3{9, 9, 4}));
    EXPECT_NEAR(vol->value(4, 8, 1), 1.0 + 3.0, 1e-12);  // theta = pi/2: Re0 + Im1 (imag=+)
    EXPECT_EQ(vol->value(0, 0, 1), 0.0);                  // corner: r > r_max
    TempDir dir2;
    auto minus = read_mesh(theta_file(dir2, "-"), {{"record", std::string("rho")}, {"theta_output", std::string("volume")}})
                     .get<ScalarField3D>("field");
    EXPECT_NEAR(minus->value(4, 8, 1), 1.0 - 3.0, 1e-12);  // imag=-: Re0 - Im1
    // A radial vector turned Cartesian: at theta = pi/2, E = (0, E_r, E_z).
    auto e = read_mesh(plus, {{"record", std::string("E")}, {"theta_output", std::string("volume")}}).get<VectorField3D>("vector");
    const Vec3 at = e->value(e->grid().index(4, 8, 0));
    EXPECT_NEAR(at[0], 0.0, 1e-12);
    EXPECT_NEAR(at[1], 1.0, 1e-12);
    EXPECT_EQ(at[2], 5.0);
    const std::string err = error_of([&] { read_mesh(plus, {{"record", std::string("rho")}, {"stride", Int3{2, 1, 1}}}); },
                                     ErrorCode::BadParameter);
    EXPECT_NE(err.find("thetaMode"), std::string::npos) << err;
}

TEST(ReadOpenPMDMesh, Draft2AttributesAreAccepted) {
    TempDir dir;
    MeshSpec m;
    const fs::path p = mesh_file(dir, m, "2.0.0");
    {
        h5::File f(H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
        h5::write_fixed_string_attribute(f, "openPMDextension", "ED-PIC", "t");  // 2.0: a string
        h5::Dataset d(H5Dopen2(f, "/data/100/meshes/rho", H5P_DEFAULT));
        h5::write_double_array_attribute(d, "gridUnitSI", {1e-6, 1e-6, 1e-6}, "t");  // 2.0: one per axis
        H5Adelete(d, "dataOrder");  // removed in 2.0
        H5Adelete(d, "unitSI");     // recommended only in 2.0: defaults to 1
    }
    NodeRun r = read_mesh(p);
    auto f = r.get<ScalarField3D>("field");
    EXPECT_EQ(f->value(1, 2, 3), fxyz(1, 2, 3));
    EXPECT_DOUBLE_EQ(f->grid().spacing[2], 3e-6);
    auto s = opmd::open_series(p);
    EXPECT_TRUE(s.files[0].ed_pic);
    std::string all;
    for (const auto& w : r.warnings) all += w + "\n";
    EXPECT_EQ(all.find("dataOrder"), std::string::npos) << all;  // not a deviation in 2.0
    EXPECT_EQ(all.find("unitSI"), std::string::npos) << all;
    EXPECT_NE(all.find("2.0 draft"), std::string::npos) << all;
}

}  // namespace read_openpmd_mesh_test
}  // namespace
}  // namespace pf::test
