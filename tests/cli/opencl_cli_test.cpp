// `plasmaflow devices` and the backend parameter from the command line, each in its own process
// (the device list is read once per process): with the machine's OpenCL platforms, and with none
// (OCL_ICD_VENDORS pointed at an empty folder, as on a machine without any OpenCL driver).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "backends/opencl/cl_runtime.hpp"
#include "tests/support/files.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {
namespace {
namespace opencl_cli_test {

struct Proc {
    int code;
    std::string out, err;
};

// Runs the CLI with `env` prefixed (VAR=value ...), output to files in dir.
Proc run(const TempDir& dir, const std::string& env, const std::string& args) {
    const std::string cmd = env + " " + PLASMAFLOW_CLI_EXE + " " + args + " > " + (dir / "out.txt").string() + " 2> " +
                            (dir / "err.txt").string();
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, file_text(dir / "out.txt"), file_text(dir / "err.txt")};
}

void write_graph(const std::filesystem::path& file, const std::string& backend) {
    std::ofstream(file) << R"({"format": "plasmaflow-graph", "version": 1,
      "nodes": [{"id": "rho", "type": "SyntheticWakefield", "params": {"dims": [16, 12, 12]}},
                {"id": "V", "type": "PotentialFromDensity", "params": {"backend": ")"
                        << backend << R"("}},
                {"id": "E", "type": "Gradient", "params": {"backend": ")"
                        << backend << R"("}},
                {"id": "stats", "type": "FieldStatistics"}],
      "links": [{"from": "rho.rho", "to": "V.density"}, {"from": "V.potential", "to": "E.field"},
                {"from": "V.potential", "to": "stats.field"}]})";
}

TEST(OpenCLCli, DevicesListsWhatThereIsAndWhatAutoTakes) {
    if (opencl::list_devices().empty()) GTEST_SKIP() << "no OpenCL device (install pocl-opencl-icd to run this)";
    TempDir dir;
    Proc p = run(dir, "", "devices");
    ASSERT_EQ(p.code, 0) << p.err;
    EXPECT_NE(p.out.find("0:0"), std::string::npos) << p.out;
    EXPECT_NE(p.out.find("backend=auto uses:"), std::string::npos) << p.out;
    p = run(dir, "", "devices --json");
    ASSERT_EQ(p.code, 0) << p.err;
    const auto j = nlohmann::json::parse(p.out);
    ASSERT_FALSE(j["devices"].empty());
    EXPECT_GT(j["devices"][0]["max_allocation_bytes"].get<std::uint64_t>(), 0u);
    EXPECT_TRUE(j["devices"][0].contains("fp64"));
    EXPECT_EQ(run(dir, "", "devices --bogus").code, 2);
}

TEST(OpenCLCli, WithoutAnyPlatformAutoRunsOnTheCpuAndSaysSoOnceAndOpenclIsAClearError) {
    TempDir dir;
    std::filesystem::create_directories(dir / "no_vendors");
    const std::string none = "OCL_ICD_VENDORS=" + (dir / "no_vendors").string();
    Proc p = run(dir, none, "devices");
    EXPECT_EQ(p.code, 0);
    EXPECT_NE(p.out.find("no OpenCL device: no OpenCL platform is installed"), std::string::npos) << p.out;

    write_graph(dir / "auto.json", "auto");
    p = run(dir, none, "run " + (dir / "auto.json").string() + " --out " + dir.path().string());
    EXPECT_EQ(p.code, 0) << p.err;
    const std::string notice = "note: backend auto: no OpenCL GPU (no OpenCL platform is installed";
    const auto first = p.err.find(notice);
    EXPECT_NE(first, std::string::npos) << p.err;
    EXPECT_EQ(p.err.find(notice, first + 1), std::string::npos) << "the notice is printed once: " << p.err;

    write_graph(dir / "opencl.json", "opencl");
    p = run(dir, none, "run " + (dir / "opencl.json").string() + " --out " + dir.path().string());
    EXPECT_EQ(p.code, 1);
    EXPECT_NE(p.err.find("node 'V' (PotentialFromDensity), parameter 'backend'"), std::string::npos) << p.err;
    EXPECT_NE(p.err.find("no OpenCL device: no OpenCL platform is installed"), std::string::npos) << p.err;
}

TEST(OpenCLCli, TheReportListsEachNodesCopies) {
    if (opencl::list_devices().empty()) GTEST_SKIP() << "no OpenCL device (install pocl-opencl-icd to run this)";
    TempDir dir;
    write_graph(dir / "g.json", "opencl");
    Proc p = run(dir, "", "run " + (dir / "g.json").string() + " --out " + dir.path().string() + " --report " +
                              (dir / "r.json").string());
    ASSERT_EQ(p.code, 0) << p.err;
    const auto r = nlohmann::json::parse(file_text(dir / "r.json"));
    std::map<std::string, nlohmann::json> by_id;
    for (const auto& n : r["nodes"]) by_id[n["id"].get<std::string>()] = n;
    const std::uint64_t bytes = 16 * 12 * 12 * sizeof(float);
    ASSERT_TRUE(by_id["V"].contains("transfers")) << by_id["V"].dump();
    EXPECT_EQ(by_id["V"]["transfers"]["to_device"]["copies"], 1);
    EXPECT_EQ(by_id["V"]["transfers"]["to_device"]["bytes"], bytes);
    EXPECT_FALSE(by_id["E"].contains("transfers")) << "E takes V where it is: " << by_id["E"].dump();
    EXPECT_EQ(by_id["stats"]["transfers"]["to_host"]["copies"], 1);
    EXPECT_FALSE(by_id["rho"].contains("transfers"));
}

}  // namespace opencl_cli_test
}  // namespace
}  // namespace pf::test
