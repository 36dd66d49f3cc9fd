// WriteOpenPMD: what it writes reads back exactly through ReadOpenPMDMesh.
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
namespace write_openpmd_test {

namespace fs = std::filesystem;
using namespace openpmd_files;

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

}  // namespace write_openpmd_test
}  // namespace
}  // namespace pf::test
