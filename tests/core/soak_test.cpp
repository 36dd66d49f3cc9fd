// Soak: the same graph run 1,000 times in one process through the executor API, a parameter
// changed at every run so that the cache keeps evicting (churn). Resident memory at the end must
// be within 48 MiB of what it was after the first 10 runs. The cache's budget is 16 MiB; a leak of
// one 24 x 32 x 32 field per run (96 MB over the runs) or a cache that outgrows its budget fails
// it. Measured: 72.7 MiB after 10 runs, 81.6 MiB after 1,000 (Release, 19 s).
// PLASMAFLOW_SOAK_RUNS changes the count (the sanitizer stage of scripts/test.sh runs 100, where
// the churn runs under ASan and LeakSanitizer but the resident bound does not apply).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <unistd.h>

#include "core/cache.hpp"
#include "core/executor.hpp"
#include "nodes/register_all_nodes.hpp"

namespace pf {
namespace {
namespace soak_test {

std::size_t resident_bytes() {
    std::ifstream statm("/proc/self/statm");
    std::size_t pages_total = 0, pages_resident = 0;
    statm >> pages_total >> pages_resident;
    return pages_resident * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

Graph soak_graph(double bunch_charge, std::int64_t order) {
    Graph g;
    g.nodes = {NodeInstance{"wake", "SyntheticWakefield",
                            {{"dims", Int3{24, 32, 32}}, {"particles_per_species", std::int64_t{2000}},
                             {"bunch_charge", bunch_charge}}},
               NodeInstance{"stats", "FieldStatistics", {}},
               NodeInstance{"field", "Gradient", {{"order", std::string(order == 4 ? "4" : "2")}}},
               NodeInstance{"magnitude", "Magnitude", {}},
               NodeInstance{"slab", "Crop", {}}};
    g.links = {Link{{"wake", "rho"}, {"stats", "field"}}, Link{{"wake", "rho"}, {"field", "field"}},
               Link{{"field", "gradient"}, {"magnitude", "field"}}, Link{{"magnitude", "magnitude"}, {"slab", "field"}}};
    return g;
}

TEST(Soak, AThousandRunsWithCacheChurnKeepResidentMemoryBounded) {
    const char* env = std::getenv("PLASMAFLOW_SOAK_RUNS");
    const int runs = env ? std::max(20, std::atoi(env)) : 1000;
    const NodeRegistry& registry = built_in_registry();
    OutputCache cache(std::size_t{16} << 20);
    const Executor executor(registry);
    std::size_t after_ten = 0;
    for (int i = 0; i < runs; ++i) {
        RunOptions opt;
        opt.cache = &cache;
        opt.threads = 2;
        // 37 charges x 2 orders: results come back from the cache now and then, most are new.
        const RunResult r = executor.run(soak_graph(1e-12 * (1 + i % 37), i % 3 == 0 ? 4 : 2), opt);
        ASSERT_TRUE(r.ok()) << "run " << i;
        ASSERT_LE(cache.used_bytes(), cache.budget()) << "run " << i;
        if (i == 9) after_ten = resident_bytes();
    }
    const std::size_t at_end = resident_bytes();
    std::printf("soak: %d runs, resident %.1f MiB after 10, %.1f MiB at the end; cache %zu entries, %zu evictions\n", runs,
                after_ten / 1048576.0, at_end / 1048576.0, cache.entries(), cache.evictions());
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer holds freed memory in its quarantine (256 MiB), so resident memory grows by
    // design there; LeakSanitizer checks for leaks at exit instead.
    (void)at_end;
#else
    EXPECT_LE(at_end, after_ten + (std::size_t{48} << 20));
#endif
    EXPECT_GT(cache.evictions(), 100u);  // the churn really happened
}

}  // namespace soak_test
}  // namespace
}  // namespace pf
