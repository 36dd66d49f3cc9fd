// Parallel HDF5 (the MPI flavour only; serial HDF5 has no MPI-IO driver): one file that every
// rank of a communicator writes at once, each rank the rows of each dataset it owns (core/slabs.hpp).
// Every function here is collective: all ranks of the file's communicator call it, in the same
// order, with the same arguments except for their own rows and samples. Failures throw
// UserError (WriteFailed) naming `shown` (the destination of an atomic write) on the ranks where
// HDF5 failed; deciding what all ranks then raise is the caller's (nodes/WriteHDF5.cpp agrees on
// it after each step). Attributes are written with the serial helpers (hdf5_file.hpp): in parallel
// HDF5 an attribute write is collective metadata, so every rank writes the same value.
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "core/communicator.hpp"
#include "io/hdf5/hdf5_file.hpp"

namespace pf::h5 {

// How a rank's samples reach the file: one MPI-IO call that all ranks make together (MPI-IO
// may then combine their pieces), or each rank's own call.
enum class Transfer { Collective, Independent };

// Independent: the faster on this machine, by about 10%. A 241 x 401 x 401 float32 field (155 MB)
// at -np 2, create + write + close into the page cache of the local disk, 14 sets of 10 runs
// taken in turn on the shared 2-core machine (load 4 to 9): the median of the sets' medians was
// 0.160 s collective, 0.144 s independent, and independent was lower in 10 of the 14 sets (the
// best single runs overlap: 0.08 to 0.15 s both). A rank's rows of a field are one contiguous
// stretch of the file, so MPI-IO's two-phase collective buffering only adds an exchange.
// Measured with the disabled test WriteHDF5Mpi.DISABLED_CollectiveAgainstIndependentTransfers
// (tests/mpi/write_hdf5_mpi_test.cpp; its comment has the command).
// Compressed datasets are written collectively whatever is asked: parallel HDF5 writes through
// filters in collective calls only.
inline constexpr Transfer kDefaultTransfer = Transfer::Independent;

// Creates (truncates) `path` with the MPI-IO driver on every rank of `comm`.
File create_file_on_ranks(const std::filesystem::path& path, const Communicator& comm,
                          const std::filesystem::path& shown);

// Creates a dataset of the whole shape (making intermediate groups). An empty `chunk` stores it
// contiguously; otherwise in chunks of that shape, with shuffle and gzip at `compression` > 0 as
// the serial create_dataset sets them.
Dataset create_dataset_on_ranks(hid_t loc, const std::string& path, hid_t file_type, const std::vector<hsize_t>& shape,
                                const std::vector<hsize_t>& chunk, int compression, const std::filesystem::path& shown);

// The chunk shape for a compressed dataset whose axis `row_axis` is split over the ranks, rank r's
// rows starting at rank_starts[r] (in any order): the serial chunk_shape (its first axis capped at
// chunk_axis0 when nonzero, as create_dataset does), with the chunks' extent along row_axis cut to
// a divisor of every rank's start where that keeps at least half of it, so that no chunk holds
// rows of two ranks (a shared chunk's samples are first sent to the one rank that compresses it).
std::vector<hsize_t> rank_aligned_chunk(const std::vector<hsize_t>& shape, std::size_t element_bytes,
                                        std::size_t row_axis, const std::vector<hsize_t>& rank_starts,
                                        hsize_t chunk_axis0 = 0);

// Writes this rank's box [start, start + count) of the dataset from buf (C order, mem_type). The
// ranks split the dataset along row_axis: the box's count is 1 on the axes before it, and on the
// axes after it the same on every rank. The box goes in calls of at most max_bytes each (MPI-IO
// counts in int), as many on every rank as the rank with the most rows, `most_rows` (the same on
// every rank), needs; in collective calls a rank with fewer rows, or none, takes part with an
// empty selection.
// Filtered datasets are written collectively whatever `transfer` says.
void write_rows(hid_t dataset, hid_t mem_type, const std::vector<hsize_t>& start, const std::vector<hsize_t>& count,
                std::size_t row_axis, hsize_t most_rows, const void* buf, Transfer transfer, const std::string& what,
                const std::filesystem::path& shown, std::size_t max_bytes = std::size_t{1} << 30);

}  // namespace pf::h5
