#include "core/communicator.hpp"

#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace pf {
namespace {

class SerialCommunicator final : public Communicator {
public:
    int rank() const override { return 0; }
    int size() const override { return 1; }
    void barrier() const override {}
    void allreduce(double*, std::size_t, ReduceOp) const override {}
    void allreduce(std::int64_t*, std::size_t, ReduceOp) const override {}
    std::vector<std::string> allgather(const std::string& mine) const override { return {mine}; }
    std::string broadcast(const std::string& bytes, int) const override { return bytes; }
    void send(int, const void*, std::size_t, int) const override {
        throw std::logic_error("send on a one-rank communicator");
    }
    void receive(int, void*, std::size_t, int) const override {
        throw std::logic_error("receive on a one-rank communicator");
    }
    void exchange(int to, const void* out, std::size_t out_bytes, int from, void* in, std::size_t in_bytes,
                  int) const override {
        // A rank exchanging with itself (periodic neighbours of one rank) copies.
        if (to != 0 || from != 0 || out_bytes != in_bytes) throw std::logic_error("exchange on a one-rank communicator");
        if (in_bytes) std::memmove(in, out, in_bytes);
    }
    [[noreturn]] void abort(int code) const override { std::_Exit(code); }
    const void* native() const override { return nullptr; }
};

}  // namespace

const Communicator& serial_communicator() {
    static const SerialCommunicator one;  // stateless
    return one;
}

}  // namespace pf
