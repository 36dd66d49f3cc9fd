// The information and request passes (core/data_request.hpp) through the executor with the real
// nodes: what is read, what is computed, and that the results are those of a run without requests.
#include "core/data_request.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/executor.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace data_request_test {

namespace fs = std::filesystem;

// A float32 file of dims, spacing 0.5 m, origin (-3, 1, 2), smooth values (exact stencils differ
// from one-sided ones, so ghost cells matter).
fs::path write_file(const TempDir& dir, Dims3 dims = {20, 24, 28}, const std::string& name = "f.h5") {
    auto f = make_field(
        dims, [](auto i, auto j, auto k) { return std::sin(0.3 * i) * std::cos(0.2 * j) + 0.01 * k * k + 0.1 * i * j; },
        {0.5, 0.5, 0.5}, {-3, 1, 2});
    const auto& d = std::get<SampleArray<double>>(f->samples());
    std::vector<float> v(d.begin(), d.end());
    auto f32 = std::make_shared<const ScalarField3D>(f->grid(), std::move(v), "test", "C/m^3");
    run_node("WriteHDF5", {{"field", f32}}, {{"file", (dir / name).string()}, {"xdmf", false}});
    return dir / name;
}

RunResult run(const Graph& g, bool requests, OutputCache* cache = nullptr, std::vector<std::string> targets = {}) {
    RunOptions o;
    o.threads = 2;
    o.use_requests = requests;
    o.cache = cache;
    o.targets = std::move(targets);
    return Executor(registry()).run(g, o);
}

const NodeRecord& node(const RunResult& r, const std::string& id) {
    const NodeRecord* n = r.find(id);
    if (!n) throw std::runtime_error("no node " + id);
    EXPECT_TRUE(n->status == NodeStatus::Computed || n->status == NodeStatus::Cached) << n->error;
    return *n;
}

template <class T>
std::shared_ptr<const T> output(const RunResult& r, const std::string& id, const std::string& port) {
    auto v = value_as<T>(node(r, id).outputs.at(port));
    EXPECT_TRUE(v) << id << "." << port;
    return v;
}

void expect_same_field(const ScalarField3D& a, const ScalarField3D& b) {
    ASSERT_EQ(a.grid().dims, b.grid().dims);
    for (int ax = 0; ax < 3; ++ax) {
        EXPECT_NEAR(a.grid().origin[ax], b.grid().origin[ax], 1e-12);
        EXPECT_NEAR(a.grid().spacing[ax], b.grid().spacing[ax], 1e-12);
    }
    for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.value(i), b.value(i)) << "sample " << i;
}

std::string reader(const fs::path& file, const std::string& id = "read") {
    return R"({"id": ")" + id + R"(", "type": "ReadHDF5", "params": {"file": ")" + file.string() + R"("}})";
}

TEST(DataRequest, SelectionIsAnchoredAtSampleZeroAndNeverEmpty) {
    const Grid3 g{{10, 10, 10}, {1, 1, 1}, {0, 0, 0}};
    FieldRequest r;
    r.box.lo = {3.2, 0, 0};
    r.box.hi = {6.5, 9, 9};
    r.max_spacing = {2.5, 0, 1.0};
    const SampleSelection s = select_samples(g, r);
    EXPECT_EQ(s.stride[0], 2u);  // the most whole samples within 2.5 m
    EXPECT_EQ(s.begin[0], 2u);   // 3 rounded down to the stride's lattice
    EXPECT_EQ(s.count[0], 4u);   // 2, 4, 6, 8: up to 6.5 needs the sample past it
    EXPECT_EQ(s.stride[1], 1u);
    EXPECT_EQ(s.count[1], 10u);
    FieldRequest outside;
    outside.box.lo = outside.box.hi = {50, 50, 50};
    const SampleSelection o = select_samples(g, outside);
    EXPECT_EQ(o.count, (Dims3{1, 1, 1}));
    EXPECT_EQ(o.begin, (Dims3{9, 9, 9}));
    // Normalised requests choose the same samples, and the whole field is the full request.
    const FieldRequest n = normalized(r, g);
    const SampleSelection again = select_samples(g, n);
    EXPECT_EQ(again.begin, s.begin);
    EXPECT_EQ(again.count, s.count);
    EXPECT_EQ(again.stride, s.stride);
    EXPECT_EQ(normalized(n, g), n);
    FieldRequest whole;
    whole.box = bounds_of(g);
    EXPECT_TRUE(normalized(whole, g).is_full());
    EXPECT_TRUE(FieldRequest::full().covers(r));
    EXPECT_FALSE(r.covers(FieldRequest::full()));
}

TEST(DataRequest, ReaderThenCropReadsOnlyTheCropsBox) {
    TempDir dir;
    const fs::path file = write_file(dir);
    const Graph g = graph_from(R"("nodes": [)" + reader(file) + R"(,
        {"id": "crop", "type": "Crop", "params": {"begin": [4, 6, 8], "end": [10, 12, 14]}}],
        "links": [{"from": "read.field", "to": "crop.field"}])");
    const RunResult with = run(g, true), without = run(g, false);
    EXPECT_EQ(node(with, "read").bytes_read.value_or(0), 6u * 6 * 6 * 4);
    EXPECT_EQ(node(without, "read").bytes_read.value_or(0), 20u * 24 * 28 * 4);
    expect_same_field(*output<ScalarField3D>(with, "crop", "field"), *output<ScalarField3D>(without, "crop", "field"));
    // The report says what was asked and read.
    const auto report = nlohmann::json::parse(run_report_json(with));
    for (const auto& n : report["nodes"])
        if (n["id"] == "read") {
            EXPECT_EQ(n["bytes_read"], 6 * 6 * 6 * 4);
            EXPECT_TRUE(n["request"].is_object());
            EXPECT_EQ(n["grid"]["field"]["dims"], nlohmann::json::array({6, 6, 6}));
        }
}

// Auto colours included: they come from the planes shown, whatever the reader gave.
TEST(DataRequest, SliceReadsAboutOnePlaneAndDrawsTheSamePicture) {
    TempDir dir;
    const fs::path file = write_file(dir);
    for (const std::string where : {R"("where": "middle")", R"("where": "position", "position": 7.3)"}) {
        const Graph g = graph_from(R"("nodes": [)" + reader(file) + R"(,
            {"id": "slice", "type": "Slice", "params": {"axis": "z", )" + where + R"(}}],
            "links": [{"from": "read.field", "to": "slice.field"}])");
        const RunResult with = run(g, true), without = run(g, false);
        EXPECT_LE(node(with, "read").bytes_read.value_or(0), 2u * 20 * 24 * 4) << where;
        EXPECT_GE(node(with, "read").bytes_read.value_or(0), 1u * 20 * 24 * 4) << where;
        EXPECT_EQ(output<Image>(with, "slice", "image")->rgba, output<Image>(without, "slice", "image")->rgba) << where;
        EXPECT_EQ(std::get<double>(node(with, "slice").outputs.at("position_used")),
                  std::get<double>(node(without, "slice").outputs.at("position_used")));
    }
}

TEST(DataRequest, GradientThenCropEqualsTheWholeGradientThanksToGhostCells) {
    TempDir dir;
    const fs::path file = write_file(dir);
    for (const std::string order : {"2", "4"}) {
        const Graph g = graph_from(R"("nodes": [)" + reader(file) + R"(,
            {"id": "grad", "type": "Gradient", "params": {"order": ")" + order + R"("}},
            {"id": "mag", "type": "Magnitude"},
            {"id": "crop", "type": "Crop", "params": {"begin": [5, 6, 7], "end": [12, 13, 14]}}],
            "links": [{"from": "read.field", "to": "grad.field"}, {"from": "grad.gradient", "to": "mag.field"},
                      {"from": "mag.magnitude", "to": "crop.field"}])");
        const RunResult with = run(g, true), without = run(g, false);
        const std::uint64_t ghost = order == "4" ? 2 : 1;
        EXPECT_EQ(node(with, "read").bytes_read.value_or(0), (7 + 2 * ghost) * (7 + 2 * ghost) * (7 + 2 * ghost) * 4);
        expect_same_field(*output<ScalarField3D>(with, "crop", "field"), *output<ScalarField3D>(without, "crop", "field"));
    }
    // Crop before Gradient: the interior of the cropped gradient is the whole gradient's there.
    const Graph g = graph_from(R"("nodes": [)" + reader(file) + R"(,
        {"id": "crop", "type": "Crop", "params": {"begin": [5, 6, 7], "end": [12, 13, 14]}},
        {"id": "grad", "type": "Gradient"}, {"id": "whole", "type": "Gradient"}],
        "links": [{"from": "read.field", "to": "crop.field"}, {"from": "crop.field", "to": "grad.field"},
                  {"from": "read.field", "to": "whole.field"}])");
    const RunResult r = run(g, true);
    auto part = output<VectorField3D>(r, "grad", "gradient");
    auto whole = output<VectorField3D>(r, "whole", "gradient");
    for (std::size_t i = 1; i + 1 < 7; ++i)
        for (std::size_t j = 1; j + 1 < 7; ++j)
            for (std::size_t k = 1; k + 1 < 7; ++k)
                for (int c = 0; c < 3; ++c)
                    ASSERT_EQ(part->value(part->grid().index(i, j, k))[c],
                              whole->value(whole->grid().index(i + 5, j + 6, k + 7))[c]);
}

TEST(DataRequest, TwoConsumersGetOneReadOfTheUnionOfTheirBoxes) {
    TempDir dir;
    const fs::path file = write_file(dir);
    const Graph g = graph_from(R"("nodes": [)" + reader(file) + R"(,
        {"id": "a", "type": "Crop", "params": {"begin": [2, 2, 2], "end": [6, 6, 6]}},
        {"id": "b", "type": "Crop", "params": {"begin": [8, 4, 3], "end": [10, 9, 5]}}],
        "links": [{"from": "read.field", "to": "a.field"}, {"from": "read.field", "to": "b.field"}])");
    const RunResult with = run(g, true), without = run(g, false);
    EXPECT_EQ(with.count(NodeStatus::Computed), 3u);  // one read
    EXPECT_EQ(node(with, "read").bytes_read.value_or(0), (10u - 2) * (9 - 2) * (6 - 2) * 4);  // the union's box
    for (const char* id : {"a", "b"})
        expect_same_field(*output<ScalarField3D>(with, id, "field"), *output<ScalarField3D>(without, id, "field"));
}

TEST(DataRequest, CacheServesACoarserRequestFromAFinerResultWithoutRecomputing) {
    TempDir dir;
    const fs::path file = write_file(dir);
    auto graph = [&](int stride) {
        return graph_from(R"("nodes": [)" + reader(file) + R"(,
            {"id": "iso", "type": "Isosurface", "params": {"mode": "value", "value": 3.0, "stride": )" +
                          std::to_string(stride) + R"(}}],
            "links": [{"from": "read.field", "to": "iso.field"}])");
    };
    OutputCache cache(std::size_t{1} << 30);
    const RunResult fine = run(graph(1), true, &cache);
    EXPECT_EQ(node(fine, "read").status, NodeStatus::Computed);
    const RunResult coarse = run(graph(2), true, &cache);
    EXPECT_EQ(node(coarse, "read").status, NodeStatus::Cached);  // cut from the full read
    EXPECT_FALSE(node(coarse, "read").bytes_read);
    EXPECT_EQ(output<ScalarField3D>(coarse, "read", "field")->grid().dims, (Dims3{10, 12, 14}));
    // The same as a fresh read at stride 2, and the same surface as striding inside Isosurface.
    const RunResult fresh = run(graph(2), true);
    EXPECT_EQ(node(fresh, "read").bytes_read.value_or(0), 10u * 12 * 14 * 4);
    expect_same_field(*output<ScalarField3D>(coarse, "read", "field"), *output<ScalarField3D>(fresh, "read", "field"));
    const RunResult reference = run(graph(2), false);
    auto a = output<TriangleMesh>(coarse, "iso", "mesh");
    auto b = output<TriangleMesh>(reference, "iso", "mesh");
    ASSERT_GT(b->triangles.size(), 0u);
    EXPECT_EQ(a->triangles, b->triangles);
    EXPECT_EQ(a->vertices, b->vertices);
}

// A strided Isosurface with a colour field, when another consumer makes one reader read
// everything: the field arrives whole and the colour strided (or the other way round). Both are
// brought to the coarser lattice: the surface and its colours are those of the same graph
// without the other consumer, where both arrive strided.
TEST(DataRequest, AStridedIsosurfaceGetsItsFieldAndColourOnOneLatticeWhateverElseReadsThem) {
    TempDir dir;
    const fs::path file = write_file(dir);
    const fs::path colour = write_file(dir, {20, 24, 28}, "c.h5");
    auto graph = [&](const std::string& other) {
        const std::string stats = other.empty() ? "" : R"(, {"id": "stats", "type": "FieldStatistics"})";
        const std::string link = other.empty() ? "" : R"(, {"from": ")" + other + R"(.field", "to": "stats.field"})";
        return graph_from(R"("nodes": [)" + reader(file) + ", " + reader(colour, "readc") + R"(,
            {"id": "iso", "type": "Isosurface", "params": {"mode": "value", "value": 3.0, "stride": 2}})" + stats + R"(],
            "links": [{"from": "read.field", "to": "iso.field"}, {"from": "readc.field", "to": "iso.colour_field"})" +
                          link + "]");
    };
    const RunResult alone = run(graph(""), true);
    auto b = output<TriangleMesh>(alone, "iso", "mesh");
    ASSERT_TRUE(b);
    ASSERT_GT(b->triangles.size(), 0u);
    for (const std::string other : {"read", "readc"}) {
        const RunResult with = run(graph(other), true);
        EXPECT_EQ(output<ScalarField3D>(with, other, "field")->grid().dims, (Dims3{20, 24, 28})) << other << " read whole";
        auto a = output<TriangleMesh>(with, "iso", "mesh");
        ASSERT_TRUE(a);
        EXPECT_EQ(a->triangles, b->triangles) << other << " read whole";
        EXPECT_EQ(a->vertices, b->vertices);
        EXPECT_EQ(a->vertex_scalars, b->vertex_scalars);
    }
}

TEST(DataRequest, VolumeRenderPreviewReadsACoarserFieldWithinAStatedError) {
    TempDir dir;
    // A bubble-like shell: something with structure at several scales.
    auto f = make_field(
        {96, 96, 96},
        [](auto i, auto j, auto k) {
            const double x = (i - 47.5) / 30.0, y = (j - 47.5) / 24.0, z = (k - 47.5) / 24.0;
            const double r = std::sqrt(x * x + y * y + z * z);
            return std::exp(-(r - 1.0) * (r - 1.0) / 0.02) + 0.2 * std::exp(-r * r / 0.05);
        },
        {1e-7, 1e-7, 1e-7}, {0, 0, 0});
    const auto& d = std::get<SampleArray<double>>(f->samples());
    run_node("WriteHDF5", {{"field", std::make_shared<const ScalarField3D>(f->grid(), std::vector<float>(d.begin(), d.end()), "rho", "")}},
             {{"file", (dir / "v.h5").string()}, {"xdmf", false}});
    auto graph = [&](const std::string& detail) {
        return graph_from(R"("nodes": [)" + reader(dir / "v.h5") + R"(,
            {"id": "render", "type": "VolumeRender", "params": {"width": 64, "height": 64, "method": "raycast",
             "overlays": false, "compositing": "point", "detail": ")" + detail + R"("}}],
            "links": [{"from": "read.field", "to": "render.field"}])");
    };
    const RunResult preview = run(graph("auto"), true), full = run(graph("full"), true);
    const std::uint64_t whole = 96u * 96 * 96 * 4;
    EXPECT_EQ(node(full, "read").bytes_read.value_or(0), whole);
    EXPECT_LE(node(preview, "read").bytes_read.value_or(0), whole / 4);  // every other sample or coarser
    auto a = output<Image>(preview, "render", "image"), b = output<Image>(full, "render", "image");
    ASSERT_EQ(a->rgba.size(), b->rgba.size());
    double sum = 0;
    for (std::size_t i = 0; i < a->rgba.size(); ++i) {
        const double e = static_cast<double>(a->rgba[i]) - static_cast<double>(b->rgba[i]);
        sum += e * e;
    }
    const double rms = std::sqrt(sum / static_cast<double>(a->rgba.size()));
    EXPECT_GT(rms, 0.0);   // it is a different picture...
    EXPECT_LT(rms, 4.0);   // ...within 4 of 255 RMS (measured 1.58: every other sample, 1/8 of the bytes)
    std::printf("VolumeRender 64 x 64 detail auto vs full: RMS %.2f, %llu of %llu bytes read\n", rms,
                static_cast<unsigned long long>(node(preview, "read").bytes_read.value_or(0)),
                static_cast<unsigned long long>(whole));
    // A bad detail names the parameter.
    const RunResult bad = run(graph("fine"), true);
    EXPECT_EQ(bad.find("render")->status, NodeStatus::Failed);
    EXPECT_NE(bad.find("render")->error.find("detail"), std::string::npos);
}

TEST(DataRequest, InformationPassCatchesADimensionMismatchBeforeAnyNodeRuns) {
    // A potential through Crop into an input that expects a charge density: validation sees no
    // dimension on Crop's output; the information pass knows it.
    const Graph g = graph_from(R"("nodes": [
        {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [16, 16, 16], "particles_per_species": 10}},
        {"id": "pot", "type": "PotentialFromDensity"},
        {"id": "crop", "type": "Crop", "params": {"begin": [1, 1, 1]}},
        {"id": "again", "type": "PotentialFromDensity"}],
        "links": [{"from": "wake.rho", "to": "pot.density"}, {"from": "pot.potential", "to": "crop.field"},
                  {"from": "crop.field", "to": "again.density"}])");
    struct Started : RunObserver {
        std::atomic<int> n{0};
        void node_started(const std::string&) override { ++n; }
    } started;
    RunOptions o;
    o.observer = &started;
    try {
        Executor(registry()).run(g, o);
        ADD_FAILURE() << "the mismatch was not caught";
    } catch (const UserError& e) {
        EXPECT_NE(e.format().find("again"), std::string::npos) << e.format();
        EXPECT_NE(e.format().find("density"), std::string::npos) << e.format();
        EXPECT_NE(e.format().find("crop.field"), std::string::npos) << e.format();
    }
    EXPECT_EQ(started.n.load(), 0);
}

TEST(DataRequest, MovingACropAfterAGlobalOperatorDoesNotRecomputeIt) {
    auto graph = [](int begin) {
        return graph_from(R"("nodes": [
            {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [16, 20, 20], "particles_per_species": 10}},
            {"id": "pot", "type": "PotentialFromDensity"},
            {"id": "crop", "type": "Crop", "params": {"begin": [)" + std::to_string(begin) + R"(, 2, 2], "end": [12, 14, 14]}}],
            "links": [{"from": "wake.rho", "to": "pot.density"}, {"from": "pot.potential", "to": "crop.field"}])");
    };
    OutputCache cache(std::size_t{1} << 30);
    const RunResult first = run(graph(2), true, &cache);
    EXPECT_EQ(node(first, "pot").status, NodeStatus::Computed);
    const RunResult moved = run(graph(4), true, &cache);
    EXPECT_EQ(node(moved, "pot").status, NodeStatus::Cached);  // it needs the whole density either way
    EXPECT_EQ(node(moved, "crop").status, NodeStatus::Computed);
    EXPECT_EQ(output<ScalarField3D>(moved, "crop", "field")->grid().dims, (Dims3{8, 12, 12}));
}

TEST(DataRequest, TheRunRecordKeepsWhatEachOutputWasToBe) {
    const Graph g = graph_from(R"("nodes": [
        {"id": "wake", "type": "SyntheticWakefield", "params": {"dims": [8, 10, 12], "particles_per_species": 25}},
        {"id": "crop", "type": "Crop", "params": {"begin": [1, 2, 3], "end": [5, 6, 7]}}],
        "links": [{"from": "wake.rho", "to": "crop.field"}])");
    const RunResult r = run(g, true, nullptr, {"crop", "wake"});
    const auto& wake = node(r, "wake").output_info;
    const auto* rho = std::get_if<FieldInfo>(&wake.at("rho"));
    ASSERT_TRUE(rho);
    EXPECT_EQ(rho->grid, output<ScalarField3D>(r, "wake", "rho")->grid());  // said before, true after
    EXPECT_EQ(rho->dimension, output<ScalarField3D>(r, "wake", "rho")->dimension());
    const auto* electrons = std::get_if<ParticleInfo>(&wake.at("electrons"));
    ASSERT_TRUE(electrons);
    EXPECT_EQ(electrons->count, output<Particles>(r, "wake", "electrons")->count());
    const auto* crop = std::get_if<FieldInfo>(&node(r, "crop").output_info.at("field"));
    ASSERT_TRUE(crop);
    EXPECT_EQ(crop->grid, output<ScalarField3D>(r, "crop", "field")->grid());
}

TEST(DataRequest, OutputRequestsAskATargetForACoarserPreview) {
    TempDir dir;
    const fs::path file = write_file(dir);
    const Graph g = graph_from(R"("nodes": [)" + reader(file) + R"(], "links": [])");
    RunOptions o;
    FieldRequest r;
    r.max_spacing = {1.0, 1.0, 1.0};  // every other sample of 0.5 m
    o.output_requests["read"] = r;
    const RunResult res = Executor(registry()).run(g, o);
    EXPECT_EQ(output<ScalarField3D>(res, "read", "field")->grid().dims, (Dims3{10, 12, 14}));
}

}  // namespace data_request_test
}  // namespace
}  // namespace pf::test
