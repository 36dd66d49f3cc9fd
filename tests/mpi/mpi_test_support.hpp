// What the MPI tests share: the world communicator (set by tests/mpi/main.cpp) and a folder all
// ranks see.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "core/communicator.hpp"
#include "core/executor.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test {

const Communicator& world();

// One folder for all ranks (rank 0 makes it and says where), removed at the end, after every
// rank is done with it.
class SharedDir {
public:
    SharedDir() {
        std::string p;
        if (world().rank() == 0) {
            own_ = std::make_unique<TempDir>();
            p = own_->path().string();
        }
        path_ = world().broadcast(p, 0);
    }
    ~SharedDir() { world().barrier(); }
    SharedDir(const SharedDir&) = delete;
    SharedDir& operator=(const SharedDir&) = delete;
    std::filesystem::path operator/(const std::string& n) const { return path_ / n; }
    const std::filesystem::path& path() const { return path_; }

private:
    std::unique_ptr<TempDir> own_;
    std::filesystem::path path_;
};

// Runs a graph of the built-in nodes with one thread per rank: on every rank together
// (distributed), or on the calling rank alone (the serial reference).
inline RunResult run_graph(const Graph& g, const std::filesystem::path& out, bool distributed) {
    RunOptions o;
    o.output_dir = out;
    o.threads = 1;
    if (distributed) o.communicator = &world();
    return Executor(registry()).run(g, o);
}

}  // namespace pf::test
