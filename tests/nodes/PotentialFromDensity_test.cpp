#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "core/cache.hpp"
#include "core/executor.hpp"
#include "core/graph_json.hpp"
#include "kernels/poisson/poisson.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace potential_from_density_test {

constexpr double kK = 8.9875517873681764e9;
constexpr double kPi = 3.14159265358979323846;

using Params = std::map<std::string, Value>;

std::shared_ptr<const ScalarField3D> potential(std::shared_ptr<const ScalarField3D> rho, Params p = {}) {
    auto V = run_node("PotentialFromDensity", {{"density", rho}}, std::move(p)).get<ScalarField3D>("potential");
    EXPECT_TRUE(V);
    return V;
}

// A centred cubic grid of n^3 cells of side L, samples at the cell centres.
template <class F>
std::shared_ptr<const ScalarField3D> centred(std::size_t n, double L, F rho_of_r) {
    const double h = L / static_cast<double>(n);
    auto x = [&](std::size_t i) { return (static_cast<double>(i) + 0.5) * h - 0.5 * L; };
    return make_field({n, n, n}, [&](auto i, auto j, auto k) { return rho_of_r(std::sqrt(x(i) * x(i) + x(j) * x(j) + x(k) * x(k))); },
                      {h, h, h}, {x(0), x(0), x(0)});
}

double radius(const ScalarField3D& f, std::size_t i, std::size_t j, std::size_t k) {
    const Grid3& g = f.grid();
    double r2 = 0;
    const std::size_t idx[3] = {i, j, k};
    for (int a = 0; a < 3; ++a) {
        const double x = g.origin[a] + static_cast<double>(idx[a]) * g.spacing[a];
        r2 += x * x;
    }
    return std::sqrt(r2);
}

// Max |V - V_exact| over the grid, relative to max |V_exact|.
template <class F>
double max_rel_error(const ScalarField3D& V, F exact) {
    const Dims3 n = V.grid().dims;
    double err = 0, vmax = 0;
    for (std::size_t i = 0; i < n[0]; ++i)
        for (std::size_t j = 0; j < n[1]; ++j)
            for (std::size_t k = 0; k < n[2]; ++k) {
                const double e = exact(radius(V, i, j, k));
                err = std::max(err, std::abs(V.value(i, j, k) - e));
                vmax = std::max(vmax, std::abs(e));
            }
    return err / vmax;
}

constexpr double kSigma = 1e-6, kQ = 1e-15;  // m, C

double gaussian_rho(double r) {
    return kQ / (std::pow(2 * kPi, 1.5) * kSigma * kSigma * kSigma) * std::exp(-0.5 * r * r / (kSigma * kSigma));
}
double gaussian_V(double r) {
    return r < 1e-12 * kSigma ? kK * kQ * std::sqrt(2 / kPi) / kSigma : kK * kQ * std::erf(r / (std::sqrt(2.0) * kSigma)) / r;
}

TEST(PotentialFromDensity, GaussianChargeMatchesAnalyticAndConvergesSecondOrder) {
    for (const char* kernel : {"point", "integrated"}) {
        double prev = 0;
        for (std::size_t n : {16, 32, 64}) {
            auto V = potential(centred(n, 10 * kSigma, gaussian_rho), {{"kernel", std::string(kernel)}, {"precision", std::string("float64")}});
            EXPECT_EQ(V->unit(), "V");
            EXPECT_EQ(V->name(), "V");
            const double e = max_rel_error(*V, gaussian_V);
            std::printf("Gaussian %-10s n=%2zu  max rel error %.3e", kernel, n, e);
            if (prev > 0) std::printf("  order %.2f", std::log2(prev / e));
            std::printf("\n");
            if (prev > 0) {
                EXPECT_GT(std::log2(prev / e), n == 64 ? 1.9 : 1.7) << kernel << " n=" << n;  // -> 2
            }
            if (n == 64) {
                EXPECT_LT(e, 1.5e-3) << kernel;
            }
            prev = e;
        }
    }
}

TEST(PotentialFromDensity, UniformSphereMatchesAnalyticInsideAndOutside) {
    const double R = 3e-6, L = 10e-6;
    const std::size_t n = 40;
    auto rho = centred(n, L, [&](double r) { return r <= R ? 1e-3 : 0.0; });
    double Q = 0;  // the charge the grid holds
    for (std::size_t i = 0; i < rho->size(); ++i) Q += rho->value(i);
    Q *= std::pow(L / static_cast<double>(n), 3);
    const double Rq = std::cbrt(Q / (4.0 / 3.0 * kPi * 1e-3));  // the sphere of the same charge
    auto exact = [&](double r) { return r >= Rq ? kK * Q / r : kK * Q * (3 * Rq * Rq - r * r) / (2 * Rq * Rq * Rq); };
    for (const char* kernel : {"point", "integrated"}) {
        auto V = potential(rho, {{"kernel", std::string(kernel)}});
        const double e = max_rel_error(*V, exact);
        std::printf("sphere %-10s n=%zu  max rel error %.3e\n", kernel, n, e);
        EXPECT_LT(e, 1e-2) << kernel;
    }
}

std::shared_ptr<const ScalarField3D> random_field(Dims3 n, Vec3 h, unsigned seed) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    return make_field(n, [&](auto, auto, auto) { return u(gen); }, h);
}

double max_abs_diff(const ScalarField3D& a, const ScalarField3D& b, double* scale = nullptr) {
    double d = 0, m = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        d = std::max(d, std::abs(a.value(i) - b.value(i)));
        m = std::max(m, std::abs(b.value(i)));
    }
    if (scale) *scale = m;
    return d / m;
}

TEST(PotentialFromDensity, FftAndDirectAgreeToRoundOff) {
    const std::pair<Dims3, Vec3> cases[] = {{{7, 6, 5}, {1e-6, 2e-6, 1.5e-6}}, {{1, 1, 9}, {1e-3, 1e-3, 1e-3}},
                                            {{2, 2, 2}, {1, 1, 1}}, {{4, 3, 1}, {1e-9, 1e-7, 1e-8}}};
    for (const auto& [n, h] : cases)
        for (const char* kernel : {"point", "integrated"})
            for (const char* precision : {"float32", "float64"}) {
                auto rho = random_field(n, h, 7);
                Params p{{"kernel", std::string(kernel)}, {"precision", std::string(precision)}};
                auto fft = potential(rho, p);
                p["method"] = std::string("direct");
                auto direct = potential(rho, p);
                const double tol = std::string(precision) == "float32" ? 2e-6 : 1e-13;
                EXPECT_LT(max_abs_diff(*fft, *direct), tol) << kernel << " " << precision << " " << n[0] << "x" << n[1] << "x" << n[2];
                EXPECT_EQ(fft->precision(), std::string(precision) == "float32" ? Precision::Float32 : Precision::Float64);
            }
}

TEST(PotentialFromDensity, SinglePositiveChargeGivesPositiveCoulombFalloff) {
    const double h = 1e-6;
    const std::size_t n = 21;
    auto rho = make_field({n, n, n}, [](auto i, auto j, auto k) { return i == 10 && j == 10 && k == 10 ? 1.0 : 0.0; }, {h, h, h});
    const double q = h * h * h;
    for (const char* kernel : {"point", "integrated"}) {
        auto V = potential(rho, {{"kernel", std::string(kernel)}, {"precision", std::string("float64")}});
        for (std::size_t i = 0; i < V->size(); ++i) ASSERT_GT(V->value(i), 0.0);
        EXPECT_NEAR(V->value(10, 10, 10), kK * q * poisson::self_average_inv_r({h, h, h}), 1e-12 * V->value(10, 10, 10));
        for (std::size_t d : {2, 5, 10}) {  // 1/r along an axis; the integrated kernel within 1e-3 at r >= 2h
            const double exact = kK * q / (static_cast<double>(d) * h);
            EXPECT_NEAR(V->value(10 + d, 10, 10), exact, (std::string(kernel) == "point" ? 1e-12 : 1e-2) * exact);
        }
        EXPECT_GT(V->value(11, 10, 10), V->value(12, 10, 10));
    }
}

TEST(PotentialFromDensity, SelfTermIsTheCellMeanOfInverseR) {
    EXPECT_NEAR(poisson::self_average_inv_r({1, 1, 1}), 2.380077, 1e-6);
    // Anisotropic: the closed form against a midpoint quadrature of the cell.
    const Vec3 h{1, 2, 0.25};
    double sum = 0;
    const int q = 200;
    for (int a = 0; a < q; ++a)
        for (int b = 0; b < q; ++b)
            for (int c = 0; c < q; ++c) {
                const double x = ((a + 0.5) / q - 0.5) * h[0], y = ((b + 0.5) / q - 0.5) * h[1], z = ((c + 0.5) / q - 0.5) * h[2];
                sum += 1 / std::sqrt(x * x + y * y + z * z);
            }
    EXPECT_NEAR(poisson::self_average_inv_r(h), sum / (q * q * q), 2e-3 * sum / (q * q * q));
    // Far cells: the multipole form and the exact integral agree across the switch.
    for (const Vec3& d : {Vec3{24.1, 0.5, 0.3}, Vec3{20, 20, 20}, Vec3{30, 1, 2}}) {
        const Vec3 c{0.5, 1, 2};
        const double exact = poisson::box_integral_inv_r({d[0] - 0.25, d[1] - 0.5, d[2] - 1}, {d[0] + 0.25, d[1] + 0.5, d[2] + 1}) / 1.0;
        EXPECT_NEAR(poisson::cell_average_inv_r(d, c), exact, 1e-8 * exact) << d[0];
    }
}

TEST(PotentialFromDensity, PeriodicSingleFourierModeIsExact) {
    const Dims3 n{16, 8, 12};
    const Vec3 h{1e-6, 2e-6, 1e-6};
    const double Lx = 16e-6, Lz = 12e-6;
    auto rho = make_field(n, [&](auto i, auto, auto k) {
        return std::cos(2 * kPi * static_cast<double>(i) * h[0] / Lx) * std::sin(2 * kPi * 2 * static_cast<double>(k) * h[2] / Lz);
    }, h);
    const double k2 = std::pow(2 * kPi / Lx, 2) + std::pow(4 * kPi / Lz, 2);
    for (const char* precision : {"float32", "float64"}) {
        auto V = potential(rho, {{"boundary", std::string("periodic")}, {"precision", std::string(precision)}});
        double err = 0, vmax = 0;
        for (std::size_t i = 0; i < V->size(); ++i) {
            const double e = rho->value(i) / (poisson::kEps0 * k2);
            err = std::max(err, std::abs(V->value(i) - e));
            vmax = std::max(vmax, std::abs(e));
        }
        EXPECT_LT(err / vmax, std::string(precision) == "float32" ? 1e-5 : 1e-12) << precision;
    }
}

TEST(PotentialFromDensity, DirichletSingleSineModeIsExact) {
    const Dims3 n{9, 5, 7};
    const Vec3 h{1e-3, 1e-3, 2e-3};
    auto mode = [&](std::size_t a, std::size_t i, int p) { return std::sin(kPi * p * static_cast<double>(i + 1) / static_cast<double>(n[a] + 1)); };
    auto rho = make_field(n, [&](auto i, auto j, auto k) { return mode(0, i, 1) * mode(1, j, 2) * mode(2, k, 3); }, h);
    double k2 = 0;
    const int p[3] = {1, 2, 3};
    for (int a = 0; a < 3; ++a) k2 += std::pow(kPi * p[a] / ((static_cast<double>(n[static_cast<std::size_t>(a)]) + 1) * h[static_cast<std::size_t>(a)]), 2);
    auto V = potential(rho, {{"boundary", std::string("dirichlet")}, {"precision", std::string("float64")}});
    double err = 0, vmax = 0;
    for (std::size_t i = 0; i < V->size(); ++i) {
        const double e = rho->value(i) / (poisson::kEps0 * k2);
        err = std::max(err, std::abs(V->value(i) - e));
        vmax = std::max(vmax, std::abs(e));
    }
    EXPECT_LT(err / vmax, 1e-12);
}

std::shared_ptr<const ScalarField3D> float_field(Dims3 n, Vec3 h, double value_at_centre, double value) {
    Grid3 g{n, h, {0, 0, 0}};
    std::vector<float> v(g.size(), static_cast<float>(value));
    v[g.index(n[0] / 2, n[1] / 2, n[2] / 2)] = static_cast<float>(value_at_centre);
    return std::make_shared<const ScalarField3D>(g, std::move(v), "rho", "C/m^3");
}

TEST(PotentialFromDensity, ExtremeMagnitudesScaleExactlyInFloat32) {
    const Dims3 n{6, 5, 4};
    const Vec3 h{1e-6, 1e-6, 2e-6};
    auto unit = potential(float_field(n, h, 2.0, 0.5), {{"precision", std::string("float64")}});
    for (double mag : {1e-30, 1e+30}) {
        for (const char* boundary : {"free", "periodic", "dirichlet"}) {
            auto V = potential(float_field(n, h, 2.0 * mag, 0.5 * mag), {{"boundary", std::string(boundary)}});
            auto ref = potential(float_field(n, h, 2.0, 0.5), {{"boundary", std::string(boundary)}, {"precision", std::string("float64")}});
            double scale = 0;
            for (std::size_t i = 0; i < V->size(); ++i) ASSERT_TRUE(std::isfinite(V->value(i)));
            const double d = [&] {
                double m = 0, r = 0;
                for (std::size_t i = 0; i < V->size(); ++i) {
                    m = std::max(m, std::abs(V->value(i) / mag - ref->value(i)));
                    r = std::max(r, std::abs(ref->value(i)));
                }
                scale = r;
                return m / r;
            }();
            EXPECT_LT(d, 1e-5) << boundary << " " << mag;
            EXPECT_GT(scale, 0);
        }
    }
    (void)unit;
    // Too large for float32 output: a clear error naming the precision parameter.
    const std::string text = error_of([&] { potential(float_field(n, {1, 1, 1}, 1e30f, 1e30f)); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'precision'"), std::string::npos) << text;
    auto big = potential(float_field(n, {1, 1, 1}, 1e30f, 1e30f), {{"precision", std::string("float64")}});
    EXPECT_TRUE(std::isfinite(big->value(0)));
}

TEST(PotentialFromDensity, ZeroDensityGivesExactlyZero) {
    for (const char* boundary : {"free", "periodic", "dirichlet"}) {
        auto V = potential(make_field({3, 4, 5}, [](auto, auto, auto) { return 0.0; }), {{"boundary", std::string(boundary)}});
        for (std::size_t i = 0; i < V->size(); ++i) ASSERT_EQ(V->value(i), 0.0);
    }
}

TEST(PotentialFromDensity, DegenerateGridsSpacingsAndAspectRatios) {
    // 1 x 1 x N, 2 x 2 x 2, 1e-9 m and 1 m, 1:100: fft equals direct and the sign is right.
    const std::pair<Dims3, Vec3> cases[] = {{{1, 1, 16}, {1e-9, 1e-9, 1e-9}}, {{2, 2, 2}, {1, 1, 1}},
                                            {{5, 5, 5}, {1e-2, 1e-2, 1}}, {{1, 1, 1}, {1e-9, 1e-9, 1e-9}}};
    for (const auto& [n, h] : cases) {
        auto rho = make_field(n, [](auto, auto, auto) { return 1e-3; }, h);
        auto V = potential(rho, {{"precision", std::string("float64")}});
        auto D = potential(rho, {{"precision", std::string("float64")}, {"method", std::string("direct")}});
        EXPECT_LT(max_abs_diff(*V, *D), 1e-13);
        for (std::size_t i = 0; i < V->size(); ++i) EXPECT_GT(V->value(i), 0);
    }
    // One cell: V = k rho V_cell <1/r>_cell exactly.
    auto one = potential(make_field({1, 1, 1}, [](auto, auto, auto) { return 2.0; }, {1e-9, 2e-9, 3e-9}), {{"precision", std::string("float64")}});
    EXPECT_NEAR(one->value(0), kK * 2.0 * 6e-27 * poisson::self_average_inv_r({1e-9, 2e-9, 3e-9}), 1e-12 * one->value(0));
}

TEST(PotentialFromDensity, NonFiniteIsAnErrorNamingTheVoxelOrZeroWithAWarning) {
    auto bad = make_field({3, 4, 5}, [](auto i, auto j, auto k) {
        return i == 1 && j == 2 && k == 3 ? std::numeric_limits<double>::quiet_NaN() : (i == 2 ? std::numeric_limits<double>::infinity() : 1.0);
    });
    const std::string text = error_of([&] { potential(bad); }, ErrorCode::BadInput);
    EXPECT_NE(text.find("PotentialFromDensity"), std::string::npos) << text;
    EXPECT_NE(text.find("input 'density'"), std::string::npos) << text;
    EXPECT_NE(text.find("(1, 2, 3)"), std::string::npos) << text;

    auto run = run_node("PotentialFromDensity", {{"density", bad}}, {{"nonfinite", std::string("zero")}});
    ASSERT_EQ(run.warnings.size(), 1u);
    EXPECT_NE(run.warnings[0].find("(1, 2, 3)"), std::string::npos) << run.warnings[0];
    auto V = run.get<ScalarField3D>("potential");
    auto clean = potential(make_field({3, 4, 5}, [](auto i, auto j, auto k) { return (i == 1 && j == 2 && k == 3) || i == 2 ? 0.0 : 1.0; }));
    EXPECT_LT(max_abs_diff(*V, *clean), 1e-6);
}

TEST(PotentialFromDensity, DirectWithNonFreeBoundaryIsAnError) {
    const std::string text = error_of([&] {
        potential(make_field({3, 3, 3}, [](auto, auto, auto) { return 1.0; }), {{"method", std::string("direct")}, {"boundary", std::string("periodic")}});
    }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'method'"), std::string::npos) << text;
}

TEST(PotentialFromDensity, GoodSizesAndPadding) {
    EXPECT_EQ(fft::good_size(481), 486u);
    EXPECT_EQ(fft::good_size(801), 810u);
    EXPECT_EQ(fft::good_size(1), 1u);
    EXPECT_EQ(fft::good_size(11), 12u);
    EXPECT_EQ(poisson::free_padded_dims({241, 401, 401}), (Dims3{486, 810, 810}));
    EXPECT_EQ(poisson::free_padded_dims({1, 2, 3}), (Dims3{1, 4, 6}));
}

// The free-space kernel spectrum is kept in the run's cache (core/derived_store.hpp), under its
// budget, and nowhere else: a second density on the same grid finds it there and gives the same
// potential bit for bit as a run with no cache at all; a budget too small for it keeps nothing.
RunResult run_potential(std::uint64_t seed, OutputCache* cache) {
    const std::string text = R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "wake", "type": "SyntheticWakefield",
                 "params": {"dims": [24, 32, 32], "particles_per_species": 10, "seed": )" +
                             std::to_string(seed) + R"(}},
                {"id": "V", "type": "PotentialFromDensity"}],
      "links": [{"from": "wake.rho", "to": "V.density"}]})";
    LoadResult g = graph_from_json_text(text, {});
    EXPECT_TRUE(g.ok());
    RunOptions o;
    o.threads = 2;
    o.cache = cache;
    o.targets = {"V"};
    return Executor(registry()).run(g.graph, o);
}

std::vector<double> values_of(const RunResult& r) {
    const NodeRecord* n = r.find("V");
    EXPECT_TRUE(n && n->status == NodeStatus::Computed) << (n ? n->error : "no node V");
    auto V = value_as<ScalarField3D>(n->outputs.at("potential"));
    std::vector<double> v(V->size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = V->value(i);
    return v;
}

TEST(PotentialFromDensity, TheKernelSpectrumIsKeptInTheRunsCacheUnderItsBudget) {
    OutputCache cache(std::size_t{1} << 30);
    run_potential(1, &cache);
    const std::size_t spectrum = cache.derived_bytes();
    // The padded grid of 24 x 32 x 32 cells is 48 x 64 x 64: its real octant is 25 x 33 x 33 floats.
    EXPECT_EQ(spectrum, std::size_t{25} * 33 * 33 * sizeof(float));
    const RunResult second = run_potential(2, &cache);  // another density: V computes again
    EXPECT_EQ(cache.derived_bytes(), spectrum);          // and found the spectrum kept
    EXPECT_EQ(values_of(second), values_of(run_potential(2, nullptr)));
    bool listed = false;
    for (const auto& k : second.kept)
        if (k.name == "run_cache") listed = k.bytes == cache.used_bytes() && k.bytes >= spectrum;
    EXPECT_TRUE(listed) << "the run report lists the run's cache with its bytes";
    OutputCache small(spectrum - 1);  // the outputs fit, the spectrum does not
    EXPECT_EQ(values_of(run_potential(2, &small)), values_of(run_potential(2, nullptr)));
    EXPECT_EQ(small.derived_bytes(), 0u);
}

}  // namespace potential_from_density_test
}  // namespace
}  // namespace pf::test
