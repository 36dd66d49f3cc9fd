// The GL render thread: every GL call on one thread, jobs from TBB tasks, kept textures, shutdown.
#include <gtest/gtest.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <random>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "render/gl/gl_renderer.hpp"
#include "render/gl/render_thread.hpp"
#include "tests/render_gl/gl_test_support.hpp"

namespace pf::test {
namespace {
namespace render_thread_test {

using render::gl::RenderThread;

std::thread::id render_thread_id() {
    return RenderThread::instance().call([](render::gl::Context&, auto&) { return std::this_thread::get_id(); });
}

// A field with structure (so that cameras give different pictures) whose values depend on `seed`.
std::shared_ptr<const ScalarField3D> wavy_field(int seed, Dims3 dims = {20, 24, 22}) {
    Grid3 g{dims, {1e-7, 1e-7, 1e-7}, {0, 0, 0}};
    std::vector<float> v(g.size());
    for (std::size_t i = 0; i < dims[0]; ++i)
        for (std::size_t j = 0; j < dims[1]; ++j)
            for (std::size_t k = 0; k < dims[2]; ++k)
                v[g.index(i, j, k)] = static_cast<float>(
                    std::sin(0.3 * double(i) + 0.1 * seed) * std::cos(0.4 * double(j)) * (double(k) / double(dims[2])));
    return std::make_shared<const ScalarField3D>(g, std::move(v), "rho", "C/m^3");
}

render::VolumeScene wavy_scene(std::shared_ptr<const ScalarField3D> field, double azimuth, std::size_t size = 48) {
    render::TransferFunction tf = flat_transfer({0.9f, 0.6f, 0.3f, 0.35f}, 5e-7, -1.0, 1.0);
    for (std::size_t i = 0; i < tf.lut.size(); ++i) {
        const float t = (float(i) + 0.5f) / float(tf.lut.size());
        tf.lut[i] = {t, 0.4f, 1.0f - t, std::abs(2.0f * t - 1.0f) * 0.6f};
    }
    render::VolumeScene s = face_on_scene(field, tf, size, 48);
    Vec3 lo{}, hi{};
    render::field_box(field->grid(), lo, hi);
    s.camera = render::orbit_camera(lo, hi, render::OrbitView{azimuth, 20.0, 0.0}, 1.0);
    return s;
}

TEST(RenderThread, EveryJobRunsOnTheOneRenderThread) {
    PF_REQUIRE_GL();
    const std::thread::id id = render_thread_id();
    EXPECT_NE(id, std::this_thread::get_id());
    std::set<std::thread::id> seen;
    std::mutex m;
    tbb::task_arena arena(4);
    arena.execute([&] {
        tbb::parallel_for(0, 64, [&](int) {
            const auto got = render_thread_id();
            std::lock_guard lock(m);
            seen.insert(got);
        });
    });
    EXPECT_EQ(seen, std::set<std::thread::id>{id});
}

TEST(RenderThread, ExceptionsReachTheCallerAndNestedJobsRunInline) {
    PF_REQUIRE_GL();
    RenderThread& t = RenderThread::instance();
    EXPECT_THROW(t.call([](render::gl::Context&, auto&) -> int { throw std::invalid_argument("bad scene"); }),
                 std::invalid_argument);
    // A job that submits a job: run in order on the same thread instead of deadlocking.
    const int v = t.call([&](render::gl::Context&, auto&) {
        return t.call([](render::gl::Context&, auto&) { return 41; }) + 1;
    });
    EXPECT_EQ(v, 42);
    EXPECT_THROW(t.call([](render::gl::Context&, auto&) { RenderThread::shutdown(); }), std::logic_error);
}

// Shutdown stops the thread in order; the next use starts a new one with a new context.
TEST(RenderThread, ShutdownThenRestart) {
    PF_REQUIRE_GL();
    const auto scene = wavy_scene(wavy_field(1), 30.0);
    const Image before = render::render_slicing(scene);
    RenderThread::shutdown();
    RenderThread::shutdown();  // idempotent
    EXPECT_EQ(render::kept_textures().count, 0u);  // (restarts the thread) nothing survived
    EXPECT_FALSE(RenderThread::instance().description().empty());
    render::SlicingReport report;
    EXPECT_EQ(render::render_slicing(scene, &report).rgba, before.rgba);
    EXPECT_TRUE(report.uploaded);
}

// Eight renders at once from TBB tasks (in an arena of 4 threads, so tasks queue and workers steal)
// while other tasks allocate and free memory: every image is its sequential reference, on both
// backends. Before the render thread, renders made contexts on the workers that ran them.
void concurrent_renders(const char* backend) {
    BackendScope scope(backend);
    if (auto why = render::gl_unavailable_reason()) GTEST_SKIP() << backend << ": " << *why;
    std::cout << backend << ": " << RenderThread::instance().description() << "\n";
    constexpr int kRenders = 8, kRounds = 3;
    std::vector<render::VolumeScene> scenes;
    std::vector<Image> expected;
    for (int i = 0; i < kRenders; ++i) {
        scenes.push_back(wavy_scene(wavy_field(i), -120.0 + 30.0 * i));
        expected.push_back(render::render_slicing(scenes.back()));
    }
    render::drop_kept_textures();
    std::atomic<int> renders_left{kRenders};
    std::atomic<int> mismatches{0};
    tbb::task_arena arena(4);
    arena.execute([&] {
        tbb::task_group g;
        for (int i = 0; i < kRenders; ++i)
            g.run([&, i] {
                for (int round = 0; round < kRounds; ++round) {
                    if (round == 1) render::drop_kept_textures();  // classify and upload again, concurrently
                    if (render::render_slicing(scenes[static_cast<std::size_t>(i)]).rgba !=
                        expected[static_cast<std::size_t>(i)].rgba)
                        ++mismatches;
                }
                --renders_left;
            });
        for (int i = 0; i < kRenders; ++i)
            g.run([&, i] {
                std::mt19937 rng(static_cast<unsigned>(i));
                std::vector<std::vector<char>> blocks;
                while (renders_left.load() > 0) {
                    blocks.emplace_back(std::uniform_int_distribution<std::size_t>(16, 1 << 16)(rng), char(i));
                    if (blocks.size() > 64) blocks.erase(blocks.begin(), blocks.begin() + 32);
                    tbb::parallel_for(0, 4, [&](int) { std::vector<double> scratch(1000 + 37 * i, 1.0); });
                }
            });
        g.wait();
    });
    EXPECT_EQ(mismatches.load(), 0);
}

TEST(RenderThread, EightConcurrentTbbRendersWhileOthersAllocateOSMesa) { concurrent_renders("osmesa"); }
TEST(RenderThread, EightConcurrentTbbRendersWhileOthersAllocateEgl) { concurrent_renders("egl"); }

// A second image of the same field with another camera draws with the kept texture, and is the
// image a fresh upload gives; another value range classifies again.
TEST(RenderThread, KeptTextureServesAnotherCamera) {
    PF_REQUIRE_GL();
    render::drop_kept_textures();
    auto field = wavy_field(3);
    auto scene = wavy_scene(field, 10.0);
    render::SlicingReport first, second, fresh, ranged;
    const Image a = render::render_slicing(scene, &first);
    EXPECT_TRUE(first.uploaded);
    scene = wavy_scene(field, 70.0);
    const Image b = render::render_slicing(scene, &second);
    EXPECT_FALSE(second.uploaded);
    EXPECT_EQ(second.upload_s, 0.0);
    EXPECT_EQ(second.texture_dims, first.texture_dims);
    EXPECT_GT(image_diff(a, b).rms, 1.0);  // the view did change
    render::drop_kept_textures();
    EXPECT_EQ(render::render_slicing(scene, &fresh).rgba, b.rgba);
    EXPECT_TRUE(fresh.uploaded);
    // Another colour table over the same range: still the kept texture.
    for (auto& c : scene.transfer.lut) c[0] = 1.0f - c[0];
    render::SlicingReport recoloured;
    render::render_slicing(scene, &recoloured);
    EXPECT_FALSE(recoloured.uploaded);
    scene.transfer.hi = 2.0;  // another value mapping: classified again
    render::render_slicing(scene, &ranged);
    EXPECT_TRUE(ranged.uploaded);
    EXPECT_EQ(render::kept_textures().count, 2u);
}

// A kept texture goes when its field goes (the executor's cache evicted it), and the budget holds.
TEST(RenderThread, KeptTexturesFollowTheFieldsAndTheBudget) {
    PF_REQUIRE_GL();
    render::drop_kept_textures();
    {
        auto gone = wavy_field(4);
        render::render_slicing(wavy_scene(gone, 0.0));
        EXPECT_EQ(render::kept_textures().count, 1u);
    }
    auto kept = wavy_field(5);
    render::render_slicing(wavy_scene(kept, 0.0));  // its upload drops the texture of the freed field
    const auto k = render::kept_textures();
    EXPECT_EQ(k.count, 1u);
    EXPECT_EQ(k.bytes, 20u * 24u * 22u * 4u);  // the scene's f32 texture
    setenv("PLASMAFLOW_GL_TEXTURE_MB", "0.01", 1);  // less than one such texture: only the newest stays
    auto other = wavy_field(6);
    render::SlicingReport r1, r2;
    render::render_slicing(wavy_scene(other, 0.0), &r1);
    render::render_slicing(wavy_scene(kept, 0.0), &r2);
    unsetenv("PLASMAFLOW_GL_TEXTURE_MB");
    EXPECT_TRUE(r1.uploaded);
    EXPECT_TRUE(r2.uploaded);  // evicted by `other`'s upload, least recently used first
    EXPECT_EQ(render::kept_textures().count, 1u);
}

}  // namespace render_thread_test
}  // namespace
}  // namespace pf::test
