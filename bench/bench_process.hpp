// Helpers the benchmarks share to run each case in its own process (so that peak memory is the
// case's own) and to read the one-line JSON their reference scripts print.
#pragma once

#include <string>

namespace pf::bench {

double peak_mb();  // this process's maximum resident memory so far (MB)
// This executable's path, to re-run it with a case's arguments; `fallback` if /proc has none.
std::string self_path(const char* fallback);
std::string run_capture(const std::string& cmd);  // the command's stdout ("" if it cannot start)
// The number after "key": in a one-line JSON text; NaN when the key is absent.
double json_number(const std::string& text, const std::string& key);

}  // namespace pf::bench
