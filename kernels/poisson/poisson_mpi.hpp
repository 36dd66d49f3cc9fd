// The electric potential of a charge density spread over the ranks of an MPI run in x-slabs
// (core/slabs.hpp), with FFTW-MPI: the same results as poisson::potential() on the whole field.
// Only in builds with PLASMAFLOW_MPI.
//
// Free space: the serial solver's pruned Hockney convolution, distributed. Each rank transforms
// its own rows along z and y (rows beyond N0 of the padded grid are zero and never stored), the
// rows are transposed into y-columns by all-to-all exchanges in bands of z-frequencies (so only
// one band is held twice), each rank runs the x transforms and the kernel product on its columns,
// and the way back is the same. A rank's columns are the y-frequencies j and M1 - j of one block
// of the kernel's octant rows, so it needs only that block of the kernel spectrum, which FFTW-MPI
// computes distributed (a 3D DCT-I). Per rank that is about 1/P of the serial arrays; a full
// padded FFTW-MPI transform would need the padded grid's zero half as well.
// Periodic and Dirichlet: FFTW-MPI 3D transforms of the unpadded grid (r2c / c2r, RODFT00), the
// spectrum multiplied in FFTW's transposed layout, rows redistributed between the balanced slabs
// and FFTW's blocks by all-to-all exchanges.
#pragma once

#include <cstdint>
#include <string>

#include "core/communicator.hpp"
#include "core/data_types.hpp"
#include "kernels/poisson/poisson.hpp"

namespace pf::poisson {

// The potential of a charge density distributed over the ranks of `comm` in x-slabs: `rho_rows`
// holds exactly the rows slab_rows(global.dims[0], rank, size) of the global grid `global` (its
// grid is those rows). Returns V (name "V", unit "V", opt.precision) on the same rows.
// Collective: every rank calls it with the same global grid and options. The same results as
// potential() on the whole field to float tolerance. Throws NotRepresentable on overflow and
// pf::Cancelled on every rank alike, std::invalid_argument for Method::Direct or rows that are not
// the rank's slab (also on every rank alike).
ScalarField3D potential_distributed(const ScalarField3D& rho_rows, const Grid3& global, const Options& opt,
                                    const Communicator& comm, const kernels::Progress& hooks = {});

// Bytes rank `rank` of `size` allocates besides its result (for the memory plan), like
// working_bytes(): its share of the transform arrays, the band held twice, its block of the kernel
// spectrum (kept in a small process-wide cache afterwards) and the per-thread buffers (TBB's default
// concurrency); `what` names the largest part. FFTW-MPI's own transpose buffers are not included.
std::uint64_t distributed_working_bytes(const Dims3& global, const Options& opt, int rank, int size,
                                        std::string* what = nullptr);

}  // namespace pf::poisson
