// `plasmaflow edit` and `view` on the command line: help, bad options and unreadable files are one
// clear line and exit 2, before any window opens (in-process; no display needed).
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <sstream>

#include "cli/cli.hpp"

namespace pf {
namespace {
namespace editor_cli_test {

struct Outcome {
    int code;
    std::string out, err;
};

Outcome cli(std::vector<std::string> args) {
    std::ostringstream out, err;
    std::atomic<bool> cancel{false};
    const int code = run_cli(args, out, err, &cancel);
    return {code, out.str(), err.str()};
}

TEST(EditorCli, HelpListsTheOptions) {
    Outcome r = cli({"edit", "--help"});
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.out.find("--screenshot FILE.png --frames N"), std::string::npos) << r.out;
    EXPECT_NE(cli({"view", "-h"}).out.find("plasmaflow view"), std::string::npos);
}

TEST(EditorCli, BadOptionsAreOneLineAndExit2) {
    struct Case {
        std::vector<std::string> args;
        std::string message;
    };
    for (const Case& c : std::vector<Case>{
             {{"edit", "g.json", "--frames", "many"}, "--frames: not a number: many"},
             {{"edit", "g.json", "--frames", "-3"}, "--frames must be 0..1000000"},
             {{"edit", "g.json", "--screenshot", "shot.jpg"}, "--screenshot writes a .png file"},
             {{"edit", "g.json", "--size", "10x10"}, "--size must be between 320x240 and 8192x8192"},
             {{"edit", "g.json", "--restore", "maybe"}, "--restore takes yes, no or ask"},
             {{"edit", "a.json", "b.json"}, "one file only (got a.json and b.json)"},
             {{"edit", "--bogus"}, "unknown option --bogus"},
             {{"view", "--events"}, "--events needs a value"},
         }) {
        Outcome r = cli(c.args);
        EXPECT_EQ(r.code, 2) << c.message;
        EXPECT_NE(r.err.find("error: " + c.args[0] + ": " + c.message), std::string::npos) << r.err;
    }
}

TEST(EditorCli, AMissingOrCorruptFileIsNamedBeforeAnyWindow) {
    Outcome missing = cli({"view", "/nonexistent/lwfa.h5", "--frames", "1"});
    EXPECT_EQ(missing.code, 2);
    EXPECT_NE(missing.err.find("/nonexistent/lwfa.h5"), std::string::npos) << missing.err;
    const std::string bad = ::testing::TempDir() + "/pf_editor_bad_graph.json";
    { std::ofstream(bad) << "{\"format\": \"plasmaflow-graph\", \"version\": 1, \"nodes\": [{\"id\": 3}]}"; }
    Outcome corrupt = cli({"edit", bad});
    EXPECT_EQ(corrupt.code, 2);
    EXPECT_NE(corrupt.err.find(bad), std::string::npos) << corrupt.err;
    EXPECT_NE(corrupt.err.find("/nodes/0"), std::string::npos) << corrupt.err;
}

}  // namespace editor_cli_test
}  // namespace
}  // namespace pf
