#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <utility>

#include "kernels/alpha_shape/alpha_shape.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/field_math.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace alpha_shape_test {

using P = std::array<double, 3>;
using Cloud = std::vector<P>;

std::shared_ptr<const Particles> particles(const Cloud& c) {
    auto p = std::make_shared<Particles>();
    for (const P& x : c)
        for (std::size_t a = 0; a < 3; ++a) p->position[a].push_back(x[a]);
    return p;
}

NodeRun shape(const Cloud& c, std::map<std::string, Value> params = {}) {
    return run_node("AlphaShape", {{"points", particles(c)}}, std::move(params));
}

NodeRun shape_at(const Cloud& c, double alpha, std::map<std::string, Value> params = {}) {
    params["mode"] = std::string("value");
    params["alpha"] = alpha;
    return shape(c, std::move(params));
}

// A fixed generator for test data (no dependence on std's distributions).
struct Rng {
    std::uint64_t s;
    double uniform() {  // [0, 1)
        std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
    }
};

// n points on the sphere of radius r (Fibonacci spiral: near-uniform, exactly cospherical up to rounding).
Cloud sphere_surface(std::size_t n, double r, P c = {0, 0, 0}) {
    Cloud out;
    const double golden = std::numbers::pi * (3 - std::sqrt(5.0));
    for (std::size_t i = 0; i < n; ++i) {
        const double z = 1 - 2 * (double(i) + 0.5) / double(n), rho = std::sqrt(1 - z * z), t = golden * double(i);
        out.push_back({c[0] + r * rho * std::cos(t), c[1] + r * rho * std::sin(t), c[2] + r * z});
    }
    return out;
}

// n points uniform in the ball of radius r (rejection from the cube), plus the surface points.
Cloud ball(std::size_t n_inside, std::size_t n_surface, double r, P c = {0, 0, 0}, std::uint64_t seed = 7) {
    Cloud out = sphere_surface(n_surface, r, c);
    Rng rng{seed};
    while (out.size() < n_inside + n_surface) {
        const P x{2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1};
        if (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] < 1) out.push_back({c[0] + r * x[0], c[1] + r * x[1], c[2] + r * x[2]});
    }
    return out;
}

Cloud scaled(Cloud c, double s) {
    for (P& x : c)
        for (double& v : x) v *= s;
    return c;
}

struct Topology {
    std::size_t boundary = 0, nonmanifold = 0, misoriented = 0, degenerate = 0, edges = 0;
    bool closed() const { return boundary == 0 && nonmanifold == 0 && misoriented == 0 && degenerate == 0; }
};

// Every edge in exactly two triangles, traversed once in each direction.
Topology topology(const TriangleMesh& m) {
    Topology t;
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
    std::set<std::pair<std::uint32_t, std::uint32_t>> directed;
    for (const auto& tri : m.triangles) {
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) ++t.degenerate;
        for (std::size_t s = 0; s < 3; ++s) {
            const std::uint32_t a = tri[s], b = tri[(s + 1) % 3];
            ++uses[std::minmax(a, b)];
            if (!directed.insert({a, b}).second) ++t.misoriented;
        }
    }
    t.edges = uses.size();
    for (const auto& [e, n] : uses) {
        if (n == 1) ++t.boundary;
        if (n > 2) ++t.nonmanifold;
    }
    return t;
}

// Signed enclosed volume (divergence theorem), about centre c: > 0 when the winding is outward.
double volume(const TriangleMesh& m, P c = {0, 0, 0}) {
    double s = 0;
    for (const auto& t : m.triangles)
        s += dot(sub(vtx(m, t[0]), c), cross(sub(vtx(m, t[1]), c), sub(vtx(m, t[2]), c))) / 6;
    return s;
}

std::size_t component_count(const TriangleMesh& m) {
    const auto it = m.vertex_scalars.find("component");
    if (it == m.vertex_scalars.end()) return 0;
    std::set<float> ids(it->second.begin(), it->second.end());
    return ids.size();
}

// The triangles as sorted vertex-position triples, for comparing meshes built differently.
std::set<std::array<std::array<float, 3>, 3>> triangle_set(const TriangleMesh& m) {
    std::set<std::array<std::array<float, 3>, 3>> out;
    for (const auto& t : m.triangles) {
        std::array<std::array<float, 3>, 3> v{m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]};
        std::sort(v.begin(), v.end());
        out.insert(v);
    }
    return out;
}

const double kBallVolume = 4.0 / 3.0 * std::numbers::pi;  // of the unit ball

// Watertight: no edge used once, each edge used as often in one direction as in the other.
bool watertight(const TriangleMesh& m) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> balance;
    for (const auto& t : m.triangles)
        for (std::size_t s = 0; s < 3; ++s) {
            const std::uint32_t a = t[s], b = t[(s + 1) % 3];
            balance[std::minmax(a, b)] += a < b ? 1 : -1;
        }
    return std::all_of(balance.begin(), balance.end(), [](const auto& e) { return e.second == 0; });
}

// CGAL's optimal alpha is the smallest with one solid component and every point on or in the
// solid: for points on a sphere that solid is a thin pinched shell (watertight, not 2-manifold);
// optimal_scale 1.5 gives the closed sphere-like surface.
TEST(AlphaShape, PointsOnASphereGiveOneClosedOutwardSurfaceOfTheBallsVolume) {
    const double r = 1e-5;  // 10 um: alpha ~ 1e-10 m^2
    const Cloud c = sphere_surface(400, r);
    NodeRun opt = shape(c);
    EXPECT_TRUE(opt.warnings.empty()) << opt.warnings.front();
    EXPECT_EQ(opt.number("components"), 1);
    EXPECT_TRUE(watertight(*opt.get<TriangleMesh>("mesh")));
    EXPECT_LE(opt.number("alpha_used"), r * r * (1 + 1e-9));
    NodeRun run = shape(c, {{"optimal_scale", 1.5}});
    EXPECT_NEAR(run.number("alpha_used") / opt.number("alpha_used"), 1.5, 1e-12);
    auto m = run.get<TriangleMesh>("mesh");
    EXPECT_EQ(run.number("components"), 1);
    EXPECT_EQ(component_count(*m), 1u);
    const Topology t = topology(*m);
    EXPECT_TRUE(t.closed()) << t.boundary << " " << t.nonmanifold << " " << t.misoriented << " " << t.degenerate;
    EXPECT_EQ(m->vertices.size(), 400u);
    EXPECT_EQ(m->triangles.size(), 2 * 400u - 4);  // a triangulated sphere: F = 2V - 4
    const double v = volume(*m);
    EXPECT_GT(v, 0);  // outward winding
    EXPECT_NEAR(v / (kBallVolume * r * r * r), 1.0, 0.02);
    ASSERT_EQ(m->normals.size(), m->vertices.size());
    for (std::size_t i = 0; i < m->vertices.size(); ++i) {
        const P p = vtx(*m, std::uint32_t(i)), n{m->normals[i][0], m->normals[i][1], m->normals[i][2]};
        EXPECT_GT(dot(n, p) / std::sqrt(dot(p, p)), 0.99);  // outward, radial
    }
    EXPECT_TRUE(run.get<TriangleMesh>("mesh_1")->triangles.empty());
    NodeRun below = shape_at(c, 0.5 * r * r);  // below every tetrahedron's circumradius (about r)
    EXPECT_TRUE(below.get<TriangleMesh>("mesh")->triangles.empty());
    EXPECT_EQ(below.number("components"), 0);
    ASSERT_EQ(below.warnings.size(), 1u);
    EXPECT_NE(below.warnings[0].find("empty mesh"), std::string::npos);
}

TEST(AlphaShape, FilledBallAtTheOptimalAlphaIsOneSolidOfTheBallsVolume) {
    const Cloud c = ball(2000, 800, 1.0);
    NodeRun opt = shape(c);
    EXPECT_EQ(opt.number("components"), 1);
    EXPECT_EQ(opt.number("points_used"), 2800);
    EXPECT_TRUE(watertight(*opt.get<TriangleMesh>("mesh")));
    EXPECT_NEAR(volume(*opt.get<TriangleMesh>("mesh")) / kBallVolume, 1.0, 0.15);  // carved between the points
    NodeRun run = shape(c, {{"optimal_scale", 1.5}});
    auto m = run.get<TriangleMesh>("mesh");
    EXPECT_TRUE(topology(*m).closed());
    EXPECT_NEAR(volume(*m) / kBallVolume, 1.0, 0.02);  // the polytope of 800 surface points: ~0.99
}

// Convex: every input point lies inside or on every triangle's plane (to rounding), the mesh is
// closed and its vertices are input points. Such a polytope is the convex hull.
TEST(AlphaShape, HugeAlphaGivesTheConvexHull) {
    Cloud c;
    Rng rng{3};
    for (int i = 0; i < 1500; ++i) c.push_back({rng.uniform(), 2 * rng.uniform(), 3 * rng.uniform()});
    for (int k = 0; k < 8; ++k) c.push_back({double(k & 1), 2.0 * ((k >> 1) & 1), 3.0 * ((k >> 2) & 1)});
    NodeRun run = shape_at(c, 1e300);
    auto m = run.get<TriangleMesh>("mesh");
    EXPECT_EQ(run.number("components"), 1);
    EXPECT_TRUE(topology(*m).closed());
    EXPECT_NEAR(volume(*m), 6.0, 1e-5);  // the 1 x 2 x 3 box
    std::set<std::array<float, 3>> inputs;
    for (const P& p : c) inputs.insert({float(p[0]), float(p[1]), float(p[2])});
    for (const auto& v : m->vertices) EXPECT_TRUE(inputs.count(v));
    for (const auto& t : m->triangles) {
        const P a = vtx(*m, t[0]), n = cross(sub(vtx(*m, t[1]), a), sub(vtx(*m, t[2]), a));
        const double len = std::sqrt(dot(n, n));
        for (const P& p : c) ASSERT_LE(dot(n, sub(p, a)) / len, 1e-6);
    }
    // The optimal alpha of a box full of points is far below the hull's and keeps one solid.
    NodeRun opt = shape(c);
    EXPECT_EQ(opt.number("components"), 1);
    EXPECT_LT(opt.number("alpha_used"), 1.0);
}

TEST(AlphaShape, TwoBallsAreTwoComponentsAndATinyAlphaIsEmpty) {
    Cloud c = ball(800, 300, 1.0, {-2, 0, 0}, 1);
    const Cloud b = ball(800, 300, 1.0, {2, 0, 0}, 2);
    c.insert(c.end(), b.begin(), b.end());
    NodeRun two = shape_at(c, 0.2);
    auto m = two.get<TriangleMesh>("mesh");
    EXPECT_EQ(two.number("components"), 2);
    EXPECT_EQ(component_count(*m), 2u);
    EXPECT_TRUE(topology(*m).closed());
    EXPECT_NEAR(volume(*m) / (2 * kBallVolume), 1.0, 0.06);
    NodeRun opt = shape(c);  // one component needs a bridge between the balls
    EXPECT_EQ(opt.number("components"), 1);
    EXPECT_GT(opt.number("alpha_used"), 0.2);
    NodeRun many = shape_at(c, 0.004);  // near the spacing: many small solids
    EXPECT_GT(many.number("components"), 2);
    NodeRun none = shape_at(c, 1e-6);
    EXPECT_EQ(none.number("components"), 0);
    EXPECT_TRUE(none.get<TriangleMesh>("mesh")->triangles.empty());
    EXPECT_EQ(none.warnings.size(), 1u);
}

TEST(AlphaShape, ListModeGivesOneMeshPerLevelMatchingSingleAlphaRuns) {
    const Cloud c = ball(1500, 400, 1.0);
    NodeRun list = shape(c, {{"mode", std::string("list")}, {"alphas", std::string("0.02, 0.1 ;1e9")}});
    NodeRun fine = shape_at(c, 0.02), mid = shape_at(c, 0.1);
    EXPECT_EQ(triangle_set(*list.get<TriangleMesh>("mesh")), triangle_set(*fine.get<TriangleMesh>("mesh")));
    EXPECT_EQ(triangle_set(*list.get<TriangleMesh>("mesh_1")), triangle_set(*mid.get<TriangleMesh>("mesh")));
    EXPECT_EQ(list.number("components"), fine.number("components"));
    EXPECT_EQ(list.number("alpha_used"), 0.02);
    auto hull = list.get<TriangleMesh>("mesh_2");
    EXPECT_TRUE(topology(*hull).closed());
    EXPECT_EQ(triangle_set(*hull), triangle_set(*shape_at(c, 1e9).get<TriangleMesh>("mesh")));
    EXPECT_TRUE(list.get<TriangleMesh>("mesh_3")->triangles.empty());
    // Coarser levels enclose more.
    EXPECT_LE(volume(*list.get<TriangleMesh>("mesh")), volume(*list.get<TriangleMesh>("mesh_1")));
    EXPECT_LE(volume(*list.get<TriangleMesh>("mesh_1")), volume(*hull) * (1 + 1e-9));
}

TEST(AlphaShape, ParallelAndSequentialTriangulationsGiveTheSameSurface) {
    const Cloud c = ball(3000, 600, 1.0, {0, 0, 0}, 11);
    NodeRun seq = shape_at(c, 0.05, {{"triangulation", std::string("sequential")}});
    NodeRun par = shape_at(c, 0.05, {{"triangulation", std::string("parallel")}});
    EXPECT_EQ(triangle_set(*seq.get<TriangleMesh>("mesh")), triangle_set(*par.get<TriangleMesh>("mesh")));
    EXPECT_EQ(seq.number("components"), par.number("components"));
}

// The node's exact cell test gives the same surface as CGAL's Fixed_alpha_shape_3 classification.
TEST(AlphaShape, ExactCellTestMatchesFixedAlphaShape3) {
    const Cloud c = ball(1500, 400, 1.0, {0, 0, 0}, 21);
    std::array<std::vector<double>, 3> xyz;
    for (const P& p : c)
        for (std::size_t a = 0; a < 3; ++a) xyz[a].push_back(p[a]);
    for (const double alpha : {0.005, 0.05, 1e9}) {
        kernels::AlphaShapeOptions direct, fixed;
        direct.alphas = fixed.alphas = {alpha};
        fixed.method = kernels::AlphaMethod::Fixed;
        const auto a = kernels::alpha_shape(xyz, direct, {});
        const auto b = kernels::alpha_shape(xyz, fixed, {});
        ASSERT_EQ(a.levels.size(), 1u);
        ASSERT_EQ(b.levels.size(), 1u);
        EXPECT_EQ(triangle_set(a.levels[0].mesh), triangle_set(b.levels[0].mesh)) << alpha;
        EXPECT_EQ(a.levels[0].components, b.levels[0].components) << alpha;
        EXPECT_FALSE(a.levels[0].mesh.triangles.empty());
    }
}

TEST(AlphaShape, DuplicatesChangeNothing) {
    const Cloud c = ball(1000, 300, 1.0);
    Cloud dup = c;
    for (int k = 0; k < 2; ++k) dup.insert(dup.end(), c.begin(), c.end());
    NodeRun once = shape_at(c, 0.1), thrice = shape_at(dup, 0.1);
    EXPECT_EQ(triangle_set(*once.get<TriangleMesh>("mesh")), triangle_set(*thrice.get<TriangleMesh>("mesh")));
    EXPECT_EQ(thrice.number("points_used"), 3900);
    EXPECT_TRUE(thrice.warnings.empty());
    EXPECT_EQ(shape(dup).number("alpha_used"), shape(c).number("alpha_used"));
}

TEST(AlphaShape, FlatOrTooFewPointsGiveAnEmptyMeshAndAWarning) {
    Cloud plane, line, lattice;
    for (int i = 0; i < 10; ++i)
        for (int j = 0; j < 10; ++j) plane.push_back({0.1 * i, 0.1 * j + 0.01 * i, 0});
    for (int i = 0; i < 50; ++i) line.push_back({0x1p-20 * i, 0x1p-19 * i, -3 * 0x1p-20 * i});  // exactly collinear
    const std::vector<std::pair<Cloud, std::string>> cases{
        {plane, "coplanar"},
        {line, "collinear"},
        {{}, "only 0 distinct"},
        {{{1, 2, 3}}, "only 1 distinct"},
        {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, "only 3 distinct"},
        {{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, "only 1 distinct"},
    };
    for (const auto& [cloud, why] : cases)
        for (const char* mode : {"value", "optimal", "list"}) {
            NodeRun run = shape(cloud, {{"mode", std::string(mode)}, {"alphas", std::string("1, 2")}});
            EXPECT_TRUE(run.get<TriangleMesh>("mesh")->triangles.empty()) << why;
            EXPECT_EQ(run.number("components"), 0);
            ASSERT_EQ(run.warnings.size(), 1u) << why;
            EXPECT_NE(run.warnings[0].find(why), std::string::npos) << run.warnings[0];
        }
    // One point off the plane: a pyramid, the hull at a large alpha.
    plane.push_back({0.45, 0.5, 0.3});
    NodeRun pyramid = shape_at(plane, 1e6);
    EXPECT_TRUE(topology(*pyramid.get<TriangleMesh>("mesh")).closed());
    EXPECT_GT(volume(*pyramid.get<TriangleMesh>("mesh")), 0);
    // A cubic lattice, exactly representable (every cell's 8 corners exactly cospherical): exact
    // predicates and exact alpha comparisons give whole cubes, the exact volume.
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
            for (int k = 0; k < 6; ++k) lattice.push_back({0.25 * i, 0.25 * j, 0.25 * k});
    for (const char* mode : {"value", "optimal"}) {
        NodeRun run = shape(lattice, {{"mode", std::string(mode)}, {"alpha", 0.046875}});  // = (0.25 sqrt(3) / 2)^2
        auto m = run.get<TriangleMesh>("mesh");
        EXPECT_TRUE(topology(*m).closed()) << mode;
        EXPECT_NEAR(volume(*m), 1.953125, 1e-6) << mode;
        if (std::string(mode) == "optimal") {
            EXPECT_NEAR(run.number("alpha_used"), 0.046875, 1e-9);  // CGAL's value, raised by 1e-9 relative
        }
        EXPECT_EQ(run.number("components"), 1);
    }
}

TEST(AlphaShape, NonFinitePointsAreSkippedWithAWarning) {
    Cloud c = ball(500, 200, 1.0);
    c.push_back({std::numeric_limits<double>::quiet_NaN(), 0, 0});
    c.push_back({0, std::numeric_limits<double>::infinity(), 0});
    NodeRun run = shape_at(c, 0.2);
    EXPECT_EQ(run.number("points_used"), 700);
    ASSERT_EQ(run.warnings.size(), 1u);
    EXPECT_NE(run.warnings[0].find("skipped 2 points"), std::string::npos);
    EXPECT_TRUE(topology(*run.get<TriangleMesh>("mesh")).closed());
}

// The same cloud at micrometre, metre and astronomic scales: the same surface, alpha ~ s^2.
TEST(AlphaShape, ScaleInvariantFromMicrometresToHugeSizes) {
    const Cloud c = ball(1000, 300, 1.0);
    NodeRun ref = shape(c), ref_fixed = shape_at(c, 0.05);
    const double alpha = ref.number("alpha_used");
    const auto ref_tris = ref.get<TriangleMesh>("mesh")->triangles.size();
    auto ref_mesh = ref_fixed.get<TriangleMesh>("mesh");
    for (const double s : {1e-6, 1e-3, 1e6, 1e15}) {
        const Cloud cs = scaled(c, s);
        NodeRun opt = shape(cs);
        EXPECT_NEAR(opt.number("alpha_used") / (alpha * s * s), 1.0, 1e-9) << s;
        EXPECT_EQ(opt.get<TriangleMesh>("mesh")->triangles.size(), ref_tris) << s;
        NodeRun fixed = shape_at(cs, 0.05 * s * s);
        auto m = fixed.get<TriangleMesh>("mesh");
        EXPECT_EQ(m->triangles.size(), ref_mesh->triangles.size()) << s;
        EXPECT_TRUE(topology(*m).closed()) << s;
        EXPECT_NEAR(volume(*m) / (s * s * s), volume(*ref_mesh), 1e-3) << s;
        for (const auto& n : m->normals) ASSERT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-4) << s;
    }
}

TEST(AlphaShape, MaxPointsSubsampleIsDeterministicPerSeed) {
    const Cloud c = ball(5000, 1000, 1.0);
    const std::map<std::string, Value> p1{{"max_points", std::int64_t{1500}}, {"seed", std::int64_t{5}}};
    NodeRun a = shape_at(c, 0.1, p1), b = shape_at(c, 0.1, p1);
    EXPECT_EQ(a.number("points_used"), 1500);
    EXPECT_EQ(triangle_set(*a.get<TriangleMesh>("mesh")), triangle_set(*b.get<TriangleMesh>("mesh")));
    NodeRun other = shape_at(c, 0.1, {{"max_points", std::int64_t{1500}}, {"seed", std::int64_t{6}}});
    EXPECT_NE(triangle_set(*a.get<TriangleMesh>("mesh")), triangle_set(*other.get<TriangleMesh>("mesh")));
    NodeRun all = shape_at(c, 0.1, {{"max_points", std::int64_t{1000000}}});
    EXPECT_EQ(all.number("points_used"), 6000);
}

TEST(AlphaShape, SubsampleIsUniformWithoutReplacement) {
    const std::size_t n = 50, k = 10, trials = 4000;
    std::vector<double> hits(n, 0);
    for (std::uint64_t seed = 0; seed < trials; ++seed) {
        const auto idx = kernels::subsample_indices(n, k, seed);
        ASSERT_EQ(idx.size(), k);
        ASSERT_TRUE(std::is_sorted(idx.begin(), idx.end()));
        ASSERT_EQ(std::adjacent_find(idx.begin(), idx.end()), idx.end());  // no repeats
        for (auto i : idx) hits[i] += 1;
    }
    // Each index is taken with probability k / n = 0.2: 800 of 4000, sd 25; 6 sd bounds.
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(hits[i], 800, 150) << i;
    EXPECT_EQ(kernels::subsample_indices(5, 9, 1).size(), 5u);
    EXPECT_EQ(kernels::subsample_indices(100, 30, 42), kernels::subsample_indices(100, 30, 42));
}

TEST(AlphaShape, BadAlphaListsAreOneLineErrorsNamingTheParameter) {
    const Cloud c = ball(100, 50, 1.0);
    for (const char* text : {"", "abc", "1, 2, 3, 4, 5", "1, -2", "1e999"}) {
        const std::string e = error_of([&] { shape(c, {{"mode", std::string("list")}, {"alphas", std::string(text)}}); },
                                       ErrorCode::BadParameter);
        EXPECT_NE(e.find("alphas"), std::string::npos) << e;
    }
}

TEST(AlphaShape, StopsWhenCancelled) {
    EXPECT_TRUE(stops_when_cancelled("AlphaShape", {{"points", particles(ball(3000, 500, 1.0))}}, {}, 0.3));
}

}  // namespace alpha_shape_test
}  // namespace
}  // namespace pf::test
