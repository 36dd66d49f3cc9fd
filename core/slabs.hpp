// Fields in x-slabs over the ranks of an MPI run (core/communicator.hpp). Rank r owns rows
// [n r / P, n (r + 1) / P) of a grid's axis 0 (x, the slowest axis in storage, as in FFTW-MPI's
// slab decomposition): the counts differ by at most one, and no rank owns nothing while n >= P.
//
// A distributed node's output on a rank is a piece: the rows its consumers asked for, which are the
// rank's own rows plus the ghost rows a stencil needs (Gradient's request grows its box), located
// by position as everywhere in the request pass (core/data_request.hpp). What a piece holds beyond
// the rank's own rows is read or computed again, never sent, except where a node can only compute
// its own rows (the potential, whose ghost rows come from the neighbours: complete_rows).
#pragma once

#include <cstddef>

#include "core/communicator.hpp"
#include "core/data_request.hpp"
#include "core/value.hpp"

namespace pf {

struct RowRange {
    std::size_t begin = 0, count = 0;
    std::size_t end() const { return begin + count; }
    bool operator==(const RowRange&) const = default;
};

// The rows of n that `rank` of `size` owns.
RowRange slab_rows(std::size_t n, int rank, int size);
// The box of those rows of `g` (x from the first to the last owned sample; y and z unbounded).
Box3 slab_box(const Grid3& g, int rank, int size);

// The rows of `piece` (a field on part of `whole`'s lattice, possibly strided) whose x lies in the
// rows `rank` owns of `whole`.
RowRange owned_rows(const Grid3& piece, const Grid3& whole, int rank, int size);

// A field cut to rows [r.begin, r.end()) of axis 0 (metadata kept; the same object when r is all).
Value cut_rows(const Value& field, RowRange r);

// Gathers a distributed field to `root`: every rank sends the rows of its piece it owns of `whole`
// (the field's grid before any request). Root gets the field over all of them, the other ranks an
// empty Value. A value that is not a field is returned as it is (every rank has the same one).
// Throws std::runtime_error when the pieces do not lie on one lattice.
Value gather_rows(const Value& piece, const Grid3& whole, const Communicator& comm, int root = 0);

// Gives every rank the rows of its `wanted` box that its piece lacks, from the ranks that own them:
// for a node that computed only its own rows (the potential) while its consumers asked for ghost
// rows too. Collective; returns the piece unchanged where nothing is missing on any rank.
Value complete_rows(const Value& piece, const Box3& wanted, const Grid3& whole, const Communicator& comm);

}  // namespace pf
