#include <gtest/gtest.h>

#include <cmath>

#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace volume_render_test {

std::shared_ptr<const ScalarField3D> blob() {
    return make_field({16, 16, 16}, [](auto i, auto j, auto k) {
        const double x = double(i) - 7.5, y = double(j) - 7.5, z = double(k) - 7.5;
        return 1e6 * std::exp(-(x * x + y * y + z * z) / 8.0) - 8e5 * std::exp(-((x - 5) * (x - 5) + y * y + z * z) / 4.0);
    }, {1e-7, 1e-7, 1e-7});
}

std::map<std::string, Value> small(std::map<std::string, Value> p = {}) {
    p.emplace("width", std::int64_t{48});
    p.emplace("height", std::int64_t{40});
    p.emplace("slices", std::int64_t{64});
    p.emplace("method", std::string("raycast"));  // the CPU renderer's tests; render_gl tests cover slicing
    return p;
}

int drawn(const Image& img, std::uint8_t bg = 0) {
    int n = 0;
    for (std::size_t p = 0; p < img.width * img.height; ++p)
        n += img.rgba[p * 4] != bg || img.rgba[p * 4 + 1] != bg || img.rgba[p * 4 + 2] != bg;
    return n;
}

TEST(VolumeRender, DefaultsFromTheDataDrawSomethingAndReportTheChoice) {
    auto run = run_node("VolumeRender", {{"field", blob()}}, small({{"overlays", false}}));
    auto img = run.get<Image>("image");
    ASSERT_TRUE(img);
    EXPECT_EQ(img->width, 48u);
    EXPECT_EQ(img->height, 40u);
    EXPECT_GT(drawn(*img), 100);
    EXPECT_DOUBLE_EQ(run.number("value_lo"), -run.number("value_hi"));  // both signs: symmetric
    const auto& choice = std::get<std::string>(run.outputs.at("choices"));
    EXPECT_NE(choice.find("diverging"), std::string::npos) << choice;
    EXPECT_NE(choice.find("raycast"), std::string::npos) << choice;
    EXPECT_TRUE(run.warnings.empty());
    // Overlays add the box, axes and colour bar on top.
    auto with = run_node("VolumeRender", {{"field", blob()}}, small());
    EXPECT_GT(drawn(*with.get<Image>("image")), drawn(*img) + 50);
}

TEST(VolumeRender, ParametersChangeThePicture) {
    const auto base = run_node("VolumeRender", {{"field", blob()}}, small({{"overlays", false}})).get<Image>("image");
    auto differs = [&](std::map<std::string, Value> p) {
        p.emplace("overlays", false);
        const auto img = run_node("VolumeRender", {{"field", blob()}}, small(p)).get<Image>("image");
        return img->rgba != base->rgba;
    };
    EXPECT_TRUE(differs({{"azimuth", 30.0}}));
    EXPECT_TRUE(differs({{"colour_map", std::string("grey")}}));
    EXPECT_TRUE(differs({{"opacity_scale", 0.1}}));
    EXPECT_TRUE(differs({{"shading", std::string("on")}}));
    EXPECT_TRUE(differs({{"compositing", std::string("point")}}));
    EXPECT_TRUE(differs({{"compositing", std::string("preintegrated")}}));
    EXPECT_TRUE(differs({{"background", Vec3{1, 1, 1}}}));
    EXPECT_TRUE(differs({{"range", std::string("manual")}, {"range_lo", 0.0}, {"range_hi", 1e5}}));
    EXPECT_TRUE(differs({{"scale", std::string("linear")}}));  // the Gaussian tails made auto pick symlog
}

TEST(VolumeRender, MeshesAndLinesAreDrawnInTheScene) {
    auto mesh = std::make_shared<TriangleMesh>();  // a square across the box centre, facing x
    mesh->vertices = {{0.75e-6f, 0.2e-6f, 0.2e-6f}, {0.75e-6f, 1.3e-6f, 0.2e-6f}, {0.75e-6f, 1.3e-6f, 1.3e-6f}, {0.75e-6f, 0.2e-6f, 1.3e-6f}};
    mesh->triangles = {{0, 1, 2}, {0, 2, 3}};
    auto none = make_field({16, 16, 16}, [](auto, auto, auto) { return 0.0; }, {1e-7, 1e-7, 1e-7});
    std::map<std::string, Value> p = small({{"overlays", false}, {"azimuth", 0.0}, {"elevation", 0.0}, {"range", std::string("manual")},
                                            {"range_lo", 1.0}, {"range_hi", 2.0}});
    auto run = run_node("VolumeRender", {{"field", none}, {"meshes", std::shared_ptr<const TriangleMesh>(mesh)}}, p);
    auto img = run.get<Image>("image");
    const std::uint8_t* centre = &img->rgba[(20 * 48 + 24) * 4];
    EXPECT_GT(centre[0], 150);  // light grey square, seen face on
    EXPECT_EQ(img->rgba[0], 0);  // corner: background
    auto lines = std::make_shared<Polylines>();
    lines->vertices = {{0.75e-6f, 0.0f, 0.75e-6f}, {0.75e-6f, 1.5e-6f, 0.75e-6f}};
    lines->offsets = {0, 2};
    auto lrun = run_node("VolumeRender", {{"field", none}, {"lines", std::shared_ptr<const Polylines>(lines)}}, p);
    const auto l = lrun.get<Image>("image");
    int lit = 0;
    for (std::size_t x = 0; x < 48; ++x) lit += l->rgba[(20 * 48 + x) * 4] > 200 || l->rgba[(19 * 48 + x) * 4] > 200;
    EXPECT_GT(lit, 10);  // a horizontal white line through the middle
    EXPECT_TRUE(lrun.warnings.empty());
}

TEST(VolumeRender, LinesAreColouredByTheirVertexScalar) {
    auto none = make_field({16, 16, 16}, [](auto, auto, auto) { return 0.0; }, {1e-7, 1e-7, 1e-7});
    auto lines = std::make_shared<Polylines>();
    lines->vertices = {{0.75e-6f, 0.0f, 0.75e-6f}, {0.75e-6f, 0.75e-6f, 0.75e-6f}, {0.75e-6f, 1.5e-6f, 0.75e-6f}};
    lines->offsets = {0, 3};
    lines->vertex_scalars["magnitude"] = {1.0f, 50.0f, 100.0f};
    const Value in = std::shared_ptr<const Polylines>(lines);
    auto green_span = [&](std::map<std::string, Value> extra, std::vector<std::string>* warnings = nullptr) {
        std::map<std::string, Value> p = small({{"overlays", false}, {"azimuth", 0.0}, {"elevation", 0.0},
                                                {"range", std::string("manual")}, {"range_lo", 1.0}, {"range_hi", 2.0}});
        for (auto& [k, v] : extra) p[k] = v;
        auto run = run_node("VolumeRender", {{"field", none}, {"lines", in}}, p);
        if (warnings) *warnings = run.warnings;
        const auto img = run.get<Image>("image");
        int lo = 255, hi = 0;
        for (std::size_t y = 18; y < 22; ++y)
            for (std::size_t x = 0; x < 48; ++x) {
                const std::uint8_t* px = &img->rgba[(y * 48 + x) * 4];
                if (px[0] + px[1] + px[2] < 60) continue;  // background
                lo = std::min<int>(lo, px[1]);
                hi = std::max<int>(hi, px[1]);
            }
        return hi - lo;
    };
    EXPECT_GT(green_span({}), 100);  // by 'magnitude' (the default): dark at 1, bright at 100
    EXPECT_LT(green_span({{"line_colour_by", std::string("")}}), 30);  // one constant colour
    std::vector<std::string> warnings;
    EXPECT_LT(green_span({{"line_colour_by", std::string("energy")}}, &warnings), 30);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("energy"), std::string::npos);
}

TEST(VolumeRender, FitVisibleZoomsOntoWhatTheTableShows) {
    // A small blob in one corner of a large, faint box: fit = visible fills the picture with it.
    auto corner = make_field({32, 32, 32}, [](auto i, auto j, auto k) {
        const double x = double(i) - 6, y = double(j) - 6, z = double(k) - 6;
        return std::exp(-(x * x + y * y + z * z) / 12.0) + 1e-6 * double((i * 7 + j * 3 + k) % 5);
    }, {1e-7, 1e-7, 1e-7});
    auto lit = [&](const char* fit) {
        const auto img = run_node("VolumeRender", {{"field", corner}}, small({{"overlays", false}, {"fit", std::string(fit)}, {"scale", std::string("linear")}}))
                             .get<Image>("image");
        return drawn(*img, 0);
    };
    const int visible = lit("visible"), box = lit("box");
    EXPECT_GT(visible, 3 * box) << visible << " vs " << box;
}

TEST(VolumeRender, BadInputsAreClearErrors) {
    std::string t = error_of([&] { run_node("VolumeRender", {{"field", blob()}}, small({{"range", std::string("manual")}, {"range_lo", 2.0}, {"range_hi", 1.0}})); },
                 ErrorCode::BadParameter);
    EXPECT_NE(t.find("range_hi"), std::string::npos) << t;
    error_of([&] { run_node("VolumeRender", {{"field", blob()}}, small({{"width", std::int64_t{0}}})); }, ErrorCode::BadParameter);
}

TEST(VolumeRender, DegenerateFieldsRenderWithoutNaNOrCrash) {
    auto constant = make_field({4, 4, 4}, [](auto, auto, auto) { return -3.0; });
    EXPECT_TRUE(run_node("VolumeRender", {{"field", constant}}, small()).get<Image>("image"));
    auto flat = make_field({5, 5, 1}, [](auto i, auto, auto) { return double(i); });
    auto r = run_node("VolumeRender", {{"field", flat}}, small());
    EXPECT_FALSE(r.warnings.empty());
    auto nan = make_field({4, 4, 4}, [](auto, auto, auto) { return std::nan(""); });
    auto n = run_node("VolumeRender", {{"field", nan}}, small({{"overlays", false}}));
    EXPECT_EQ(drawn(*n.get<Image>("image")), 0);
    auto huge = make_field({6, 6, 6}, [](auto i, auto, auto) { return i == 3 ? 1e300 : -1e-300; });
    EXPECT_TRUE(run_node("VolumeRender", {{"field", huge}}, small()).get<Image>("image"));
}

}  // namespace volume_render_test
}  // namespace
}  // namespace pf::test
