#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace fft_convolve_test {

std::shared_ptr<const ScalarField3D> random_field(Dims3 n, unsigned seed) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    return make_field(n, [&](auto, auto, auto) { return u(gen); });
}

std::shared_ptr<const ScalarField3D> convolve(std::shared_ptr<const ScalarField3D> f, std::shared_ptr<const ScalarField3D> g,
                                              std::string precision = "float64") {
    auto r = run_node("FFTConvolve", {{"field", f}, {"kernel", g}}, {{"precision", precision}}).get<ScalarField3D>("result");
    EXPECT_TRUE(r);
    return r;
}

// result(i) = sum_j f(j) g(i - j + floor(n_g / 2)), zero outside both.
double direct(const ScalarField3D& f, const ScalarField3D& g, std::size_t i, std::size_t j, std::size_t k) {
    const Dims3 nf = f.grid().dims, ng = g.grid().dims;
    double s = 0;
    for (std::size_t a = 0; a < nf[0]; ++a)
        for (std::size_t b = 0; b < nf[1]; ++b)
            for (std::size_t c = 0; c < nf[2]; ++c) {
                const auto x = static_cast<std::ptrdiff_t>(i) - static_cast<std::ptrdiff_t>(a) + static_cast<std::ptrdiff_t>(ng[0] / 2);
                const auto y = static_cast<std::ptrdiff_t>(j) - static_cast<std::ptrdiff_t>(b) + static_cast<std::ptrdiff_t>(ng[1] / 2);
                const auto z = static_cast<std::ptrdiff_t>(k) - static_cast<std::ptrdiff_t>(c) + static_cast<std::ptrdiff_t>(ng[2] / 2);
                if (x < 0 || y < 0 || z < 0 || x >= static_cast<std::ptrdiff_t>(ng[0]) || y >= static_cast<std::ptrdiff_t>(ng[1]) ||
                    z >= static_cast<std::ptrdiff_t>(ng[2]))
                    continue;
                s += f.value(a, b, c) * g.value(static_cast<std::size_t>(x), static_cast<std::size_t>(y), static_cast<std::size_t>(z));
            }
    return s;
}

TEST(FFTConvolve, MatchesADirectLinearConvolution) {
    const std::pair<Dims3, Dims3> cases[] = {{{5, 6, 7}, {3, 4, 5}}, {{4, 3, 5}, {6, 7, 2}}, {{1, 1, 9}, {1, 1, 4}}, {{2, 2, 2}, {2, 2, 2}}};
    for (const auto& [nf, ng] : cases)
        for (const char* precision : {"float32", "float64"}) {
            auto f = random_field(nf, 1), g = random_field(ng, 2);
            auto r = convolve(f, g, precision);
            EXPECT_EQ(r->grid(), f->grid());
            double err = 0, m = 0;
            for (std::size_t i = 0; i < nf[0]; ++i)
                for (std::size_t j = 0; j < nf[1]; ++j)
                    for (std::size_t k = 0; k < nf[2]; ++k) {
                        const double e = direct(*f, *g, i, j, k);
                        err = std::max(err, std::abs(r->value(i, j, k) - e));
                        m = std::max(m, std::abs(e));
                    }
            EXPECT_LT(err / m, std::string(precision) == "float32" ? 1e-5 : 1e-13) << precision << " " << nf[0] << " " << ng[0];
        }
}

TEST(FFTConvolve, DeltaKernelGivesTheFieldBack) {
    auto f = random_field({6, 5, 4}, 3);
    for (Dims3 ng : {Dims3{1, 1, 1}, Dims3{3, 3, 3}, Dims3{4, 5, 2}}) {
        auto delta = make_field(ng, [&](auto i, auto j, auto k) { return i == ng[0] / 2 && j == ng[1] / 2 && k == ng[2] / 2 ? 1.0 : 0.0; });
        auto r = convolve(f, delta);
        for (std::size_t i = 0; i < f->size(); ++i) EXPECT_NEAR(r->value(i), f->value(i), 1e-14);
        // Repeated with the same kernel: the cached spectrum gives the same result.
        auto again = convolve(f, delta);
        for (std::size_t i = 0; i < f->size(); ++i) EXPECT_EQ(again->value(i), r->value(i));
    }
}

TEST(FFTConvolve, ExtremeMagnitudesAndZero) {
    auto f = random_field({4, 4, 4}, 4), g = random_field({3, 3, 3}, 5);
    auto ref = convolve(f, g);
    auto scaled = [](const ScalarField3D& x, double s) {
        return make_field(x.grid().dims, [&](auto i, auto j, auto k) { return x.value(i, j, k) * s; });
    };
    auto r = convolve(scaled(*f, 1e30), scaled(*g, 1e-30), "float32");
    for (std::size_t i = 0; i < r->size(); ++i) EXPECT_NEAR(r->value(i), ref->value(i), 1e-5);
    auto z = convolve(scaled(*f, 0), g);
    for (std::size_t i = 0; i < z->size(); ++i) EXPECT_EQ(z->value(i), 0.0);
}

TEST(FFTConvolve, NonFiniteIsAnErrorNamingTheInputAndVoxel) {
    auto f = make_field({3, 3, 3}, [](auto i, auto j, auto k) { return i == 2 && j == 0 && k == 1 ? std::numeric_limits<double>::quiet_NaN() : 1.0; });
    const std::string text = error_of([&] { convolve(random_field({3, 3, 3}, 1), f); }, ErrorCode::BadInput);
    EXPECT_NE(text.find("input 'kernel'"), std::string::npos) << text;
    EXPECT_NE(text.find("(2, 0, 1)"), std::string::npos) << text;
}

}  // namespace fft_convolve_test
}  // namespace
}  // namespace pf::test
