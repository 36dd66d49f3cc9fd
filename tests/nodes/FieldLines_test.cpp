#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <thread>

#include <oneapi/tbb/task_arena.h>

#include "kernels/field_lines/field_lines.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/field_math.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace field_lines_test {

std::shared_ptr<const Particles> points(const std::vector<Vec3>& ps) {
    auto p = std::make_shared<Particles>();
    for (const Vec3& x : ps)
        for (std::size_t a = 0; a < 3; ++a) p->position[a].push_back(x[a]);
    return p;
}

struct Result {
    std::shared_ptr<const Polylines> lines;
    NodeRun run;
    std::size_t count() const { return lines->line_count(); }
    std::vector<Vec3> line(std::size_t l) const {
        std::vector<Vec3> v;
        for (std::uint32_t i = lines->offsets[l]; i < lines->offsets[l + 1]; ++i)
            v.push_back({lines->vertices[i][0], lines->vertices[i][1], lines->vertices[i][2]});
        return v;
    }
    std::vector<float> magnitude(std::size_t l) const {
        const auto& m = lines->vertex_scalars.at("magnitude");
        return {m.begin() + lines->offsets[l], m.begin() + lines->offsets[l + 1]};
    }
};

Result trace(std::shared_ptr<const VectorField3D> f, std::map<std::string, Value> params,
             std::shared_ptr<const Particles> seeds = nullptr) {
    ValueMap in{{"field", std::move(f)}};
    if (seeds) in["seeds"] = seeds;
    Result r{nullptr, run_node("FieldLines", std::move(in), std::move(params))};
    r.lines = r.run.get<Polylines>("lines");
    EXPECT_TRUE(r.lines);
    EXPECT_EQ(r.run.number("line_count"), static_cast<double>(r.lines->line_count()));
    EXPECT_EQ(r.run.number("vertex_count"), static_cast<double>(r.lines->vertices.size()));
    EXPECT_EQ(r.lines->vertex_scalars.at("magnitude").size(), r.lines->vertices.size());
    EXPECT_EQ(r.lines->vertex_scalars.at("seed").size(), r.lines->vertices.size());
    return r;
}

double length(const std::vector<Vec3>& v) {
    double s = 0;
    for (std::size_t i = 1; i < v.size(); ++i) s += norm(sub(v[i], v[i - 1]));
    return s;
}

const Value kPoints = std::string("points");
const Value kForward = std::string("forward");
const Value kRK4 = std::string("rk4");

TEST(FieldLines, UniformFieldGivesStraightLinesEndingOnTheBoundary) {
    // Along x: the line spans the box [0, 1] m through the seed.
    auto f = vfield({11, 6, 6}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3&) { return Vec3{2, 0, 0}; });
    auto r = trace(f, {{"seeding", kPoints}}, points({{0.23, 0.2, 0.31}}));
    ASSERT_EQ(r.count(), 1u);
    auto v = r.line(0);
    EXPECT_NEAR(v.front()[0], 0.0, 1e-7);
    EXPECT_NEAR(v.back()[0], 1.0, 1e-7);
    for (const Vec3& p : v) {
        EXPECT_NEAR(p[1], 0.2, 1e-7);
        EXPECT_NEAR(p[2], 0.31, 1e-7);
    }
    for (float m : r.magnitude(0)) EXPECT_FLOAT_EQ(m, 2.0f);
    // Oblique: (1, 2, 3) from the box centre leaves through the z = 1 face (after dz = 0.5).
    auto g = vfield({11, 11, 11}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3&) { return Vec3{1, 2, 3}; });
    auto s = trace(g, {{"seeding", kPoints}, {"direction", kForward}}, points({{0.5, 0.5, 0.5}}));
    ASSERT_EQ(s.count(), 1u);
    auto w = s.line(0);
    EXPECT_NEAR(w.back()[2], 1.0, 1e-7);
    EXPECT_NEAR(w.back()[0], 0.5 + 0.5 / 3, 1e-6);
    EXPECT_NEAR(w.back()[1], 0.5 + 1.0 / 3, 1e-6);
    EXPECT_NEAR(length(w), 0.5 * std::sqrt(14.0) / 3, 1e-6);
}

TEST(FieldLines, PointChargeGivesRadialLinesWithFallingMagnitude) {
    const Vec3 q{0.05, 0.05, 0.05};  // a cell centre: no sample at the singularity
    auto f = vfield({21, 21, 21}, {0.1, 0.1, 0.1}, {-1, -1, -1}, [&](const Vec3& p) {
        const Vec3 d = sub(p, q);
        const double r = norm(d);
        return Vec3{d[0] / (r * r * r), d[1] / (r * r * r), d[2] / (r * r * r)};
    });
    std::vector<Vec3> seeds;
    for (int i = 0; i < 12; ++i) {
        const double th = 0.3 + 0.2 * i, ph = 0.7 * i;
        seeds.push_back({q[0] + 0.3 * std::sin(th) * std::cos(ph), q[1] + 0.3 * std::sin(th) * std::sin(ph),
                         q[2] + 0.3 * std::cos(th)});
    }
    auto r = trace(f, {{"seeding", kPoints}, {"direction", kForward}}, points(seeds));
    ASSERT_EQ(r.count(), seeds.size());
    double worst = 0;  // largest distance of a vertex from its seed's ray, in cells
    for (std::size_t l = 0; l < r.count(); ++l) {
        auto v = r.line(l);
        auto m = r.magnitude(l);
        const Vec3 u = sub(seeds[l], q);
        const double un = norm(u);
        ASSERT_GE(v.size(), 3u);
        for (std::size_t i = 0; i < v.size(); ++i) {
            const Vec3 d = sub(v[i], q);
            const double along = (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]) / un;
            worst = std::max(worst, std::sqrt(std::max(0.0, norm(d) * norm(d) - along * along)) / 0.1);
            if (i > 0) {
                EXPECT_LT(m[i], m[i - 1]) << l << " " << i;
            }
        }
        // Ends on the boundary of the box.
        const Vec3& e = v.back();
        EXPECT_NEAR(std::max({std::abs(e[0]), std::abs(e[1]), std::abs(e[2])}), 1.0, 1e-6);
    }
    EXPECT_LT(worst, 0.06);  // trilinear interpolation error of 1/r^2 near the charge
    RecordProperty("radial_max_offset_cells", std::to_string(worst));
}

// (-y, x, 0): circles about the z axis; linear, so trilinear interpolation is exact.
std::shared_ptr<const VectorField3D> swirl(Vec3 spacing = {0.1, 0.1, 0.1}, Vec3 origin = {-2, -2, -0.2},
                                           Dims3 dims = {41, 41, 5}) {
    return vfield(dims, spacing, origin, [](const Vec3& p) { return Vec3{-p[1], p[0], 0}; });
}

// Largest | |x,y| - radius | over a line, and whether it is closed.
double radius_error(const std::vector<Vec3>& v, double radius) {
    double e = 0;
    for (const Vec3& p : v) e = std::max(e, std::abs(std::hypot(p[0], p[1]) - radius));
    return e;
}

TEST(FieldLines, CircularFieldGivesClosedCircles) {
    const std::vector<Vec3> seeds{{0.5, 0, 0}, {1.0, 0, 0.1}, {0, -1.5, 0}};
    const double radius[] = {0.5, 1.0, 1.5};
    for (const Value& integrator : {Value{std::string("rk45")}, kRK4}) {
        auto r = trace(swirl(), {{"seeding", kPoints}, {"integrator", integrator}, {"step", 0.1}}, points(seeds));
        ASSERT_EQ(r.count(), 3u);
        for (std::size_t l = 0; l < 3; ++l) {
            auto v = r.line(l);
            EXPECT_EQ(v.front(), v.back()) << "closed loops end where they start";
            EXPECT_NEAR(length(v), 2 * M_PI * radius[l], 0.01 * 2 * M_PI * radius[l]);
            EXPECT_LT(length(v), 2 * M_PI * radius[l] + 1e-5);  // chords of the circle
            // rk45 tolerance 1e-6 per unit length: drift ~1e-6 x 2 pi r; rk4 step 0.1 cell: ~1e-8.
            EXPECT_LT(radius_error(v, radius[l]), 2e-5) << l;
            for (const Vec3& p : v) EXPECT_NEAR(p[2], seeds[l][2], 1e-6);
            // Runs counterclockwise, along F.
            for (std::size_t i = 1; i < v.size(); ++i) EXPECT_GT(v[i - 1][0] * v[i][1] - v[i - 1][1] * v[i][0], 0);
        }
    }
    // Without loop detection the line goes round until max_length.
    auto open = trace(swirl(), {{"seeding", kPoints}, {"closure_distance", 0.0}, {"max_length", 10.0}},
                      points({{1, 0, 0}}));
    ASSERT_EQ(open.count(), 1u);
    EXPECT_NEAR(length(open.line(0)), 10.0, 0.02);  // steps are arcs, vertices their chords
    EXPECT_LE(length(open.line(0)), 10.0);
}

TEST(FieldLines, ToleranceTradesVerticesForAccuracy) {
    const double tols[] = {1e-2, 1e-4, 1e-6, 1e-8, 1e-10};
    std::size_t prev_vertices = 0;
    double prev_err = std::numeric_limits<double>::infinity();
    for (double tol : tols) {
        auto r = trace(swirl(),
                       {{"seeding", kPoints}, {"tolerance", tol}, {"max_step", 50.0}, {"closure_distance", 0.0},
                        {"max_length", 4 * 2 * M_PI}, {"direction", kForward}},
                       points({{1, 0, 0}}));
        ASSERT_EQ(r.count(), 1u);
        const std::size_t n = r.lines->vertices.size();
        const double err = radius_error(r.line(0), 1.0);
        char name[64], value[64];
        std::snprintf(name, sizeof name, "tol_%.0e", tol);
        std::snprintf(value, sizeof value, "vertices %zu radius_error %.2e", n, err);
        RecordProperty(name, value);
        EXPECT_GT(n, prev_vertices) << tol;
        EXPECT_LT(err, std::max(prev_err, 1e-7)) << tol;  // until float32 vertices dominate
        EXPECT_LT(err, 100 * tol * 4 * 2 * M_PI + 1e-6) << tol;
        prev_vertices = n;
        prev_err = err;
    }
}

TEST(FieldLines, DipoleLinesRunFromPlusToMinus) {
    const Vec3 plus{-0.55, 0.05, 0.05}, minus{0.55, 0.05, 0.05};
    auto f = vfield({31, 31, 31}, {0.1, 0.1, 0.1}, {-1.5, -1.5, -1.5}, [&](const Vec3& p) {
        Vec3 e{0, 0, 0};
        for (auto [c, s] : {std::pair{plus, 1.0}, std::pair{minus, -1.0}}) {
            const Vec3 d = sub(p, c);
            const double r = norm(d);
            for (std::size_t a = 0; a < 3; ++a) e[a] += s * d[a] / (r * r * r);
        }
        return e;
    });
    std::vector<Vec3> seeds;  // on a sphere around +, facing -
    for (int i = 0; i < 8; ++i) {
        const double th = 0.15 + 0.12 * i, ph = 0.8 * i;
        seeds.push_back({plus[0] + 0.25 * std::cos(th), plus[1] + 0.25 * std::sin(th) * std::cos(ph),
                         plus[2] + 0.25 * std::sin(th) * std::sin(ph)});
    }
    auto r = trace(f, {{"seeding", kPoints}}, points(seeds));
    ASSERT_EQ(r.count(), seeds.size());
    for (std::size_t l = 0; l < r.count(); ++l) {
        auto v = r.line(l);
        EXPECT_LT(norm(sub(v.front(), plus)), 0.15) << l;  // within 1.5 cells of the charges
        EXPECT_LT(norm(sub(v.back(), minus)), 0.15) << l;
    }
}

TEST(FieldLines, MinMagnitudeStopsLinesInAZeroRegion) {
    // |F| = 1 for x <= 0.5, 0 from x = 0.6 (linear in between).
    auto f = vfield({11, 3, 3}, {0.1, 0.1, 0.1}, {0, 0, 0},
                    [](const Vec3& p) { return Vec3{p[0] < 0.55 ? 1.0 : 0.0, 0, 0}; });
    for (double min_magnitude : {0.0, 0.5}) {
        auto r = trace(f, {{"seeding", kPoints}, {"min_magnitude", min_magnitude}}, points({{0.1, 0.1, 0.1}}));
        ASSERT_EQ(r.count(), 1u);
        auto v = r.line(0);
        EXPECT_NEAR(v.front()[0], 0.0, 1e-7);
        EXPECT_GT(v.back()[0], min_magnitude > 0 ? 0.5 : 0.55);
        EXPECT_LT(v.back()[0], min_magnitude > 0 ? 0.55 : 0.6);
        for (float m : r.magnitude(0)) EXPECT_GE(m, min_magnitude > 0 ? 0.5f : 1e-4f);
    }
    // A seed in the zero region gives no line.
    auto none = trace(f, {{"seeding", kPoints}}, points({{0.8, 0.1, 0.1}}));
    EXPECT_EQ(none.count(), 0u);
}

TEST(FieldLines, MaxLengthIsRespected) {
    auto f = vfield({21, 3, 3}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3&) { return Vec3{1, 0, 0}; });
    for (const Value& integrator : {Value{std::string("rk45")}, kRK4}) {
        auto r = trace(f, {{"seeding", kPoints}, {"max_length", 0.35}, {"integrator", integrator}},
                       points({{1.0, 0.1, 0.1}}));
        ASSERT_EQ(r.count(), 1u);
        auto v = r.line(0);
        EXPECT_NEAR(length(v), 0.35, 1e-6);
        EXPECT_NEAR(v.front()[0], 1.0 - 0.175, 1e-6);  // half each way
        EXPECT_NEAR(v.back()[0], 1.0 + 0.175, 1e-6);
    }
    auto steps = trace(f, {{"seeding", kPoints}, {"max_steps", 4}, {"integrator", kRK4}}, points({{1.0, 0.1, 0.1}}));
    EXPECT_EQ(steps.lines->vertices.size(), 5u);  // seed + 2 steps each way
}

TEST(FieldLines, PointSeedingUsesTheParticlePositions) {
    auto f = swirl();
    const std::vector<Vec3> seeds{{0.5, 0, 0}, {5.0, 0, 0}, {0, 0, 0}, {1.0, 0.2, -0.1}};
    auto r = trace(f, {{"seeding", kPoints}}, points(seeds));
    // (5, 0, 0) is outside the box (warned); (0, 0, 0) is the null of the field (no line).
    ASSERT_EQ(r.count(), 2u);
    ASSERT_EQ(r.run.warnings.size(), 1u);
    EXPECT_NE(r.run.warnings[0].find("1 seed points lie outside the field's box"), std::string::npos);
    const auto& seed = r.lines->vertex_scalars.at("seed");
    EXPECT_EQ(seed[r.lines->offsets[0]], 0.0f);
    EXPECT_EQ(seed[r.lines->offsets[1]], 3.0f);
    for (std::size_t l = 0; l < 2; ++l) {
        const Vec3& s = seeds[l == 0 ? 0 : 3];
        double nearest = 1;
        for (const Vec3& p : r.line(l)) nearest = std::min(nearest, norm(sub(p, s)));
        EXPECT_LT(nearest, 1e-6);  // the seed is a vertex
    }
    // seed_count caps the number of points used: every k-th.
    auto capped = trace(f, {{"seeding", kPoints}, {"seed_count", 2}}, points({{0.5, 0, 0}, {0.6, 0, 0}, {0.7, 0, 0}}));
    ASSERT_EQ(capped.count(), 2u);
    EXPECT_EQ(capped.lines->vertex_scalars.at("seed")[capped.lines->offsets[1]], 1.0f);  // (0.7, 0, 0)
    EXPECT_NEAR(std::hypot(capped.line(1)[0][0], capped.line(1)[0][1]), 0.7, 1e-5);
    // points without the seeds input is an error.
    error_of([&] { run_node("FieldLines", {{"field", f}}, {{"seeding", kPoints}}); }, ErrorCode::BadInput);
}

TEST(FieldLines, RandomSeedingIsDeterministicAndFollowsTheMagnitude) {
    // |F| = 9 for x > 0.5, 1 below: about 90 % of the seeds (voxel-weighted) land in the strong half.
    auto f = vfield({20, 10, 10}, {0.1, 0.1, 0.1}, {0.05, 0, 0},
                    [](const Vec3& p) { return Vec3{0, 0, p[0] > 1.0 ? 9.0 : 1.0}; });
    std::vector<Vec3> one, two, other;
    tbb::task_arena(1).execute([&] { one = kernels::field_line_random_seeds(*f, 4000, 7); });
    tbb::task_arena(2).execute([&] { two = kernels::field_line_random_seeds(*f, 4000, 7); });
    other = kernels::field_line_random_seeds(*f, 4000, 8);
    ASSERT_EQ(one.size(), 4000u);
    EXPECT_EQ(one, two);
    EXPECT_NE(one, other);
    std::size_t strong = 0;
    for (const Vec3& p : one) {
        strong += p[0] > 1.0;
        EXPECT_GE(p[0], 0.05);
        EXPECT_LE(p[0], 1.95);
        EXPECT_GE(p[1], 0.0);
        EXPECT_LE(p[2], 0.9);
    }
    // Voxels 10..19 on x hold weight 9 each: 90/100 of the mass; their cells cover x > 1.0.
    EXPECT_NEAR(strong / 4000.0, 0.9, 0.02);
    // Through the node: the same lines for the same seed.
    auto a = trace(f, {{"seeding", std::string("random")}, {"seed", 3}, {"seed_count", 50}});
    auto b = trace(f, {{"seeding", std::string("random")}, {"seed", 3}, {"seed_count", 50}});
    EXPECT_EQ(a.lines->vertices, b.lines->vertices);
    EXPECT_EQ(a.count(), 50u);
}

TEST(FieldLines, LatticeSeedingGivesAboutSeedCountPoints) {
    const Grid3 g{{21, 11, 6}, {0.1, 0.1, 0.1}, {0, 0, 0}};
    for (std::size_t n : {1u, 10u, 200u, 1000u}) {
        auto s = kernels::field_line_lattice_seeds(g, n);
        EXPECT_GT(s.size(), n * 0.7) << n;
        EXPECT_LT(s.size(), n * 1.4 + 1) << n;
        for (const Vec3& p : s) EXPECT_TRUE(p[0] > 0 && p[0] < 2 && p[1] > 0 && p[1] < 1 && p[2] > 0 && p[2] < 0.5);
    }
    auto f = vfield(g.dims, g.spacing, g.origin, [](const Vec3&) { return Vec3{0, 0, 1}; });
    auto r = trace(f, {});
    EXPECT_GT(r.count(), 140u);
    EXPECT_LT(r.count(), 280u);
    EXPECT_TRUE(r.run.warnings.empty());
}

TEST(FieldLines, ZeroFieldGivesNoLines) {
    auto f = vfield({5, 5, 5}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3&) { return Vec3{0, 0, 0}; });
    for (const Value& seeding : {Value{std::string("lattice")}, Value{std::string("random")}}) {
        auto r = trace(f, {{"seeding", seeding}});
        EXPECT_EQ(r.count(), 0u);
        EXPECT_TRUE(r.lines->vertices.empty());
        ASSERT_EQ(r.run.warnings.size(), 1u);
    }
}

TEST(FieldLines, NaNStopsTheLine) {
    // NaN samples at x index 7: no step may sample the cells [6, 8] along x.
    auto f = vfield({11, 3, 3}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3& p) {
        return Vec3{std::abs(p[0] - 0.7) < 1e-9 ? std::numeric_limits<double>::quiet_NaN() : 1.0, 0, 0};
    });
    auto r = trace(f, {{"seeding", kPoints}}, points({{0.2, 0.1, 0.1}}));
    ASSERT_EQ(r.count(), 1u);
    auto v = r.line(0);
    EXPECT_NEAR(v.front()[0], 0.0, 1e-7);
    EXPECT_LE(v.back()[0], 0.6 + 1e-6);
    EXPECT_GT(v.back()[0], 0.4);
    for (float m : r.magnitude(0)) EXPECT_TRUE(std::isfinite(m));
}

TEST(FieldLines, ThinAndTinyGrids) {
    // 1 x 1 x N: lines move along z only; the x, y components count in |F| only.
    auto line = vfield({1, 1, 11}, {0.1, 0.1, 0.1}, {0.3, 0.4, 0}, [](const Vec3&) { return Vec3{0.3, 0.4, 1.2}; });
    auto r = trace(line, {{"seed_count", 3}});
    ASSERT_EQ(r.count(), 3u);
    for (std::size_t l = 0; l < 3; ++l) {
        auto v = r.line(l);
        EXPECT_NEAR(v.front()[2], 0.0, 1e-7);
        EXPECT_NEAR(v.back()[2], 1.0, 1e-7);
        for (const Vec3& p : v) {
            EXPECT_NEAR(p[0], 0.3, 1e-7);
            EXPECT_NEAR(p[1], 0.4, 1e-7);
        }
        EXPECT_FLOAT_EQ(r.magnitude(l)[1], 1.3f);
    }
    // 2 x 2 x 2: a diagonal field crosses the one cell corner to corner.
    auto cube = vfield({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, [](const Vec3&) { return Vec3{1, 1, 1}; });
    auto c = trace(cube, {{"seeding", kPoints}}, points({{0.5, 0.5, 0.5}}));
    ASSERT_EQ(c.count(), 1u);
    EXPECT_NEAR(length(c.line(0)), std::sqrt(3.0), 1e-6);
    EXPECT_NEAR(c.line(0).back()[0], 1.0, 1e-7);
    // 1 x 1 x 1: nowhere to go.
    auto dot = vfield({1, 1, 1}, {1, 1, 1}, {0, 0, 0}, [](const Vec3&) { return Vec3{1, 0, 0}; });
    EXPECT_EQ(trace(dot, {}).count(), 0u);
}

TEST(FieldLines, AnisotropicSpacingAndFloat32) {
    // Circles on a grid with spacing 0.05 x 0.1 x 0.2 m and an off-centre origin.
    auto f = swirl({0.05, 0.1, 0.2}, {-1.6, -1.3, -0.4}, {61, 28, 5});
    auto r = trace(f, {{"seeding", kPoints}}, points({{1.0, 0, 0}, {0.5, -0.5, 0.2}}));
    ASSERT_EQ(r.count(), 2u);
    for (std::size_t l = 0; l < 2; ++l) {
        auto v = r.line(l);
        EXPECT_EQ(v.front(), v.back());
        EXPECT_LT(radius_error(v, l == 0 ? 1.0 : std::sqrt(0.5)), 2e-5);
    }
    // float32 samples give the same lines to float32 accuracy.
    const Grid3& g = f->grid();
    std::array<SampleBuffer, 3> c;
    for (int a = 0; a < 3; ++a) {
        std::vector<float> v(g.size());
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(f->value(i)[static_cast<std::size_t>(a)]);
        c[static_cast<std::size_t>(a)] = std::move(v);
    }
    auto f32 = std::make_shared<const VectorField3D>(g, std::move(c), "E", "V/m");
    auto s = trace(f32, {{"seeding", kPoints}}, points({{1.0, 0, 0}, {0.5, -0.5, 0.2}}));
    ASSERT_EQ(s.count(), 2u);
    EXPECT_LT(radius_error(s.line(0), 1.0), 1e-4);
}

TEST(FieldLines, ProgressFromTheCallingThreadAndCancellation) {
    auto f = swirl();
    const auto seeds = kernels::field_line_lattice_seeds(f->grid(), 500);
    const auto caller = std::this_thread::get_id();
    std::vector<double> fractions;
    bool other_thread = false;
    const kernels::Progress ph{[&](double x) {
                                          other_thread |= std::this_thread::get_id() != caller;
                                          fractions.push_back(x);
                                      },
                                      [] { return false; }};
    kernels::FieldLineStats st;
    auto lines = kernels::trace_field_lines(*f, seeds, {}, ph, &st);
    EXPECT_FALSE(other_thread);
    ASSERT_GE(fractions.size(), 2u);
    EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
    EXPECT_EQ(fractions.back(), 1.0);
    EXPECT_EQ(lines.line_count() + st.dropped, seeds.size());
    EXPECT_GT(st.closed, 0u);
    std::atomic<int> polls{0};
    auto none = kernels::trace_field_lines(*f, seeds, {}, {nullptr, [&] { return ++polls > 10; }});
    EXPECT_EQ(none.line_count(), 0u);
}

TEST(FieldLines, BadStepBoundsAreAnError) {
    auto f = swirl();
    const std::string text =
        error_of([&] { trace(f, {{"min_step", 3.0}, {"max_step", 2.0}}); }, ErrorCode::BadParameter);
    EXPECT_NE(text.find("min_step"), std::string::npos);
}

}  // namespace field_lines_test
}  // namespace
}  // namespace pf::test
