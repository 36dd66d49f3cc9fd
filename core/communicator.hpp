// The ranks of an MPI run, as the engine sees them. core/ knows only this interface: the serial
// build has one rank (serial_communicator()), the MPI flavour (scripts/build.sh mpi) adds an
// implementation over MPI_COMM_WORLD (core/mpi_communicator.hpp). Distributed nodes reach it
// through ComputeContext::communicator(); the executor uses it to agree on failures, to gather
// pieces of fields to rank 0 and to fill ghost rows (core/slabs.hpp).
//
// Every call is collective unless it says otherwise: all ranks make it, in the same order. Calls
// are made from one thread at a time (MPI_THREAD_SERIALIZED).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pf {

enum class ReduceOp { Sum, Min, Max };

class Communicator {
public:
    virtual ~Communicator() = default;
    virtual int rank() const = 0;
    virtual int size() const = 0;
    bool distributed() const { return size() > 1; }

    virtual void barrier() const = 0;
    // In place, element-wise over the ranks.
    virtual void allreduce(double* values, std::size_t count, ReduceOp op) const = 0;
    virtual void allreduce(std::int64_t* values, std::size_t count, ReduceOp op) const = 0;
    // Every rank's bytes, in rank order, on every rank.
    virtual std::vector<std::string> allgather(const std::string& mine) const = 0;
    // Root's bytes on every rank.
    virtual std::string broadcast(const std::string& bytes, int root) const = 0;
    // Point to point (not collective): `bytes` may exceed 2 GiB (sent in pieces).
    virtual void send(int to, const void* data, std::size_t bytes, int tag) const = 0;
    virtual void receive(int from, void* data, std::size_t bytes, int tag) const = 0;
    // Both at once, so that neighbours exchanging rows cannot deadlock.
    virtual void exchange(int to, const void* out, std::size_t out_bytes, int from, void* in, std::size_t in_bytes,
                          int tag) const = 0;
    // Ends every rank of the run now (not collective): for a failure inside a collective step,
    // where the other ranks would otherwise wait for this one forever.
    [[noreturn]] virtual void abort(int code) const = 0;
    // The MPI_Comm behind it (a pointer to it), for nodes that call MPI libraries (FFTW-MPI,
    // parallel HDF5); nullptr for the serial communicator.
    virtual const void* native() const = 0;

    double allreduce(double v, ReduceOp op) const {
        allreduce(&v, 1, op);
        return v;
    }
    std::int64_t allreduce(std::int64_t v, ReduceOp op) const {
        allreduce(&v, 1, op);
        return v;
    }
};

// One rank: every collective is the identity.
const Communicator& serial_communicator();

}  // namespace pf
