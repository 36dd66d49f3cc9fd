#include <gtest/gtest.h>

#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <utility>

#include "tests/support/error_checks.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Value kValueMode = std::string("value");

NodeRun iso(std::shared_ptr<const ScalarField3D> f, std::map<std::string, Value> params = {}, ValueMap extra = {}) {
    extra["field"] = std::move(f);
    return run_node("Isosurface", std::move(extra), std::move(params));
}

NodeRun iso_at(std::shared_ptr<const ScalarField3D> f, double value, std::map<std::string, Value> params = {}) {
    params["mode"] = kValueMode;
    params["value"] = value;
    return iso(std::move(f), std::move(params));
}

struct Topology {
    std::size_t v = 0, e = 0, f = 0;
    std::size_t boundary_edges = 0;      // used once
    std::size_t nonmanifold_edges = 0;   // used more than twice
    std::size_t misoriented_edges = 0;   // used twice in the same direction
    std::size_t degenerate = 0;          // triangles repeating an index
    long euler() const { return long(v) - long(e) + long(f); }
    bool closed() const { return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 && degenerate == 0; }
};

Topology topology(const TriangleMesh& m) {
    Topology t;
    t.v = m.vertices.size();
    t.f = m.triangles.size();
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;      // sorted pair -> count
    std::set<std::pair<std::uint32_t, std::uint32_t>> directed;
    for (const auto& tri : m.triangles) {
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) ++t.degenerate;
        for (int s = 0; s < 3; ++s) {
            const std::uint32_t a = tri[std::size_t(s)], b = tri[std::size_t((s + 1) % 3)];
            ++uses[{std::min(a, b), std::max(a, b)}];
            if (!directed.insert({a, b}).second) ++t.misoriented_edges;
        }
    }
    t.e = uses.size();
    for (const auto& [edge, n] : uses) {
        if (n == 1) ++t.boundary_edges;
        if (n > 2) ++t.nonmanifold_edges;
    }
    return t;
}

using P = std::array<double, 3>;
P vtx(const TriangleMesh& m, std::uint32_t i) { return {m.vertices[i][0], m.vertices[i][1], m.vertices[i][2]}; }
P sub(P a, P b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P cross(P a, P b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(P a, P b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

double area(const TriangleMesh& m) {
    double s = 0;
    for (const auto& t : m.triangles) {
        const P n = cross(sub(vtx(m, t[1]), vtx(m, t[0])), sub(vtx(m, t[2]), vtx(m, t[0])));
        s += std::sqrt(dot(n, n)) / 2;
    }
    return s;
}

// Signed volume enclosed (divergence theorem); positive when the normals point away from the inside.
double volume(const TriangleMesh& m) {
    double s = 0;
    for (const auto& t : m.triangles) s += dot(vtx(m, t[0]), cross(vtx(m, t[1]), vtx(m, t[2]))) / 6;
    return s;
}

double min_triangle_area(const TriangleMesh& m) {
    double lo = std::numeric_limits<double>::infinity();
    for (const auto& t : m.triangles) {
        const P n = cross(sub(vtx(m, t[1]), vtx(m, t[0])), sub(vtx(m, t[2]), vtx(m, t[0])));
        lo = std::min(lo, std::sqrt(dot(n, n)) / 2);
    }
    return lo;
}

std::size_t duplicate_positions(const TriangleMesh& m) {
    auto v = m.vertices;
    std::sort(v.begin(), v.end());
    return std::size_t(std::adjacent_find(v.begin(), v.end()) - v.begin()) == v.size() ? 0 : 1;
}

// A field sampled at the physical positions of a grid.
template <class F>
std::shared_ptr<const ScalarField3D> sampled(Dims3 dims, Vec3 spacing, Vec3 origin, F f) {
    return make_field(
        dims,
        [&](auto i, auto j, auto k) {
            return f(origin[0] + double(i) * spacing[0], origin[1] + double(j) * spacing[1],
                     origin[2] + double(k) * spacing[2]);
        },
        spacing, origin);
}

// Positive inside a ball of radius r at c (R - |x - c|, a signed distance, inside > 0).
auto ball(double r, P c = {0, 0, 0}) {
    return [=](double x, double y, double z) {
        return r - std::sqrt((x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]));
    };
}

// The sphere at 64^3 over [-1, 1]^3 (h = 2/63), R = 0.7 (22 cells).
std::shared_ptr<const ScalarField3D> sphere64() {
    const double h = 2.0 / 63;
    return sampled({64, 64, 64}, {h, h, h}, {-1, -1, -1}, ball(0.7));
}

TEST(Isosurface, SphereIsClosedWithTheRightAreaVolumeAndNormals) {
    NodeRun run = iso_at(sphere64(), 0.0);
    auto m = run.get<TriangleMesh>("mesh");
    ASSERT_TRUE(m);
    EXPECT_TRUE(run.warnings.empty());
    const Topology t = topology(*m);
    EXPECT_TRUE(t.closed()) << t.boundary_edges << " " << t.nonmanifold_edges << " " << t.misoriented_edges;
    EXPECT_EQ(t.euler(), 2);
    EXPECT_EQ(run.number("triangle_count"), double(m->triangles.size()));
    EXPECT_EQ(run.number("iso_value"), 0.0);
    const double r = 0.7, a = area(*m), v = volume(*m);
    EXPECT_NEAR(a / (4 * std::numbers::pi * r * r), 1.0, 0.01) << a;
    EXPECT_NEAR(v / (4.0 / 3 * std::numbers::pi * r * r * r), 1.0, 0.01) << v;
    ASSERT_EQ(m->normals.size(), m->vertices.size());
    for (std::size_t i = 0; i < m->vertices.size(); ++i) {
        const P p = vtx(*m, std::uint32_t(i)), n{m->normals[i][0], m->normals[i][1], m->normals[i][2]};
        EXPECT_NEAR(std::sqrt(dot(p, p)), r, 0.01);
        EXPECT_GT(dot(n, p) / std::sqrt(dot(p, p)), 0.99);  // outward, radial
    }
    for (const auto& tri : m->triangles) {  // winding agrees: the face normal points outward too
        const P n = cross(sub(vtx(*m, tri[1]), vtx(*m, tri[0])), sub(vtx(*m, tri[2]), vtx(*m, tri[0])));
        EXPECT_GT(dot(n, vtx(*m, tri[0])), 0);
    }
    EXPECT_EQ(duplicate_positions(*m), 0u);
    ASSERT_TRUE(m->vertex_scalars.count("value"));
    EXPECT_EQ(m->vertex_scalars.at("value").size(), m->vertices.size());
    RecordProperty("sphere64_triangles", std::to_string(m->triangles.size()));
    std::printf("sphere 64^3, R = 22 cells: %zu vertices, %zu triangles, area error %.3g%%, volume error %.3g%%\n",
                m->vertices.size(), m->triangles.size(), 100 * (a / (4 * std::numbers::pi * r * r) - 1),
                100 * (v / (4.0 / 3 * std::numbers::pi * r * r * r) - 1));
}

TEST(Isosurface, TorusHasEulerCharacteristicZero) {
    const double h = 2.0 / 47;
    auto f = sampled({48, 48, 48}, {h, h, h}, {-1, -1, -1}, [](double x, double y, double z) {
        const double q = std::sqrt(x * x + y * y) - 0.6;
        return 0.25 - std::sqrt(q * q + z * z);
    });
    auto m = iso_at(f, 0.0).get<TriangleMesh>("mesh");
    const Topology t = topology(*m);
    EXPECT_TRUE(t.closed());
    EXPECT_EQ(t.euler(), 0);
    EXPECT_GT(volume(*m), 0);
}

TEST(Isosurface, TwoSpheresTouchingAtAGridPointAreClosed) {
    // Radius 5 cells, centres 10 cells apart: both surfaces pass exactly through sample (15, 10, 10).
    auto f = make_field({31, 21, 21}, [](auto i, auto j, auto k) {
        auto d = [&](double cx) {
            return 5.0 - std::sqrt((double(i) - cx) * (double(i) - cx) + (double(j) - 10) * (double(j) - 10) +
                                   (double(k) - 10) * (double(k) - 10));
        };
        return std::max(d(10), d(20));
    });
    ASSERT_EQ(f->value(15, 10, 10), 0.0);
    auto m = iso_at(f, 0.0).get<TriangleMesh>("mesh");
    const Topology t = topology(*m);
    EXPECT_TRUE(t.closed()) << t.boundary_edges << " " << t.nonmanifold_edges << " " << t.misoriented_edges;
    EXPECT_EQ(t.euler(), 2);  // the touching sample counts as inside: one surface through a thin neck
    EXPECT_EQ(duplicate_positions(*m), 0u);
    EXPECT_GT(min_triangle_area(*m), 0.0);
}

// Corner values of a 2 x 2 x 2 (or wider) block placed inside a grid padded with "below".
std::shared_ptr<const ScalarField3D> padded(Dims3 block, const std::vector<double>& v, double pad = -1) {
    return make_field({block[0] + 2, block[1] + 2, block[2] + 2}, [&](auto i, auto j, auto k) {
        if (i == 0 || j == 0 || k == 0 || i > block[0] || j > block[1] || k > block[2]) return pad;
        return v[((i - 1) * block[1] + (j - 1)) * block[2] + (k - 1)];
    });
}

TEST(Isosurface, EverySignPatternOfACubeGivesAClosedSurface) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> mag(0.1, 1.0);
    for (unsigned pattern = 0; pattern < 256; ++pattern) {
        std::vector<double> v(8);
        for (unsigned c = 0; c < 8; ++c) v[c] = ((pattern >> c) & 1 ? 1 : -1) * mag(rng);
        auto m = iso_at(padded({2, 2, 2}, v), 0.0).get<TriangleMesh>("mesh");
        const Topology t = topology(*m);
        EXPECT_TRUE(t.closed()) << "pattern " << pattern;
        EXPECT_EQ(t.euler() % 2, 0) << "pattern " << pattern;
        EXPECT_EQ(pattern == 0, m->triangles.empty());
        EXPECT_GT(volume(*m), pattern == 0 ? -1e-12 : 0.0) << "pattern " << pattern;
    }
}

TEST(Isosurface, FaceAmbiguousPairsOfCubesAreClosed) {
    // Every pattern of two cubes sharing a face (3 x 2 x 2 samples): the shared face's ambiguous
    // diagonal configurations included, with values of either magnitude on each side.
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> mag(0.05, 1.0);
    std::size_t failures = 0;
    for (unsigned pattern = 0; pattern < 4096; ++pattern) {
        std::vector<double> v(12);
        for (unsigned c = 0; c < 12; ++c) v[c] = ((pattern >> c) & 1 ? 1 : -1) * mag(rng);
        auto m = iso_at(padded({3, 2, 2}, v), 0.0).get<TriangleMesh>("mesh");
        const Topology t = topology(*m);
        if (!t.closed() || t.euler() % 2 != 0) ++failures;
    }
    EXPECT_EQ(failures, 0u);
}

TEST(Isosurface, IsoEqualToGridValuesMakesNoCracksOrDuplicates) {
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> val(-1, 1);
    for (int trial = 0; trial < 50; ++trial) {
        std::vector<double> v(4 * 4 * 4);
        for (auto& x : v) x = val(rng);
        auto m = iso_at(padded({4, 4, 4}, v), 0.0).get<TriangleMesh>("mesh");  // many samples == iso
        const Topology t = topology(*m);
        EXPECT_TRUE(t.closed()) << trial;
        EXPECT_EQ(duplicate_positions(*m), 0u) << trial;
        if (!m->triangles.empty()) {
            EXPECT_GT(min_triangle_area(*m), 0.0) << trial;
        }
    }
    // A plane through samples: f = i - 2, iso 0, is cut exactly at i = 2 without duplicates.
    auto plane = make_field({5, 3, 3}, [](auto i, auto, auto) { return double(i) - 2; });
    auto m = iso_at(plane, 0.0).get<TriangleMesh>("mesh");
    EXPECT_FALSE(m->triangles.empty());
    EXPECT_EQ(duplicate_positions(*m), 0u);
    for (const auto& p : m->vertices) EXPECT_NEAR(p[0], 2.0, 2e-3);
}

TEST(Isosurface, ConstantFieldGivesAnEmptyMesh) {
    auto f = make_field({4, 4, 4}, [](auto, auto, auto) { return 3.0; });
    for (double v : {3.0, 1.0}) {
        NodeRun run = iso_at(f, v);
        EXPECT_TRUE(run.get<TriangleMesh>("mesh")->triangles.empty());
        EXPECT_TRUE(run.get<TriangleMesh>("mesh")->vertices.empty());
        EXPECT_EQ(run.number("triangle_count"), 0.0);
    }
    NodeRun a = iso(f);  // auto: 1.5, outside the data range [3, 3]
    EXPECT_EQ(a.number("iso_value"), 1.5);
    EXPECT_TRUE(a.get<TriangleMesh>("mesh")->triangles.empty());
    ASSERT_EQ(a.warnings.size(), 1u);
    EXPECT_NE(a.warnings[0].find("outside the data range"), std::string::npos) << a.warnings[0];
}

TEST(Isosurface, NaNCellsAreSkippedWithOneWarning) {
    const double h = 1.0 / 15;
    Grid3 g{{32, 32, 32}, {h, h, h}, {-1, -1, -1}};
    auto clean = sampled(g.dims, g.spacing, g.origin, ball(0.6));
    std::vector<double> v(g.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = clean->value(i);
    v[g.index(16, 16, 24)] = kNaN;  // just outside the surface (radius 9 cells)
    auto f = std::make_shared<const ScalarField3D>(g, std::move(v), "rho", "C/m^3");
    NodeRun run = iso_at(f, 0.0);
    ASSERT_EQ(run.warnings.size(), 1u);
    EXPECT_NE(run.warnings[0].find("skipped 8 cells"), std::string::npos) << run.warnings[0];
    auto m = run.get<TriangleMesh>("mesh");
    const Topology t = topology(*m);
    EXPECT_GT(t.boundary_edges, 0u);  // a hole where the cells were skipped
    EXPECT_EQ(t.nonmanifold_edges + t.misoriented_edges + t.degenerate, 0u);
    std::vector<bool> used(m->vertices.size());
    for (const auto& tri : m->triangles)
        for (auto i : tri) used[i] = true;
    EXPECT_EQ(std::count(used.begin(), used.end(), false), 0);  // no orphan vertices
    EXPECT_LT(m->triangles.size(), iso_at(clean, 0.0).get<TriangleMesh>("mesh")->triangles.size());
}

TEST(Isosurface, TwoByTwoByTwoGrid) {
    // Only corner (1, 0, 0) above: it lies in 2 of the 6 tetrahedra; 4 crossed edges, 2 triangles.
    auto f = make_field({2, 2, 2}, [](auto i, auto j, auto k) { return i == 1 && j == 0 && k == 0 ? 1.0 : -1.0; },
                        {2, 2, 2});
    auto m = iso_at(f, 0.0).get<TriangleMesh>("mesh");
    EXPECT_EQ(m->vertices.size(), 4u);
    EXPECT_EQ(m->triangles.size(), 2u);
    const Topology t = topology(*m);
    EXPECT_EQ(t.degenerate + t.misoriented_edges + t.nonmanifold_edges, 0u);
    std::set<std::array<float, 3>> expected{{1, 0, 0}, {2, 1, 0}, {2, 0, 1}, {2, 1, 1}};  // edge midpoints
    const std::set<std::array<float, 3>> got(m->vertices.begin(), m->vertices.end());
    EXPECT_EQ(got, expected);
    for (const auto& n : m->normals) EXPECT_LT(n[0], 0);  // towards lower values, away from the corner
    auto all = make_field({2, 2, 2}, [](auto, auto, auto) { return 1.0; });
    EXPECT_TRUE(iso_at(all, 0.5).get<TriangleMesh>("mesh")->triangles.empty());
}

TEST(Isosurface, AnisotropicSpacingAndOriginGiveMetres) {
    // f = 2x + y - z sampled on spacing (0.5, 1, 2) from origin (1, -3, 2): a plane; every vertex on it.
    const Vec3 sp{0.5, 1, 2}, org{1, -3, 2};
    auto plane = [](double x, double y, double z) { return 2 * x + y - z; };
    auto f = sampled({9, 7, 5}, sp, org, plane);
    auto m = iso_at(f, 1.3).get<TriangleMesh>("mesh");  // between the (integer) samples
    ASSERT_FALSE(m->triangles.empty());
    const double len = std::sqrt(6.0);
    for (std::size_t i = 0; i < m->vertices.size(); ++i) {
        const auto& p = m->vertices[i];
        EXPECT_NEAR(plane(p[0], p[1], p[2]), 1.3, 1e-5);
        EXPECT_GE(p[0], 1 - 1e-6);
        EXPECT_LE(p[0], 1 + 8 * 0.5 + 1e-6);
        EXPECT_GE(p[2], 2 - 1e-6);
        EXPECT_LE(p[2], 2 + 4 * 2 + 1e-6);
        EXPECT_NEAR(m->normals[i][0], -2 / len, 1e-5);  // -grad f / |grad f|
        EXPECT_NEAR(m->normals[i][1], -1 / len, 1e-5);
        EXPECT_NEAR(m->normals[i][2], 1 / len, 1e-5);
    }
    // An ellipsoid on anisotropic cells still closes and holds its volume.
    auto e = sampled({41, 31, 21}, {0.05, 0.1, 0.2}, {-1, -1.5, -2}, [](double x, double y, double z) {
        return 1 - std::sqrt(x * x / 0.64 + y * y / 1.44 + z * z / 2.56);
    });
    auto me = iso_at(e, 0.0).get<TriangleMesh>("mesh");
    const Topology t = topology(*me);
    EXPECT_TRUE(t.closed());
    EXPECT_EQ(t.euler(), 2);
    EXPECT_NEAR(volume(*me) / (4.0 / 3 * std::numbers::pi * 0.8 * 1.2 * 1.6), 1.0, 0.02);
}

std::shared_ptr<const ScalarField3D> to_float32(const ScalarField3D& f) {
    std::vector<float> v(f.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<float>(f.value(i));
    return std::make_shared<const ScalarField3D>(f.grid(), std::move(v), f.name(), f.unit());
}

TEST(Isosurface, Float32AndFloat64Agree) {
    const double h = 2.0 / 31;
    auto f64 = sampled({32, 32, 32}, {h, h, h}, {-1, -1, -1}, ball(0.55, {0.01, 0.02, 0.03}));
    auto f32 = to_float32(*f64);
    auto a = iso_at(f64, 0.0).get<TriangleMesh>("mesh");
    auto b = iso_at(f32, 0.0).get<TriangleMesh>("mesh");
    ASSERT_EQ(a->triangles, b->triangles);
    ASSERT_EQ(a->vertices.size(), b->vertices.size());
    for (std::size_t i = 0; i < a->vertices.size(); ++i)
        for (std::size_t c = 0; c < 3; ++c) EXPECT_NEAR(a->vertices[i][c], b->vertices[i][c], 1e-5);
    EXPECT_TRUE(topology(*b).closed());
}

TEST(Isosurface, StrideTwoGivesACoarserClosedMeshCloseToTheFullOne) {
    const double h = 2.0 / 64;
    auto f = sampled({65, 65, 65}, {h, h, h}, {-1, -1, -1}, ball(0.7));
    auto full = iso_at(f, 0.0).get<TriangleMesh>("mesh");
    auto coarse = iso_at(f, 0.0, {{"stride", std::int64_t{2}}}).get<TriangleMesh>("mesh");
    const Topology t = topology(*coarse);
    EXPECT_TRUE(t.closed());
    EXPECT_EQ(t.euler(), 2);
    EXPECT_LT(coarse->triangles.size(), full->triangles.size() / 3);
    EXPECT_NEAR(volume(*coarse) / volume(*full), 1.0, 0.01);
    for (const auto& p : coarse->vertices)  // on the sphere to within a coarse cell's chord error
        EXPECT_NEAR(std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]), 0.7, 0.01);
}

TEST(Isosurface, DeterministicForAnyThreadCount) {
    auto f = sphere64();
    NodeRun one, two;
    tbb::task_arena(1).execute([&] { one = iso_at(f, 0.0); });
    tbb::task_arena(2).execute([&] { two = iso_at(f, 0.0); });
    auto a = one.get<TriangleMesh>("mesh"), b = two.get<TriangleMesh>("mesh");
    EXPECT_EQ(a->vertices, b->vertices);
    EXPECT_EQ(a->triangles, b->triangles);
    EXPECT_EQ(a->normals, b->normals);
}

TEST(Isosurface, ColorFieldIsSampledAtTheVertices) {
    const double h = 2.0 / 31;
    Grid3 g{{32, 32, 32}, {h, h, h}, {-1, -1, -1}};
    auto f = sampled(g.dims, g.spacing, g.origin, ball(0.6));
    std::vector<double> x(g.size());
    for (std::size_t i = 0; i < 32; ++i)
        for (std::size_t j = 0; j < 32; ++j)
            for (std::size_t k = 0; k < 32; ++k) x[g.index(i, j, k)] = 3 * (-1 + h * i) - (-1 + h * k);
    auto color = std::make_shared<const ScalarField3D>(g, std::move(x), "phi", "V");
    for (std::int64_t stride : {1, 2}) {
        auto m = iso(f, {{"mode", kValueMode}, {"stride", stride}}, {{"color_field", color}}).get<TriangleMesh>("mesh");
        ASSERT_TRUE(m->vertex_scalars.count("phi"));
        EXPECT_FALSE(m->vertex_scalars.count("value"));
        const auto& s = m->vertex_scalars.at("phi");
        ASSERT_EQ(s.size(), m->vertices.size());
        for (std::size_t i = 0; i < s.size(); ++i)  // trilinear is exact on a linear field
            EXPECT_NEAR(s[i], 3 * m->vertices[i][0] - m->vertices[i][2], 1e-5);
    }
    auto other = make_field({4, 4, 4}, [](auto, auto, auto) { return 0.0; });
    const std::string text = error_of([&] { iso(f, {}, {{"color_field", other}}); }, ErrorCode::BadInput);
    EXPECT_NE(text.find("color_field"), std::string::npos) << text;
}

TEST(Isosurface, AutoValueIsHalfThe99thPercentileWithTheTailsSign) {
    // 1000 samples: 980 at 0, 20 at -10 (the top 2% tail is negative): auto = -5.
    auto f = make_field({10, 10, 10}, [](auto i, auto j, auto) { return i == 3 && j < 2 ? -10.0 : 0.0; });
    NodeRun run = iso(f);
    EXPECT_NEAR(run.number("iso_value"), -5.0, 10.0 / 4096);
    EXPECT_TRUE(run.warnings.empty());
    // The surface encloses the samples >= iso (everything but the negative slab): normals point into it.
    EXPECT_FALSE(run.get<TriangleMesh>("mesh")->triangles.empty());
    auto p = make_field({10, 10, 10}, [](auto i, auto j, auto) { return i == 3 && j < 2 ? 10.0 : 0.0; });
    EXPECT_NEAR(iso(p).number("iso_value"), 5.0, 10.0 / 4096);
    // Normals and "value" can be left out / are the iso.
    auto m = iso(p, {{"compute_normals", false}}).get<TriangleMesh>("mesh");
    EXPECT_TRUE(m->normals.empty());
    for (float s : m->vertex_scalars.at("value")) EXPECT_NEAR(s, 5.0, 0.01);
}

TEST(Isosurface, StopsWhenCancelled) {
    const double h = 2.0 / 95;
    auto f = sampled({96, 96, 96}, {h, h, h}, {-1, -1, -1}, ball(0.7));
    EXPECT_TRUE(stops_when_cancelled("Isosurface", {{"field", f}}, {}, 0.0));
    EXPECT_TRUE(stops_when_cancelled("Isosurface", {{"field", f}}, {}, 0.3));
}

}  // namespace
}  // namespace pf::test
