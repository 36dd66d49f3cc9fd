// FieldStatistics over the ranks of an MPI run (core/communicator.hpp): each rank holds some rows
// of the field, every rank gets the statistics of all of them together, the same on every rank
// and as field_statistics() (field_statistics.hpp) gives them for the whole field:
//  - counts, min, max, the first non-finite sample, the percentiles and the histogram exactly;
//  - mean and std to rounding (each rank's moments, merged in rank order: the sums are grouped
//    otherwise than the serial chunks, ~1e-16 relative apart); on one rank exactly.
// Percentiles: the order statistics they need are found by refining brackets of the samples'
// order-preserving integer keys over all ranks at once: per bracket and pass, 2^12 bins of keys
// with their counts and smallest and largest key, reduced over the ranks; the sought rank's bin,
// shrunk to the keys it holds, is the next bracket, until it is one key (a run of equal values
// ends there at once) or holds few enough keys to gather them all. float32 takes at most 3
// counting passes, float64 at most 6, and one pass that gathers; 192000 float64 samples took 2 + 1.
// Generic over the communicator: the serial build has it too, where one rank gives exactly
// field_statistics()'s results.
#pragma once

#include <cstddef>
#include <vector>

#include "core/communicator.hpp"
#include "kernels/statistics/field_statistics.hpp"

namespace pf::kernels {

// Collective. `own_rows`: this rank's samples, ranks in order holding consecutive whole planes of
// one grid (the x-slabs of core/slabs.hpp, cut to the rows each rank owns), so that
// first_nonfinite is the linear index in that grid. All ranks pass the same options and the same
// precision of samples. ph.progress is called between steps; ph.cancelled is never polled: one
// rank stopping alone would leave the others waiting inside a collective step.
FieldStats field_statistics_on_ranks(const ScalarField3D& own_rows, const StatsOptions& opt, const Communicator& comm,
                                     const Progress& ph);

// How the percentile brackets are refined (tests use small numbers to exercise many passes).
struct Refinement {
    std::size_t bins = 4096;          // per bracket and pass (a power of two is used: the one at or under it, >= 2)
    std::size_t gather_limit = 4096;  // a bracket holding at most this many keys (on all ranks) is gathered
};

// Collective: exact percentiles of the union of all ranks' samples, one result per query, as
// field_percentiles(whole field, queries) gives them. *passes (when given): the passes over the
// samples it took (counting ones and the gathering one).
std::vector<std::vector<double>> field_percentiles_on_ranks(const ScalarField3D& own_rows,
                                                            const std::vector<PercentileQuery>& queries,
                                                            const Communicator& comm, const Refinement& how = {},
                                                            std::size_t* passes = nullptr);

}  // namespace pf::kernels
