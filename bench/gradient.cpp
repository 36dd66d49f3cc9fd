// Gradient node on the paper's full grid (241 x 401 x 401 float32, a smooth potential-like field,
// spacing 0.1 um): order 2 and 4, with 1 and 2 TBB threads (a task arena, as the executor runs
// nodes). Each timed call is the node's whole compute: the three 155 MB output arrays are
// allocated inside it (their release is not timed). Each case runs twice: "outputs reused", where
// the previous call's released outputs come back from the buffer pool (core/sample_memory.hpp)
// already faulted in, as on a re-run in the editor or the next timestep of a batch; and
// "fresh memory", where the pool is emptied before each call, so every output page is faulted in. The reference, measured in the same run,
// is numpy.gradient of the same-shaped float32 array (bench/numpy_gradient.py, best of 3, run
// with $PLASMAFLOW_PYTHON, else /usr/bin/python3, else python3). Two context rows time only the
// allocation of three zero-filled std::vector<float> of that size, with and without the
// huge-page advice and parallel fault-in Gradient uses. Target: Gradient at least 4x faster than numpy.
// Run: build/bench/bench_gradient   (Google Benchmark's table, then the summary table)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <sys/mman.h>

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include "core/node_type.hpp"
#include "core/sample_memory.hpp"
#include "nodes/register_all_nodes.hpp"

#ifndef PLASMAFLOW_BENCH_DIR
#define PLASMAFLOW_BENCH_DIR "bench"
#endif

namespace {

using namespace pf;

constexpr std::size_t kNx = 241, kNy = 401, kNz = 401;

const NodeRegistry& registry() { return built_in_registry(); }

// sin(0.05 i) cos(0.03 j) + 1e-3 (k - nz/2)^2, the same field as numpy_gradient.py.
const std::shared_ptr<const ScalarField3D>& field() {
    static const auto f = [] {
        Grid3 g{{kNx, kNy, kNz}, {1e-7, 1e-7, 1e-7}, {0, 0, 0}};
        std::vector<float> v(g.size());
        tbb::parallel_for(std::size_t{0}, kNx, [&](std::size_t i) {
            for (std::size_t j = 0; j < kNy; ++j)
                for (std::size_t k = 0; k < kNz; ++k) {
                    const double dk = static_cast<double>(k) - kNz / 2.0;
                    v[g.index(i, j, k)] = static_cast<float>(std::sin(0.05 * static_cast<double>(i)) *
                                                                 std::cos(0.03 * static_cast<double>(j)) +
                                                             1e-3 * dk * dk);
                }
        });
        return std::make_shared<const ScalarField3D>(g, std::move(v), "V", "V");
    }();
    return f;
}

std::map<std::string, double>& best() {
    static std::map<std::string, double> r;  // case -> best seconds
    return r;
}

using Clock = std::chrono::steady_clock;

void BM_Gradient(benchmark::State& state) {
    const std::string order = std::to_string(state.range(0));
    const int threads = static_cast<int>(state.range(1));
    const bool fresh = state.range(2) == 0;  // 0: the pool is emptied first, so outputs fault fresh memory in
    const NodeType* t = registry().find("Gradient");
    ValueMap inputs{{"field", field()}};
    ValueMap params;  // every parameter at its default (backend auto: the CPU here), then the case's
    for (const auto& d : t->decl.params) params[d.key] = d.default_value;
    params["order"] = Value{order};
    params["negate"] = Value{true};
    tbb::task_arena arena(threads);
    double fastest = std::numeric_limits<double>::infinity();
    for (auto _ : state) {
        if (fresh) large_pool_release_all();
        ValueMap outputs;
        const auto t0 = Clock::now();
        arena.execute([&] {
            ComputeContext ctx(t->decl, "grad", inputs, params, outputs, nullptr, nullptr, {}, {});
            t->compute(ctx);
        });
        const double s = std::chrono::duration<double>(Clock::now() - t0).count();
        state.SetIterationTime(s);
        fastest = std::min(fastest, s);
        benchmark::DoNotOptimize(outputs);
    }  // the outputs are released here, outside the timed region
    best()["Gradient order " + order + ", " + std::to_string(threads) + " thread" + (threads > 1 ? "s" : "") +
           (fresh ? ", fresh memory" : ", outputs reused")] = fastest;
}

// Three zero-filled std::vector<float> of the grid's size; advise = what Gradient does first.
void BM_Allocate(benchmark::State& state) {
    const bool advise = state.range(0) == 1;
    const std::size_t n = kNx * kNy * kNz;
    double fastest = std::numeric_limits<double>::infinity();
    for (auto _ : state) {
        std::vector<float> v[3];
        const auto t0 = Clock::now();
        for (auto& x : v) {
            x.reserve(n);
            if (advise) {
                constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
                const auto base = reinterpret_cast<std::uintptr_t>(x.data());
                const std::uintptr_t lo = (base + kHuge - 1) & ~(kHuge - 1), hi = (base + n * sizeof(float)) & ~(kHuge - 1);
                madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
                tbb::parallel_for(lo, hi, 4 * kHuge, [hi](std::uintptr_t b) {
                    madvise(reinterpret_cast<void*>(b), std::min<std::uintptr_t>(4 * kHuge, hi - b), MADV_POPULATE_WRITE);
                });
            }
            x.resize(n);
        }
        const double s = std::chrono::duration<double>(Clock::now() - t0).count();
        state.SetIterationTime(s);
        fastest = std::min(fastest, s);
        benchmark::DoNotOptimize(v);
    }
    best()[advise ? "(allocation only, huge pages faulted in by 2 threads)" : "(allocation only, 4 KiB pages, 1 thread)"] = fastest;
}

BENCHMARK(BM_Gradient)
    ->ArgsProduct({{2, 4}, {1, 2}, {1, 0}})
    ->ArgNames({"order", "threads", "pool"})
    ->UseManualTime()
    ->MinTime(2.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Allocate)->Arg(1)->Arg(0)->ArgName("huge_pages")->UseManualTime()->Iterations(3)->Unit(benchmark::kMillisecond);

std::string python() {
    if (const char* p = std::getenv("PLASMAFLOW_PYTHON")) return p;
    return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

// numpy.gradient's best-of-3 seconds, or a negative number when the reference could not run.
double numpy_seconds() {
    const std::string cmd = python() + " " + PLASMAFLOW_BENCH_DIR + "/numpy_gradient.py " + std::to_string(kNx) + " " +
                            std::to_string(kNy) + " " + std::to_string(kNz);
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return -1;
    char buf[256] = {};
    const bool got = std::fgets(buf, sizeof buf, p) != nullptr;
    const int rc = pclose(p);
    if (!got || rc != 0) return -1;
    char* end = nullptr;
    const double s = std::strtod(buf, &end);
    return end == buf ? -1 : s;
}

void print_summary(double numpy) {
    std::printf("\nGradient of a %zu x %zu x %zu float32 field; times are the best call; reference: numpy.gradient\n",
                kNx, kNy, kNz);
    std::printf("| case | time (s) | ratio vs numpy | target >= 4x |\n|---|---|---|---|\n");
    for (const bool context : {false, true})  // the node's cases first, then the allocation-only rows
        for (const auto& [name, seconds] : best()) {
            if ((name.front() == '(') != context) continue;
            if (numpy > 0)
                std::printf("| %s | %.4f | %.2fx | %s |\n", name.c_str(), seconds, numpy / seconds,
                            context ? "-" : (numpy / seconds >= 4.0 ? "yes" : "NO"));
            else
                std::printf("| %s | %.4f | - | - |\n", name.c_str(), seconds);
        }
    if (numpy > 0)
        std::printf("| numpy.gradient (reference, 1 thread) | %.4f | 1.00x | - |\n", numpy);
    else
        std::printf("numpy reference unavailable: '%s %s/numpy_gradient.py' failed (set PLASMAFLOW_PYTHON)\n",
                    python().c_str(), PLASMAFLOW_BENCH_DIR);
}

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    const double numpy = numpy_seconds();  // after ours, so neither competes for the cores or memory
    print_summary(numpy);
    return 0;
}
