// Transfer-function mapping, table lookup, opacity correction, quantisation, colormaps, and the
// defaults from the data on synthetic fields (outliers, one sign, both signs, many decades,
// constant, NaN).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "kernels/volume/volume_defaults.hpp"
#include "render/colormap.hpp"
#include "render/transfer_function_defaults.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::render {
namespace {
namespace transfer_function_test {

TransferFunction ramp_tf(double lo, double hi, Scale scale) {
    TransferSpec s;
    s.lo = lo, s.hi = hi, s.scale = scale, s.linear_threshold = 1.0;
    return build_transfer_function(s);
}

TEST(RenderTransferFunction, NormalizedMapsLinearLogSymlogAndNaN) {
    const auto lin = ramp_tf(-2.0, 2.0, Scale::Linear);
    EXPECT_FLOAT_EQ(lin.normalized(0.0), 0.5f);
    EXPECT_FLOAT_EQ(lin.normalized(-5.0), 0.0f);
    EXPECT_FLOAT_EQ(lin.normalized(1e300), 1.0f);
    EXPECT_TRUE(std::isnan(lin.normalized(std::nan(""))));
    const auto lg = ramp_tf(1e-3, 1e3, Scale::Log);
    EXPECT_NEAR(lg.normalized(1.0), 0.5f, 1e-6);
    EXPECT_FLOAT_EQ(lg.normalized(-1.0), 0.0f);
    EXPECT_FLOAT_EQ(lg.normalized(0.0), 0.0f);
    const auto sl = ramp_tf(-1e6, 1e6, Scale::Symlog);
    EXPECT_FLOAT_EQ(sl.normalized(0.0), 0.5f);
    EXPECT_NEAR(sl.normalized(1e3) - 0.5f, 0.5f - sl.normalized(-1e3), 1e-6);
    EXPECT_GT(sl.normalized(1e3), 0.5f + 0.4f * 0.5f);  // log-like: 1e3 of 1e6 is far up the range
}

TEST(RenderTransferFunction, LookupInterpolatesBetweenTexelCentresLikeGL) {
    TransferFunction tf;
    tf.lut.assign(256, Rgba{0, 0, 0, 0});
    tf.lut[255] = {1, 1, 1, 1};
    EXPECT_FLOAT_EQ(tf.lookup_normalized(1.0f)[3], 1.0f);
    EXPECT_FLOAT_EQ(tf.lookup_normalized((254.5f) / 256.0f)[3], 0.0f);
    EXPECT_NEAR(tf.lookup_normalized(255.0f / 256.0f)[3], 0.5f, 1e-5);
    EXPECT_EQ(tf.lookup_normalized(std::nanf(""))[3], 0.0f);
}

TEST(RenderTransferFunction, OpacityCorrectionComposesSlabs) {
    // Two slabs of half the reference thickness are as opaque as one of the full thickness.
    const float half = corrected_alpha(0.6f, 0.5, 1.0);
    EXPECT_NEAR(1.0 - (1.0 - half) * (1.0 - half), 0.6, 1e-6);
    EXPECT_FLOAT_EQ(corrected_alpha(0.6f, 1.0, 1.0), 0.6f);
    EXPECT_EQ(corrected_alpha(0.0f, 3.0, 1.0), 0.0f);
    EXPECT_EQ(corrected_alpha(1.0f, 1e-9, 1.0), 1.0f);
    EXPECT_GT(corrected_alpha(1e-7f, 1e-3, 1.0), 0.0f);  // tiny alpha, thin slab: no underflow to 0
}

TEST(RenderTransferFunction, QuantizeMatchesTexturePrecisions) {
    EXPECT_FLOAT_EQ(quantize(0.5f, TexturePrecision::U8), 128.0f / 255.0f);
    EXPECT_EQ(quantize(0.3f, TexturePrecision::F32), 0.3f);
    const float h = quantize(0.3f, TexturePrecision::F16);
    EXPECT_NEAR(h, 0.3f, 0.3f / 2048.0f);
    EXPECT_NE(h, 0.3f);
    EXPECT_EQ(h, 0.300048828125f);  // half 0x34CD = 0.25 * (1 + 205/1024), the nearest to 0.3
    EXPECT_EQ(quantize(1e-6f, TexturePrecision::F16), 17.0f / 16777216.0f);  // subnormal half: steps of 2^-24
    EXPECT_EQ(quantize(0.5f + 1.0f / 4096.0f, TexturePrecision::F16), 0.5f);  // a tie rounds to even
    EXPECT_EQ(quantize(1.0f, TexturePrecision::F16), 1.0f);
    EXPECT_TRUE(std::isnan(quantize(std::nanf(""), TexturePrecision::F16)));
    EXPECT_EQ(quantize(std::nanf(""), TexturePrecision::U8), 0.0f);
}

TEST(RenderColormap, TablesAreDefinedAndDivergingIsSymmetric) {
    for (const auto& name : colormap_names()) {
        auto m = colormap_from_name(name);
        ASSERT_TRUE(m) << name;
        EXPECT_EQ(colormap_name(*m), name);
        for (const Rgb& c : colormap_table(*m, 300))
            for (float x : c) EXPECT_TRUE(x >= 0.0f && x <= 1.0f) << name;
    }
    EXPECT_FALSE(colormap_from_name("jet"));
    const auto d = colormap_table(Colormap::Diverging, 256);
    auto lightness = [](const Rgb& c) { return 0.2126f * c[0] + 0.7152f * c[1] + 0.0722f * c[2]; };
    EXPECT_GT(lightness(d[128]), lightness(d[0]) + 0.5f);
    EXPECT_NEAR(lightness(d[10]), lightness(d[245]), 0.12f);
    EXPECT_GT(d[0][2], d[0][0]);     // blue end
    EXPECT_GT(d[255][0], d[255][2]);  // red end
    const auto s = colormap_table(Colormap::Sequential, 64);
    for (std::size_t i = 1; i < s.size(); ++i) EXPECT_GE(lightness(s[i]) + 1e-3f, lightness(s[i - 1])) << i;
}

// Defaults on synthetic fields through the same summary the nodes use.
std::shared_ptr<const ScalarField3D> field_of(std::vector<double> v) {
    Grid3 g{{v.size(), 1, 1}, {1, 1, 1}, {0, 0, 0}};
    return std::make_shared<const ScalarField3D>(g, std::move(v));
}

TransferSpec defaults_of(const std::vector<double>& v) {
    return choose_transfer(kernels::summarize_for_rendering(*field_of(v)));
}

TEST(RenderDefaults, OutliersDoNotWashOutTheRange) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(1.0, 2.0);
    std::vector<double> v(20000);
    for (auto& x : v) x = u(rng);
    for (int i = 0; i < 20; ++i) v[static_cast<std::size_t>(i) * 997] = 1e9;  // 0.1% outliers
    const TransferSpec t = defaults_of(v);
    EXPECT_EQ(t.colormap, Colormap::Sequential);
    EXPECT_EQ(t.scale, Scale::Linear);
    EXPECT_NEAR(t.lo, 1.005, 0.01);
    EXPECT_LT(t.hi, 2.0 + 1e-9);
    EXPECT_GT(t.hi, 1.98);
    EXPECT_EQ(t.ramp, AlphaRamp::Rising);
}

TEST(RenderDefaults, OneNegativeSignRampsTowardsTheLargerMagnitude) {
    std::vector<double> v(5000);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = -1.0 - static_cast<double>(i % 100) / 100.0;
    const TransferSpec t = defaults_of(v);
    EXPECT_EQ(t.colormap, Colormap::Sequential);
    EXPECT_EQ(t.ramp, AlphaRamp::Falling);
    EXPECT_TRUE(t.reverse_colormap);
    const TransferFunction tf = build_transfer_function(t);
    EXPECT_GT(tf.lookup(-1.98)[3], 0.9f);
    EXPECT_LT(tf.lookup(-1.0)[3], 0.05f);
}

TEST(RenderDefaults, BothSignsGiveASymmetricDivergingMap) {
    std::vector<double> v;
    for (int i = -500; i <= 1500; ++i) v.push_back(i * 1e-3);  // more positive than negative
    const TransferSpec t = defaults_of(v);
    EXPECT_EQ(t.colormap, Colormap::Diverging);
    EXPECT_EQ(t.ramp, AlphaRamp::FromCentre);
    EXPECT_DOUBLE_EQ(t.lo, -t.hi);
    EXPECT_NEAR(t.hi, 1.49, 0.01);  // p99.5 of |v|
    const TransferFunction tf = build_transfer_function(t);
    EXPECT_NEAR(tf.normalized(0.0), 0.5f, 1e-6);
    EXPECT_LT(tf.lookup(0.0)[3], 0.01f);
    EXPECT_NEAR(tf.lookup(-0.7)[3], tf.lookup(0.7)[3], 1e-3);
}

TEST(RenderDefaults, ManyDecadesChooseLogOrSymlog) {
    std::vector<double> pos(8001);
    for (std::size_t i = 0; i < pos.size(); ++i) pos[i] = std::pow(10.0, static_cast<double>(i) / 1000.0);  // 1..1e8
    const TransferSpec t = defaults_of(pos);
    EXPECT_EQ(t.scale, Scale::Log);
    EXPECT_NEAR(std::log10(t.lo), 0.04, 0.01);
    EXPECT_NEAR(std::log10(t.hi), 7.96, 0.01);
    const TransferFunction tf = build_transfer_function(t);
    EXPECT_NEAR(tf.normalized(1e4), 0.5f, 0.01f);
    std::vector<double> both = pos;
    for (double x : pos) both.push_back(-x);
    const TransferSpec s = defaults_of(both);
    EXPECT_EQ(s.colormap, Colormap::Diverging);
    EXPECT_EQ(s.scale, Scale::Symlog);
    EXPECT_GT(s.linear_threshold, 1.0);
    EXPECT_LT(s.linear_threshold, 1e3);
    // A narrow one-signed range stays linear.
    std::vector<double> narrow(1000);
    for (std::size_t i = 0; i < narrow.size(); ++i) narrow[i] = 5.0 + static_cast<double>(i) * 1e-3;
    EXPECT_EQ(defaults_of(narrow).scale, Scale::Linear);
}

TEST(RenderDefaults, ConstantAndZeroFieldsGetAWidenedRange) {
    const TransferSpec c = defaults_of(std::vector<double>(100, 4.0));
    EXPECT_DOUBLE_EQ(c.lo, 2.0);
    EXPECT_DOUBLE_EQ(c.hi, 6.0);
    const TransferSpec z = defaults_of(std::vector<double>(100, 0.0));
    EXPECT_DOUBLE_EQ(z.lo, -0.5);
    EXPECT_DOUBLE_EQ(z.hi, 0.5);
    const TransferFunction tf = build_transfer_function(z);
    const Rgba a = tf.lookup(0.0);
    for (float x : a) EXPECT_TRUE(std::isfinite(x));
    const TransferSpec tiny = defaults_of(std::vector<double>(100, -1e-300));
    EXPECT_LT(tiny.lo, tiny.hi);
}

TEST(RenderDefaults, NaNSamplesAreLeftOut) {
    std::vector<double> v(1000);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = i % 3 == 0 ? std::nan("") : static_cast<double>(i % 50);
    const DataSummary s = kernels::summarize_for_rendering(*field_of(v));
    EXPECT_EQ(s.nonfinite, 334u);
    EXPECT_EQ(s.finite, 666u);
    const TransferSpec t = choose_transfer(s);
    EXPECT_TRUE(std::isfinite(t.lo) && std::isfinite(t.hi));
    EXPECT_GE(t.lo, 0.0);
    EXPECT_LE(t.hi, 49.0);
    const TransferSpec none = defaults_of(std::vector<double>(10, std::nan("")));
    EXPECT_DOUBLE_EQ(none.lo, 0.0);
    EXPECT_DOUBLE_EQ(none.hi, 1.0);
}

TEST(RenderDefaults, MakeValidRepairsALogScaleOfNonPositiveRange) {
    DataSummary s;
    s.positive_low = 1e-2;
    TransferSpec spec;
    spec.scale = Scale::Log;
    spec.lo = -1.0;
    spec.hi = 10.0;
    const auto msg = make_valid(spec, s);
    ASSERT_TRUE(msg);
    EXPECT_DOUBLE_EQ(spec.lo, 1e-2);
    TransferSpec neg;
    neg.scale = Scale::Log;
    neg.lo = -10.0;
    neg.hi = -1.0;
    ASSERT_TRUE(make_valid(neg, s));
    EXPECT_EQ(neg.scale, Scale::Symlog);
    EXPECT_GT(neg.linear_threshold, 0.0);
    TransferSpec ok;
    EXPECT_FALSE(make_valid(ok, s));
}

}  // namespace transfer_function_test
}  // namespace
}  // namespace pf::render

namespace pf::render {
namespace {
namespace transfer_function_test {

// A table of 256 entries: colour red ramping 0..1 with t, alpha from `alpha(t)`.
template <class F>
TransferFunction table_tf(F alpha) {
    TransferFunction tf;
    tf.lut.resize(256);
    for (std::size_t i = 0; i < 256; ++i) {
        const float t = (static_cast<float>(i) + 0.5f) / 256.0f;
        tf.lut[i] = {t, 0.0f, 1.0f - t, static_cast<float>(alpha(t))};
    }
    return tf;
}

TEST(RenderPreintegration, OneValueSlabsAreThePointTable) {
    const auto tf = table_tf([](float t) { return 0.9 * t * t; });
    const auto table = preintegrate(tf);
    ASSERT_EQ(table.n, 256u);
    for (float t : {0.0f, 0.1f, 0.37f, 0.5f, 0.93f, 1.0f}) {
        const Rgba p = tf.lookup_normalized(t), s = table.slab(t, t);
        EXPECT_NEAR(s[0], p[0], 2e-3) << t;
        EXPECT_NEAR(s[2], p[2], 2e-3) << t;
        EXPECT_NEAR(s[3], -std::log1p(-p[3]), 5e-3) << t;  // extinction of the point's alpha
    }
}

TEST(RenderPreintegration, ASlabAveragesExtinctionAndWeighsColourByIt) {
    // Constant alpha: the extinction is that of the alpha, the colour the mean over the interval.
    const auto flat = preintegrate(table_tf([](float) { return 0.5; }));
    const Rgba s = flat.slab(0.2f, 0.8f);
    EXPECT_NEAR(s[3], std::log(2.0), 1e-4);
    EXPECT_NEAR(s[0], 0.5, 1e-3);
    EXPECT_NEAR(flat.slab(0.8f, 0.2f)[0], 0.5, 1e-3);  // either direction
    // A step: transparent below 0.5, alpha 0.5 above. Half the slab [0.4, 0.6] absorbs, and its
    // colour is that of the absorbing half (mean red 0.55), not of the whole.
    const auto step = preintegrate(table_tf([](float t) { return t < 0.5f ? 0.0 : 0.5; }));
    const Rgba h = step.slab(0.4f, 0.6f);
    EXPECT_NEAR(h[3], 0.5 * std::log(2.0), 0.02);
    EXPECT_NEAR(h[0], 0.55, 0.01);
    // A thin opaque band between two samples that both miss it is still seen.
    const auto band = preintegrate(table_tf([](float t) { return std::abs(t - 0.5f) < 0.02f ? 0.99 : 0.0; }));
    EXPECT_GT(band.slab(0.3f, 0.7f)[3], 0.4);
    EXPECT_EQ(band.slab(0.3f, 0.3f)[3], 0.0f);
    EXPECT_EQ(band.slab(0.7f, 0.7f)[3], 0.0f);
}

}  // namespace transfer_function_test
}  // namespace
}  // namespace pf::render
