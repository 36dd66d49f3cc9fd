// Engine overhead: what the executor costs per node beyond the nodes' own work.
//
//   chain:   n0 -> n1 -> ... -> n999          (no parallelism possible: pure scheduling latency)
//   fan-out: src -> {n0 ... n999} -> (sinks)  (1000 ready nodes at once: queueing throughput)
//
// Each node is trivial (adds two numbers). The reference, measured in the same run, calls the same
// compute functions directly in a loop with no graph. Per-node overhead =
// (executor time - reference time) / nodes. Target: under 20 us per node on a 2-core machine.
// Then validation and run time against graph size, 10^2..10^6 nodes (issue 12 item 3).
// Run: build/bench/bench_engine   (Google Benchmark's table, the summary table, the size curve)
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "core/executor.hpp"
#include "core/validate.hpp"

namespace {

using namespace pf;

constexpr int kNodes = 1000;

NodeRegistry make_registry() {
    NodeRegistry r;
    NodeDecl d;
    d.type = "Inc";
    d.label = "Inc";
    d.category = "Bench";
    d.doc = "out = in + step";
    d.inputs = {optional_port("in", ValueType::Number, "input")};
    d.outputs = {port("out", ValueType::Number, "in + step")};
    d.params = {number_param("step", 1.0, std::nullopt, std::nullopt, "", "increment")};
    r.add({d, [](ComputeContext& ctx) {
               const Value& v = ctx.input_value("in");
               const double in = std::holds_alternative<double>(v) ? std::get<double>(v) : 0.0;
               ctx.set_output("out", in + ctx.number("step"));
           }});
    return r;
}

const NodeRegistry& registry() {
    static const NodeRegistry r = make_registry();
    return r;
}

Graph make_graph(bool chain, int nodes = kNodes) {
    Graph g;
    g.nodes.reserve(static_cast<std::size_t>(nodes) + 1);
    g.links.reserve(static_cast<std::size_t>(nodes));
    g.nodes.push_back({"src", "Inc", {}});
    for (int i = 0; i < nodes; ++i) {
        const std::string id = "n" + std::to_string(i);
        g.nodes.push_back({id, "Inc", {{"step", Value{static_cast<double>(i % 7)}}}});
        const std::string from = chain ? (i == 0 ? "src" : "n" + std::to_string(i - 1)) : "src";
        g.links.push_back(Link{{from, "out"}, {id, "in"}});
    }
    return g;
}

std::map<std::string, double>& results() {
    static std::map<std::string, double> r;  // benchmark name -> seconds per iteration (bench only)
    return r;
}

void record(benchmark::State& state, const std::string& name, double seconds_total) {
    const double per_iter = seconds_total / static_cast<double>(state.iterations());
    results()[name] = per_iter;
    state.counters["us_per_node"] = per_iter * 1e6 / (kNodes + 1);
}

void BM_Executor(benchmark::State& state) {
    const bool chain = state.range(0) == 0;
    const int threads = static_cast<int>(state.range(1));
    const bool cached = state.range(2) == 1;
    Graph g = make_graph(chain);
    Executor ex(registry());
    OutputCache cache(std::size_t{1} << 30);
    RunOptions opt;
    opt.threads = threads;
    opt.cache = cached ? &cache : nullptr;
    if (cached) ex.run(g, opt);  // warm: every node then comes from the cache
    double total = 0;
    for (auto _ : state) {
        auto t0 = std::chrono::steady_clock::now();
        RunResult r = ex.run(g, opt);
        total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        benchmark::DoNotOptimize(r);
        if (!r.ok()) state.SkipWithError("run failed");
    }
    record(state,
           std::string(chain ? "chain" : "fanout") + "/t" + std::to_string(threads) + (cached ? "/cached" : "/computed"),
           total);
}

// The same 1001 compute calls with no executor: the work the nodes themselves do.
void BM_DirectCalls(benchmark::State& state) {
    const NodeType* t = registry().find("Inc");
    double total = 0;
    for (auto _ : state) {
        auto t0 = std::chrono::steady_clock::now();
        ValueMap params{{"step", Value{1.0}}};
        Value prev = 0.0;
        for (int i = 0; i <= kNodes; ++i) {
            ValueMap in{{"in", prev}}, out;
            ComputeContext ctx(t->decl, "n", in, params, out, nullptr, nullptr, {}, {});
            t->compute(ctx);
            prev = out["out"];
        }
        total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        benchmark::DoNotOptimize(prev);
    }
    record(state, "direct", total);
}

BENCHMARK(BM_DirectCalls)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Executor)
    ->ArgsProduct({{0, 1}, {1, 2}, {0, 1}})
    ->ArgNames({"fanout", "threads", "cached"})
    ->Unit(benchmark::kMillisecond);

void print_summary() {
    const double direct = results().count("direct") ? results()["direct"] : 0.0;
    std::printf("\nEngine overhead per node (%d trivial nodes + 1 source), reference = direct compute calls\n",
                kNodes);
    std::printf("| graph | threads | cache | run (ms) | per node (us) | overhead per node (us) | target < 20 us |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    for (const auto& [name, seconds] : results()) {
        if (name == "direct") continue;
        const auto a = name.find('/'), b = name.rfind('/');
        const double per_node = seconds * 1e6 / (kNodes + 1);
        const double overhead = (seconds - direct) * 1e6 / (kNodes + 1);
        std::printf("| %s | %s | %s | %.2f | %.2f | %.2f | %s |\n", name.substr(0, a).c_str(),
                    name.substr(a + 2, b - a - 2).c_str(), name.substr(b + 1).c_str(), seconds * 1e3, per_node,
                    overhead, overhead < 20.0 ? "yes" : "NO");
    }
    std::printf("| direct calls (reference) | 1 | - | %.2f | %.2f | 0 | - |\n", direct * 1e3, direct * 1e6 / (kNodes + 1));
}

// Issue 12 item 3: validation and the executor's per-node cost from 10^2 to 10^6 nodes (one run
// each, 2 threads; PLASMAFLOW_ENGINE_MAX_NODES caps the sizes). Target: 10^6 nodes validate in under 2 s.
void print_size_curve() {
    const char* cap_env = std::getenv("PLASMAFLOW_ENGINE_MAX_NODES");
    const long cap = cap_env ? std::atol(cap_env) : 1000000;
    std::printf("\nValidation and run time against graph size (trivial nodes, 2 threads, one run each)\n");
    std::printf("| graph | nodes | validate (s) | validate per node (us) | run (s) | run per node (us) |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (int n : {100, 1000, 10000, 100000, 1000000}) {
        if (n > cap) break;
        for (bool chain : {true, false}) {
            const Graph g = make_graph(chain, n);
            auto t0 = std::chrono::steady_clock::now();
            const Problems ps = validate_graph(g, registry());
            const double v = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            RunOptions opt;
            opt.threads = 2;
            t0 = std::chrono::steady_clock::now();
            const RunResult r = Executor(registry()).run(g, opt);
            const double run = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::printf("| %s | %d | %.4f | %.2f | %.3f | %.2f |%s\n", chain ? "chain" : "fan-out", n + 1, v,
                        v * 1e6 / (n + 1), run, run * 1e6 / (n + 1), ps.empty() && r.ok() ? "" : " FAILED");
            std::fflush(stdout);
        }
    }
}

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    print_summary();
    print_size_curve();
    return 0;
}
