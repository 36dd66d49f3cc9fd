// The OpenCL backend against the CPU path: PotentialFromDensity (every boundary, both kernels,
// both precisions), FFTConvolve, Gradient (orders 2 and 4) and Magnitude on random and analytic
// fields; the documented errors; and a chain that stays on the device copying exactly what its
// report says. Runs on whatever device there is (PoCL in CI); skips where there is none.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <tuple>

#include "core/executor.hpp"
#include "core/graph_json.hpp"
#include "backends/opencl/cl_runtime.hpp"
#include "kernels/poisson/poisson.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace opencl_backend_test {

using Params = std::map<std::string, Value>;

bool have_device() { return !opencl::list_devices().empty(); }

#define REQUIRE_OPENCL()                                                                             \
    do {                                                                                             \
        if (!have_device()) GTEST_SKIP() << "no OpenCL device (install pocl-opencl-icd to run these)"; \
    } while (0)

std::shared_ptr<const ScalarField3D> random_field(Dims3 n, unsigned seed, Vec3 h = {1e-6, 1.5e-6, 0.8e-6},
                                                  double scale = 1.0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    return make_field(n, [&](auto, auto, auto) { return scale * u(rng); }, h, {-3e-6, 1e-6, 0});
}

// max |a - b| / max |b| over the samples.
double rel_diff(const ScalarField3D& a, const ScalarField3D& b) {
    EXPECT_EQ(a.grid(), b.grid());
    double d = 0, m = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        d = std::max(d, std::abs(a.value(i) - b.value(i)));
        m = std::max(m, std::abs(b.value(i)));
    }
    return m > 0 ? d / m : d;
}

double rel_diff(const VectorField3D& a, const VectorField3D& b) {
    double d = 0, m = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const Vec3 x = a.value(i), y = b.value(i);
        for (int c = 0; c < 3; ++c) {
            d = std::max(d, std::abs(x[c] - y[c]));
            m = std::max(m, std::abs(y[c]));
        }
    }
    return m > 0 ? d / m : d;
}

std::shared_ptr<const ScalarField3D> potential(std::shared_ptr<const ScalarField3D> rho, const std::string& backend,
                                               Params p) {
    p["backend"] = backend;
    auto V = run_node("PotentialFromDensity", {{"density", rho}}, std::move(p)).get<ScalarField3D>("potential");
    EXPECT_TRUE(V);
    return V;
}

TEST(OpenCLBackend, DevicesAreListedWithTheirLimits) {
    REQUIRE_OPENCL();
    for (const auto& d : opencl::list_devices()) {
        EXPECT_FALSE(d.name.empty());
        EXPECT_GT(d.global_memory, 0u);
        EXPECT_GT(d.max_allocation, 0u);
        EXPECT_LE(d.max_allocation, d.global_memory);
    }
    const auto first = opencl::find_device("0:0", false);
    ASSERT_TRUE(first);
    const auto by_name = opencl::find_device(first->name.substr(0, 4), false);
    ASSERT_TRUE(by_name);
    EXPECT_EQ(by_name->platform_index, 0u);
}

TEST(OpenCLBackend, PotentialMatchesTheCpuForEveryBoundaryKernelAndPrecision) {
    REQUIRE_OPENCL();
    const bool fp64 = opencl::find_device("", false)->fp64;
    // Sizes that do not divide evenly, an axis of 1 sample, and a physical scale (1e-6 m cells).
    for (const Dims3 n : {Dims3{13, 10, 7}, Dims3{9, 1, 12}})
        for (const char* boundary : {"free", "periodic", "dirichlet"})
            for (const char* kernel : {"point", "integrated"})
                for (const char* precision : {"float32", "float64"}) {
                    if (std::string(precision) == "float64" && !fp64) continue;
                    if (std::string(kernel) == "integrated" && std::string(boundary) != "free") continue;
                    SCOPED_TRACE(std::string(boundary) + " " + kernel + " " + precision + " " + std::to_string(n[0]) +
                                 "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]));
                    auto rho = random_field(n, 7, {1e-6, 1.5e-6, 0.8e-6}, 3e-3);
                    const Params p{{"boundary", boundary}, {"kernel", kernel}, {"precision", precision}};
                    auto cpu = potential(rho, "cpu", p);
                    auto dev = potential(rho, "opencl", p);
                    ASSERT_TRUE(dev->device_samples());
                    EXPECT_EQ(dev->precision(), cpu->precision());
                    EXPECT_LT(rel_diff(*dev, *cpu), std::string(precision) == "float32" ? 2e-5 : 1e-11);
                }
}

// The potential issue's analytic cases, on the device: a Gaussian charge (erf(r / sqrt(2) s) / r),
// a single Fourier mode (periodic) and a single sine mode (dirichlet), exact but for round-off.
TEST(OpenCLBackend, PotentialMatchesTheAnalyticCases) {
    REQUIRE_OPENCL();
    const bool fp64 = opencl::find_device("", false)->fp64;
    const char* precision = fp64 ? "float64" : "float32";
    constexpr double kPi = poisson::kPi, sigma = 1e-6, q = 1e-15;
    const std::size_t n = 48;
    const double h = 10 * sigma / static_cast<double>(n);
    auto x = [&](std::size_t i) { return (static_cast<double>(i) + 0.5) * h - 5 * sigma; };
    auto rho = make_field({n, n, n}, [&](auto i, auto j, auto k) {
        const double r2 = x(i) * x(i) + x(j) * x(j) + x(k) * x(k);
        return q / (std::pow(2 * kPi, 1.5) * sigma * sigma * sigma) * std::exp(-0.5 * r2 / (sigma * sigma));
    }, {h, h, h}, {x(0), x(0), x(0)});
    for (const char* kernel : {"point", "integrated"}) {
        auto V = potential(rho, "opencl", {{"kernel", kernel}, {"precision", precision}});
        double err = 0, vmax = 0;
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t j = 0; j < n; ++j)
                for (std::size_t k = 0; k < n; ++k) {
                    const double r = std::sqrt(x(i) * x(i) + x(j) * x(j) + x(k) * x(k));
                    const double e = poisson::kCoulomb * q * std::erf(r / (std::sqrt(2.0) * sigma)) / r;
                    err = std::max(err, std::abs(V->value(i, j, k) - e));
                    vmax = std::max(vmax, std::abs(e));
                }
        EXPECT_LT(err / vmax, 2.5e-3) << kernel;  // the discretisation error at 48^3, as on the CPU
    }
    const Dims3 np{16, 8, 12};
    const Vec3 hp{1e-6, 2e-6, 1e-6};
    auto mode_field = make_field(np, [&](auto i, auto, auto k) {
        return std::cos(2 * kPi * static_cast<double>(i) / 16.0) * std::sin(2 * kPi * 2 * static_cast<double>(k) / 12.0);
    }, hp);
    const double k2p = std::pow(2 * kPi / 16e-6, 2) + std::pow(4 * kPi / 12e-6, 2);
    auto Vp = potential(mode_field, "opencl", {{"boundary", "periodic"}, {"precision", precision}});
    const Dims3 nd{9, 5, 7};
    const Vec3 hd{1e-3, 1e-3, 2e-3};
    auto sine = [&](std::size_t a, std::size_t i, int m) {
        return std::sin(kPi * m * static_cast<double>(i + 1) / static_cast<double>(nd[a] + 1));
    };
    auto sine_field = make_field(nd, [&](auto i, auto j, auto k) { return sine(0, i, 1) * sine(1, j, 2) * sine(2, k, 3); }, hd);
    double k2d = 0;
    for (std::size_t a = 0; a < 3; ++a)
        k2d += std::pow(kPi * static_cast<double>(a + 1) / ((static_cast<double>(nd[a]) + 1) * hd[a]), 2);
    auto Vd = potential(sine_field, "opencl", {{"boundary", "dirichlet"}, {"precision", precision}});
    for (const auto& [V, src, k2] : {std::tuple{Vp, mode_field, k2p}, std::tuple{Vd, sine_field, k2d}}) {
        double err = 0, vmax = 0;
        for (std::size_t i = 0; i < V->size(); ++i) {
            const double e = src->value(i) / (poisson::kEps0 * k2);
            err = std::max(err, std::abs(V->value(i) - e));
            vmax = std::max(vmax, std::abs(e));
        }
        EXPECT_LT(err / vmax, fp64 ? 1e-11 : 1e-5);
    }
}

TEST(OpenCLBackend, PotentialAtExtremeMagnitudesAndZero) {
    REQUIRE_OPENCL();
    for (const double scale : {1e-30, 1e25}) {
        auto rho = random_field({8, 9, 10}, 3, {1e-6, 1e-6, 1e-6}, scale);
        auto cpu = potential(rho, "cpu", {});
        auto dev = potential(rho, "opencl", {});
        EXPECT_LT(rel_diff(*dev, *cpu), 2e-5) << scale;
    }
    auto zero = make_field({5, 6, 7}, [](auto, auto, auto) { return 0.0; });
    auto v = potential(zero, "opencl", {});
    for (std::size_t i = 0; i < v->size(); ++i) ASSERT_EQ(v->value(i), 0.0);
    // Beyond float32: the same error as on the CPU, naming the precision parameter.
    auto huge = random_field({6, 6, 6}, 4, {1, 1, 1}, 1e30);
    try {
        potential(huge, "opencl", {});
        FAIL() << "no error";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().key, "parameter 'precision'");
        EXPECT_NE(std::string(e.what()).find("float32 range"), std::string::npos);
    }
}

TEST(OpenCLBackend, ConvolutionMatchesTheCpu) {
    REQUIRE_OPENCL();
    auto f = random_field({17, 12, 9}, 11);
    auto g = random_field({5, 4, 3}, 12);
    for (const char* precision : {"float32", "float64"}) {
        if (std::string(precision) == "float64" && !opencl::find_device("", false)->fp64) continue;
        auto run = [&](const char* backend) {
            return run_node("FFTConvolve", {{"field", f}, {"kernel", g}}, {{"precision", precision}, {"backend", backend}})
                .get<ScalarField3D>("result");
        };
        auto cpu = run("cpu"), dev = run("opencl");
        EXPECT_LT(rel_diff(*dev, *cpu), std::string(precision) == "float32" ? 2e-5 : 1e-12) << precision;
    }
}

TEST(OpenCLBackend, GradientAndMagnitudeMatchTheCpu) {
    REQUIRE_OPENCL();
    for (const Dims3 n : {Dims3{11, 7, 13}, Dims3{2, 1, 6}, Dims3{5, 5, 5}})
        for (const char* order : {"2", "4"}) {
            auto f = random_field(n, 5);
            auto run = [&](const char* backend) {
                return run_node("Gradient", {{"field", f}}, {{"order", order}, {"backend", backend}})
                    .get<VectorField3D>("gradient");
            };
            auto cpu = run("cpu"), dev = run("opencl");
            ASSERT_TRUE(dev->device_component(0));
            EXPECT_LT(rel_diff(*dev, *cpu), 1e-14) << order;
            auto mag = [&](const char* backend, std::shared_ptr<const VectorField3D> v) {
                return run_node("Magnitude", {{"field", v}}, {{"backend", backend}}).get<ScalarField3D>("magnitude");
            };
            EXPECT_LT(rel_diff(*mag("opencl", dev), *mag("cpu", cpu)), 1e-15);
        }
}

TEST(OpenCLBackend, MagnitudeOfHugeAndTinyComponentsStaysExact) {
    REQUIRE_OPENCL();
    for (const double s : {1e300, 1e-300, 1e-310}) {
        Grid3 g{{2, 1, 1}, {1, 1, 1}, {0, 0, 0}};
        std::array<SampleBuffer, 3> c{SampleArray<double>{3 * s, 0}, SampleArray<double>{4 * s, 0},
                                      SampleArray<double>{0, 0}};
        auto v = std::make_shared<const VectorField3D>(g, std::move(c), "v", "V/m");
        auto m = run_node("Magnitude", {{"field", v}}, {{"backend", "opencl"}}).get<ScalarField3D>("magnitude");
        EXPECT_NEAR(m->value(0) / (5 * s), 1.0, 1e-12) << s;
        EXPECT_EQ(m->value(1), 0.0);
    }
}

TEST(OpenCLBackend, AutoNeverPicksACpuDeviceAndSaysSo) {
    REQUIRE_OPENCL();
    bool gpu = false;
    for (const auto& d : opencl::list_devices()) gpu = gpu || d.type == "gpu";
    auto f = random_field({4, 4, 4}, 1);
    auto r = run_node("Gradient", {{"field", f}}, {{"backend", "auto"}});
    auto v = r.get<VectorField3D>("gradient");
    if (gpu) {
        EXPECT_TRUE(v->device_component(0));
    } else {
        EXPECT_FALSE(v->device_component(0));
        EXPECT_TRUE(r.warnings.empty());  // the notice goes to stderr once per process, not to every node
        const std::string notice = opencl::auto_fallback_notice();
        EXPECT_NE(notice.find("no OpenCL GPU (only CPU devices: 0:0"), std::string::npos) << notice;
        EXPECT_NE(notice.find("run on the CPU"), std::string::npos) << notice;
    }
}

TEST(OpenCLBackend, ErrorsNameTheDeviceAndTheParameter) {
    REQUIRE_OPENCL();
    auto rho = random_field({12, 12, 12}, 2);
    // A device that is not there.
    try {
        run_node("PotentialFromDensity", {{"density", rho}}, {{"backend", "opencl"}, {"device", "no-such-device"}});
        FAIL() << "no error";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().key, "parameter 'device'");
        EXPECT_NE(std::string(e.what()).find("no OpenCL device matches 'no-such-device'"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("available: 0:0"), std::string::npos) << e.what();
    }
    // A grid over the (forced) largest allocation: the numbers, before anything is allocated.
    setenv("PLASMAFLOW_OPENCL_MAX_ALLOC", "50000", 1);
    try {
        run_node("PotentialFromDensity", {{"density", rho}}, {{"backend", "opencl"}});
        unsetenv("PLASMAFLOW_OPENCL_MAX_ALLOC");
        FAIL() << "no error";
    } catch (const UserError& e) {
        unsetenv("PLASMAFLOW_OPENCL_MAX_ALLOC");
        EXPECT_EQ(e.code(), ErrorCode::TooLarge);
        EXPECT_NE(std::string(e.what()).find("24 x 24 x 24"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("largest single allocation of 50000 bytes"), std::string::npos) << e.what();
    }
    // A kernel that fails to build: the device and the first lines of the build log.
    setenv("PLASMAFLOW_OPENCL_FAIL_BUILD", "gradient", 1);
    try {
        run_node("Gradient", {{"field", rho}}, {{"backend", "opencl"}});
        unsetenv("PLASMAFLOW_OPENCL_FAIL_BUILD");
        FAIL() << "no error";
    } catch (const UserError& e) {
        unsetenv("PLASMAFLOW_OPENCL_FAIL_BUILD");
        const std::string what = e.what();
        EXPECT_EQ(e.where().key, "parameter 'backend'");
        EXPECT_NE(what.find("OpenCL device 0:0"), std::string::npos) << what;
        EXPECT_NE(what.find("kernel 'gradient' failed to build"), std::string::npos) << what;
        EXPECT_NE(what.find("forced build failure"), std::string::npos) << what;
    }
    // direct is CPU-only.
    EXPECT_THROW(run_node("PotentialFromDensity", {{"density", rho}}, {{"backend", "opencl"}, {"method", "direct"}}),
                 UserError);
}

// potential -> gradient -> magnitude on the device, then a CPU node: one copy up (the density),
// one copy down (|E| for FieldStatistics), nothing in between.
TEST(OpenCLBackend, AChainThatStaysOnTheDeviceCopiesOnlyAtItsEnds) {
    REQUIRE_OPENCL();
    const std::string text = R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "rho", "type": "SyntheticWakefield", "params": {"dims": [24, 20, 20]}},
                {"id": "V", "type": "PotentialFromDensity", "params": {"backend": "opencl"}},
                {"id": "E", "type": "Gradient", "params": {"backend": "opencl"}},
                {"id": "absE", "type": "Magnitude", "params": {"backend": "opencl"}},
                {"id": "stats", "type": "FieldStatistics"}],
      "links": [{"from": "rho.rho", "to": "V.density"}, {"from": "V.potential", "to": "E.field"},
                {"from": "E.gradient", "to": "absE.field"}, {"from": "absE.magnitude", "to": "stats.field"}]})";
    LoadResult loaded = graph_from_json_text(text, {});
    ASSERT_TRUE(loaded.ok());
    RunOptions o;
    o.targets = {"stats"};
    const RunResult r = Executor(registry()).run(loaded.graph, o);
    for (const auto& rec : r.nodes) ASSERT_EQ(rec.error, "") << rec.id;
    const std::size_t n = 24 * 20 * 20;
    auto t = [&](const char* id) { return r.find(id)->transfers; };
    EXPECT_EQ(t("rho").to_device + t("rho").to_host, 0u);
    EXPECT_EQ(t("V").to_device, 1u);
    EXPECT_EQ(t("V").to_device_bytes, n * sizeof(float));
    EXPECT_EQ(t("V").to_host, 0u);
    EXPECT_EQ(t("E").to_device + t("E").to_host, 0u);
    EXPECT_EQ(t("absE").to_device + t("absE").to_host, 0u);
    EXPECT_EQ(t("stats").to_host, 1u);
    EXPECT_EQ(t("stats").to_host_bytes, n * sizeof(float));
    EXPECT_EQ(t("stats").to_device, 0u);
}

}  // namespace opencl_backend_test
}  // namespace
}  // namespace pf::test

#undef REQUIRE_OPENCL  // file-local (the tests build as unity batches)
