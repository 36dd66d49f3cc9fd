// The memory plan from the command line: a grid too large for the budget is refused before
// anything runs (exit 2, the node and the numbers), --memory-limit and its bad forms, validate's
// planned peak, the report's plan, and the plan against the peak memory a real run reaches.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <cerrno>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/memory_plan.hpp"
#include "tests/support/cli_run.hpp"
#include "tests/support/node_harness.hpp"

extern char** environ;

namespace pf::test {
namespace {
namespace memory_cli_test {

namespace fs = std::filesystem;

const std::string kMain = std::string(PLASMAFLOW_SOURCE_DIR) + "/graphs/wakefield.json";

TEST(MemoryCli, AGridTooLargeForTheBudgetIsRefusedBeforeAnythingRuns) {
    TempDir dir;
    // The case: 1024^3 cells, the potential's padded grid is 8 times that.
    const CliResult r = cli({"run", kMain, "--set", "wake.dims=[1024,1024,1024]", "--output", "potential", "--out",
                             (dir / "out").string(), "--memory-limit", "16G"});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("node 'potential' (PotentialFromDensity)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("the padded grid 2048 x 2048 x 2048"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("over the limit of 16.00 GiB (--memory-limit 16G)"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out" / "wakefield.h5"));
    // The same with a budget that holds it is not refused by the plan (validate only plans).
    const CliResult v = cli({"validate", kMain, "--set", "wake.dims=[1024,1024,1024]", "--memory-limit", "64G"});
    EXPECT_EQ(v.code, 0) << v.err;
    EXPECT_NE(v.out.find("planned peak memory"), std::string::npos) << v.out;
    EXPECT_NE(v.out.find("of the 64.00 GiB limit"), std::string::npos) << v.out;
    const CliResult w = cli({"validate", kMain, "--set", "wake.dims=[1024,1024,1024]", "--memory-limit", "16G"});
    EXPECT_EQ(w.code, 2);
    EXPECT_NE(w.err.find("node 'potential'"), std::string::npos) << w.err;
}

TEST(MemoryCli, TheDefaultBudgetIsAShareOfPhysicalMemory) {
    if (physical_memory_bytes() > (std::uint64_t{128} << 30))
        GTEST_SKIP() << "this machine could plan a 2048^3 potential; the default budget is tested on smaller ones";
    const CliResult r = cli({"validate", kMain, "--set", "wake.dims=[2048,2048,2048]"});
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("80% of"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("of physical memory"), std::string::npos) << r.err;
    // none lifts the check (validate only plans: nothing is allocated).
    EXPECT_EQ(cli({"validate", kMain, "--set", "wake.dims=[2048,2048,2048]", "--memory-limit", "none"}).code, 0);
}

TEST(MemoryCli, BadLimitsAreOneLine) {
    for (const char* bad : {"lots", "-4G", "0", "200%", "4Q"}) {
        const CliResult r = cli({"run", kMain, "--memory-limit", bad});
        EXPECT_EQ(r.code, 2) << bad;
        EXPECT_NE(r.err.find("--memory-limit needs a size"), std::string::npos) << r.err;
        EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
    }
    EXPECT_EQ(cli({"run", kMain, "--memory-limit"}).code, 2);
}

// Runs the CLI in a child process; its peak resident memory (bytes) from wait4.
struct Measured {
    int code = -1;
    std::uint64_t peak_rss = 0;
};
Measured run_measured(const std::vector<std::string>& args, const fs::path& log) {
    std::vector<std::string> all{PLASMAFLOW_CLI_EXE};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid = 0;
    Measured m;
    if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) == 0) {
        int status = 0;
        rusage ru{};
        while (::wait4(pid, &status, 0, &ru) < 0 && errno == EINTR) {
        }
        m.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        m.peak_rss = static_cast<std::uint64_t>(ru.ru_maxrss) * 1024;
    }
    posix_spawn_file_actions_destroy(&fa);
    return m;
}

TEST(MemoryCli, ThePlanIsNotBelowWhatARunReaches) {
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "AddressSanitizer's shadow memory and quarantine are not what the plan models";
#endif
    TempDir dir;
    // The main job on a grid big enough that its arrays, not the program, dominate memory.
    const Measured m = run_measured({"run", kMain, "--set", "wake.dims=[200,240,240]", "--out", (dir / "out").string(),
                                     "--report", (dir / "r.json").string(), "--threads", "2"},
                                    dir / "log.txt");
    ASSERT_EQ(m.code, 0) << std::ifstream(dir / "log.txt").rdbuf();
    std::ifstream in(dir / "r.json");
    const auto plan = nlohmann::json::parse(in)["memory_plan"];
    const auto planned = plan["peak_bytes"].get<std::uint64_t>();
    // The program itself (libraries, GL, the thread pools) is about 100 MB resident before any field.
    const std::uint64_t program = std::uint64_t{160} << 20;
    EXPECT_LE(m.peak_rss, planned + program) << "planned " << bytes_text(planned) << ", reached " << bytes_text(m.peak_rss);
    EXPECT_LE(planned, 3 * m.peak_rss) << "planned " << bytes_text(planned) << ", reached " << bytes_text(m.peak_rss);
    bool potential = false;
    for (const auto& n : plan["nodes"])
        if (n["id"] == "potential") {
            potential = true;
            EXPECT_TRUE(n["known"].get<bool>());
            EXPECT_GT(n["working_bytes"].get<std::uint64_t>(), 4 * n["outputs_bytes"].get<std::uint64_t>());
        }
    EXPECT_TRUE(potential);
}

}  // namespace memory_cli_test
}  // namespace
}  // namespace pf::test
