// FieldLines with backend opencl: the same lines as the CPU (kernels/field_lines/field_lines.cpp) on
// analytic fields, both integrators and directions, the stopping rules, batches and re-traced long
// lines, errors, and a field computed on the device (Gradient backend opencl) traced without a copy.
// Skipped when there is no OpenCL device (PoCL: apt-get install pocl-opencl-icd).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "core/executor.hpp"
#include "kernels/field_lines/field_lines.hpp"
#include "backends/opencl/field_lines.hpp"
#include "tests/support/error_checks.hpp"
#include "tests/support/field_math.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"
#include "tests/support/scoped_env.hpp"

namespace pf::test {
namespace {
namespace field_lines_opencl_test {

namespace fs = std::filesystem;

// Vertices of the two backends agree to this, in units of the box diagonal. Measured on PoCL 3.1
// (pthread, x86-64, double inside the kernel): 0, the lines are bit for bit the CPU's (363,124
// vertices in AnalyticFieldsGiveTheCpuLines). Vertex counts must be equal: a last-bit difference
// that changes one step of rk45 shows there first.
constexpr double kVertexTolerance = 1e-5;

#define SKIP_WITHOUT_OPENCL()                                                                               \
    do {                                                                                                    \
        std::string problem;                                                                                \
        if (opencl::list_devices(&problem).empty())                                                         \
            GTEST_SKIP() << "no OpenCL device (" << problem << "); the opencl backend's tests need one, e.g. " \
                         << "PoCL: apt-get install pocl-opencl-icd";                                        \
    } while (0)

// No progress, never cancelled (the CPU tracer polls `cancelled`).
const kernels::Progress kPhases{nullptr, [] { return false; }};

std::shared_ptr<opencl::Device> device() { return opencl::Device::open(*opencl::find_device("", false)); }

Vec3 point_charges(const Vec3& p, const std::vector<std::pair<Vec3, double>>& charges) {
    Vec3 e{0, 0, 0};
    for (const auto& [c, q] : charges) {
        const Vec3 d = sub(p, c);
        const double r = norm(d);
        for (std::size_t a = 0; a < 3; ++a) e[a] += q * d[a] / (r * r * r);
    }
    return e;
}

// The analytic fields: name, field, seeds to trace.
struct Case {
    std::string name;
    std::shared_ptr<const VectorField3D> field;
    std::vector<Vec3> seeds;
};

std::vector<Vec3> lattice_and(const Grid3& g, std::size_t n, std::vector<Vec3> extra) {
    auto s = kernels::field_line_lattice_seeds(g, n);
    s.insert(s.end(), extra.begin(), extra.end());
    return s;
}

std::vector<Case> cases(bool f32) {
    std::vector<Case> out;
    const auto add = [&](std::string name, std::shared_ptr<const VectorField3D> f, std::vector<Vec3> extra,
                         std::size_t n = 40) {
        auto seeds = lattice_and(f->grid(), n, std::move(extra));
        out.push_back({std::move(name), std::move(f), std::move(seeds)});
    };
    add("uniform", vfield({11, 11, 11}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3&) { return Vec3{1, 2, 3}; }, f32),
        {{0.5, 0.5, 0.5}, {1.5, 0.5, 0.5}});  // the second is outside the box: no line
    // (-y, x, 0): circles about z that close; the origin is a null (no line).
    add("circular",
        vfield({41, 41, 5}, {0.1, 0.1, 0.1}, {-2, -2, -0.2}, [](const Vec3& p) { return Vec3{-p[1], p[0], 0}; }, f32),
        {{0.5, 0, 0}, {1.0, 0, 0.1}, {0, -1.5, 0}, {0, 0, 0}});
    const Vec3 q{0.05, 0.05, 0.05};  // a cell centre: no sample at the singularity
    add("radial", vfield({21, 21, 21}, {0.1, 0.1, 0.1}, {-1, -1, -1},
                         [&](const Vec3& p) { return point_charges(p, {{q, 1.0}}); }, f32),
        {{0.3, 0.1, -0.2}, {-0.5, 0.4, 0.2}});
    const Vec3 plus{-0.55, 0.05, 0.05}, minus{0.55, 0.05, 0.05};
    add("dipole", vfield({31, 31, 31}, {0.1, 0.1, 0.1}, {-1.5, -1.5, -1.5},
                         [&](const Vec3& p) { return point_charges(p, {{plus, 1.0}, {minus, -1.0}}); }, f32),
        {{-0.3, 0.1, 0.05}, {-0.55, 0.3, 0.05}});
    // NaN samples at x index 7: lines stop before the cells that hold them.
    add("nan", vfield({11, 3, 3}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3& p) {
            return Vec3{std::abs(p[0] - 0.7) < 1e-9 ? std::numeric_limits<double>::quiet_NaN() : 1.0, 0.1 * p[1], 0};
        }, f32),
        {{0.2, 0.1, 0.1}, {0.9, 0.1, 0.1}}, 6);
    // One-sample axes: x, y count in |F| only; a plane of circles.
    add("thin", vfield({1, 1, 11}, {0.1, 0.1, 0.1}, {0.3, 0.4, 0}, [](const Vec3&) { return Vec3{0.3, 0.4, 1.2}; }, f32),
        {{0.3, 0.4, 0.55}}, 3);
    add("plane", vfield({41, 41, 1}, {0.1, 0.1, 0.1}, {-2, -2, 0}, [](const Vec3& p) { return Vec3{-p[1], p[0], 0.3}; },
                        f32),
        {{0.7, 0.2, 0}});
    // Anisotropic spacing, off-centre origin.
    add("anisotropic", vfield({61, 28, 5}, {0.05, 0.1, 0.2}, {-1.6, -1.3, -0.4},
                              [](const Vec3& p) { return Vec3{-p[1], p[0], 0.05}; }, f32),
        {{1.0, 0, 0}, {0.5, -0.5, 0.2}});
    return out;
}

// A vector field's components copied to device buffers.
struct DeviceField {
    std::array<opencl::Buffer, 3> buffers;
    std::array<opencl::DeviceArray, 3> arrays;
};

std::unique_ptr<DeviceField> upload(opencl::Device& d, const VectorField3D& f) {
    auto out = std::make_unique<DeviceField>();
    for (int c = 0; c < 3; ++c) {
        const auto a = static_cast<std::size_t>(c);
        std::visit(
            [&](const auto& v) {
                out->buffers[a] = opencl::Buffer(d, v.size() * sizeof(v[0]), "a test field");
                d.write(out->buffers[a], v.data(), v.size() * sizeof(v[0]));
            },
            f.component(c));
        out->arrays[a] = {&out->buffers[a], f.precision(), nullptr};
    }
    return out;
}

struct Compared {
    double vertex = 0;     // largest |difference| of a vertex coordinate / box diagonal
    double magnitude = 0;  // largest relative difference of a vertex's magnitude
    std::size_t vertices = 0;
    kernels::FieldLineStats stats;  // the CPU's (compare)
};

// The same lines: count, vertices per line, seeds; vertices and magnitudes within `tol`.
Compared expect_same_lines(const Polylines& cpu, const Polylines& cl, double scale, double tol,
                           const std::string& what) {
    Compared r;
    EXPECT_EQ(cl.line_count(), cpu.line_count()) << what;
    EXPECT_EQ(cl.offsets, cpu.offsets) << what << ": vertices per line";
    EXPECT_EQ(cl.vertex_scalars.at("seed"), cpu.vertex_scalars.at("seed")) << what;
    EXPECT_EQ(cl.vertices.size(), cl.vertex_scalars.at("magnitude").size()) << what;
    if (cl.vertices.size() != cpu.vertices.size()) return r;
    const auto& mc = cpu.vertex_scalars.at("magnitude");
    const auto& mo = cl.vertex_scalars.at("magnitude");
    for (std::size_t i = 0; i < cpu.vertices.size(); ++i) {
        for (std::size_t a = 0; a < 3; ++a)
            r.vertex = std::max(r.vertex, std::abs(double(cl.vertices[i][a]) - double(cpu.vertices[i][a])) / scale);
        r.magnitude = std::max(r.magnitude, std::abs(double(mo[i]) - double(mc[i])) /
                                                std::max(1e-30, std::abs(double(mc[i]))));
    }
    r.vertices = cpu.vertices.size();
    EXPECT_LE(r.vertex, tol) << what;
    EXPECT_LE(r.magnitude, tol) << what;
    return r;
}

void expect_same_stats(const kernels::FieldLineStats& cpu, const kernels::FieldLineStats& cl, const std::string& what) {
    EXPECT_EQ(cl.closed, cpu.closed) << what << ": closed lines";
    EXPECT_EQ(cl.dropped, cpu.dropped) << what << ": dropped seeds";
    EXPECT_EQ(cl.too_many, cpu.too_many) << what;
}

// Traces `c` on both backends with `opt`; expects the same lines and stats.
Compared compare(opencl::Device& d, const Case& c, const kernels::FieldLineOptions& opt, const std::string& what) {
    kernels::FieldLineStats sc, so;
    const auto cpu = kernels::trace_field_lines(*c.field, c.seeds, opt, kPhases, &sc);
    auto on = upload(d, *c.field);
    const auto cl = opencl::trace_field_lines_on_device(d, on->arrays, c.field->grid(), c.seeds, opt, kPhases, &so);
    expect_same_stats(sc, so, what);
    Vec3 lo, hi;
    kernels::field_line_box(c.field->grid(), lo, hi);
    Compared r = expect_same_lines(cpu, cl, std::max(norm(sub(hi, lo)), 1e-300), kVertexTolerance, what);
    r.stats = sc;
    return r;
}

kernels::FieldLineOptions options(bool rk4, const std::string& direction) {
    kernels::FieldLineOptions o;
    o.integrator = rk4 ? kernels::FieldLineIntegrator::RK4 : kernels::FieldLineIntegrator::RK45;
    o.forward = direction != "backward";
    o.backward = direction != "forward";
    return o;
}

// min_relative's 1e-4 of the largest |F|, as the node sets it.
double min_magnitude_of(const VectorField3D& f) { return 1e-4 * kernels::field_line_max_magnitude(f); }

TEST(FieldLinesOpenCL, AnalyticFieldsGiveTheCpuLines) {
    SKIP_WITHOUT_OPENCL();
    auto d = device();
    double worst = 0;
    std::size_t vertices = 0, closed = 0, dropped = 0;
    for (bool f32 : {false, true})
        for (const Case& c : cases(f32))
            for (bool rk4 : {false, true})
                for (const std::string direction : {"both", "forward", "backward"}) {
                    auto opt = options(rk4, direction);
                    opt.min_magnitude = min_magnitude_of(*c.field);
                    const std::string what = c.name + (f32 ? " float32 " : " float64 ") + (rk4 ? "rk4 " : "rk45 ") +
                                             direction;
                    const Compared r = compare(*d, c, opt, what);
                    worst = std::max(worst, r.vertex);
                    vertices += r.vertices;
                    closed += r.stats.closed;
                    dropped += r.stats.dropped;
                }
    EXPECT_GT(closed, 0u) << "the circular field's lines close";
    EXPECT_GT(dropped, 0u) << "seeds outside the box, at a null, by a NaN";
    EXPECT_GT(vertices, 10000u);
    char text[96];
    std::snprintf(text, sizeof text, "%zu vertices, largest difference %.3g of the box diagonal", vertices, worst);
    RecordProperty("agreement", text);
}

TEST(FieldLinesOpenCL, StoppingRulesMatchTheCpu) {
    SKIP_WITHOUT_OPENCL();
    auto d = device();
    // |F| = 1 for x <= 0.5, 0 from x = 0.6 (linear in between): min_magnitude stops the lines.
    const Case step{"step",
                    vfield({11, 3, 3}, {0.1, 0.1, 0.1}, {0, 0, 0},
                           [](const Vec3& p) { return Vec3{p[0] < 0.55 ? 1.0 : 0.0, 0, 0}; }),
                    {{0.1, 0.1, 0.1}, {0.8, 0.1, 0.1}, {0.3, 0.05, 0.2}}};
    for (bool rk4 : {false, true})
        for (double m : {1e-4, 0.5}) {
            auto opt = options(rk4, "both");
            opt.min_magnitude = m;
            compare(*d, step, opt, "min_magnitude " + std::to_string(m) + (rk4 ? " rk4" : " rk45"));
        }
    const Case circle = cases(false)[1];
    for (bool rk4 : {false, true}) {
        const std::string name = rk4 ? " rk4" : " rk45";
        // No loop detection: round and round until max_length.
        auto open = options(rk4, "both");
        open.closure_distance = 0;
        open.max_length = 10;
        compare(*d, circle, open, "open loops" + name);
        // An odd step budget, and loops longer than the forward half's budget, which close where
        // the backward half meets the forward end.
        auto budget = options(rk4, "both");
        budget.max_steps = rk4 ? 301 : 41;
        budget.step = 0.25;
        EXPECT_GT(compare(*d, circle, budget, "max_steps" + name).stats.closed, 0u) << name;
        // Tight and loose tolerances, small steps, a large closure distance.
        for (double tol : {1e-3, 1e-9}) {
            auto t = options(rk4, "both");
            t.tolerance = tol;
            t.max_step = 8;
            t.min_step = 0.2;
            t.step = 0.7;
            t.closure_distance = 3;
            compare(*d, circle, t, "tolerance " + std::to_string(tol) + name);
        }
    }
    // A sink: lines turn back (> 90 degrees in one step) at the charge.
    const Vec3 q{0.05, 0.05, 0.05};
    const Case sink{"sink",
                    vfield({21, 21, 21}, {0.1, 0.1, 0.1}, {-1, -1, -1},
                           [&](const Vec3& p) { return point_charges(p, {{q, -1.0}}); }),
                    kernels::field_line_lattice_seeds({{21, 21, 21}, {0.1, 0.1, 0.1}, {-1, -1, -1}}, 60)};
    for (bool rk4 : {false, true}) compare(*d, sink, options(rk4, "forward"), rk4 ? "sink rk4" : "sink rk45");
}

TEST(FieldLinesOpenCL, BatchesAndLongLinesTracedAgainGiveTheSameLines) {
    SKIP_WITHOUT_OPENCL();
    auto d = device();
    // A 64 KiB allocation limit: slots of 256 vertices, 16 seeds a batch; the long circles overflow
    // their slots and are traced again into exact ones.
    const Case c = cases(true)[1];  // float32: 33.6 kB a component
    Case many = c;
    many.seeds = kernels::field_line_lattice_seeds(c.field->grid(), 100);
    ScopedEnv limit("PLASMAFLOW_OPENCL_MAX_ALLOC", "65536");
    auto opt = options(true, "both");
    opt.step = 0.1;
    opt.min_magnitude = min_magnitude_of(*c.field);
    const auto cpu = kernels::trace_field_lines(*many.field, many.seeds, opt, kPhases);
    std::size_t longest = 0;
    for (std::size_t l = 0; l < cpu.line_count(); ++l)
        longest = std::max<std::size_t>(longest, cpu.offsets[l + 1] - cpu.offsets[l]);
    EXPECT_GT(longest, 1000u) << "some lines overflow a slot of 256";
    EXPECT_LT(longest * 16, 65536u) << "and fit one buffer";
    std::vector<double> progress;
    kernels::Progress ph{[&](double f) { progress.push_back(f); }, [] { return false; }};
    kernels::FieldLineStats sc, so;
    kernels::trace_field_lines(*many.field, many.seeds, opt, kPhases, &sc);
    auto on = upload(*d, *many.field);
    const auto cl = opencl::trace_field_lines_on_device(*d, on->arrays, many.field->grid(), many.seeds, opt, ph, &so);
    expect_same_stats(sc, so, "batched");
    expect_same_lines(cpu, cl, 4 * std::sqrt(2.0), kVertexTolerance, "batched");
    EXPECT_GE(progress.size(), 8u) << "a progress report per batch";
    EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end()));
    EXPECT_EQ(progress.back(), 1.0);
    // Cancelled between batches: no lines.
    int polls = 0;
    const auto none = opencl::trace_field_lines_on_device(*d, on->arrays, many.field->grid(), many.seeds, opt,
                                                           {nullptr, [&] { return ++polls > 2; }});
    EXPECT_EQ(none.line_count(), 0u);
}

TEST(FieldLinesOpenCL, ALineOverTheLargestAllocationIsAnError) {
    SKIP_WITHOUT_OPENCL();
    // 2 kB: a slot holds 128 vertices, and a line of ~4000 (step 0.01 cells) fits no buffer.
    auto f = vfield({11, 3, 3}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3&) { return Vec3{1, 0, 0}; }, true);
    auto points = std::make_shared<Particles>();
    for (std::size_t a = 0; a < 3; ++a) points->position[a].push_back(a == 0 ? 0.5 : 0.1);
    ScopedEnv limit("PLASMAFLOW_OPENCL_MAX_ALLOC", "2048");
    const std::string text = error_of(
        [&] {
            run_node("FieldLines", {{"field", f}, {"seeds", points}},
                     {{"backend", std::string("opencl")}, {"seeding", std::string("points")},
                      {"integrator", std::string("rk4")}, {"step", 0.01}});
        },
        ErrorCode::TooLarge);
    EXPECT_NE(text.find("backend"), std::string::npos) << text;
    EXPECT_NE(text.find("the vertices of the longest field lines"), std::string::npos) << text;
}

// The node's outputs on both backends.
struct NodeLines {
    std::shared_ptr<const Polylines> lines;
    NodeRun run;
};

NodeLines node_lines(std::shared_ptr<const VectorField3D> f, std::map<std::string, Value> params,
                     const std::string& backend, std::shared_ptr<const Particles> seeds = nullptr) {
    params["backend"] = backend;
    ValueMap in{{"field", std::move(f)}};
    if (seeds) in["seeds"] = std::move(seeds);
    NodeLines r{nullptr, run_node("FieldLines", std::move(in), std::move(params))};
    r.lines = r.run.get<Polylines>("lines");
    EXPECT_TRUE(r.lines);
    EXPECT_EQ(r.run.number("line_count"), static_cast<double>(r.lines->line_count()));
    EXPECT_EQ(r.run.number("vertex_count"), static_cast<double>(r.lines->vertices.size()));
    return r;
}

TEST(FieldLinesOpenCL, NodeGivesTheCpuLinesForEverySeeding) {
    SKIP_WITHOUT_OPENCL();
    const Vec3 plus{-0.55, 0.05, 0.05}, minus{0.55, 0.05, 0.05};
    auto f = vfield({31, 31, 31}, {0.1, 0.1, 0.1}, {-1.5, -1.5, -1.5},
                    [&](const Vec3& p) { return point_charges(p, {{plus, 1.0}, {minus, -1.0}}); }, true);
    auto points = std::make_shared<Particles>();
    for (const Vec3& p : kernels::field_line_lattice_seeds(f->grid(), 30))
        for (std::size_t a = 0; a < 3; ++a) points->position[a].push_back(p[a] * 1.3);  // some outside
    const std::vector<std::pair<std::string, std::map<std::string, Value>>> runs{
        {"lattice", {{"seed_count", 150}}},
        {"lattice rk4", {{"seed_count", 80}, {"integrator", std::string("rk4")}}},
        {"random", {{"seeding", std::string("random")}, {"seed_count", 120}, {"seed", 5}}},
        {"points", {{"seeding", std::string("points")}, {"direction", std::string("backward")}}},
        {"min_magnitude", {{"seed_count", 100}, {"min_magnitude", 2.0}}},
    };
    for (const auto& [name, params] : runs) {
        auto cpu = node_lines(f, params, "cpu", points);
        auto cl = node_lines(f, params, "opencl", points);
        EXPECT_GT(cpu.lines->line_count(), 10u) << name;
        expect_same_lines(*cpu.lines, *cl.lines, std::sqrt(3.0) * 3, kVertexTolerance, name);
        EXPECT_EQ(cl.run.warnings, cpu.run.warnings) << name;
    }
    // A zero field: no lines and the same warning.
    auto zero = vfield({5, 5, 5}, {0.1, 0.1, 0.1}, {0, 0, 0}, [](const Vec3&) { return Vec3{0, 0, 0}; });
    auto cpu = node_lines(zero, {}, "cpu"), cl = node_lines(zero, {}, "opencl");
    EXPECT_EQ(cl.lines->line_count(), 0u);
    EXPECT_EQ(cl.run.warnings, cpu.run.warnings);
    // Cancelled: stops.
    EXPECT_TRUE(stops_when_cancelled("FieldLines", {{"field", f}}, {{"backend", std::string("opencl")}}, 0.0));
}

// Float inside the kernel (what a device without double precision runs): the same curves to
// float32 accuracy, not the same vertices (rk45 takes other steps along them).
TEST(FieldLinesOpenCL, FloatKernelIsCloseToTheCpu) {
    SKIP_WITHOUT_OPENCL();
    ScopedEnv single("PLASMAFLOW_FIELDLINES_FLOAT_KERNEL", "1");
    auto circle = vfield({41, 41, 5}, {0.1, 0.1, 0.1}, {-2, -2, -0.2},
                         [](const Vec3& p) { return Vec3{-p[1], p[0], 0}; }, true);
    auto points = std::make_shared<Particles>();
    for (double r : {0.5, 1.0, 1.5})
        for (std::size_t a = 0; a < 3; ++a) points->position[a].push_back(a == 0 ? r : 0.0);
    double largest = 0;  // measured on PoCL: 2.2e-6 m (rk4, radius 1.5 m, 377 vertices)
    for (const std::string integrator : {"rk45", "rk4"}) {
        const std::map<std::string, Value> params{{"seeding", std::string("points")}, {"integrator", integrator}};
        auto cl = node_lines(circle, params, "opencl", points);
        auto cpu = node_lines(circle, params, "cpu", points);
        ASSERT_EQ(cl.lines->line_count(), 3u) << integrator;
        for (std::size_t l = 0; l < 3; ++l) {
            const auto& v = cl.lines->vertices;
            const std::uint32_t b = cl.lines->offsets[l], e = cl.lines->offsets[l + 1];
            EXPECT_EQ(v[b], v[e - 1]) << integrator << ": closed";
            const double radius = 0.5 * double(l + 1);
            double worst = 0;
            for (std::uint32_t i = b; i < e; ++i) worst = std::max(worst, std::abs(std::hypot(v[i][0], v[i][1]) - radius));
            EXPECT_LT(worst, 1e-4) << integrator;
            const double n_cpu = cpu.lines->offsets[l + 1] - cpu.lines->offsets[l];
            largest = std::max(largest, worst);
            EXPECT_NEAR(double(e - b), n_cpu, 0.05 * n_cpu + 2) << integrator;
        }
    }
    RecordProperty("float_kernel_radius_error_m", std::to_string(largest));
}

// -grad V on the device, then its lines on the device: the field is not copied either way.
TEST(FieldLinesOpenCL, DeviceResidentFieldIsNotCopied) {
    SKIP_WITHOUT_OPENCL();
    TempDir dir;
    const Vec3 plus{-0.5, 0, 0}, minus{0.5, 0, 0};  // between samples
    auto V = make_field(
        {24, 24, 24},
        [&](auto i, auto j, auto k) {
            const Vec3 p{-1.15 + 0.1 * i, -1.15 + 0.1 * j, -1.15 + 0.1 * k};
            return 1 / norm(sub(p, plus)) - 1 / norm(sub(p, minus));
        },
        {0.1, 0.1, 0.1}, {-1.15, -1.15, -1.15});
    const auto& d64 = std::get<SampleArray<double>>(V->samples());
    auto V32 = std::make_shared<const ScalarField3D>(V->grid(), std::vector<float>(d64.begin(), d64.end()), "V", "V");
    run_node("WriteHDF5", {{"field", V32}}, {{"file", (dir / "v.h5").string()}, {"xdmf", false}});
    const auto graph = [&](const std::string& backend, const std::string& seeding) {
        return graph_from(R"("nodes": [
            {"id": "read", "type": "ReadHDF5", "params": {"file": ")" + (dir / "v.h5").string() + R"("}},
            {"id": "grad", "type": "Gradient", "params": {"backend": "opencl"}},
            {"id": "lines", "type": "FieldLines", "params": {"backend": ")" + backend + R"(", "seeding": ")" +
                          seeding + R"(", "seed_count": 100}}],
            "links": [{"from": "read.field", "to": "grad.field"}, {"from": "grad.gradient", "to": "lines.field"}])");
    };
    const auto run = [&](const Graph& g) {
        RunOptions o;
        o.threads = 2;
        RunResult r = Executor(registry()).run(g, o);
        for (const auto& n : r.nodes) EXPECT_EQ(n.status, NodeStatus::Computed) << n.id << ": " << n.error;
        return r;
    };
    const RunResult on = run(graph("opencl", "lattice"));
    const NodeRecord* lines = on.find("lines");
    ASSERT_TRUE(lines);
    EXPECT_EQ(lines->transfers.to_host, 0u) << "the gradient stays on the device";
    EXPECT_EQ(lines->transfers.to_device, 0u) << "it is there already";
    EXPECT_EQ(on.find("grad")->transfers.to_device, 1u) << "V, read on the host";
    EXPECT_TRUE(lines->warnings.empty());
    const auto report = nlohmann::json::parse(run_report_json(on));
    for (const auto& n : report["nodes"])
        if (n["id"] == "lines") {
            EXPECT_FALSE(n.contains("transfers")) << n.dump();
        }
    // The CPU backend copies the gradient to the host (once), and traces the same lines.
    const RunResult cpu = run(graph("cpu", "lattice"));
    EXPECT_EQ(cpu.find("lines")->transfers.to_host, 1u);
    auto a = value_as<Polylines>(lines->outputs.at("lines"));
    auto b = value_as<Polylines>(cpu.find("lines")->outputs.at("lines"));
    ASSERT_TRUE(a && b);
    EXPECT_GT(a->line_count(), 50u);
    expect_same_lines(*b, *a, 2.3 * std::sqrt(3.0), kVertexTolerance, "Gradient -> FieldLines");
    // Random seeding needs |F| per voxel on the host: one copy there, none to the device.
    const RunResult random = run(graph("opencl", "random"));
    EXPECT_EQ(random.find("lines")->transfers.to_host, 1u);
    EXPECT_EQ(random.find("lines")->transfers.to_device, 0u);
}

// 1000 seeds on a 64^3 float32 field, CPU (TBB) against the device; run with
// --gtest_also_run_disabled_tests --gtest_filter='*Timing*'.
TEST(FieldLinesOpenCL, DISABLED_Timing64Cubed) {
    SKIP_WITHOUT_OPENCL();
    auto d = device();
    const Vec3 plus{-0.55, 0.05, 0.05}, minus{0.55, 0.05, 0.05};
    const double h = 3.2 / 63;
    auto f = vfield({64, 64, 64}, {h, h, h}, {-1.6, -1.6, -1.6},
                    [&](const Vec3& p) { return point_charges(p, {{plus, 1.0}, {minus, -1.0}}); }, true);
    const auto seeds = kernels::field_line_lattice_seeds(f->grid(), 1000);
    auto on = upload(*d, *f);
    for (bool rk4 : {false, true}) {
        auto opt = options(rk4, "both");
        opt.min_magnitude = min_magnitude_of(*f);
        opencl::trace_field_lines_on_device(*d, on->arrays, f->grid(), {seeds[0]}, opt, kPhases);  // builds the kernel
        const auto t0 = std::chrono::steady_clock::now();
        const auto cpu = kernels::trace_field_lines(*f, seeds, opt, kPhases);
        const auto t1 = std::chrono::steady_clock::now();
        const auto cl = opencl::trace_field_lines_on_device(*d, on->arrays, f->grid(), seeds, opt, kPhases);
        const auto t2 = std::chrono::steady_clock::now();
        const Compared r = expect_same_lines(cpu, cl, 3.2 * std::sqrt(3.0), kVertexTolerance, "timing");
        std::printf("%s: %zu seeds, %zu lines, %zu vertices: cpu %.3f s, opencl %.3f s (%s); max diff %.3g\n",
                    rk4 ? "rk4" : "rk45", seeds.size(), cpu.line_count(), cpu.vertices.size(),
                    std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t1).count(),
                    d->where().c_str(), r.vertex);
    }
}

}  // namespace field_lines_opencl_test
}  // namespace
}  // namespace pf::test

#undef SKIP_WITHOUT_OPENCL  // file-local (the tests build as unity batches)
