// openPMD reading and writing: small files made here for every layout case, then the real files
// in ../shared/data/real (skipped with a message where absent).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/executor.hpp"
#include "core/validate.hpp"
#include "nodes/support/hdf5_file.hpp"
#include "nodes/support/openpmd.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace read_openpmd_test {

namespace fs = std::filesystem;

// ---- a tiny openPMD writer for the tests (independent of WriteOpenPMD) ----------------------

struct MeshSpec {
    std::string name = "rho";
    std::string order = "C";
    std::vector<std::string> labels{"x", "y", "z"};  // as the file lists them
    std::vector<hsize_t> dims{4, 3, 5};              // HDF5 dims
    std::vector<double> spacing{1, 2, 3}, offset{10, 20, 30}, position{0.5, 0, 0};
    double grid_unit = 1e-6, unit_si = 2.0;
    std::vector<double> dimension{-3, 0, 1, 1, 0, 0, 0};
};

void root_attributes(hid_t f, const std::string& version = "1.1.0", const std::string& encoding = "groupBased",
                     const std::string& meshes = "meshes/", const std::string& particles = "particles/") {
    h5::write_fixed_string_attribute(f, "openPMD", version, "t");
    h5::write_uint32_attribute(f, "openPMDextension", 0, "t");
    h5::write_fixed_string_attribute(f, "basePath", "/data/%T/", "t");
    if (!meshes.empty()) h5::write_fixed_string_attribute(f, "meshesPath", meshes, "t");
    if (!particles.empty()) h5::write_fixed_string_attribute(f, "particlesPath", particles, "t");
    h5::write_fixed_string_attribute(f, "iterationEncoding", encoding, "t");
    h5::write_fixed_string_attribute(f, "iterationFormat", encoding == "groupBased" ? "/data/%T/" : "data%T.h5", "t");
}

hid_t make_group(hid_t f, const std::string& path) {
    h5::Silence silence;
    h5::PropList lcpl(H5Pcreate(H5P_LINK_CREATE));
    H5Pset_create_intermediate_group(lcpl, 1);
    if (H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0) return H5Gopen2(f, path.c_str(), H5P_DEFAULT);
    return H5Gcreate2(f, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
}

void iteration_group(hid_t f, const std::string& name, double time) {
    h5::Group g(make_group(f, "/data/" + name));
    h5::write_double_attribute(g, "time", time, "t");
    h5::write_double_attribute(g, "dt", 1.0, "t");
    h5::write_double_attribute(g, "timeUnitSI", 1e-15, "t");
}

void mesh_attrs(hid_t o, const MeshSpec& m) {
    h5::write_fixed_string_attribute(o, "geometry", "cartesian", "t");
    h5::write_fixed_string_attribute(o, "dataOrder", m.order, "t");
    h5::write_string_array_attribute(o, "axisLabels", m.labels, "t");
    h5::write_double_array_attribute(o, "gridSpacing", m.spacing, "t");
    h5::write_double_array_attribute(o, "gridGlobalOffset", m.offset, "t");
    h5::write_double_attribute(o, "gridUnitSI", m.grid_unit, "t");
    h5::write_double_array_attribute(o, "unitDimension", m.dimension, "t");
}

// A scalar dataset at `path` with values value(index in HDF5 order).
void dataset(hid_t f, const std::string& path, const std::vector<hsize_t>& dims, const std::vector<double>& v) {
    h5::Dataset d = h5::create_dataset(f, path, H5T_IEEE_F64LE, dims, 0, "t");
    h5::write_all(d, H5T_NATIVE_DOUBLE, v.data(), path, "t");
}

// f(x, y, z) of canonical indices, stored following the labels' HDF5 dim order.
double fxyz(std::size_t x, std::size_t y, std::size_t z) { return 100.0 * x + 10.0 * y + z; }

std::vector<double> fill(const MeshSpec& m) {
    std::vector<std::string> h = m.labels;  // labels in HDF5 dim order
    if (m.order == "F") std::reverse(h.begin(), h.end());
    std::vector<double> v;
    const auto n = m.dims.size();
    std::vector<std::size_t> idx(n, 0);
    std::size_t total = 1;
    for (auto d : m.dims) total *= d;
    for (std::size_t q = 0; q < total; ++q) {
        std::size_t rem = q;
        for (std::size_t a = n; a-- > 0;) {
            idx[a] = rem % m.dims[a];
            rem /= m.dims[a];
        }
        std::size_t c[3] = {0, 0, 0};
        for (std::size_t a = 0; a < std::min(n, h.size()); ++a) c[h[a][0] - 'x'] = idx[a];
        v.push_back(fxyz(c[0], c[1], c[2]));
    }
    return v;
}

void write_scalar_mesh(hid_t f, const std::string& it, const MeshSpec& m) {
    const std::string path = "/data/" + it + "/meshes/" + m.name;
    h5::Group g(make_group(f, "/data/" + it + "/meshes"));
    dataset(f, path, m.dims, fill(m));
    h5::Dataset d(H5Dopen2(f, path.c_str(), H5P_DEFAULT));
    mesh_attrs(d, m);
    h5::write_double_attribute(d, "unitSI", m.unit_si, "t");
    h5::write_double_array_attribute(d, "position", m.position, "t");
}

fs::path mesh_file(const TempDir& dir, const MeshSpec& m, const std::string& version = "1.1.0") {
    const fs::path p = dir / ("mesh_" + m.order + std::to_string(m.dims.size()) + ".h5");
    h5::File f = h5::create_file(p);
    root_attributes(f, version);
    iteration_group(f, "100", 5.0);
    write_scalar_mesh(f, "100", m);
    return p;
}

NodeRun read_mesh(const fs::path& file, std::map<std::string, Value> params = {}) {
    params["file"] = file.string();
    return run_node("ReadOpenPMDMesh", {}, params);
}

void expect_canonical(const ScalarField3D& f, const MeshSpec& m, Dims3 dims) {
    ASSERT_EQ(f.grid().dims, dims);
    for (std::size_t i = 0; i < dims[0]; ++i)
        for (std::size_t j = 0; j < dims[1]; ++j)
            for (std::size_t k = 0; k < dims[2]; ++k) ASSERT_EQ(f.value(i, j, k), m.unit_si * fxyz(i, j, k));
}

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

// A vector record E with x constant, y and z datasets.
fs::path vector_file(const TempDir& dir) {
    const fs::path p = dir / "vector.h5";
    h5::File f = h5::create_file(p);
    root_attributes(f);
    iteration_group(f, "1", 0.0);
    MeshSpec m;
    m.dimension = {1, 1, -3, -1, 0, 0, 0};
    h5::Group e(make_group(f, "/data/1/meshes/E"));
    mesh_attrs(e, m);
    {
        h5::Group x(make_group(f, "/data/1/meshes/E/x"));
        h5::write_double_attribute(x, "value", 7.0, "t");
        h5::write_uint64_array_attribute(x, "shape", {4, 3, 5}, "t");
        h5::write_double_attribute(x, "unitSI", 3.0, "t");
        h5::write_double_array_attribute(x, "position", {0.5, 0, 0}, "t");
    }
    for (const char* c : {"y", "z"}) {
        const std::string path = std::string("/data/1/meshes/E/") + c;
        dataset(f, path, m.dims, fill(m));
        h5::Dataset d(H5Dopen2(f, path.c_str(), H5P_DEFAULT));
        h5::write_double_attribute(d, "unitSI", 1.0, "t");
        h5::write_double_array_attribute(d, "position", {0.5, 0, 0}, "t");
    }
    return p;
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

// Three iterations, group based, the middle one zero-padded.
fs::path series_file(const TempDir& dir) {
    const fs::path p = dir / "series.h5";
    h5::File f = h5::create_file(p);
    root_attributes(f);
    MeshSpec m;
    const char* names[3] = {"100", "0000000200", "300"};
    for (int i = 0; i < 3; ++i) {
        iteration_group(f, names[i], 10.0 * (i + 1));
        m.unit_si = i + 1;
        write_scalar_mesh(f, names[i], m);
    }
    return p;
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

TEST(WriteOpenPMD, RoundTripIsExact) {
    TempDir dir;
    auto rho = std::make_shared<ScalarField3D>(Grid3{{3, 4, 5}, {1e-7, 2e-7, 3e-7}, {-1e-6, 0, 5e-7}},
                                               std::vector<float>(60, 0.f), "rho", "C/m^3");
    {
        std::vector<float> v(60);
        for (std::size_t i = 0; i < 60; ++i) v[i] = static_cast<float>(std::pow(-1.7, static_cast<double>(i % 9)) * 1e-30);
        rho = std::make_shared<ScalarField3D>(rho->grid(), v, "rho", "C/m^3");
    }
    std::array<SampleBuffer, 3> c;
    for (int a = 0; a < 3; ++a) {
        std::vector<double> v(60);
        for (std::size_t i = 0; i < 60; ++i) v[i] = 1e12 * (static_cast<double>(i) - 30.0 * a) / 7.0;
        c[static_cast<std::size_t>(a)] = v;
    }
    auto e = std::make_shared<VectorField3D>(rho->grid(), c, "E", "V/m");
    e->set_dimension(dimension::electric_field());
    NodeRun w = run_node("WriteOpenPMD",
                         {{"field", std::shared_ptr<const ScalarField3D>(rho)}, {"vector", std::shared_ptr<const VectorField3D>(e)}},
                         {{"iteration", std::int64_t{42}}, {"time", 1e-13}}, {}, dir.path());
    EXPECT_TRUE(w.warnings.empty());
    const fs::path p = dir / "fields_openpmd.h5";
    auto back = read_mesh(p, {{"record", std::string("rho")}});
    auto f = back.get<ScalarField3D>("field");
    EXPECT_EQ(f->grid(), rho->grid());
    EXPECT_EQ(f->precision(), Precision::Float32);
    EXPECT_EQ(std::get<SampleArray<float>>(f->samples()), std::get<SampleArray<float>>(rho->samples()));
    EXPECT_EQ(*f->dimension(), dimension::charge_density());
    EXPECT_EQ(std::get<std::int64_t>(back.outputs.at("iteration")), 42);
    EXPECT_EQ(back.number("time"), 1e-13);
    auto v = read_mesh(p, {{"record", std::string("E")}}).get<VectorField3D>("vector");
    for (int a = 0; a < 3; ++a) EXPECT_EQ(std::get<SampleArray<double>>(v->component(a)), std::get<SampleArray<double>>(e->component(a)));
    EXPECT_EQ(*v->dimension(), dimension::electric_field());
    // fileBased name
    run_node("WriteOpenPMD", {{"field", std::shared_ptr<const ScalarField3D>(rho)}},
             {{"file", std::string("d%T.h5")}, {"iteration", std::int64_t{7}}}, {}, dir.path());
    auto s = opmd::open_series((dir / "d%T.h5").string());
    EXPECT_EQ(s.files.at(0).encoding, "fileBased");
    EXPECT_EQ(s.iterations.at(0).number, 7u);
}

// A thetaMode file: scalar record rho [3 modes, r, z] with Re0 = 1, Re1 = 2, Im1 = 3, and a vector
// record E (one mode) with E_r = 1, E_t = 0, E_z = 5.
fs::path theta_file(const TempDir& dir, const std::string& imag) {
    const fs::path p = dir / ("theta" + imag + ".h5");
    h5::File f = h5::create_file(p);
    root_attributes(f);
    iteration_group(f, "1", 0);
    auto attrs = [&](hid_t o) {
        h5::write_fixed_string_attribute(o, "geometry", "thetaMode", "t");
        h5::write_fixed_string_attribute(o, "geometryParameters", "m=2;imag=" + imag, "t");
        h5::write_fixed_string_attribute(o, "dataOrder", "C", "t");
        h5::write_string_array_attribute(o, "axisLabels", {"r", "z"}, "t");
        h5::write_double_array_attribute(o, "gridSpacing", {1, 2}, "t");
        h5::write_double_array_attribute(o, "gridGlobalOffset", {0, 0}, "t");
        h5::write_double_attribute(o, "gridUnitSI", 1e-6, "t");
        h5::write_double_array_attribute(o, "unitDimension", {-3, 0, 1, 1, 0, 0, 0}, "t");
    };
    std::vector<double> v;
    for (double mode : {1.0, 2.0, 3.0}) v.insert(v.end(), 20, mode);
    h5::Group g(make_group(f, "/data/1/meshes"));
    dataset(f, "/data/1/meshes/rho", {3, 5, 4}, v);
    {
        h5::Dataset d(H5Dopen2(f, "/data/1/meshes/rho", H5P_DEFAULT));
        attrs(d);
        h5::write_double_attribute(d, "unitSI", 1.0, "t");
        h5::write_double_array_attribute(d, "position", {0, 0}, "t");
    }
    h5::Group e(make_group(f, "/data/1/meshes/E"));
    attrs(e);
    for (auto [c, value] : {std::pair{"r", 1.0}, std::pair{"t", 0.0}, std::pair{"z", 5.0}}) {
        const std::string path = std::string("/data/1/meshes/E/") + c;
        dataset(f, path, {1, 5, 4}, std::vector<double>(20, value));
        h5::Dataset d(H5Dopen2(f, path.c_str(), H5P_DEFAULT));
        h5::write_double_attribute(d, "unitSI", 1.0, "t");
        h5::write_double_array_attribute(d, "position", {0, 0}, "t");
    }
    return p;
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

TEST(OpenPMDDimensions, CaughtBeforeAnythingRunsWhenOnlyTheFileKnowsThem) {
    TempDir dir;
    const fs::path p = vector_file(dir);  // E: an electric field
    Graph g;
    g.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}, {"component", std::string("y")}}});
    g.nodes.push_back({"crop", "Crop", {}});  // passes the dimension on; validation cannot know it
    g.nodes.push_back({"potential", "PotentialFromDensity", {}});
    g.links.push_back({{"read", "field"}, {"crop", "field"}});
    g.links.push_back({{"crop", "field"}, {"potential", "density"}});
    ASSERT_TRUE(validate_graph(g, registry()).empty());
    // The information pass reads the file's unitDimension and carries it through Crop.
    const Problems problems = describe_graph(g, registry());
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].node_id, "potential");
    EXPECT_EQ(problems[0].key, "density");
    const std::string want = "input 'density' expects C/m^3 (L^-3 T I) but crop.field will give V/m (L M T^-3 I^-1)";
    EXPECT_NE(problems[0].message.find(want), std::string::npos) << problems[0].message;
    RunOptions opt;
    try {
        Executor(registry()).run(g, opt);
        ADD_FAILURE() << "ran";
    } catch (const UserError& e) {
        EXPECT_EQ(e.code(), ErrorCode::BadGraph);
        EXPECT_NE(e.format().find(want), std::string::npos) << e.format();
    }
}

// Requests (core/data_request.hpp) through the axis resolution: a Fortran-order file whose
// labels are not x, y, z; the box and the stride land on the right samples.
TEST(OpenPMDRequests, ReadsOnlyTheBoxAndStrideAskedWithTheSameSamples) {
    TempDir dir;
    MeshSpec m;
    m.order = "F";
    m.labels = {"x", "y", "z"};  // F: HDF5 dims reversed (z, y, x)
    m.dims = {14, 10, 12};
    m.spacing = {1, 2, 3};
    m.offset = {10, 20, 30};
    m.position = {0.5, 0, 0};
    const fs::path p = mesh_file(dir, m);
    Graph g;
    g.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}}});
    g.nodes.push_back({"crop", "Crop", {{"begin", Int3{2, 3, 4}}, {"end", Int3{6, 7, 9}}}});
    g.links.push_back({{"read", "field"}, {"crop", "field"}});
    RunOptions with, without;
    without.use_requests = false;
    const RunResult a = Executor(registry()).run(g, with), b = Executor(registry()).run(g, without);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(a.find("read")->bytes_read.value_or(0), 4u * 4 * 5 * 8);  // float64 in the file
    EXPECT_EQ(b.find("read")->bytes_read.value_or(0), 12u * 10 * 14 * 8);
    auto fa = value_as<ScalarField3D>(a.find("crop")->outputs.at("field"));
    auto fb = value_as<ScalarField3D>(b.find("crop")->outputs.at("field"));
    ASSERT_EQ(fa->grid(), fb->grid());
    for (std::size_t i = 0; i < fa->size(); ++i) ASSERT_EQ(fa->value(i), fb->value(i));
    // A preview of the reader at twice the spacing is its stride [2, 2, 2].
    Graph only;
    only.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}}});
    RunOptions preview;
    preview.output_coarsening["read"] = 2.0;
    const RunResult c = Executor(registry()).run(only, preview);
    only.nodes[0].params["stride"] = Int3{2, 2, 2};
    const RunResult d = Executor(registry()).run(only, without);
    ASSERT_TRUE(c.ok() && d.ok());
    auto fc = value_as<ScalarField3D>(c.find("read")->outputs.at("field"));
    auto fd = value_as<ScalarField3D>(d.find("read")->outputs.at("field"));
    ASSERT_EQ(fc->grid(), fd->grid());
    for (std::size_t i = 0; i < fc->size(); ++i) ASSERT_EQ(fc->value(i), fd->value(i));
}

TEST(OpenPMDCache, IterationAndFileAreInTheKey) {
    TempDir dir;
    const fs::path p = series_file(dir);
    Graph g;
    g.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}}});
    OutputCache cache(64 << 20);
    RunOptions opt;
    opt.cache = &cache;
    Executor ex(registry());
    EXPECT_EQ(ex.run(g, opt).find("read")->status, NodeStatus::Computed);
    EXPECT_EQ(ex.run(g, opt).find("read")->status, NodeStatus::Cached);
    g.nodes[0].params["iteration_index"] = std::int64_t{0};
    EXPECT_EQ(ex.run(g, opt).find("read")->status, NodeStatus::Computed);
    EXPECT_EQ(ex.run(g, opt).find("read")->status, NodeStatus::Cached);
    // A pattern names no single file: the key holds the files of the selected iteration.
    TempDir d2;
    MeshSpec m;
    auto write = [&](double unit) {
        h5::File f = h5::create_file(d2 / "it_7.h5");
        root_attributes(f, "1.1.0", "fileBased");
        iteration_group(f, "7", 0);
        m.unit_si = unit;
        write_scalar_mesh(f, "7", m);
        m.dims = {4, 3, 6};  // a different size next time, so the identity differs even within a second
    };
    write(1.0);
    g.nodes[0].params = {{"file", (d2 / "it_%T.h5").string()}};
    auto first = ex.run(g, opt);
    EXPECT_EQ(first.find("read")->status, NodeStatus::Computed);
    write(2.0);
    auto second = ex.run(g, opt);
    EXPECT_EQ(second.find("read")->status, NodeStatus::Computed);
    EXPECT_EQ(value_as<ScalarField3D>(second.find("read")->outputs.at("field"))->value(1, 0, 0), 200.0);
}

// ---- particles ------------------------------------------------------------------------------

fs::path particle_file(const TempDir& dir, bool with_offset, bool patches, std::size_t n = 100) {
    const fs::path p = dir / (std::string("particles") + (with_offset ? "_off" : "") + (patches ? "_p" : "") + ".h5");
    h5::File f = h5::create_file(p);
    root_attributes(f, "1.1.0", "groupBased", "", "particles/");
    iteration_group(f, "5", 0);
    const std::string sp = "/data/5/particles/e";
    std::vector<double> x(n), y(n, 0.5), px(n), w(n);
    for (std::size_t i = 0; i < n; ++i) {
        x[i] = static_cast<double>(i);
        px[i] = static_cast<double>(i) * 2.0;  // per macroparticle (macroWeighted 1)
        w[i] = 2.0;
    }
    for (const char* c : {"x", "y", "z"}) {
        dataset(f, sp + "/position/" + c, {n}, c[0] == 'x' ? x : y);
        h5::Dataset d(H5Dopen2(f, (sp + "/position/" + c).c_str(), H5P_DEFAULT));
        h5::write_double_attribute(d, "unitSI", 1e-6, "t");
        if (with_offset) {
            h5::Group g(make_group(f, sp + "/positionOffset/" + c));
            h5::write_double_attribute(g, "value", 1000.0, "t");
            h5::write_uint64_array_attribute(g, "shape", {n}, "t");
            h5::write_double_attribute(g, "unitSI", 1e-9, "t");
        }
        dataset(f, sp + "/momentum/" + c, {n}, c[0] == 'x' ? px : std::vector<double>(n, 0.0));
    }
    {
        h5::Group m(make_group(f, sp + "/momentum"));
        h5::write_double_attribute(m, "macroWeighted", 1, "t");
        h5::write_double_attribute(m, "weightingPower", 1, "t");
    }
    dataset(f, sp + "/weighting", {n}, w);
    h5::Group q(make_group(f, sp + "/charge"));
    h5::write_double_attribute(q, "value", -1.0, "t");
    h5::write_uint64_array_attribute(q, "shape", {n}, "t");
    h5::write_double_attribute(q, "unitSI", 1.602e-19, "t");
    if (patches) {  // two patches: [0, 50) and [50, 100) along x
        dataset(f, sp + "/particlePatches/numParticles", {2}, {50, 50});
        dataset(f, sp + "/particlePatches/numParticlesOffset", {2}, {0, 50});
        dataset(f, sp + "/particlePatches/offset/x", {2}, {0, 50e-6});
        dataset(f, sp + "/particlePatches/extent/x", {2}, {50e-6, 50e-6});
    }
    return p;
}

NodeRun read_particles(const fs::path& p, std::map<std::string, Value> params = {}) {
    params["file"] = p.string();
    return run_node("ReadOpenPMDParticles", {}, params);
}

TEST(ReadOpenPMDParticles, PositionsOffsetsMomentumWeighting) {
    TempDir dir;
    auto r = read_particles(particle_file(dir, true, false));
    auto p = r.get<Particles>("particles");
    ASSERT_EQ(p->count(), 100u);
    EXPECT_DOUBLE_EQ(p->position[0][3], 3e-6 + 1e-6);  // position + positionOffset (1000 nm)
    EXPECT_DOUBLE_EQ(p->attributes.at("px").values[3], 3.0);  // 6 per macroparticle / weight 2
    EXPECT_EQ(p->attributes.at("weight").values[3], 2.0);
    EXPECT_DOUBLE_EQ(p->charge, -1.602e-19);
    EXPECT_EQ(std::get<std::int64_t>(r.outputs.at("total")), 100);

    TempDir dir2;
    auto q = read_particles(particle_file(dir2, false, false));
    EXPECT_DOUBLE_EQ(q.get<Particles>("particles")->position[0][3], 3e-6);
    bool warned = false;
    for (const auto& w : q.warnings) warned = warned || w.find("no positionOffset") != std::string::npos;
    EXPECT_TRUE(warned);
}

TEST(ReadOpenPMDParticles, StrideRandomBoxMomentum) {
    TempDir dir;
    const fs::path file = particle_file(dir, false, true);
    auto every = read_particles(file, {{"stride", std::int64_t{7}}}).get<Particles>("particles");
    ASSERT_EQ(every->count(), 15u);
    EXPECT_DOUBLE_EQ(every->position[0][2], 14e-6);
    auto r1 = read_particles(file, {{"random_count", std::int64_t{10}}, {"seed", std::int64_t{3}}}).get<Particles>("particles");
    auto r2 = read_particles(file, {{"random_count", std::int64_t{10}}, {"seed", std::int64_t{3}}}).get<Particles>("particles");
    auto r3 = read_particles(file, {{"random_count", std::int64_t{10}}, {"seed", std::int64_t{4}}}).get<Particles>("particles");
    ASSERT_EQ(r1->count(), 10u);
    EXPECT_EQ(r1->position[0], r2->position[0]);
    EXPECT_NE(r1->position[0], r3->position[0]);
    auto box = read_particles(file, {{"use_box", true}, {"box_min", Vec3{9.5e-6, 0, 0}}, {"box_max", Vec3{20.5e-6, 1, 1}}});
    auto b = box.get<Particles>("particles");
    ASSERT_EQ(b->count(), 11u);
    EXPECT_DOUBLE_EQ(b->position[0].front(), 10e-6);
    bool patch_note = false;
    for (const auto& w : box.warnings) patch_note = patch_note || w.find("1 of 2 particle patches") != std::string::npos;
    EXPECT_TRUE(patch_note);
    auto mom = read_particles(file, {{"use_momentum", true}, {"momentum_min", Vec3{90, -1, -1}}, {"momentum_max", Vec3{1e9, 1, 1}}});
    EXPECT_EQ(mom.get<Particles>("particles")->count(), 10u);  // px = i >= 90
}

// ---- dimensions at validation and at run time -----------------------------------------------

TEST(OpenPMDDimensions, ElectricFieldIntoPotentialIsRefusedAtValidation) {
    TempDir dir;
    const fs::path p = vector_file(dir);
    Graph g;
    g.nodes.push_back({"read", "ReadOpenPMDMesh", {{"file", p.string()}, {"component", std::string("y")}}});
    g.nodes.push_back({"potential", "PotentialFromDensity", {}});
    g.links.push_back({{"read", "field"}, {"potential", "density"}});
    Problems ps = validate_graph(g, registry());
    ASSERT_EQ(ps.size(), 1u);
    EXPECT_NE(ps[0].message.find("V/m (L M T^-3 I^-1)"), std::string::npos) << ps[0].message;
    EXPECT_NE(ps[0].message.find("C/m^3 (L^-3 T I)"), std::string::npos) << ps[0].message;
    TempDir d2;
    MeshSpec m;
    g.nodes[0].params = {{"file", mesh_file(d2, m).string()}};
    EXPECT_TRUE(validate_graph(g, registry()).empty());
}

TEST(OpenPMDDimensions, Text) {
    EXPECT_EQ(dimension_text(dimension::charge_density()), "C/m^3 (L^-3 T I)");
    EXPECT_EQ(dimension_text(dimension::make(0, 0, 0, 0, 1)), "K (theta)");
    EXPECT_EQ(dimension::potential().over(dimension::length()), dimension::electric_field());
    EXPECT_EQ(dimension_from_unit("V/m"), dimension::electric_field());
    EXPECT_FALSE(dimension_from_unit(""));
}

}  // namespace read_openpmd_test
}  // namespace
}  // namespace pf::test
