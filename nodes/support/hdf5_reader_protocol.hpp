// What the HDF5 reader helper (plasmaflow-hdf5-reader, hdf5_reader_main.cpp) and its parent
// (hdf5_isolated.cpp) agree on: exit codes and the header at the start of the shared memory the
// helper reads into. Plain C++ with no project dependencies, so the helper links HDF5 alone.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace pf::h5::reader {

inline constexpr int kExitOk = 0;
inline constexpr int kExitUsage = 2;      // bad arguments, or the shared memory could not be mapped
inline constexpr int kExitHdf5Error = 3;  // HDF5 reported an error; its message is the one stderr line

// The samples start this far into the shared memory: one page, so they are page aligned and the
// header's page is the only one both processes write.
inline constexpr std::size_t kDataOffset = 4096;

// The helper stores how many elements it has read so far after each slab; the parent polls it
// for progress. Lock-free atomics on shared memory work across processes.
struct SharedHeader {
    std::atomic<std::uint64_t> done{0};
    std::atomic<std::uint64_t> total{0};
};
static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
static_assert(sizeof(SharedHeader) <= kDataOffset);

// Reads go in slabs of whole first-axis planes of about this many bytes, so progress moves.
inline constexpr std::size_t kSlabBytes = std::size_t{32} << 20;

}  // namespace pf::h5::reader
