// Runs the command line in-process and captures what it prints, for the CLI tests.
#pragma once

#include <sstream>
#include <string>
#include <vector>

#include "cli/cli.hpp"

namespace pf::test {

struct CliResult {
    int code;
    std::string out;
    std::string err;
};

inline CliResult cli(std::vector<std::string> args) {
    std::ostringstream out, err;
    const int code = run_cli(args, out, err);
    return {code, out.str(), err.str()};
}

}  // namespace pf::test
