// plasmaflow: run, validate and document node graphs from the command line.
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>

#include "cli/cli.hpp"
#ifdef PLASMAFLOW_MPI
#include "core/mpi_communicator.hpp"
#endif

namespace {
// Set by SIGINT/SIGTERM; running nodes see it at their next progress() or check_cancelled().
std::atomic<bool> g_cancel{false};
extern "C" void on_signal(int) { g_cancel.store(true); }

#ifdef PLASMAFLOW_MPI
// Started by mpirun (or srun): the launchers set these. A plain start stays serial and needs no MPI.
bool under_mpi_launcher() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
        if (std::getenv(v)) return true;
    return false;
}
#endif
}  // namespace

int main(int argc, char** argv) {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
#ifdef PLASMAFLOW_MPI
    std::unique_ptr<pf::MpiSession> mpi;
    if (under_mpi_launcher()) mpi = std::make_unique<pf::MpiSession>(&argc, &argv);
    std::vector<std::string> args(argv + 1, argv + argc);
    if (mpi && mpi->world().rank() != 0) {
        // Rank 0 speaks for the run (the ranks agree on every outcome); the others stay quiet
        // except for failures they alone see, which they print themselves before stopping the run.
        std::ofstream quiet("/dev/null");
        return pf::run_cli(args, quiet, quiet, &g_cancel, &mpi->world());
    }
    return pf::run_cli(args, std::cout, std::cerr, &g_cancel, mpi ? &mpi->world() : nullptr);
#else
    std::vector<std::string> args(argv + 1, argv + argc);
    return pf::run_cli(args, std::cout, std::cerr, &g_cancel);
#endif
}
