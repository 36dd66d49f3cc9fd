#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/field_math.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace downsample_test {

double ramp(std::size_t i, std::size_t j, std::size_t k) { return 100.0 * i + 10.0 * j + k; }

std::shared_ptr<const ScalarField3D> down(std::shared_ptr<const ScalarField3D> f, std::map<std::string, Value> params) {
    auto out = run_node("Downsample", {{"field", std::move(f)}}, std::move(params)).get<ScalarField3D>("field");
    EXPECT_TRUE(out);
    return out;
}

const Value kStride = std::string("stride");

TEST(Downsample, StrideKeepsEveryKthSampleAndTheOrigin) {
    auto in = make_field({5, 4, 3}, ramp, {0.5, 1, 2}, {1, 2, 3});
    auto f = down(in, {{"method", kStride}});
    EXPECT_EQ(f->grid().dims, (Dims3{3, 2, 2}));  // ceil(n / 2)
    EXPECT_EQ(f->grid().spacing, (Vec3{1, 2, 4}));
    EXPECT_EQ(f->grid().origin, (Vec3{1, 2, 3}));
    EXPECT_EQ(f->value(0, 0, 0), 0.0);
    EXPECT_EQ(f->value(1, 1, 1), 222.0);
    EXPECT_EQ(f->value(2, 1, 1), 422.0);
    EXPECT_EQ(f->value(2, 0, 1), 402.0);
    EXPECT_EQ(f->name(), "test");
    EXPECT_EQ(f->unit(), "C/m^3");
}

TEST(Downsample, AverageMeansEachBlockAndCentresTheOrigin) {
    auto in = make_field({4, 4, 4}, ramp, {0.5, 1, 2}, {1, 2, 3});
    auto f = down(in, {});  // defaults: factor [2, 2, 2], average
    EXPECT_EQ(f->grid().dims, (Dims3{2, 2, 2}));
    EXPECT_EQ(f->grid().spacing, (Vec3{1, 2, 4}));
    EXPECT_EQ(f->grid().origin, (Vec3{1.25, 2.5, 4}));  // origin + (k - 1) / 2 * spacing
    EXPECT_EQ(f->value(0, 0, 0), 55.5);
    EXPECT_EQ(f->value(1, 1, 1), 277.5);
    EXPECT_EQ(f->value(1, 0, 1), 257.5);
}

TEST(Downsample, PartialBlocksAverageTheSamplesTheyHave) {
    auto in = make_field({5, 1, 1}, [](auto i, auto, auto) { return 1.0 * i; }, {2, 1, 1}, {10, 0, 0});
    auto f = down(in, {{"factor", Int3{2, 1, 1}}});
    ASSERT_EQ(f->grid().dims, (Dims3{3, 1, 1}));
    EXPECT_EQ(f->value(0), 0.5);
    EXPECT_EQ(f->value(1), 2.5);
    EXPECT_EQ(f->value(2), 4.0);  // the last block has one sample
    EXPECT_EQ(f->grid().origin[0], 11.0);
    EXPECT_EQ(f->grid().spacing[0], 4.0);
    // Documented: the partial block stays on the lattice, at 19 m; its one sample is at 18 m.
    EXPECT_EQ(f->grid().origin[0] + 2 * f->grid().spacing[0], 19.0);

    auto g = down(make_field({3, 5, 7}, ramp), {{"factor", Int3{2, 2, 3}}});
    ASSERT_EQ(g->grid().dims, (Dims3{2, 3, 3}));
    EXPECT_EQ(g->value(1, 2, 2), 200 + 40 + 6);          // one x, one y, one z sample
    EXPECT_EQ(g->value(0, 2, 0), 50 + 40 + 1);           // x {0,1}, y {4}, z {0,1,2}
    EXPECT_EQ(g->value(1, 1, 1), 200 + 25 + 4);          // x {2}, y {2,3}, z {3,4,5}
}

TEST(Downsample, AnisotropicFactors) {
    auto in = make_field({2, 4, 6}, ramp, {1, 2, 3});
    auto f = down(in, {{"factor", Int3{1, 2, 3}}});
    EXPECT_EQ(f->grid().dims, (Dims3{2, 2, 2}));
    EXPECT_EQ(f->grid().spacing, (Vec3{1, 4, 9}));
    EXPECT_EQ(f->grid().origin, (Vec3{0, 1, 3}));
    EXPECT_EQ(f->value(1, 1, 1), 100 + 25 + 4);
    EXPECT_EQ(f->value(0, 1, 0), 25 + 1);
    auto s = down(in, {{"factor", Int3{1, 2, 3}}, {"method", kStride}});
    EXPECT_EQ(s->value(1, 1, 1), 100 + 20 + 3);
    EXPECT_EQ(s->grid().origin, (Vec3{0, 0, 0}));
}

TEST(Downsample, NaNPolicyBothWays) {
    const double v[] = {1, kNaN, 3, 5, kNaN, kNaN, kInf, 7};
    auto in = make_field({8, 1, 1}, [&](auto i, auto, auto) { return v[i]; });
    for (auto f : {in, to_float32(*in)}) {
        auto honest = down(f, {{"factor", Int3{2, 1, 1}}});
        EXPECT_TRUE(std::isnan(honest->value(0)));
        EXPECT_EQ(honest->value(1), 4.0);
        EXPECT_TRUE(std::isnan(honest->value(2)));
        EXPECT_EQ(honest->value(3), kInf);  // IEEE: Inf + 7 over 2
        auto finite = down(f, {{"factor", Int3{2, 1, 1}}, {"ignore_nonfinite", true}});
        EXPECT_EQ(finite->value(0), 1.0);
        EXPECT_EQ(finite->value(1), 4.0);
        EXPECT_TRUE(std::isnan(finite->value(2)));  // a block with no finite sample
        EXPECT_EQ(finite->value(3), 7.0);
        auto stride = down(f, {{"factor", Int3{2, 1, 1}}, {"method", kStride}});
        EXPECT_EQ(stride->value(0), 1.0);
        EXPECT_TRUE(std::isnan(stride->value(2)));
    }
}

TEST(Downsample, KeepsThePrecision) {
    auto in64 = make_field({4, 4, 4}, [](auto i, auto j, auto k) { return 0.1 * i + 0.01 * j + 0.001 * k; });
    auto in32 = to_float32(*in64);
    for (const Value& method : {Value{std::string("average")}, kStride}) {
        auto f32 = down(in32, {{"method", method}});
        auto f64 = down(in64, {{"method", method}});
        EXPECT_EQ(f32->precision(), Precision::Float32);
        EXPECT_EQ(f64->precision(), Precision::Float64);
        EXPECT_NEAR(f32->value(1, 1, 1), f64->value(1, 1, 1), 1e-6);
    }
    // float32 averages are summed in double, then rounded once.
    auto f = down(in32, {});
    double sum = 0;
    for (std::size_t i = 2; i < 4; ++i)
        for (std::size_t j = 2; j < 4; ++j)
            for (std::size_t k = 2; k < 4; ++k) sum += in32->value(i, j, k);
    EXPECT_EQ(f->value(1, 1, 1), static_cast<double>(static_cast<float>(sum / 8)));
    // Near the float64 limit the block sum overflows; the mean does not.
    auto huge = down(make_field({2, 1, 1}, [](auto, auto, auto) { return 1.5e308; }), {{"factor", Int3{2, 1, 1}}});
    EXPECT_EQ(huge->value(0), 1.5e308);
}

TEST(Downsample, ThinAndTinyGrids) {
    auto line = make_field({1, 1, 7}, [](auto, auto, auto k) { return 1.0 * k; }, {1, 2, 3}, {5, 6, 7});
    auto a = down(line, {});  // factor 2 on a 1-sample axis acts as 1
    ASSERT_EQ(a->grid().dims, (Dims3{1, 1, 4}));
    EXPECT_EQ(a->grid().spacing, (Vec3{1, 2, 6}));
    EXPECT_EQ(a->grid().origin, (Vec3{5, 6, 8.5}));
    EXPECT_EQ(a->value(0), 0.5);
    EXPECT_EQ(a->value(3), 6.0);
    auto s = down(line, {{"method", kStride}});
    ASSERT_EQ(s->grid().dims, (Dims3{1, 1, 4}));
    EXPECT_EQ(s->value(1), 2.0);
    EXPECT_EQ(s->value(3), 6.0);

    auto cube = make_field({2, 2, 2}, ramp);
    auto c = down(cube, {});
    ASSERT_EQ(c->grid().dims, (Dims3{1, 1, 1}));
    EXPECT_EQ(c->value(0), 55.5);
    EXPECT_EQ(c->grid().origin, (Vec3{0.5, 0.5, 0.5}));
    EXPECT_EQ(down(cube, {{"method", kStride}})->value(0), 0.0);
    auto same = down(cube, {{"factor", Int3{1, 1, 1}}});
    EXPECT_EQ(same->grid(), cube->grid());
    EXPECT_EQ(same->value(1, 1, 1), 111.0);
}

TEST(Downsample, FactorLargerThanTheAxisGivesOneSample) {
    // Documented: the factor is clamped to the axis length, so the one sample is the first
    // (stride) or the mean of the whole axis, centred on it (average).
    auto in = make_field({3, 3, 3}, ramp, {1, 1, 1}, {0, 0, 0});
    auto s = down(in, {{"factor", Int3{10, 10, 10}}, {"method", kStride}});
    ASSERT_EQ(s->grid().dims, (Dims3{1, 1, 1}));
    EXPECT_EQ(s->value(0), 0.0);
    EXPECT_EQ(s->grid().origin, (Vec3{0, 0, 0}));
    EXPECT_EQ(s->grid().spacing, (Vec3{3, 3, 3}));
    auto a = down(in, {{"factor", Int3{10, 1, 10}}});
    ASSERT_EQ(a->grid().dims, (Dims3{1, 3, 1}));
    EXPECT_EQ(a->value(0, 2, 0), 100 + 20 + 1);
    EXPECT_EQ(a->grid().origin, (Vec3{1, 0, 1}));
}

TEST(Downsample, FactorBelowOneIsAnError) {
    EXPECT_THROW(down(make_field({2, 2, 2}, ramp), {{"factor", Int3{0, 1, 1}}}), UserError);
    EXPECT_THROW(down(make_field({2, 2, 2}, ramp), {{"method", std::string("max")}}), UserError);
}

TEST(Downsample, LargerFieldMatchesAScalarReference) {
    // Enough rows for several parallel tasks; checks every block of an uneven factor.
    auto in = make_field({37, 29, 23}, [](auto i, auto j, auto k) { return std::sin(0.1 * i) + std::cos(0.2 * j) * k; });
    const Dims3 k{3, 4, 5};
    auto f = down(in, {{"factor", Int3{3, 4, 5}}});
    ASSERT_EQ(f->grid().dims, (Dims3{13, 8, 5}));
    for (std::size_t a = 0; a < 13; ++a)
        for (std::size_t b = 0; b < 8; ++b)
            for (std::size_t c = 0; c < 5; ++c) {
                double sum = 0;
                int n = 0;
                for (std::size_t i = a * k[0]; i < std::min<std::size_t>(37, (a + 1) * k[0]); ++i)
                    for (std::size_t j = b * k[1]; j < std::min<std::size_t>(29, (b + 1) * k[1]); ++j)
                        for (std::size_t l = c * k[2]; l < std::min<std::size_t>(23, (c + 1) * k[2]); ++l)
                            sum += in->value(i, j, l), ++n;
                ASSERT_NEAR(f->value(a, b, c), sum / n, 1e-12) << a << " " << b << " " << c;
            }
}

}  // namespace downsample_test
}  // namespace
}  // namespace pf::test
