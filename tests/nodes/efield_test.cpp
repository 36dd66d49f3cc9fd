// Potential -> field, end to end: PotentialFromDensity and Gradient together against analytic
// fields (the paper's section 4.2), their convergence as the grid is refined, signs and units,
// and graphs/efield.json driven from the command line as other tools drive it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "cli/cli.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace efield_test {

constexpr double kCoulomb = 8.9875517873681764e9;
constexpr double kPi = 3.14159265358979323846;

struct FieldErrors {
    double v;  // max |V - V_exact| / max |V_exact|
    double e;  // max |E - E_exact| / max |E_exact|
};

// A Gaussian charge Q (sigma) on an n^3 grid spanning +-5 sigma, through potential and gradient.
FieldErrors gaussian_errors(std::size_t n, const std::string& order) {
    const double sigma = 1e-6, q = 1e-12;
    const double h = 10 * sigma / static_cast<double>(n - 1);
    const Vec3 origin{-5 * sigma, -5 * sigma, -5 * sigma};
    const double a = q / (std::pow(2 * kPi, 1.5) * sigma * sigma * sigma);
    auto pos = [&](std::size_t i) { return origin[0] + static_cast<double>(i) * h; };
    auto rho = make_field({n, n, n}, [&](auto i, auto j, auto k) {
        const double r2 = pos(i) * pos(i) + pos(j) * pos(j) + pos(k) * pos(k);
        return a * std::exp(-r2 / (2 * sigma * sigma));
    }, {h, h, h}, origin);
    auto v = run_node("PotentialFromDensity", {{"density", rho}}, {{"precision", std::string("float64")}})
                 .get<ScalarField3D>("potential");
    auto e = run_node("Gradient", {{"field", v}}, {{"order", order}}).get<VectorField3D>("gradient");
    double v_err = 0, v_max = 0, e_err = 0, e_max = 0;
    for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j)
            for (std::size_t k = 0; k < n; ++k) {
                const Vec3 x{pos(i), pos(j), pos(k)};
                const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
                const double s = r / (std::sqrt(2.0) * sigma);
                const double v_exact = r < 1e-20 ? kCoulomb * q * std::sqrt(2 / kPi) / sigma : kCoulomb * q * std::erf(s) / r;
                const std::size_t idx = v->grid().index(i, j, k);
                v_err = std::max(v_err, std::fabs(v->value(idx) - v_exact));
                v_max = std::max(v_max, std::fabs(v_exact));
                const double er = r < 1e-20 ? 0.0
                                            : kCoulomb * q *
                                                  (std::erf(s) / (r * r) -
                                                   std::sqrt(2 / kPi) * std::exp(-s * s) / (sigma * r));
                const Vec3 got = e->value(idx);
                for (std::size_t c = 0; c < 3; ++c) {
                    const double exact = r < 1e-20 ? 0.0 : er * x[c] / r;
                    e_err = std::max(e_err, std::fabs(got[c] - exact));
                }
                e_max = std::max(e_max, std::fabs(er));
            }
    return {v_err / v_max, e_err / e_max};
}

TEST(ElectricField, GaussianChargeConvergesAtSecondOrderInVAndE) {
    const FieldErrors coarse = gaussian_errors(17, "2"), mid = gaussian_errors(33, "2"), fine = gaussian_errors(65, "2");
    std::printf("Gaussian charge, h = 10 sigma / 16, 32, 64:\n  V max rel err %.3e %.3e %.3e\n  E max rel err %.3e %.3e %.3e\n",
                coarse.v, mid.v, fine.v, coarse.e, mid.e, fine.e);
    EXPECT_LT(fine.v, 2e-3);
    EXPECT_LT(fine.e, 1e-2);
    // Error ratios when h halves: about 4 for second order (3 allows for the pre-asymptotic start).
    EXPECT_GT(coarse.v / mid.v, 3.0);
    EXPECT_GT(mid.v / fine.v, 3.3);
    EXPECT_GT(coarse.e / mid.e, 3.0);
    EXPECT_GT(mid.e / fine.e, 3.3);
    // A fourth-order gradient cannot beat the potential's own second-order error, but is no worse.
    EXPECT_LE(gaussian_errors(33, "4").e, 1.1 * mid.e);
}

TEST(ElectricField, PositiveChargeFieldPointsOutwardAndDipoleMatchesTheTextbookOnItsAxis) {
    const std::size_t n = 41;
    const double h = 1e-7, sigma = 1.5 * h, q = 1e-15, d = 8 * h;
    const Vec3 origin{-20 * h, -20 * h, -20 * h};
    auto blob = [&](double x, double y, double z, double zc) {
        const double r2 = x * x + y * y + (z - zc) * (z - zc);
        return q / (std::pow(2 * kPi, 1.5) * sigma * sigma * sigma) * std::exp(-r2 / (2 * sigma * sigma));
    };
    auto coord = [&](std::size_t i) { return origin[0] + static_cast<double>(i) * h; };
    auto dipole = make_field({n, n, n}, [&](auto i, auto j, auto k) {
        return blob(coord(i), coord(j), coord(k), d / 2) - blob(coord(i), coord(j), coord(k), -d / 2);
    }, {h, h, h}, origin);
    auto v = run_node("PotentialFromDensity", {{"density", dipole}}, {{"precision", std::string("float64")}})
                 .get<ScalarField3D>("potential");
    auto e = run_node("Gradient", {{"field", v}}).get<VectorField3D>("gradient");
    EXPECT_EQ(v->unit(), "V");
    EXPECT_EQ(e->unit(), "V/m");
    // On the axis beyond the + charge: E_z = k q (1/(z - d/2)^2 - 1/(z + d/2)^2), pointing away (+z).
    for (std::size_t k : {30u, 34u, 38u}) {
        const double z = coord(k);
        const double exact = kCoulomb * q * (1 / ((z - d / 2) * (z - d / 2)) - 1 / ((z + d / 2) * (z + d / 2)));
        const Vec3 got = e->value(e->grid().index(20, 20, k));
        // Second-order differences of a 1/r^2 field err by about (h / r)^2: 3% at 6 cells, 1% at 14.
        EXPECT_NEAR(got[2], exact, 0.04 * exact) << "z = " << z;
        EXPECT_NEAR(got[0], 0.0, 1e-6 * exact);
    }
    // Near the + charge the field points away from it, on every side.
    const std::size_t kc = 24;  // z = +4h = d/2
    EXPECT_GT(e->value(e->grid().index(24, 20, kc))[0], 0);
    EXPECT_LT(e->value(e->grid().index(16, 20, kc))[0], 0);
    EXPECT_GT(e->value(e->grid().index(20, 24, kc))[1], 0);
    EXPECT_GT(v->value(20, 20, kc), 0);
    EXPECT_LT(v->value(20, 20, 16), 0);
}

// Each costly node polls its cancel flag while it works, not only before it starts.
TEST(ElectricField, PotentialGradientAndFieldLinesStopWhenCancelled) {
    auto rho = make_field({48, 48, 48}, [](auto i, auto j, auto k) { return 1.0 * (i + j + k); }, {1e-7, 1e-7, 1e-7});
    EXPECT_TRUE(stops_when_cancelled("PotentialFromDensity", {{"density", rho}}, {}, 0.01));
    EXPECT_TRUE(stops_when_cancelled("PotentialFromDensity", {{"density", rho}}, {{"method", std::string("direct")}}, 0.01));
    EXPECT_TRUE(stops_when_cancelled("Gradient", {{"field", rho}}, {}, 0.01));
    auto e = run_node("Gradient", {{"field", rho}}).get<VectorField3D>("gradient");
    EXPECT_TRUE(stops_when_cancelled("FieldLines", {{"field", e}}, {}, 0.01));
    EXPECT_TRUE(stops_when_cancelled("SyntheticWakefield", {}, {{"dims", Int3{48, 64, 64}}}, 0.01));
}

// The saved graph, driven by node ids as other tools drive it.
TEST(ElectricField, EfieldGraphComputesPotentialAndFieldOfAnyDensityFile) {
    TempDir dir;
    const std::size_t n = 12;
    auto rho = make_field({n, n, n}, [&](auto i, auto j, auto k) {
        const double r2 = (i - 5.5) * (i - 5.5) + (j - 5.5) * (j - 5.5) + (k - 5.5) * (k - 5.5);
        return 1e5 * std::exp(-r2 / 4.0);
    });
    run_node("WriteHDF5", {{"field", rho}}, {{"file", (dir / "rho.h5").string()}, {"field_name", std::string("/rho")}});
    const std::string graph = (std::filesystem::path(PLASMAFLOW_SOURCE_DIR) / "graphs" / "efield.json").string();
    std::ostringstream out, err;
    int code = run_cli({"run", graph, "--set", "read.file=" + (dir / "rho.h5").string(), "--set", "read.dataset=/rho",
                        "--set", "read.spacing=[2e-7,2e-7,2e-7]", "--out", (dir / "out").string()},
                       out, err);
    ASSERT_EQ(code, 0) << err.str();
    // /V is (nx, ny, nz) in volts and /E is (3, nx, ny, nz) in V/m, with the spacing given on the command line.
    auto v = run_node("ReadHDF5", {}, {{"file", (dir / "out" / "efield.h5").string()}, {"dataset", std::string("/V")}})
                 .get<ScalarField3D>("field");
    EXPECT_EQ(v->unit(), "V");
    EXPECT_EQ(v->grid().dims, (Dims3{n, n, n}));
    EXPECT_DOUBLE_EQ(v->grid().spacing[0], 2e-7);
    EXPECT_GT(v->value(6, 6, 6), v->value(0, 0, 0));
    EXPECT_GT(v->value(0, 0, 0), 0);
    h5::Silence silence;
    h5::File f = h5::open_file(dir / "out" / "efield.h5");
    h5::Dataset e = h5::open_dataset(f, "/E", dir / "out" / "efield.h5");
    EXPECT_EQ(h5::shape_of(e), (std::vector<hsize_t>{3, n, n, n}));
}

}  // namespace efield_test
}  // namespace
}  // namespace pf::test
