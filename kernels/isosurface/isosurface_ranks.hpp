// The Isosurface node on the ranks of an MPI run (docs/mpi.md). Each rank extracts the slabs of the
// coarse lattice whose planes lie in its x-rows (marching_cubes.hpp: isosurface_planes), from its
// piece completed with the ghost rows those slabs read (the next plane, and one row each side for
// the normals). Slab c holds the vertices of plane c's edges and is extracted by one rank only, so
// a vertex on a boundary between ranks exists once: the triangles of the rank below refer to it by
// the numbering the whole surface has. Rank 0 joins the pieces in rank order, shifting each one's
// indices by the vertices before it, and gets the serial surface, vertex for vertex and triangle
// for triangle: watertight, with nothing left to weld.
//
// Only the Communicator interface (core/communicator.hpp): compiled in every flavour.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/communicator.hpp"
#include "core/data_types.hpp"
#include "core/slabs.hpp"
#include "kernels/isosurface/marching_cubes.hpp"

namespace pf::kernels {

// The data range of every rank's own rows `own` of its piece, the same on all ranks. Collective.
FieldRange field_range_on_ranks(const ScalarField3D& piece, RowRange own, const Communicator& comm);
// The automatic iso-value of the whole field (auto_iso_value), from the ranks' own rows. Collective.
double auto_iso_value_on_ranks(const ScalarField3D& piece, RowRange own, const FieldRange& range,
                               const Communicator& comm);

// The coarse planes [first, end) that `rank` extracts: those whose row (plane c is lattice row
// c * stride, lattice row m is row m * lattice_stride of the whole grid's `whole_rows`) lies in the
// rank's slab rows (core/slabs.hpp). `planes`: the coarse lattice's plane count.
std::pair<std::size_t, std::size_t> isosurface_rank_planes(std::size_t whole_rows, std::size_t lattice_stride,
                                                           std::size_t stride, std::size_t planes, int rank, int size);

// Joins the ranks' pieces (isosurface_planes of consecutive plane ranges, in rank order) on
// `root`: each piece's triangle indices shifted by the vertices of the ranks before it. Root gets
// the surface, the other ranks an empty mesh. Collective. Vertex scalars: the ones every piece has.
TriangleMesh gather_surface(const TriangleMesh& piece, const Communicator& comm, int root = 0);

}  // namespace pf::kernels
