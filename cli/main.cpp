// plasmaflow: run, validate and document node graphs from the command line.
#include <csignal>
#include <iostream>

#include "cli/cli.hpp"

namespace {
// Set by SIGINT/SIGTERM; running nodes see it at their next progress() or check_cancelled().
std::atomic<bool> g_cancel{false};
extern "C" void on_signal(int) { g_cancel.store(true); }
}  // namespace

int main(int argc, char** argv) {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::vector<std::string> args(argv + 1, argv + argc);
    return pf::run_cli(args, std::cout, std::cerr, &g_cancel);
}
