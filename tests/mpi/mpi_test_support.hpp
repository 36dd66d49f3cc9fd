// What the MPI tests share: the world communicator (set by tests/mpi/main.cpp).
#pragma once

#include "core/communicator.hpp"

namespace pf::test {
const Communicator& world();
}  // namespace pf::test
