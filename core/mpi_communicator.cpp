#include "core/mpi_communicator.hpp"

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <stdexcept>
#include <string>

namespace pf {
namespace {

// MPI counts are int: large messages go in pieces of at most 1 GiB.
constexpr std::size_t kPiece = std::size_t(1) << 30;

MPI_Op mpi_op(ReduceOp op) {
    switch (op) {
        case ReduceOp::Sum: return MPI_SUM;
        case ReduceOp::Min: return MPI_MIN;
        case ReduceOp::Max: return MPI_MAX;
    }
    return MPI_SUM;
}

void check(int rc, const char* what) {
    if (rc != MPI_SUCCESS) {
        char text[MPI_MAX_ERROR_STRING];
        int len = 0;
        MPI_Error_string(rc, text, &len);
        throw std::runtime_error(std::string("MPI ") + what + " failed: " + std::string(text, len));
    }
}

class MpiCommunicator final : public Communicator {
public:
    explicit MpiCommunicator(MPI_Comm comm) : comm_(comm) {
        MPI_Comm_rank(comm_, &rank_);
        MPI_Comm_size(comm_, &size_);
        // Errors come back as codes (and exceptions here), not as MPI's default abort.
        MPI_Comm_set_errhandler(comm_, MPI_ERRORS_RETURN);
    }
    int rank() const override { return rank_; }
    int size() const override { return size_; }
    void barrier() const override { check(MPI_Barrier(comm_), "barrier"); }
    void allreduce(double* v, std::size_t n, ReduceOp op) const override {
        check(MPI_Allreduce(MPI_IN_PLACE, v, static_cast<int>(n), MPI_DOUBLE, mpi_op(op), comm_), "allreduce");
    }
    void allreduce(std::int64_t* v, std::size_t n, ReduceOp op) const override {
        check(MPI_Allreduce(MPI_IN_PLACE, v, static_cast<int>(n), MPI_INT64_T, mpi_op(op), comm_), "allreduce");
    }
    std::vector<std::string> allgather(const std::string& mine) const override {
        if (mine.size() > INT_MAX) throw std::length_error("allgather of more than 2 GiB");
        std::vector<int> sizes(size_), offsets(size_);
        int n = static_cast<int>(mine.size());
        check(MPI_Allgather(&n, 1, MPI_INT, sizes.data(), 1, MPI_INT, comm_), "allgather");
        long total = 0;
        for (int r = 0; r < size_; ++r) {
            offsets[r] = static_cast<int>(total);
            total += sizes[r];
        }
        if (total > INT_MAX) throw std::length_error("allgather of more than 2 GiB");
        std::string all(static_cast<std::size_t>(total), '\0');
        check(MPI_Allgatherv(mine.data(), n, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, comm_),
              "allgather");
        std::vector<std::string> out(size_);
        for (int r = 0; r < size_; ++r) out[r] = all.substr(offsets[r], sizes[r]);
        return out;
    }
    std::string broadcast(const std::string& bytes, int root) const override {
        long n = static_cast<long>(bytes.size());
        check(MPI_Bcast(&n, 1, MPI_LONG, root, comm_), "broadcast");
        std::string out = rank_ == root ? bytes : std::string(static_cast<std::size_t>(n), '\0');
        for (std::size_t at = 0; at < out.size(); at += kPiece)
            check(MPI_Bcast(out.data() + at, static_cast<int>(std::min(kPiece, out.size() - at)), MPI_BYTE, root, comm_),
                  "broadcast");
        return out;
    }
    void send(int to, const void* data, std::size_t bytes, int tag) const override {
        const char* p = static_cast<const char*>(data);
        for (std::size_t at = 0; at < bytes; at += kPiece)
            check(MPI_Send(p + at, static_cast<int>(std::min(kPiece, bytes - at)), MPI_BYTE, to, tag, comm_), "send");
    }
    void receive(int from, void* data, std::size_t bytes, int tag) const override {
        char* p = static_cast<char*>(data);
        for (std::size_t at = 0; at < bytes; at += kPiece)
            check(MPI_Recv(p + at, static_cast<int>(std::min(kPiece, bytes - at)), MPI_BYTE, from, tag, comm_,
                           MPI_STATUS_IGNORE),
                  "receive");
    }
    void exchange(int to, const void* out, std::size_t out_bytes, int from, void* in, std::size_t in_bytes,
                  int tag) const override {
        const char* o = static_cast<const char*>(out);
        char* i = static_cast<char*>(in);
        // Both sides cut their messages into the same pieces, so piece k meets piece k.
        const std::size_t pieces = std::max((out_bytes + kPiece - 1) / kPiece, (in_bytes + kPiece - 1) / kPiece);
        for (std::size_t k = 0; k < pieces; ++k) {
            const std::size_t oa = std::min(out_bytes, k * kPiece), ia = std::min(in_bytes, k * kPiece);
            check(MPI_Sendrecv(o + oa, static_cast<int>(std::min(kPiece, out_bytes - oa)), MPI_BYTE, to, tag,
                               i + ia, static_cast<int>(std::min(kPiece, in_bytes - ia)), MPI_BYTE, from, tag, comm_,
                               MPI_STATUS_IGNORE),
                  "exchange");
        }
    }
    [[noreturn]] void abort(int code) const override {
        MPI_Abort(comm_, code);
        std::abort();  // MPI_Abort does not return
    }
    const void* native() const override { return &comm_; }

private:
    MPI_Comm comm_;
    int rank_ = 0, size_ = 1;
};

}  // namespace

MpiSession::MpiSession(int* argc, char*** argv) {
    int provided = MPI_THREAD_SINGLE;
    MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
    if (provided < MPI_THREAD_SERIALIZED) {
        MPI_Finalize();
        throw std::runtime_error("the MPI library does not offer MPI_THREAD_SERIALIZED");
    }
    world_ = std::make_unique<MpiCommunicator>(MPI_COMM_WORLD);
}

MpiSession::~MpiSession() {
    world_.reset();
    MPI_Finalize();
}

}  // namespace pf
