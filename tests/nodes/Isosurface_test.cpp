#include <gtest/gtest.h>

#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <bit>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <utility>

#include "kernels/isosurface/marching_cubes.hpp"
#include "kernels/isosurface/marching_cubes_table.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/field_math.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace isosurface_test {

namespace mc = kernels::mc;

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

// The tests of the surface's properties run for both methods.
class IsosurfaceMethod : public ::testing::TestWithParam<const char*> {
protected:
    std::string method() const { return GetParam(); }
    bool cubes() const { return method() == "cubes"; }
    NodeRun at(std::shared_ptr<const ScalarField3D> f, double value, std::map<std::string, Value> params = {}) const {
        params["method"] = method();
        return iso_at(std::move(f), value, std::move(params));
    }
};

INSTANTIATE_TEST_SUITE_P(Isosurface, IsosurfaceMethod, ::testing::Values("cubes", "tetrahedra"),
                         [](const auto& p) { return std::string(p.param); });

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
    std::vector<std::uint64_t> undirected, directed;  // sorted, not a map: the wakefield's mesh is large
    undirected.reserve(3 * t.f), directed.reserve(3 * t.f);
    for (const auto& tri : m.triangles) {
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) ++t.degenerate;
        for (int s = 0; s < 3; ++s) {
            const std::uint64_t a = tri[std::size_t(s)], b = tri[std::size_t((s + 1) % 3)];
            undirected.push_back(std::min(a, b) << 32 | std::max(a, b));
            directed.push_back(a << 32 | b);
        }
    }
    std::sort(undirected.begin(), undirected.end());
    std::sort(directed.begin(), directed.end());
    for (std::size_t i = 1; i < directed.size(); ++i)
        if (directed[i] == directed[i - 1]) ++t.misoriented_edges;
    for (std::size_t i = 0; i < undirected.size();) {
        std::size_t j = i;
        while (j < undirected.size() && undirected[j] == undirected[i]) ++j;
        ++t.e;
        if (j - i == 1) ++t.boundary_edges;
        if (j - i > 2) ++t.nonmanifold_edges;
        i = j;
    }
    return t;
}

using P = std::array<double, 3>;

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

TEST_P(IsosurfaceMethod, SphereIsClosedWithTheRightAreaVolumeAndNormals) {
    NodeRun run = at(sphere64(), 0.0);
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

TEST_P(IsosurfaceMethod, TorusHasEulerCharacteristicZero) {
    const double h = 2.0 / 47;
    auto f = sampled({48, 48, 48}, {h, h, h}, {-1, -1, -1}, [](double x, double y, double z) {
        const double q = std::sqrt(x * x + y * y) - 0.6;
        return 0.25 - std::sqrt(q * q + z * z);
    });
    auto m = at(f, 0.0).get<TriangleMesh>("mesh");
    const Topology t = topology(*m);
    EXPECT_TRUE(t.closed());
    EXPECT_EQ(t.euler(), 0);
    EXPECT_GT(volume(*m), 0);
}

TEST_P(IsosurfaceMethod, TwoSpheresTouchingAtAGridPointAreClosed) {
    // Radius 5 cells, centres 10 cells apart: both surfaces pass exactly through sample (15, 10, 10).
    auto f = make_field({31, 21, 21}, [](auto i, auto j, auto k) {
        auto d = [&](double cx) {
            return 5.0 - std::sqrt((double(i) - cx) * (double(i) - cx) + (double(j) - 10) * (double(j) - 10) +
                                   (double(k) - 10) * (double(k) - 10));
        };
        return std::max(d(10), d(20));
    });
    ASSERT_EQ(f->value(15, 10, 10), 0.0);
    auto m = at(f, 0.0).get<TriangleMesh>("mesh");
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

// A magnitude in [0.03, 1], log-uniform: the products that the face decider compares then fall
// on either side often.
double magnitude(std::mt19937& rng) { return std::pow(10.0, std::uniform_real_distribution<double>(-1.5, 0.0)(rng)); }

TEST_P(IsosurfaceMethod, EverySignPatternOfACubeGivesAClosedSurface) {
    // Every pattern, 24 draws of the magnitudes each: every ambiguous face of every pattern is
    // decided both ways among them (checked), so the table's entries are all exercised.
    std::mt19937 rng(7);
    const mc::CubeTable& table = mc::cube_table();
    std::array<std::array<unsigned, 6>, 256> ways{};  // bit 0: saddle outside seen, bit 1: inside
    for (unsigned pattern = 0; pattern < 256; ++pattern)
        for (int draw = 0; draw < 24; ++draw) {
            std::vector<double> v(8);
            for (unsigned c = 0; c < 8; ++c) v[c] = ((pattern >> c) & 1 ? 1 : -1) * magnitude(rng);
            // padded() orders samples x-major: corner c = bx + 2 by + 4 bz is v[4 bx + 2 by + bz].
            auto corner = [&](unsigned c) { return v[4 * (c & 1) + ((c >> 1) & 1) * 2 + (c >> 2)]; };
            unsigned cube = 0;
            for (unsigned c = 0; c < 8; ++c) cube |= unsigned(corner(c) >= 0) << c;
            for (std::size_t f = 0; f < 6; ++f)
                if ((table.ambiguous[cube] >> f) & 1) {
                    const auto& q = mc::kFaceCorners[f];
                    ways[cube][f] |= 1u << mc::saddle_inside(corner(q[0]), corner(q[1]), corner(q[2]), corner(q[3]));
                }
            auto m = at(padded({2, 2, 2}, v), 0.0).get<TriangleMesh>("mesh");
            const Topology t = topology(*m);
            ASSERT_TRUE(t.closed()) << "pattern " << pattern << " draw " << draw << ": " << t.boundary_edges << " "
                                    << t.nonmanifold_edges << " " << t.misoriented_edges << " " << t.degenerate;
            EXPECT_EQ(t.euler() % 2, 0) << "pattern " << pattern;
            EXPECT_EQ(cube == 0, m->triangles.empty());
            EXPECT_GT(volume(*m), cube == 0 ? -1e-12 : 0.0) << "pattern " << pattern;
        }
    for (unsigned pattern = 0; pattern < 256; ++pattern)
        for (std::size_t f = 0; f < 6; ++f)
            EXPECT_EQ(ways[pattern][f], (table.ambiguous[pattern] >> f) & 1 ? 3u : 0u) << pattern << " " << f;
}

TEST_P(IsosurfaceMethod, FaceAmbiguousPairsOfCubesAreClosed) {
    // Every pattern of two cubes sharing a face (3 x 2 x 2 samples): the shared face's ambiguous
    // diagonal configurations included, with values of either magnitude on each side; 3 seeds.
    std::size_t failures = 0, ambiguous_shared = 0;
    for (unsigned seed : {11u, 12u, 13u}) {
        std::mt19937 rng(seed);
        for (unsigned pattern = 0; pattern < 4096; ++pattern) {
            std::vector<double> v(12);
            for (unsigned c = 0; c < 12; ++c) v[c] = ((pattern >> c) & 1 ? 1 : -1) * magnitude(rng);
            const unsigned shared = (pattern >> 4) & 15;  // the samples at x = 1
            if (shared == 0b1001 || shared == 0b0110) ++ambiguous_shared;
            auto m = at(padded({3, 2, 2}, v), 0.0).get<TriangleMesh>("mesh");
            const Topology t = topology(*m);
            if (!t.closed() || t.euler() % 2 != 0) ++failures;
        }
    }
    EXPECT_EQ(failures, 0u);
    EXPECT_EQ(ambiguous_shared, 3u * 2 * 256);
}

TEST_P(IsosurfaceMethod, IsoEqualToGridValuesMakesNoCracksOrDuplicates) {
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> val(-1, 1);
    for (int trial = 0; trial < 50; ++trial) {
        std::vector<double> v(4 * 4 * 4);
        for (auto& x : v) x = val(rng);
        auto m = at(padded({4, 4, 4}, v), 0.0).get<TriangleMesh>("mesh");  // many samples == iso
        const Topology t = topology(*m);
        EXPECT_TRUE(t.closed()) << trial;
        EXPECT_EQ(duplicate_positions(*m), 0u) << trial;
        if (!m->triangles.empty()) {
            EXPECT_GT(min_triangle_area(*m), 0.0) << trial;
        }
    }
    // A plane through samples: f = i - 2, iso 0, is cut exactly at i = 2 without duplicates.
    auto plane = make_field({5, 3, 3}, [](auto i, auto, auto) { return double(i) - 2; });
    auto m = at(plane, 0.0).get<TriangleMesh>("mesh");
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

TEST_P(IsosurfaceMethod, NaNCellsAreSkippedWithOneWarning) {
    const double h = 1.0 / 15;
    Grid3 g{{32, 32, 32}, {h, h, h}, {-1, -1, -1}};
    auto clean = sampled(g.dims, g.spacing, g.origin, ball(0.6));
    std::vector<double> v(g.size());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = clean->value(i);
    v[g.index(16, 16, 24)] = kNaN;  // just outside the surface (radius 9 cells)
    auto f = std::make_shared<const ScalarField3D>(g, std::move(v), "rho", "C/m^3");
    NodeRun run = at(f, 0.0);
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
    EXPECT_LT(m->triangles.size(), at(clean, 0.0).get<TriangleMesh>("mesh")->triangles.size());
}

TEST_P(IsosurfaceMethod, TwoByTwoByTwoGrid) {
    // Only corner (1, 0, 0) above. Cubes: its 3 edges, one triangle. Tetrahedra: it lies in 2 of
    // the 6, which cross 4 edges (the 3 and the face diagonal to (1, 1, 1)): 2 triangles.
    auto f = make_field({2, 2, 2}, [](auto i, auto j, auto k) { return i == 1 && j == 0 && k == 0 ? 1.0 : -1.0; },
                        {2, 2, 2});
    auto m = at(f, 0.0).get<TriangleMesh>("mesh");
    EXPECT_EQ(m->vertices.size(), cubes() ? 3u : 4u);
    EXPECT_EQ(m->triangles.size(), cubes() ? 1u : 2u);
    const Topology t = topology(*m);
    EXPECT_EQ(t.degenerate + t.misoriented_edges + t.nonmanifold_edges, 0u);
    std::set<std::array<float, 3>> expected{{1, 0, 0}, {2, 1, 0}, {2, 0, 1}};  // edge midpoints
    if (!cubes()) expected.insert({2, 1, 1});
    const std::set<std::array<float, 3>> got(m->vertices.begin(), m->vertices.end());
    EXPECT_EQ(got, expected);
    for (const auto& n : m->normals) EXPECT_LT(n[0], 0);  // towards lower values, away from the corner
    auto all = make_field({2, 2, 2}, [](auto, auto, auto) { return 1.0; });
    EXPECT_TRUE(at(all, 0.5).get<TriangleMesh>("mesh")->triangles.empty());
}

TEST_P(IsosurfaceMethod, AnisotropicSpacingAndOriginGiveMetres) {
    // f = 2x + y - z sampled on spacing (0.5, 1, 2) from origin (1, -3, 2): a plane; every vertex on it.
    const Vec3 sp{0.5, 1, 2}, org{1, -3, 2};
    auto plane = [](double x, double y, double z) { return 2 * x + y - z; };
    auto f = sampled({9, 7, 5}, sp, org, plane);
    auto m = at(f, 1.3).get<TriangleMesh>("mesh");  // between the (integer) samples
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
    auto me = at(e, 0.0).get<TriangleMesh>("mesh");
    const Topology t = topology(*me);
    EXPECT_TRUE(t.closed());
    EXPECT_EQ(t.euler(), 2);
    EXPECT_NEAR(volume(*me) / (4.0 / 3 * std::numbers::pi * 0.8 * 1.2 * 1.6), 1.0, 0.02);
}

TEST_P(IsosurfaceMethod, Float32AndFloat64Agree) {
    const double h = 2.0 / 31;
    auto f64 = sampled({32, 32, 32}, {h, h, h}, {-1, -1, -1}, ball(0.55, {0.01, 0.02, 0.03}));
    auto f32 = to_float32(*f64);
    auto a = at(f64, 0.0).get<TriangleMesh>("mesh");
    auto b = at(f32, 0.0).get<TriangleMesh>("mesh");
    ASSERT_EQ(a->triangles, b->triangles);
    ASSERT_EQ(a->vertices.size(), b->vertices.size());
    for (std::size_t i = 0; i < a->vertices.size(); ++i)
        for (std::size_t c = 0; c < 3; ++c) EXPECT_NEAR(a->vertices[i][c], b->vertices[i][c], 1e-5);
    EXPECT_TRUE(topology(*b).closed());
}

TEST_P(IsosurfaceMethod, StrideTwoGivesACoarserClosedMeshCloseToTheFullOne) {
    const double h = 2.0 / 64;
    auto f = sampled({65, 65, 65}, {h, h, h}, {-1, -1, -1}, ball(0.7));
    auto full = at(f, 0.0).get<TriangleMesh>("mesh");
    auto coarse = at(f, 0.0, {{"stride", std::int64_t{2}}}).get<TriangleMesh>("mesh");
    const Topology t = topology(*coarse);
    EXPECT_TRUE(t.closed());
    EXPECT_EQ(t.euler(), 2);
    EXPECT_LT(coarse->triangles.size(), full->triangles.size() / 3);
    EXPECT_NEAR(volume(*coarse) / volume(*full), 1.0, 0.01);
    for (const auto& p : coarse->vertices)  // on the sphere to within a coarse cell's chord error
        EXPECT_NEAR(std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]), 0.7, 0.01);
}

TEST_P(IsosurfaceMethod, DeterministicForAnyThreadCount) {
    auto f = sphere64();
    NodeRun one, two;
    tbb::task_arena(1).execute([&] { one = at(f, 0.0); });
    tbb::task_arena(2).execute([&] { two = at(f, 0.0); });
    auto a = one.get<TriangleMesh>("mesh"), b = two.get<TriangleMesh>("mesh");
    EXPECT_EQ(a->vertices, b->vertices);
    EXPECT_EQ(a->triangles, b->triangles);
    EXPECT_EQ(a->normals, b->normals);
}

TEST_P(IsosurfaceMethod, ColorFieldIsSampledAtTheVertices) {
    const double h = 2.0 / 31;
    Grid3 g{{32, 32, 32}, {h, h, h}, {-1, -1, -1}};
    auto f = sampled(g.dims, g.spacing, g.origin, ball(0.6));
    std::vector<double> x(g.size());
    for (std::size_t i = 0; i < 32; ++i)
        for (std::size_t j = 0; j < 32; ++j)
            for (std::size_t k = 0; k < 32; ++k) x[g.index(i, j, k)] = 3 * (-1 + h * i) - (-1 + h * k);
    auto color = std::make_shared<const ScalarField3D>(g, std::move(x), "phi", "V");
    for (std::int64_t stride : {1, 2}) {
        auto m = iso(f, {{"mode", kValueMode}, {"stride", stride}, {"method", method()}}, {{"colour_field", color}})
                     .get<TriangleMesh>("mesh");
        ASSERT_TRUE(m->vertex_scalars.count("phi"));
        EXPECT_FALSE(m->vertex_scalars.count("value"));
        const auto& s = m->vertex_scalars.at("phi");
        ASSERT_EQ(s.size(), m->vertices.size());
        for (std::size_t i = 0; i < s.size(); ++i)  // trilinear is exact on a linear field
            EXPECT_NEAR(s[i], 3 * m->vertices[i][0] - m->vertices[i][2], 1e-5);
    }
    auto other = make_field({4, 4, 4}, [](auto, auto, auto) { return 0.0; });
    const std::string text = error_of([&] { iso(f, {}, {{"colour_field", other}}); }, ErrorCode::BadInput);
    EXPECT_NE(text.find("colour_field"), std::string::npos) << text;
}

// A gyroid sampled at about 4 samples per period: saddles everywhere, so many ambiguous faces;
// the grid's outer samples are set below the range to close the surface.
std::shared_ptr<const ScalarField3D> gyroid() {
    const std::size_t n = 26;
    return make_field({n, n, n}, [&](auto i, auto j, auto k) {
        if (i == 0 || j == 0 || k == 0 || i == n - 1 || j == n - 1 || k == n - 1) return -2.0;
        const double x = 1.6 * double(i), y = 1.6 * double(j), z = 1.6 * double(k);
        return std::sin(x) * std::cos(y) + std::sin(y) * std::cos(z) + std::sin(z) * std::cos(x);
    });
}

TEST_P(IsosurfaceMethod, GyroidWithManyAmbiguousFacesIsClosedAndOnTheIso) {
    auto f = gyroid();
    const mc::CubeTable& table = mc::cube_table();
    std::size_t ambiguous = 0;  // cells with an ambiguous face at iso 0.1
    for (std::size_t i = 0; i + 1 < 26; ++i)
        for (std::size_t j = 0; j + 1 < 26; ++j)
            for (std::size_t k = 0; k + 1 < 26; ++k) {
                unsigned cube = 0;
                for (unsigned c = 0; c < 8; ++c)
                    cube |= unsigned(f->value(i + (c & 1), j + ((c >> 1) & 1), k + (c >> 2)) >= 0.1) << c;
                ambiguous += table.ambiguous[cube] != 0;
            }
    EXPECT_GT(ambiguous, 500u);
    // The field itself as the colour: each vertex's trilinear sample is the iso, to the 1e-3 of an
    // edge that vertices keep from the samples.
    NodeRun run = iso(f, {{"mode", kValueMode}, {"value", 0.1}, {"method", method()}}, {{"colour_field", f}});
    auto m = run.get<TriangleMesh>("mesh");
    const Topology t = topology(*m);
    EXPECT_TRUE(t.closed()) << t.boundary_edges << " " << t.nonmanifold_edges << " " << t.misoriented_edges;
    EXPECT_EQ(t.euler() % 2, 0);
    EXPECT_GT(m->triangles.size(), 10000u);
    EXPECT_GT(min_triangle_area(*m), 0.0);
    EXPECT_EQ(duplicate_positions(*m), 0u);
    // (Tetrahedra put vertices on face and cube diagonals, on the piecewise-linear interpolant's
    // surface, which along a diagonal is not the trilinear one: not checked for them.)
    if (!cubes()) return;
    double worst = 0;
    ASSERT_EQ(m->vertex_scalars.size(), 1u);
    for (float s : m->vertex_scalars.begin()->second) worst = std::max(worst, std::abs(double(s) - 0.1));
    EXPECT_LT(worst, 4e-3);
}

TEST(Isosurface, CubesVertexValuesOnASphereAreTheIso) {  // (why not tetrahedra: see the gyroid)
    auto f = sphere64();
    NodeRun run = iso(f, {{"mode", kValueMode}, {"value", 0.05}}, {{"colour_field", f}});
    auto m = run.get<TriangleMesh>("mesh");
    double worst = 0;
    ASSERT_EQ(m->vertex_scalars.size(), 1u);
    for (float s : m->vertex_scalars.begin()->second) worst = std::max(worst, std::abs(double(s) - 0.05));
    EXPECT_LT(worst, 1e-3 * 2.0 / 63 * std::sqrt(3.0) + 1e-6);  // the clamp, times |f| change over an edge
}

TEST(MarchingCubes, EveryTableEntryIsClosedLoopsOfItsCrossings) {
    // Per entry: each crossed edge's vertex has one way in and one way out along the entry's
    // boundary, boundary segments lie on a face, inner edges are used once each way, k - 2
    // triangles per loop of k.
    const mc::CubeTable& table = mc::cube_table();
    std::size_t entries = 0;
    for (unsigned pattern = 0; pattern < 256; ++pattern) {
        const int n_amb = std::popcount(unsigned(table.ambiguous[pattern]));
        for (unsigned bits = 0; bits < (1u << n_amb); ++bits, ++entries) {
            const std::size_t e = table.first[pattern] + bits;
            std::map<std::pair<int, int>, int> uses;
            for (std::size_t t = table.begin[e]; t < table.begin[e + 1]; t += 3)
                for (std::size_t s = 0; s < 3; ++s)
                    ++uses[{table.edges[t + s], table.edges[t + (s + 1) % 3]}];
            std::array<int, 12> in{}, out{};
            for (const auto& [d, n] : uses) {
                ASSERT_EQ(n, 1) << pattern;
                if (uses.count({d.second, d.first})) continue;  // inner
                ++out[std::size_t(d.first)], ++in[std::size_t(d.second)];
                bool on_face = false;
                for (const auto& q : mc::kFaceCorners) {
                    auto on = [&](int edge) {
                        const int lo = mc::kEdgeLo[std::size_t(edge)], hi = lo + mc::kEdgeDir[std::size_t(edge)];
                        return std::count(q.begin(), q.end(), lo) + std::count(q.begin(), q.end(), hi) == 2;
                    };
                    on_face = on_face || (on(d.first) && on(d.second));
                }
                EXPECT_TRUE(on_face) << pattern << " " << d.first << " " << d.second;
            }
            int crossings = 0;
            for (std::size_t edge = 0; edge < 12; ++edge) {
                const int lo = mc::kEdgeLo[edge];
                const bool crossed = ((pattern >> lo) & 1) != ((pattern >> (lo + mc::kEdgeDir[edge])) & 1);
                crossings += crossed;
                EXPECT_EQ(in[edge], crossed ? 1 : 0) << pattern << " " << edge;
                EXPECT_EQ(out[edge], crossed ? 1 : 0) << pattern << " " << edge;
            }
            EXPECT_LE((table.begin[e + 1] - table.begin[e]) / 3, std::size_t(std::max(crossings - 2, 0)));
        }
    }
    EXPECT_EQ(entries + 1, table.begin.size());
    EXPECT_LE(table.max_triangles, 10u);
}

// The built-in wakefield at the electron sheath (bench/isosurface.cpp's case): cubes give under
// 40% of the tetrahedra's triangles (flying edges: 319,268 against 953,136), closed and 2-manifold
// but where the sheath meets the grid's faces.
TEST(Isosurface, WakefieldSheathByCubesIsAThirdOfTheTetrahedraAndClosed) {
    const ScalarField3D f = kernels::wakefield_rho(kernels::WakefieldParams{}, Precision::Float32);
    kernels::IsosurfaceOptions opt;
    opt.iso = -1e6;
    opt.normals = false;
    kernels::IsosurfaceStats stats;
    const TriangleMesh cubes = kernels::isosurface(f, opt, {}, stats);
    opt.method = kernels::IsosurfaceMethod::Tetrahedra;
    const std::size_t tets = kernels::isosurface(f, opt, {}, stats).triangles.size();
    EXPECT_LT(double(cubes.triangles.size()) / double(tets), 0.4) << cubes.triangles.size() << " " << tets;
    EXPECT_NEAR(double(cubes.triangles.size()) / 319268.0, 1.0, 0.05);  // vtkFlyingEdges3D's count (bench)
    const Topology t = topology(cubes);
    EXPECT_EQ(t.nonmanifold_edges + t.misoriented_edges + t.degenerate, 0u);
    // Boundary edges only on the grid's faces.
    const Grid3& g = f.grid();
    auto on_grid_face = [&](std::uint32_t v) {
        for (std::size_t a = 0; a < 3; ++a) {
            const double x = (cubes.vertices[v][a] - g.origin[a]) / g.spacing[a];
            if (std::abs(x) < 1e-2 || std::abs(x - double(g.dims[a] - 1)) < 1e-2) return true;
        }
        return false;
    };
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
    for (const auto& tri : cubes.triangles)
        for (std::size_t s = 0; s < 3; ++s)
            ++uses[{std::min(tri[s], tri[(s + 1) % 3]), std::max(tri[s], tri[(s + 1) % 3])}];
    std::size_t inner_boundary = 0;
    for (const auto& [e, n] : uses)
        if (n == 1 && !(on_grid_face(e.first) && on_grid_face(e.second))) ++inner_boundary;
    EXPECT_EQ(inner_boundary, 0u) << t.boundary_edges << " boundary edges";
    RecordProperty("wakefield_cubes_triangles", std::to_string(cubes.triangles.size()));
    std::printf("wakefield sheath: cubes %zu triangles, tetrahedra %zu (%.3f), %zu boundary edges on the grid's faces\n",
                cubes.triangles.size(), tets, double(cubes.triangles.size()) / double(tets), t.boundary_edges);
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

}  // namespace isosurface_test
}  // namespace
}  // namespace pf::test
