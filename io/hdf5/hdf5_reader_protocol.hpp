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
// With OFFSET 0 ("copy mode") the shared memory is this header alone: the helper reads into its
// own memory (2 MiB pages), publishes where in `address`, and the parent copies each slab out with
// process_vm_readv while the helper reads the next; the helper writes one byte to stdout when all
// is read and exits when the parent closes its stdin. Why: a 4 KiB-page shared mapping costs a
// first touch per page in both processes (memfd memory gets no transparent huge pages where
// shmem_enabled is never), 20x the read itself on the VM measured (bench/README.md).
struct SharedHeader {
    std::atomic<std::uint64_t> done{0};
    std::atomic<std::uint64_t> total{0};
    std::atomic<std::uint64_t> address{0};
};
static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
static_assert(sizeof(SharedHeader) <= kDataOffset);

// Reads go in slabs of whole first-axis planes of about this many bytes, so progress moves.
inline constexpr std::size_t kSlabBytes = std::size_t{32} << 20;

}  // namespace pf::h5::reader
