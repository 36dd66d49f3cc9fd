#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>

#include "core/validate.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/field_math.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace gradient_test {

const Value kOrder4 = std::string("4");

// A float64 field with value f(x, y, z) at the physical sample positions.
template <class F>
std::shared_ptr<const ScalarField3D> sampled(Dims3 dims, Vec3 spacing, F f, std::string name = "V",
                                             std::string unit = "V", Vec3 origin = {0, 0, 0}) {
    Grid3 g{dims, spacing, origin};
    std::vector<double> v(g.size());
    for (std::size_t i = 0; i < dims[0]; ++i)
        for (std::size_t j = 0; j < dims[1]; ++j)
            for (std::size_t k = 0; k < dims[2]; ++k)
                v[g.index(i, j, k)] = f(origin[0] + spacing[0] * static_cast<double>(i),
                                        origin[1] + spacing[1] * static_cast<double>(j),
                                        origin[2] + spacing[2] * static_cast<double>(k));
    return std::make_shared<const ScalarField3D>(g, std::move(v), std::move(name), std::move(unit));
}

std::shared_ptr<const VectorField3D> grad(std::shared_ptr<const ScalarField3D> f, std::map<std::string, Value> params = {}) {
    auto out = run_node("Gradient", {{"field", std::move(f)}}, std::move(params)).get<VectorField3D>("gradient");
    EXPECT_TRUE(out);
    return out;
}

Vec3 position(const Grid3& g, std::size_t idx) {
    const std::size_t k = idx % g.dims[2], j = idx / g.dims[2] % g.dims[1], i = idx / g.dims[2] / g.dims[1];
    return {g.origin[0] + g.spacing[0] * static_cast<double>(i), g.origin[1] + g.spacing[1] * static_cast<double>(j),
            g.origin[2] + g.spacing[2] * static_cast<double>(k)};
}

// max |out - expected(x, y, z)| over the samples whose every index is at least `margin` from the edges.
template <class F>
double max_error(const VectorField3D& out, F expected, std::size_t margin = 0) {
    const Grid3& g = out.grid();
    double e = 0;
    for (std::size_t idx = 0; idx < g.size(); ++idx) {
        const std::size_t ix[3] = {idx / g.dims[2] / g.dims[1], idx / g.dims[2] % g.dims[1], idx % g.dims[2]};
        bool inside = true;
        for (std::size_t a = 0; a < 3; ++a) inside = inside && ix[a] >= margin && ix[a] + margin < g.dims[a];
        if (!inside) continue;
        const Vec3 p = position(g, idx), want = expected(p[0], p[1], p[2]), got = out.value(idx);
        for (std::size_t a = 0; a < 3; ++a) e = std::max(e, std::fabs(got[a] - want[a]));
    }
    return e;
}

TEST(Gradient, ConstantGivesExactlyZero) {
    for (const Value& order : {Value{std::string("2")}, kOrder4}) {
        auto f64 = sampled({6, 5, 7}, {0.1, 0.3, 1e-7}, [](double, double, double) { return 0.7123456789; });
        for (auto f : {f64, to_float32(*f64)}) {
            auto g = grad(f, {{"order", order}});
            for (std::size_t i = 0; i < g->size(); ++i) EXPECT_EQ(g->value(i), (Vec3{0, 0, 0})) << i;
        }
    }
}

TEST(Gradient, LinearIsExactEverywhereBothOrdersAnisotropic) {
    const Vec3 spacing{0.1, 0.25, 2e-3};  // aspect ratio 125
    auto f = sampled({7, 6, 9}, spacing, [](double x, double y, double z) { return 3 * x - 2 * y + 500 * z + 7; });
    for (const Value& order : {Value{std::string("2")}, kOrder4}) {
        auto g = grad(f, {{"order", order}});
        EXPECT_LT(max_error(*g, [](double, double, double) { return Vec3{-3, 2, -500}; }), 1e-9);
    }
}

TEST(Gradient, Order2IsExactForQuadraticsEdgesIncluded) {
    auto quad = [](double x, double y, double z) { return x * x - 2 * y * y + 0.5 * z * z + x * y - 3 * y * z + z; };
    auto dquad = [](double x, double y, double z) { return Vec3{-(2 * x + y), -(-4 * y + x - 3 * z), -(z - 3 * y + 1)}; };
    auto f = sampled({5, 6, 7}, {0.5, 0.25, 2}, quad);
    EXPECT_LT(max_error(*grad(f), dquad), 1e-11);
    // Order 4 falls back to order 2 on axes of 3 and 4 samples, and is exact for quadratics too.
    auto small = sampled({3, 4, 5}, {0.5, 0.25, 2}, quad);
    EXPECT_LT(max_error(*grad(small, {{"order", kOrder4}}), dquad), 1e-11);
    // Not exact for a cubic (a check that the test can fail).
    auto cubic = sampled({5, 6, 7}, {0.5, 0.25, 2}, [](double x, double, double) { return x * x * x; });
    EXPECT_GT(max_error(*grad(cubic), [](double x, double, double) { return Vec3{-3 * x * x, 0, 0}; }), 0.1);
}

TEST(Gradient, Order4IsExactForQuarticsEdgesIncluded) {
    auto quartic = [](double x, double y, double z) {
        return x * x * x * x - 2 * y * y * y + z * z * z * z - x * y * z + 3 * x * x * y;
    };
    auto dquartic = [](double x, double y, double z) {
        return Vec3{-(4 * x * x * x - y * z + 6 * x * y), -(-6 * y * y - x * z + 3 * x * x), -(4 * z * z * z - x * y)};
    };
    auto f = sampled({7, 5, 8}, {0.5, 0.25, 0.125}, quartic, "V", "V", {-1, 0.5, -0.25});
    EXPECT_LT(max_error(*grad(f, {{"order", kOrder4}}), dquartic), 1e-10);
    EXPECT_GT(max_error(*grad(f), dquartic), 0.01);  // order 2 is not exact for quartics
}

// A smooth field on [0,1] x [0,2] x [0,0.5] (anisotropic spacing) at n samples per axis.
double wave(double x, double y, double z) { return std::sin(3 * x + 1) * std::cos(2 * y) * std::exp(z); }
Vec3 minus_grad_wave(double x, double y, double z) {
    return {-3 * std::cos(3 * x + 1) * std::cos(2 * y) * std::exp(z), 2 * std::sin(3 * x + 1) * std::sin(2 * y) * std::exp(z),
            -wave(x, y, z)};
}

struct Errors {
    double inside;  // samples at least 1/8 of the box from every edge
    double all;     // edges included
};

Errors wave_errors(std::size_t n, const Value& order) {
    const double h = 1.0 / static_cast<double>(n - 1);
    auto f = sampled({n, n, n}, {h, 2 * h, 0.5 * h}, wave);
    auto g = grad(f, {{"order", order}});
    return {max_error(*g, minus_grad_wave, (n - 1) / 8), max_error(*g, minus_grad_wave)};
}

TEST(Gradient, ConvergesAtTheStatedOrderInsideAndAtTheEdges) {
    for (const auto& [order, p] : {std::pair{Value{std::string("2")}, 2.0}, std::pair{kOrder4, 4.0}}) {
        const Errors coarse = wave_errors(33, order), mid = wave_errors(65, order), fine = wave_errors(129, order);
        const double inside1 = std::log2(coarse.inside / mid.inside), inside2 = std::log2(mid.inside / fine.inside);
        const double all1 = std::log2(coarse.all / mid.all), all2 = std::log2(mid.all / fine.all);
        // Measured (33 -> 65 -> 129 samples per axis): order 2: inside 2.00, 2.00, with edges 1.93, 1.97;
        // order 4: inside 4.00, 4.00, with edges 3.82, 3.92 (the edge formulas approach 4 from below).
        for (double observed : {inside1, inside2, all1, all2})
            EXPECT_NEAR(observed, p, 0.25) << p << ": " << inside1 << " " << inside2 << " " << all1 << " " << all2;
        std::ostringstream text;
        text << "observed order inside " << inside1 << ", " << inside2 << "; with edges " << all1 << ", " << all2
             << "; max error at n = 129: inside " << fine.inside << ", with edges " << fine.all;
        RecordProperty("order" + std::to_string(static_cast<int>(p)), text.str());
    }
}

TEST(Gradient, TinyGridsFallBackToTheOrderThatFits) {
    auto lin = [](double x, double y, double z) { return 2 * x - 3 * y + 4 * z; };
    for (const Value& order : {Value{std::string("2")}, kOrder4}) {
        auto line = grad(sampled({1, 1, 9}, {1, 1, 0.5}, lin), {{"order", order}});
        EXPECT_LT(max_error(*line, [](double, double, double) { return Vec3{0, 0, -4}; }), 1e-13);  // 1 sample: 0
        auto cube = grad(sampled({2, 2, 2}, {0.5, 2, 4}, lin), {{"order", order}});          // first-order differences
        EXPECT_LT(max_error(*cube, [](double, double, double) { return Vec3{-2, 3, -4}; }), 1e-13);
        auto one = grad(sampled({1, 1, 1}, {1, 1, 1}, lin), {{"order", order}});
        EXPECT_EQ(one->value(0), (Vec3{0, 0, 0}));
    }
    // Two samples along z: (f1 - f0) / h at both ends, whatever the field does.
    auto two = grad(sampled({1, 1, 2}, {1, 1, 0.25}, [](double, double, double z) { return z == 0 ? 1.0 : 3.0; }));
    EXPECT_DOUBLE_EQ(two->value(0)[2], -8.0);
    EXPECT_DOUBLE_EQ(two->value(1)[2], -8.0);
}

TEST(Gradient, FieldOfAPositiveChargePointsOutwardAsKQOverR2) {
    const double kq = 8.9875517923e9 * 1e-15;  // k * 1 fC
    const double h = 1e-7;                      // 0.1 um cells; the charge sits between samples
    const Vec3 q{1.05e-6, 1.05e-6, 1.05e-6};
    auto v = sampled({22, 22, 22}, {h, h, h}, [&](double x, double y, double z) {
        return kq / std::sqrt((x - q[0]) * (x - q[0]) + (y - q[1]) * (y - q[1]) + (z - q[2]) * (z - q[2]));
    });
    for (const Value& order : {Value{std::string("2")}, kOrder4}) {
        auto e = grad(v, {{"order", order}});
        EXPECT_EQ(e->name(), "E");
        EXPECT_EQ(e->unit(), "V/m");
        double worst = 0;
        for (std::size_t idx = 0; idx < e->size(); ++idx) {
            const Vec3 p = position(e->grid(), idx), ev = e->value(idx);
            const Vec3 r{p[0] - q[0], p[1] - q[1], p[2] - q[2]};
            const double rr = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
            if (rr < 5 * h) continue;  // the stencil straddles the singularity there
            EXPECT_GT(ev[0] * r[0] + ev[1] * r[1] + ev[2] * r[2], 0) << idx;  // outward
            const double radial = (ev[0] * r[0] + ev[1] * r[1] + ev[2] * r[2]) / rr;
            worst = std::max(worst, std::fabs(radial / (kq / (rr * rr)) - 1));
        }
        EXPECT_LT(worst, 0.05);
    }
}

TEST(Gradient, NamesUnitsAndNegate) {
    auto lin = [](double x, double, double) { return 5 * x; };
    auto e = grad(sampled({4, 3, 3}, {1e-9, 1, 1}, lin));  // spacing 1 nm
    EXPECT_EQ(e->name(), "E");
    EXPECT_EQ(e->unit(), "V/m");
    EXPECT_NEAR(e->value(5)[0], -5.0, 1e-9);
    auto g = grad(sampled({4, 3, 3}, {1e-9, 1, 1}, lin), {{"negate", false}});
    EXPECT_EQ(g->name(), "grad_V");
    EXPECT_EQ(g->unit(), "V/m");
    EXPECT_NEAR(g->value(5)[0], 5.0, 1e-9);
    EXPECT_EQ(grad(sampled({3, 3, 3}, {1, 1, 1}, lin, "rho", "C/m^3"), {{"negate", false}})->unit(), "C/m^3/m");
    EXPECT_EQ(grad(sampled({3, 3, 3}, {1, 1, 1}, lin, "n", ""), {{"negate", false}})->unit(), "1/m");
    EXPECT_EQ(grad(sampled({3, 3, 3}, {1, 1, 1}, lin, "rho", "C/m^3"))->grid(),
              (Grid3{{3, 3, 3}, {1, 1, 1}, {0, 0, 0}}));
}

TEST(Gradient, Float32AgreesWithFloat64AndKeepsItsPrecision) {
    auto f64 = sampled({20, 24, 28}, {1e-7, 2e-7, 5e-8}, [](double x, double y, double z) {
        return 1e3 * std::sin(2e6 * x) * std::cos(1e6 * y) + 50 * std::sin(3e6 * z);
    });
    auto f32 = to_float32(*f64);
    for (const Value& order : {Value{std::string("2")}, kOrder4}) {
        auto a = grad(f64, {{"order", order}}), b = grad(f32, {{"order", order}});
        EXPECT_EQ(a->precision(), Precision::Float64);
        EXPECT_EQ(b->precision(), Precision::Float32);
        double scale = 0, diff = 0;
        for (std::size_t i = 0; i < a->size(); ++i)
            for (std::size_t c = 0; c < 3; ++c) {
                scale = std::max(scale, std::fabs(a->value(i)[c]));
                diff = std::max(diff, std::fabs(a->value(i)[c] - b->value(i)[c]));
            }
        // float32 input rounding (6e-8 relative) amplified by 1/h differences of values ~1e3.
        EXPECT_LT(diff, 1e-5 * scale) << diff << " of " << scale;
    }
}

TEST(Gradient, NaNPropagatesToTheDerivativesWhoseStencilHoldsIt) {
    auto f = sampled({7, 7, 7}, {1, 1, 1}, [](double x, double y, double z) {
        return x == 3 && y == 3 && z == 3 ? kNaN : x + y + z;
    });
    auto g = grad(f);
    const Grid3& gr = g->grid();
    EXPECT_TRUE(std::isnan(g->value(gr.index(2, 3, 3))[0]));
    EXPECT_TRUE(std::isnan(g->value(gr.index(4, 3, 3))[0]));
    EXPECT_TRUE(std::isnan(g->value(gr.index(3, 2, 3))[1]));
    EXPECT_TRUE(std::isnan(g->value(gr.index(3, 3, 4))[2]));
    EXPECT_EQ(g->value(gr.index(3, 3, 3)), (Vec3{-1, -1, -1}));  // central: the sample itself is not used
    EXPECT_EQ(g->value(gr.index(5, 3, 3)), (Vec3{-1, -1, -1}));
    EXPECT_EQ(g->value(gr.index(2, 3, 3))[1], -1.0);
}

TEST(Gradient, RejectsAnOrderThatIsNotOffered) {
    auto f = sampled({3, 3, 3}, {1, 1, 1}, [](double x, double, double) { return x; });
    const std::string text = error_of([&] { grad(f, {{"order", std::string("3")}}); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("parameter 'order'"), std::string::npos) << text;
}

class Recorder : public NodeObserver {
public:
    void progress(double f) override { fractions.push_back(f); }
    void warning(const std::string&) override {}
    std::vector<double> fractions;
};

TEST(Gradient, ReportsProgressAndStopsWhenCancelled) {
    const NodeType* t = registry().find("Gradient");
    ASSERT_TRUE(t);
    NodeInstance inst{"g", "Gradient", {}};
    ValueMap params, outputs;
    for (const auto& pd : t->decl.params) params[pd.key] = literal_param_value(inst, pd);
    ValueMap inputs{{"field", sampled({40, 8, 8}, {1, 1, 1}, [](double x, double, double) { return x; })}};
    std::atomic<bool> cancel{false};
    Recorder rec;
    ComputeContext ctx(t->decl, "g", inputs, params, outputs, &cancel, &rec, {}, {});
    t->compute(ctx);
    ASSERT_GE(rec.fractions.size(), 3u);
    EXPECT_TRUE(std::is_sorted(rec.fractions.begin(), rec.fractions.end()));
    EXPECT_EQ(rec.fractions.back(), 1.0);
    cancel = true;
    ValueMap outputs2;
    ComputeContext ctx2(t->decl, "g", inputs, params, outputs2, &cancel, &rec, {}, {});
    EXPECT_THROW(t->compute(ctx2), Cancelled);
    EXPECT_TRUE(outputs2.empty());
}

}  // namespace gradient_test
}  // namespace
}  // namespace pf::test
