// The MPI flavour's communicator (scripts/build.sh mpi): MPI_COMM_WORLD, started with
// MPI_THREAD_SERIALIZED (the executor runs one node at a time in an MPI run, and a node's own
// worker threads never call MPI). Only in builds with PLASMAFLOW_MPI.
#pragma once

#include <memory>

#include "core/communicator.hpp"

namespace pf {

// Starts MPI (once per process) and finalises it when the returned object goes. Throws
// std::runtime_error when MPI cannot give the thread level.
class MpiSession {
public:
    MpiSession(int* argc, char*** argv);
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
    const Communicator& world() const { return *world_; }

private:
    std::unique_ptr<Communicator> world_;
};

}  // namespace pf
