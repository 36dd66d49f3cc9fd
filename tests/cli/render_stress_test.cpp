// The main graph on a coarse grid, run as a separate process with its output redirected to a
// file, many times: exactly how issue 10's abort was seen (a successful run, then "double free or
// corruption" at exit, exit 134). Every run must exit 0 with no sanitizer report in its output,
// with 2 and 4 threads, on EGL (Mesa's software device where there is no GPU) and on OSMesa.
//
// PLASMAFLOW_STRESS_RUNS sets the runs per case (default 50; scripts/test.sh lowers it for the
// slower sanitizer builds). PLASMAFLOW_STRESS_CLI runs another plasmaflow executable (how the test
// was checked against the build from before the fix: 30 of 30 runs aborted with 4 threads on EGL).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>

#include "render/gl/gl_renderer.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace render_stress_test {

int stress_runs() {
    if (const char* env = std::getenv("PLASMAFLOW_STRESS_RUNS")) return std::max(1, std::atoi(env));
    return 50;
}

std::string cli_executable() {
    if (const char* env = std::getenv("PLASMAFLOW_STRESS_CLI")) return env;
    return PLASMAFLOW_CLI_EXE;
}

// A sanitizer's report, even one cut short by the process exiting.
bool has_sanitizer_report(const std::string& log) {
    for (const char* mark : {"ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "WARNING: ThreadSanitizer",
                             "SUMMARY: UndefinedBehaviorSanitizer", "runtime error: ", "double free", "corrupted",
                             "free(): ", "malloc(): "})
        if (log.find(mark) != std::string::npos) return true;
    return false;
}

class MainGraphStress : public ::testing::TestWithParam<std::tuple<const char*, int>> {};

TEST_P(MainGraphStress, EveryRunExitsCleanly) {
    const auto [backend, threads] = GetParam();
    if (auto why = render::gl_unavailable_reason()) GTEST_SKIP() << "OpenGL not available: " << *why;
    TempDir dir;
    const std::string graph = (std::filesystem::path(PLASMAFLOW_SOURCE_DIR) / "graphs" / "wakefield.json").string();
    const std::string env = std::string("PLASMAFLOW_GL=") + backend;
    const int runs = stress_runs();
    int failures = 0;
    std::string first_failure;
    for (int i = 0; i < runs; ++i) {
        const auto out = dir / ("run_" + std::to_string(i));
        const auto log = dir / ("run_" + std::to_string(i) + ".log");
        const std::string cmd = env + " '" + cli_executable() + "' run '" + graph +
                                "' --set 'wake.dims=[48,80,80]' --set wake.particles_per_species=2000 --threads " +
                                std::to_string(threads) + " --out '" + out.string() + "' > '" + log.string() + "' 2>&1";
        const int status = std::system(cmd.c_str());
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        const std::string text = file_text(log);
        const bool png = std::filesystem::exists(out / "wakefield.png");
        if (code != 0 || has_sanitizer_report(text) || !png) {
            if (failures++ == 0) {
                first_failure = "run " + std::to_string(i) + ": exit " + std::to_string(code) +
                                (png ? "" : ", no wakefield.png") + "; the end of its output:\n" +
                                text.substr(text.size() > 1500 ? text.size() - 1500 : 0);
            }
        }
        std::filesystem::remove_all(out);
        std::filesystem::remove(log);
    }
    EXPECT_EQ(failures, 0) << failures << " of " << runs << " runs failed (" << env << ", --threads " << threads
                           << "); first: " << first_failure;
}

INSTANTIATE_TEST_SUITE_P(Backends, MainGraphStress,
                         ::testing::Combine(::testing::Values("egl", "osmesa"), ::testing::Values(2, 4)),
                         [](const ::testing::TestParamInfo<std::tuple<const char*, int>>& case_info) {
                             return std::string(std::get<0>(case_info.param)) + "_" +
                                    std::to_string(std::get<1>(case_info.param)) + "_threads";
                         });

}  // namespace render_stress_test
}  // namespace
}  // namespace pf::test
