// The pool of released large buffers (core/sample_memory.hpp): reuse, its bounds, and that nodes
// writing into reused (stale) memory still give exactly the results of fresh memory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "core/sample_memory.hpp"
#include "tests/support/node_harness.hpp"

namespace pf {
namespace {
namespace sample_memory_test {

#define SKIP_WITHOUT_POOL()                                                                            \
    if (large_pool_capacity() < 8 * kLargeBytes)                                                       \
    GTEST_SKIP() << "the buffer pool keeps nothing in this build (sanitizers) or with this "           \
                    "PLASMAFLOW_BUFFER_POOL, so there is no reuse to test"

TEST(LargeBufferPool, ReleasedBufferOfTheSameSizeIsReusedAndSmallerOnesAreNot) {
    SKIP_WITHOUT_POOL();
    large_pool_release_all();
    const std::size_t bytes = kLargeBytes + 12345;
    bool reused = true;
    void* a = large_acquire(bytes, false, &reused);
    EXPECT_FALSE(reused);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(a) % kHugePageBytes, 0u);
    std::memset(a, 1, bytes);
    large_release(a, bytes);
    EXPECT_GE(large_pool_stats().kept_bytes, bytes);
    void* b = large_acquire(bytes - 1000, false, &reused);  // the same size class
    EXPECT_TRUE(reused);
    EXPECT_EQ(a, b);
    EXPECT_EQ(large_pool_stats().kept_bytes, 0u);
    large_release(b, bytes - 1000);
    // A request well above the kept buffer's size (more than 5/4 of it) is not served from it.
    void* c = large_acquire(2 * bytes, false, &reused);
    EXPECT_FALSE(reused);
    // A request far below it is not either (it would waste most of the buffer).
    large_release(c, 2 * bytes);
    void* d = large_acquire(bytes, false, &reused);
    EXPECT_FALSE(reused) << "a buffer of twice the size must not serve this request";
    large_release(d, bytes);
    large_pool_release_all();
    EXPECT_EQ(large_pool_stats().kept_bytes, 0u);
}

TEST(LargeBufferPool, SmallRequestsBypassThePool) {
    bool reused = true;
    void* p = large_acquire(1000, true, &reused);
    EXPECT_FALSE(reused);
    large_release(p, 1000);
    large_pool_release_all();
    EXPECT_EQ(large_pool_stats().kept_bytes, 0u);
}

// What the pool keeps plus what is in use never exceeds the peak in use (in the sizes asked for,
// each up to the 5/4 a reused buffer may be larger), over a random sequence of requests.
TEST(LargeBufferPool, KeptPlusLiveStaysUnderThePeakWithoutThePool) {
    SKIP_WITHOUT_POOL();
    large_pool_release_all();
    std::mt19937 rng(7);
    std::uniform_int_distribution<std::size_t> size(kLargeBytes, 6 * kLargeBytes);
    std::vector<std::pair<void*, std::size_t>> live;
    std::size_t live_bytes = 0, peak = 0;
    for (int step = 0; step < 200; ++step) {
        if (live.size() < 5 && (live.empty() || rng() % 2)) {
            const std::size_t b = size(rng) / kHugePageBytes * kHugePageBytes;
            live.emplace_back(large_acquire(b, false), b);
            live_bytes += b;
            peak = std::max(peak, live_bytes);
        } else {
            const std::size_t i = rng() % live.size();
            large_release(live[i].first, live[i].second);
            live_bytes -= live[i].second;
            live.erase(live.begin() + static_cast<std::ptrdiff_t>(i));
        }
        const std::size_t kept = large_pool_stats().kept_bytes;
        ASSERT_LE(kept + live_bytes, peak + peak / 4) << "step " << step;
        ASSERT_LE(kept, large_pool_capacity());
    }
    for (auto& [p, b] : live) large_release(p, b);
    EXPECT_GT(large_pool_stats().reused, 0u);
    large_pool_release_all();
}

// Leaves `count` NaN-filled buffers of `bytes` in the pool: what a node allocates next of that size
// holds NaN wherever it fails to write.
void poison_pool(std::size_t bytes, int count) {
    std::vector<void*> held;
    for (int i = 0; i < count; ++i) {
        void* p = large_acquire(bytes, true);
        const float nan = std::numeric_limits<float>::quiet_NaN();
        std::fill_n(static_cast<float*>(p), bytes / sizeof(float), nan);
        held.push_back(p);
    }
    for (void* p : held) large_release(p, bytes);
}

template <class T>
std::vector<T> samples_of(const ScalarField3D& f) {
    return std::get<SampleArray<T>>(f.samples()).to_vector();
}

// Nodes that write into reused memory: Gradient (three components), Magnitude and the potential
// of every boundary give bit-identical results with NaN-filled memory in the pool.
TEST(LargeBufferPool, NodesGiveTheSameResultsInReusedStaleMemory) {
    SKIP_WITHOUT_POOL();
    const Dims3 dims{32, 256, 1024};  // 8 Mi samples: 32 MiB per float32 field, a pooled size
    auto rho = test::make_field(dims, [](std::size_t i, std::size_t j, std::size_t k) {
        return 1e-6 * std::exp(-0.01 * ((i - 16.0) * (i - 16.0) + (j - 128.0) * (j - 128.0) + (k - 512.0) * (k - 512.0) * 0.01));
    }, {1e-7, 1e-7, 1e-7});
    const std::size_t field_bytes = dims[0] * dims[1] * dims[2] * sizeof(float);
    for (const std::string boundary : {"free", "periodic", "dirichlet"}) {
        large_pool_release_all();
        const auto fresh = test::run_node("PotentialFromDensity", {{"density", rho}}, {{"boundary", Value{boundary}}});
        const auto V = fresh.get<ScalarField3D>("potential");
        const auto grad_fresh = test::run_node("Gradient", {{"field", V}});
        const auto mag_fresh = test::run_node("Magnitude", {{"field", grad_fresh.outputs.at("gradient")}});
        const auto a = samples_of<float>(*V);
        const auto ga = grad_fresh.get<VectorField3D>("gradient");
        const auto ma = samples_of<float>(*mag_fresh.get<ScalarField3D>("magnitude"));

        large_pool_release_all();
        poison_pool(field_bytes, 10);  // the solver's larger work buffers, missing, drop the oldest few
        const auto stale = test::run_node("PotentialFromDensity", {{"density", rho}}, {{"boundary", Value{boundary}}});
        const auto V2 = stale.get<ScalarField3D>("potential");
        EXPECT_EQ(samples_of<float>(*V2), a) << boundary;
        poison_pool(field_bytes, 5);
        const auto grad_stale = test::run_node("Gradient", {{"field", V2}});
        const auto gb = grad_stale.get<VectorField3D>("gradient");
        for (int c = 0; c < 3; ++c)
            EXPECT_TRUE(std::get<SampleArray<float>>(gb->component(c)) == std::get<SampleArray<float>>(ga->component(c)))
                << boundary << " component " << c;
        poison_pool(field_bytes, 5);
        const auto mag_stale = test::run_node("Magnitude", {{"field", grad_stale.outputs.at("gradient")}});
        EXPECT_EQ(samples_of<float>(*mag_stale.get<ScalarField3D>("magnitude")), ma) << boundary;
        EXPECT_GT(large_pool_stats().reused, 0u);
    }
    large_pool_release_all();
}

}  // namespace sample_memory_test
}  // namespace
}  // namespace pf

#undef SKIP_WITHOUT_POOL  // file-local (the tests build as unity batches)
