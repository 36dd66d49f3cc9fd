#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace slice_test {

// f = x index along axis 0 (both signs: -4..4), spacing 1 um.
std::shared_ptr<const ScalarField3D> ramp() {
    return make_field({9, 6, 4}, [](auto i, auto, auto) { return double(i) - 4.0; }, {1e-6, 1e-6, 1e-6});
}

TEST(Slice, ImageShowsTheSliceWithAxesAndDivergingColours) {
    auto run = run_node("Slice", {{"field", ramp()}}, {{"pixels_per_sample", std::int64_t{10}}});
    auto img = run.get<Image>("image");
    ASSERT_TRUE(img);
    // Axis z: 9 x 6 samples at 10 px each plus the margins.
    EXPECT_GT(img->width, 90u);
    EXPECT_GT(img->height, 60u);
    EXPECT_DOUBLE_EQ(run.number("value_lo"), -run.number("value_hi"));
    EXPECT_NEAR(run.number("position_used"), 1.5e-6, 1e-15);  // the middle of 0..3 um
    // Without annotations the image is exactly the plot: left column blue-ish, right column red-ish.
    auto bare = run_node("Slice", {{"field", ramp()}}, {{"pixels_per_sample", std::int64_t{2}}, {"overlays", false}});
    auto b = bare.get<Image>("image");
    ASSERT_EQ(b->width, 18u);
    ASSERT_EQ(b->height, 12u);
    const std::uint8_t* left = &b->rgba[(5 * 18 + 0) * 4];
    const std::uint8_t* right = &b->rgba[(5 * 18 + 17) * 4];
    EXPECT_GT(left[2], left[0] + 50);
    EXPECT_GT(right[0], right[2] + 50);
    // Axis x at index 0: every pixel has the colour of -4 (the low end).
    auto x0 = run_node("Slice", {{"field", ramp()}}, {{"axis", std::string("x")}, {"where", std::string("index")},
                                                      {"index", std::int64_t{0}}, {"overlays", false}, {"pixels_per_sample", std::int64_t{1}}});
    auto xi = x0.get<Image>("image");
    EXPECT_EQ(xi->width, 6u);   // y to the right
    EXPECT_EQ(xi->height, 4u);  // z up
    for (std::size_t p = 0; p < xi->width * xi->height; ++p) EXPECT_EQ(xi->rgba[p * 4 + 2], xi->rgba[2]);
}

TEST(Slice, PositionBetweenPlanesInterpolates) {
    // Axis x at 2.5 um: halfway between values -2 and -1 -> -1.5, a colour between theirs (on the
    // whole field's colour scale, read = field, so that the three slices share it).
    auto at = [&](const char* where, double pos, std::int64_t idx) {
        auto r = run_node("Slice", {{"field", ramp()}}, {{"axis", std::string("x")}, {"where", std::string(where)}, {"position", pos},
                                                        {"index", idx}, {"overlays", false}, {"pixels_per_sample", std::int64_t{1}},
                                                        {"read", std::string("field")}});
        return r.get<Image>("image")->rgba;
    };
    const auto a = at("index", 0, 2), b = at("index", 0, 3), mid = at("position", 2.5e-6, 0);
    EXPECT_NE(a[0], b[0]);
    EXPECT_GE(mid[0], std::min(a[0], b[0]));
    EXPECT_LE(mid[0], std::max(a[0], b[0]));
}

TEST(Slice, BadPositionIndexAndSizeAreClearErrors) {
    std::string t = error_of([&] { run_node("Slice", {{"field", ramp()}}, {{"where", std::string("index")}, {"index", std::int64_t{4}}}); },
                             ErrorCode::BadParameter);
    EXPECT_NE(t.find("parameter 'index'"), std::string::npos) << t;
    t = error_of([&] { run_node("Slice", {{"field", ramp()}}, {{"where", std::string("position")}, {"position", 1.0}}); },
                 ErrorCode::BadParameter);
    EXPECT_NE(t.find("parameter 'position'"), std::string::npos) << t;
    auto big = make_field({2000, 3, 3}, [](auto, auto, auto) { return 1.0; });
    t = error_of([&] { run_node("Slice", {{"field", big}}, {{"pixels_per_sample", std::int64_t{64}}}); }, ErrorCode::TooLarge);
    EXPECT_NE(t.find("pixels_per_sample"), std::string::npos) << t;
}

TEST(Slice, ConstantNaNAndTinyFieldsStillGiveAnImage) {
    auto nan = make_field({3, 3, 3}, [](auto i, auto, auto) { return i == 1 ? std::nan("") : 1e-30; });
    auto r = run_node("Slice", {{"field", nan}}, {{"overlays", false}, {"pixels_per_sample", std::int64_t{1}}});
    auto img = r.get<Image>("image");
    ASSERT_TRUE(img);
    EXPECT_EQ(img->rgba[(1 * 3 + 1) * 4], 128);  // the NaN column is mid grey
    auto one = make_field({1, 1, 1}, [](auto, auto, auto) { return 5.0; });
    EXPECT_TRUE(run_node("Slice", {{"field", one}}).get<Image>("image"));
    auto allnan = make_field({2, 2, 2}, [](auto, auto, auto) { return std::nan(""); });
    auto w = run_node("Slice", {{"field", allnan}});
    EXPECT_FALSE(w.warnings.empty());
}

}  // namespace slice_test
}  // namespace
}  // namespace pf::test
