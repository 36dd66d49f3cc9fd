#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/field_math.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace magnitude_test {

// A 1 x 1 x n vector field holding the given vectors, in T.
template <class T>
std::shared_ptr<const VectorField3D> vectors(const std::vector<Vec3>& v, std::string name = "E", std::string unit = "V/m") {
    Grid3 g{{1, 1, v.size()}, {1e-7, 1e-7, 2e-7}, {0, 1, 2}};
    std::array<std::vector<T>, 3> c;
    for (const auto& x : v)
        for (std::size_t a = 0; a < 3; ++a) c[a].push_back(static_cast<T>(x[a]));
    return std::make_shared<const VectorField3D>(g, std::array<SampleBuffer, 3>{c[0], c[1], c[2]}, std::move(name),
                                                 std::move(unit));
}

std::shared_ptr<const ScalarField3D> magnitude(std::shared_ptr<const VectorField3D> f) {
    auto out = run_node("Magnitude", {{"field", std::move(f)}}).get<ScalarField3D>("magnitude");
    EXPECT_TRUE(out);
    return out;
}

TEST(Magnitude, PythagoreanTriplesNameUnitGridAndPrecision) {
    const std::vector<Vec3> v{{3, 4, 0}, {0, -3, 4}, {2, -3, 6}, {0, 0, 0}, {-1, 0, 0}};
    auto a = magnitude(vectors<float>(v));
    auto b = magnitude(vectors<double>(v));
    EXPECT_EQ(a->precision(), Precision::Float32);
    EXPECT_EQ(b->precision(), Precision::Float64);
    for (auto m : {a, b}) {
        EXPECT_EQ(m->value(0), 5.0);
        EXPECT_EQ(m->value(1), 5.0);
        EXPECT_EQ(m->value(2), 7.0);
        EXPECT_EQ(m->value(3), 0.0);
        EXPECT_EQ(m->value(4), 1.0);
        EXPECT_EQ(m->name(), "|E|");
        EXPECT_EQ(m->unit(), "V/m");
        EXPECT_EQ(m->grid(), (Grid3{{1, 1, 5}, {1e-7, 1e-7, 2e-7}, {0, 1, 2}}));
    }
}

TEST(Magnitude, HugeAndTinyComponentsNeitherOverflowNorUnderflow) {
    // float32: squares of 1e30 (1e60) and 1e-30 (1e-60) are far outside float's range.
    auto a = magnitude(vectors<float>({{1e30, 1e30, 1e30}, {1e-30, -1e-30, 1e-30}, {3e38, 0, 0}, {1e-44, 0, 0},
                                       {3e38, 3e38, 0}}));
    EXPECT_NEAR(a->value(0) / (std::sqrt(3.0) * 1e30), 1.0, 1e-7);
    EXPECT_NEAR(a->value(1) / (std::sqrt(3.0) * 1e-30), 1.0, 1e-7);
    EXPECT_NEAR(a->value(2) / 3e38, 1.0, 1e-7);
    EXPECT_EQ(a->value(3), static_cast<double>(1e-44f));  // a denormal stays exact
    EXPECT_EQ(a->value(4), kInf);  // 4.2e38 itself is beyond float's range
    // float64: 1e200 squared overflows double, 1e-200 squared underflows it.
    auto b = magnitude(vectors<double>({{1e200, 1e200, 1e200}, {1e-200, 1e-200, -1e-200}, {1e308, 5e307, 0},
                                        {4e-320, 3e-320, 0}}));
    EXPECT_NEAR(b->value(0) / (std::sqrt(3.0) * 1e200), 1.0, 1e-15);
    EXPECT_NEAR(b->value(1) / (std::sqrt(3.0) * 1e-200), 1.0, 1e-15);
    EXPECT_NEAR(b->value(2) / std::sqrt(1.25) / 1e308, 1.0, 1e-15);
    EXPECT_NEAR(b->value(3) / 5e-320, 1.0, 1e-3);  // denormals carry few digits
}

TEST(Magnitude, NaNGivesNaNAndInfGivesInf) {
    for (auto f : {vectors<float>({{kNaN, 1, 1}, {1, kInf, 1}, {-kInf, 0, 0}}),
                   vectors<double>({{kNaN, 1, 1}, {1, kInf, 1}, {-kInf, 0, 0}})}) {
        auto m = magnitude(f);
        EXPECT_TRUE(std::isnan(m->value(0)));
        EXPECT_EQ(m->value(1), kInf);
        EXPECT_EQ(m->value(2), kInf);
    }
}

TEST(Magnitude, LargerFieldsMatchAPlainLoop) {
    Grid3 g{{9, 10, 11}, {1, 1, 1}, {0, 0, 0}};
    std::array<std::vector<double>, 3> c;
    for (std::size_t i = 0; i < g.size(); ++i)
        for (std::size_t a = 0; a < 3; ++a) c[a].push_back(std::sin(0.1 * static_cast<double>(i * (a + 1))) * 1e5);
    auto m = magnitude(std::make_shared<const VectorField3D>(g, std::array<SampleBuffer, 3>{c[0], c[1], c[2]}, "B", "T"));
    EXPECT_EQ(m->name(), "|B|");
    EXPECT_EQ(m->unit(), "T");
    for (std::size_t i = 0; i < g.size(); ++i)
        EXPECT_DOUBLE_EQ(m->value(i), std::sqrt(c[0][i] * c[0][i] + c[1][i] * c[1][i] + c[2][i] * c[2][i])) << i;
}

}  // namespace magnitude_test
}  // namespace
}  // namespace pf::test
