// VolumeRender on 1-4 ranks, sort-last: every rank ray casts its own x-rows (render_raycast_part,
// with the ghost rows its samples read), rank 0 composites the partial images in x order and adds
// background and overlays. The image must be the serial one within kRms (8-bit levels, RGB, over
// every pixel): the split composite differs from the serial one by float rounding and by early
// ray termination within a part only (measured: at most 1 level on a few pixels; see docs/mpi.md).
// Grids of 23 and 37 rows (uneven on 2-4 ranks); cameras whose rays go towards +x, towards -x,
// across x (perspective: some pixels each way), along x and from close by; jittered, point and
// pre-integrated compositing, shading, fit visible and box (a box that crops x away from some
// ranks' slabs too), overlays, strided pieces, NaN with u8, log scales, the auto defaults (whose data summary, visible region and NaN check are reduced
// over the ranks: the range outputs equal the serial ones exactly). With a mesh the field is
// gathered to rank 0 and the image is the serial one exactly. Errors are raised on every rank.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "core/executor.hpp"
#include "core/slabs.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "kernels/volume/volume_ranks.hpp"
#include "kernels/image/image_difference.hpp"
#include "render/scene.hpp"
#include "render/transfer_function_defaults.hpp"
#include "tests/mpi/mpi_test_support.hpp"
#include "tests/support/graph_text.hpp"
#include "tests/support/node_harness.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;
using test::SharedDir;
using test::world;
using FieldPtr = std::shared_ptr<const ScalarField3D>;

// The bound on the RMS difference from the serial image (8-bit levels over R, G and B of every
// pixel). Measured worst case over these tests: see the figure each test prints.
constexpr double kRms = 0.1;

// A shell, waves of both signs and a bright blob, so that every rank boundary crosses something
// visible; NaN on a few rows when asked.
FieldPtr structured(std::size_t nx, bool with_nan = false) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return test::make_field({nx, 19, 17}, [=](std::size_t i, std::size_t j, std::size_t k) {
        if (with_nan && j == 9 && i % 11 == 5 && k > 4) return nan;
        const double x = (double(i) - 0.45 * double(nx)) / double(nx) * 10.0, y = double(j) - 9.3, z = double(k) - 7.9;
        const double r = std::sqrt(x * x + y * y + z * z);
        return 2.0 * std::exp(-0.5 * (r - 6.0) * (r - 6.0)) + 0.4 * std::sin(0.8 * x) * std::cos(0.5 * y + 0.3 * z) +
               3.0 * std::exp(-0.3 * ((x + 4) * (x + 4) + y * y + (z - 2) * (z - 2)));
    }, {0.4e-6, 0.25e-6, 0.3e-6}, {-2e-6, 1e-6, 0.5e-6});
}

// Positive over six decades: the auto scale is log (positive percentiles from the ranks).
FieldPtr decades(std::size_t nx) {
    return test::make_field({nx, 21, 19}, [=](std::size_t i, std::size_t j, std::size_t k) {
        const double x = double(i) - 0.6 * double(nx), y = double(j) - 10.2, z = double(k) - 8.7;
        return 1e4 * std::exp(-0.05 * (x * x + 2 * y * y + z * z)) + 1e-2 * (1.0 + 0.5 * std::sin(double(i + j + k)));
    }, {0.3e-6, 0.3e-6, 0.3e-6});
}

// The kernel steps of the node without the executor: this rank's part of the whole field (held by
// every rank), cast on the rows it reads, composited on rank 0.
Image composited(const render::VolumeScene& scene) {
    const Communicator& comm = world();
    const Grid3& g = scene.field->grid();
    const RowRange own = slab_rows(g.dims[0], comm.rank(), comm.size());
    const auto own_piece = value_as<ScalarField3D>(cut_rows(Value{scene.field}, own));
    const kernels::RenderedRows rows = kernels::rendered_rows(*own_piece, g, comm);
    EXPECT_TRUE(rows.error.empty()) << rows.error;
    const render::RaycastPart part = kernels::rank_part(rows, comm.rank());
    const render::RowSpan need = render::raycast_part_rows(scene, part);
    render::VolumeScene mine = scene;
    mine.field = value_as<ScalarField3D>(cut_rows(Value{scene.field}, RowRange{need.begin, need.end - need.begin}));
    const render::PartialImage all = kernels::composite_on_root(render::render_raycast_part(mine, part), scene.camera, comm);
    return comm.rank() == 0 ? render::finish_partial(all, scene.background) : Image{};
}

render::VolumeScene scene_for(const FieldPtr& f, render::OrbitView view, render::Compositing c, bool shading) {
    render::VolumeScene s;
    s.field = f;
    render::TransferSpec spec;
    spec.colormap = render::Colormap::Diverging;
    spec.lo = -3.0, spec.hi = 3.0;
    spec.ramp = render::AlphaRamp::FromCentre;
    spec.opacity_scale = 0.8;
    spec.opacity_exponent = 1.5;
    spec.opacity_reference_length_m = 0.5e-6;
    s.transfer = render::build_transfer_function(spec);
    Vec3 lo, hi;
    render::field_box(f->grid(), lo, hi);
    s.width = 80, s.height = 64, s.slices = 100;
    s.camera = render::orbit_camera(lo, hi, view, 80.0 / 64.0);
    s.compositing = c;
    s.shading = shading;
    s.precision = render::TexturePrecision::F16;
    s.background = {0.2f, 0.1f, 0.05f, 1.0f};
    return s;
}

TEST(VolumeRenderMpi, TheRanksPartsCompositedOnRankZeroAreTheSerialImage) {
    const auto f = structured(37);
    double worst = 0.0;
    for (const render::OrbitView view : {render::OrbitView{0.0, 10.0, 0.0, render::UpAxis::Z},
                                         render::OrbitView{180.0, -25.0, 0.0, render::UpAxis::Z},
                                         render::OrbitView{90.0, 0.0, 0.0, render::UpAxis::Z},
                                         render::OrbitView{20.0, 30.0, 3e-6, render::UpAxis::Y}})
        for (auto c : {render::Compositing::Jittered, render::Compositing::Point, render::Compositing::Preintegrated}) {
            const render::VolumeScene scene = scene_for(f, view, c, true);
            const Image image = composited(scene);
            if (world().rank() != 0) {
                EXPECT_TRUE(image.rgba.empty());
                continue;
            }
            const render::ImageDifference d = render::image_difference(image, render::render_raycast(scene));
            EXPECT_LE(d.rms, kRms) << "azimuth " << view.azimuth_deg << ", compositing " << int(c);
            EXPECT_LE(d.max, 1);
            worst = std::max(worst, d.rms);
        }
    if (world().rank() == 0)
        std::printf("[%d ranks] composited parts vs render_raycast: worst RMS %.4f\n", world().size(), worst);
}

using test::run_graph;

// Writes the test fields once (rank 0), for every test of this file.
void write_fields(const SharedDir& dir) {
    if (world().rank() == 0) {
        const std::pair<const char*, FieldPtr> fields[] = {
            {"a23.h5", structured(23)}, {"a37.h5", structured(37)}, {"nan37.h5", structured(37, true)},
            {"log37.h5", decades(37)}};
        for (const auto& [file, f] : fields)
            test::run_node("WriteHDF5", {{"field", Value{f}}}, {{"file", std::string(file)}, {"field_name", std::string("/f")}},
                           {}, dir.path());
    }
    world().barrier();
}

Graph render_graph(const SharedDir& dir, const std::string& file, const std::string& params, bool gradient = false,
                   bool mesh = false) {
    std::string nodes = R"({"id": "read", "type": "ReadHDF5", "params": {"file": ")" + file +
                        R"(", "dataset": "/f"}}, {"id": "render", "type": "VolumeRender", "params": {"method": "raycast")" +
                        (params.empty() ? std::string() : ", " + params) + "}}";
    std::string links = R"({"from": "read.field", "to": "render.field"})";
    if (gradient) {
        // Beside it, a stencil: the reader reads ghost rows too, so the pieces hold more than their rows.
        nodes += R"(, {"id": "grad", "type": "Gradient", "params": {"order": "4"}})";
        links += R"(, {"from": "read.field", "to": "grad.field"})";
    }
    if (mesh) {
        nodes += R"(, {"id": "iso", "type": "Isosurface", "params": {"mode": "value", "value": 1.5}})";
        links += R"(, {"from": "read.field", "to": "iso.field"}, {"from": "iso.mesh", "to": "render.meshes"})";
    }
    return test::graph_from(R"("nodes": [)" + nodes + R"(], "links": [)" + links + "]", dir.path());
}

struct Case {
    std::string file, params;
    bool gradient = false;
};

TEST(VolumeRenderMpi, TheNodeOnRanksGivesTheSerialImageOnRankZero) {
    SharedDir dir;
    write_fields(dir);
    const std::string small = R"("width": 96, "height": 72, "overlays": false)";
    const std::vector<Case> cases = {
        // The auto defaults: fit visible, jittered, f16, 64 slices.
        {"a23.h5", small},
        {"a37.h5", small, true},
        // Rays towards -x (from +x), towards +x (from -x), across x, along x.
        {"a37.h5", small + R"(, "azimuth": 0, "elevation": 10, "compositing": "point", "shading": "on")"},
        {"a23.h5", small + R"(, "azimuth": 180, "elevation": -20, "compositing": "preintegrated", "shading": "on", "fit": "box")"},
        {"a37.h5", small + R"(, "azimuth": 90, "elevation": 0, "shading": "on", "texture_precision": "f32", "slices": 150)"},
        {"a23.h5", small + R"(, "up_axis": "x", "elevation": 89, "compositing": "preintegrated", "texture_precision": "u8")"},
        // Close by (perspective: rays both ways along x), and the overlays refitting the camera.
        {"a37.h5", small + R"(, "distance": 4e-6, "azimuth": 60, "elevation": 30, "up_axis": "y", "compositing": "preintegrated")"},
        {"a37.h5", R"("width": 200, "height": 160, "overlays": true, "shading": "on")"},
        {"a23.h5", R"("width": 200, "height": 160, "overlays": true, "fit": "box", "background": [0.9, 0.9, 0.8])"},
        // fit = box from close by: the request crops x, away from some ranks' slabs.
        {"a37.h5", small + R"(, "fit": "box", "distance": 4e-6, "azimuth": -90, "elevation": 0, "shading": "on")"},
        {"a37.h5", small + R"(, "fit": "box", "distance": 5e-6, "azimuth": -60, "elevation": 20, "compositing": "preintegrated")"},
        {"a37.h5", small + R"(, "fit": "box", "distance": 5e-6, "azimuth": -60, "elevation": 20)", true},
        // Strided pieces (samples about 4 pixels apart), NaN with u8 (F16 on every rank), log scales.
        {"a37.h5", R"("width": 48, "height": 40, "overlays": false, "detail": "4", "fit": "box")"},
        {"nan37.h5", small + R"(, "texture_precision": "u8", "azimuth": 0, "elevation": 0)"},
        {"log37.h5", small + R"(, "shading": "on", "compositing": "point")", true},
        {"a37.h5", small + R"(, "scale": "log", "azimuth": -30)"},
        {"a23.h5", small + R"(, "scale": "symlog", "colour_map": "two_colour", "range": "manual", "range_lo": -1, "range_hi": 3)"},
    };
    double worst = 0.0;
    int worst_max = 0;
    for (const Case& c : cases) {
        SCOPED_TRACE(c.file + ": " + c.params);
        const Graph g = render_graph(dir, c.file, c.params, c.gradient);
        const RunResult dist = run_graph(g, dir.path(), true);
        ASSERT_TRUE(dist.ok()) << dist.find("render")->error;
        const NodeRecord* r = dist.find("render");
        EXPECT_EQ(r->distributed, world().size() > 1);
        if (c.params.find("detail") != std::string::npos) {
            // The pieces are every k-th row (the reader read them so): k >= 2.
            const auto piece = value_as<ScalarField3D>(dist.find("read")->outputs.at("field"));
            ASSERT_TRUE(piece);
            EXPECT_GE(piece->grid().spacing[0], 1.99 * 0.4e-6);
        }
        const double lo = std::get<double>(r->outputs.at("value_lo")), hi = std::get<double>(r->outputs.at("value_hi"));
        EXPECT_EQ(world().allreduce(lo, ReduceOp::Max), world().allreduce(lo, ReduceOp::Min));
        EXPECT_EQ(world().allreduce(hi, ReduceOp::Max), world().allreduce(hi, ReduceOp::Min));
        if (world().rank() != 0) continue;
        const RunResult serial = run_graph(g, dir.path(), false);
        ASSERT_TRUE(serial.ok());
        const NodeRecord* want = serial.find("render");
        if (c.params.find(R"("fit": "box", "distance")") != std::string::npos && !c.gradient) {
            // The serial run reads the rows in view only (the Gradient beside it would read all).
            const auto read = value_as<ScalarField3D>(serial.find("read")->outputs.at("field"));
            ASSERT_TRUE(read);
            EXPECT_LT(read->grid().dims[0], 30u);
        }
        EXPECT_EQ(lo, std::get<double>(want->outputs.at("value_lo")));
        EXPECT_EQ(hi, std::get<double>(want->outputs.at("value_hi")));
        const auto image = value_as<Image>(r->outputs.at("image"));
        const auto serial_image = value_as<Image>(want->outputs.at("image"));
        ASSERT_TRUE(image && serial_image);
        const std::string& choices = std::get<std::string>(r->outputs.at("choices"));
        if (world().size() > 1) {
            EXPECT_NE(choices.find("sort-last"), std::string::npos) << choices;
        }
        const render::ImageDifference d = render::image_difference(*image, *serial_image);
        EXPECT_LE(d.rms, kRms);
        EXPECT_LE(d.max, 1);
        worst = std::max(worst, d.rms);
        worst_max = std::max(worst_max, d.max);
        std::printf("[%d ranks] %s {%s}: RMS %.4f, max %d\n", world().size(), c.file.c_str(), c.params.c_str(), d.rms,
                    d.max);
    }
    if (world().rank() == 0)
        std::printf("[%d ranks] VolumeRender on ranks vs serial: worst RMS %.4f, worst max %d\n", world().size(), worst,
                    worst_max);
}

TEST(VolumeRenderMpi, AMeshGathersTheFieldToRankZeroAndGivesTheSerialImageExactly) {
    SharedDir dir;
    write_fields(dir);
    const Graph g = render_graph(dir, "a37.h5", R"("width": 96, "height": 72, "overlays": false)", false, true);
    const RunResult dist = run_graph(g, dir.path(), true);
    ASSERT_TRUE(dist.ok()) << dist.find("render")->error;
    if (world().rank() != 0) return;
    const RunResult serial = run_graph(g, dir.path(), false);
    ASSERT_TRUE(serial.ok());
    const NodeRecord* r = dist.find("render");
    const auto image = value_as<Image>(r->outputs.at("image"));
    const auto serial_image = value_as<Image>(serial.find("render")->outputs.at("image"));
    ASSERT_TRUE(image && serial_image);
    EXPECT_TRUE(image->rgba == serial_image->rgba);
    const std::string& choices = std::get<std::string>(r->outputs.at("choices"));
    if (world().size() > 1) {
        EXPECT_NE(choices.find("gathered to rank 0"), std::string::npos) << choices;
    }
}

TEST(VolumeRenderMpi, ErrorsAreRaisedOnEveryRankAlike) {
    SharedDir dir;
    write_fields(dir);
    for (const std::string params : {R"("range": "manual", "range_lo": 2, "range_hi": 1)", R"("detail": "fine")"}) {
        SCOPED_TRACE(params);
        const RunResult dist = run_graph(render_graph(dir, "a23.h5", params), dir.path(), true);
        const NodeRecord* r = dist.find("render");
        EXPECT_FALSE(dist.ok());
        EXPECT_EQ(r->status, NodeStatus::Failed);
        ASSERT_TRUE(r->error_code.has_value());
        EXPECT_EQ(*r->error_code, ErrorCode::BadParameter);
    }
    // With a mesh (rank 0 renders the gathered field): rank 0's error reaches every rank.
    const RunResult gathered =
        run_graph(render_graph(dir, "a23.h5", R"("range": "manual", "range_lo": 2, "range_hi": 1)", false, true),
                  dir.path(), true);
    EXPECT_FALSE(gathered.ok());
    EXPECT_EQ(gathered.find("render")->status, NodeStatus::Failed);
    EXPECT_NE(gathered.find("render")->error.find("range_hi"), std::string::npos) << gathered.find("render")->error;
}

// The full-size wakefield (241 x 401 x 401 float32), 512 x 512, the defaults: time of the
// distributed render against the serial one on rank 0 (run by hand: --gtest_also_run_disabled_tests).
TEST(VolumeRenderMpi, DISABLED_FullWakefieldTimes) {
    SharedDir dir;
    if (world().rank() == 0) {
        const Graph make = test::graph_from(R"("nodes": [{"id": "src", "type": "SyntheticWakefield"},
            {"id": "w", "type": "WriteHDF5", "params": {"file": "wake.h5", "field_name": "/rho"}}],
            "links": [{"from": "src.rho", "to": "w.field"}])", dir.path());
        ASSERT_TRUE(run_graph(make, dir.path(), false).ok());
    }
    world().barrier();
    const Graph g = test::graph_from(R"("nodes": [{"id": "read", "type": "ReadHDF5", "params": {"file": "wake.h5"}},
        {"id": "render", "type": "VolumeRender", "params": {"method": "raycast", "overlays": false}}],
        "links": [{"from": "read.field", "to": "render.field"}])", dir.path());
    const auto t0 = std::chrono::steady_clock::now();
    const RunResult dist = run_graph(g, dir.path(), true);
    const double dist_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_TRUE(dist.ok()) << dist.find("render")->error;
    const double node_s = world().allreduce(dist.find("render")->wall_seconds, ReduceOp::Max);
    if (world().rank() != 0) return;
    const auto t1 = std::chrono::steady_clock::now();
    const RunResult serial = run_graph(g, dir.path(), false);
    const double serial_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    ASSERT_TRUE(serial.ok());
    const render::ImageDifference d = render::image_difference(*value_as<Image>(dist.find("render")->outputs.at("image")),
                                                               *value_as<Image>(serial.find("render")->outputs.at("image")));
    std::printf("[%d ranks] full wakefield 512 x 512: run %.2f s (render node %.2f s, slowest rank) vs serial run %.2f s "
                "(render node %.2f s); RMS %.4f, max %d\n",
                world().size(), dist_s, node_s, serial_s, serial.find("render")->wall_seconds, d.rms, d.max);
    EXPECT_LE(d.rms, kRms);
}

// The casting work alone, in one process: render_raycast on the full wakefield against each of P
// parts cast on the rows it reads (what one rank casts), 512 x 512, 64 jittered slices, f16.
TEST(VolumeRenderMpi, DISABLED_PartCastTimes) {
    if (world().rank() != 0) return;
    kernels::WakefieldParams p;
    const auto f = std::make_shared<const ScalarField3D>(kernels::wakefield_rho(p, Precision::Float32));
    render::VolumeScene scene;
    scene.field = f;
    render::TransferSpec spec;
    spec.colormap = render::Colormap::Diverging;
    spec.lo = -2e6, spec.hi = 2e6;
    spec.ramp = render::AlphaRamp::FromCentre;
    spec.opacity_scale = 0.6;
    spec.opacity_exponent = 2.0;
    Vec3 lo, hi;
    render::field_box(f->grid(), lo, hi);
    spec.opacity_reference_length_m = 5.9e-5 / 30.0;
    scene.transfer = render::build_transfer_function(spec);
    scene.width = scene.height = 512;
    scene.slices = 64;
    scene.precision = render::TexturePrecision::F16;
    scene.camera = render::orbit_camera(lo, hi, {-110.0, 15.0, 0.0, render::UpAxis::Z}, 1.0);
    auto seconds = [](auto&& work) {
        const auto t = std::chrono::steady_clock::now();
        work();
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    };
    Image whole;
    const double serial = seconds([&] { whole = render::render_raycast(scene); });
    for (int parts : {2, 4}) {
        double sum = 0.0, most = 0.0;
        render::PartialImage acc;
        for (int q = 0; q < parts; ++q) {
            const RowRange own = slab_rows(f->grid().dims[0], q, parts);
            render::RaycastPart part;
            part.whole = f->grid();
            part.x_lo = q == 0 ? -std::numeric_limits<double>::infinity() : lo[0] + double(own.begin) * f->grid().spacing[0];
            part.x_hi = q + 1 == parts ? std::numeric_limits<double>::infinity() : lo[0] + double(own.end()) * f->grid().spacing[0];
            const render::RowSpan need = render::raycast_part_rows(scene, part);
            render::VolumeScene mine = scene;
            mine.field = value_as<ScalarField3D>(cut_rows(Value{f}, RowRange{need.begin, need.end - need.begin}));
            render::PartialImage image;
            const double t = seconds([&] { image = render::render_raycast_part(mine, part); });
            sum += t, most = std::max(most, t);
            if (q == 0) acc = std::move(image);
            else render::composite_beyond(acc, image, scene.camera);
        }
        const double d = render::image_difference(render::finish_partial(acc, scene.background), whole).rms;
        std::printf("full wakefield 512 x 512: render_raycast %.2f s; %d parts: slowest %.2f s, all %.2f s; RMS %.4f\n",
                    serial, parts, most, sum, d);
    }
}

}  // namespace
}  // namespace pf
