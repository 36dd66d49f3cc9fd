// The `plasmaflow` command line, as a function so tests can drive it without a process.
#pragma once

#include <atomic>
#include <iosfwd>
#include <string>
#include <vector>

namespace pf {

class Communicator;

// Exit codes: 0 ok, 1 a node failed (or the run was cancelled), 2 bad graph or bad command line.
// `comm`: the ranks when started by mpirun (the MPI flavour); `run` then runs the graph on them.
int run_cli(const std::vector<std::string>& args, std::ostream& out, std::ostream& err,
            const std::atomic<bool>* cancel = nullptr, const Communicator* comm = nullptr);

}  // namespace pf
