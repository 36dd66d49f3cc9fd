// The VolumeRender node on the ranks of an MPI run (docs/mpi.md), sort-last: every rank ray casts
// its own x-rows of the field (render/scene.hpp, RaycastPart: the samples of each ray whose x lies
// in its rows, on the samples of the whole field's box) from its piece completed with the ghost
// rows those samples read, and rank 0 composites the partial images in x order, per pixel in
// the direction of its ray, then adds the background and the overlays. What the transfer function
// and the camera are chosen from is computed from every rank's own rows, so that every rank
// renders with the serial run's: the data summary (exact percentiles, field_statistics_ranks.hpp),
// the visible region (a reduction of the ranks' boxes), NaN.
//
// Only the Communicator interface (core/communicator.hpp): compiled in every flavour.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "core/communicator.hpp"
#include "core/data_types.hpp"
#include "core/slabs.hpp"
#include "render/scene.hpp"
#include "render/transfer_function_defaults.hpp"

namespace pf::kernels {

// The field a serial run renders, as the ranks hold it: the rows every rank owns of `whole` (the
// field's grid before any request), joined in x order (the grid gather_rows would give), and
// where this rank's piece lies in it. A request that crops x leaves the ranks whose slabs lie
// outside the crop rows beyond it (the selection of an empty box), so the owned rows leave a gap:
// then `crop` (rows [begin, end) of whole, what the node's own request selects) cuts the owned
// rows to it. Collective; `error` says why the rows do not join into one field (a gap, pieces on
// different lattices), the same on every rank.
struct RenderedRows {
    Grid3 grid;                   // the joined field
    std::vector<RowRange> owned;  // per rank, the rows of `grid` it owns (count 0: none)
    long long piece_first = 0;    // the row of `grid` that row 0 of this rank's piece is
    RowRange own;                 // the rows of the piece that this rank owns
    std::string error;            // empty when the rows join
};
RenderedRows rendered_rows(const ScalarField3D& piece, const Grid3& whole, const Communicator& comm,
                           const RowRange* crop = nullptr);

// The joined field on root, from every rank's own rows (rows.own), for a render that needs it
// whole (meshes, lines, slicing); the other ranks get nullptr. Collective; rows.error must be
// empty (it is the same on every rank, so all ranks skip the call alike).
std::shared_ptr<const ScalarField3D> gather_rendered(const ScalarField3D& piece, const RenderedRows& rows,
                                                     const Communicator& comm, int root = 0);

// The render defaults' data summary of the joined field (summarize_for_rendering's numbers,
// exactly) from every rank's own rows `own` of its piece. Collective.
render::DataSummary summarize_on_ranks(const ScalarField3D& piece, RowRange own, const Communicator& comm);
// The p0.5 and p99.5 of the joined field's positive values (empty when none). Collective.
std::vector<double> positive_percentiles_on_ranks(const ScalarField3D& piece, RowRange own, const Communicator& comm);
// Whether the joined field has a NaN sample. Collective.
bool any_nan_on_ranks(const ScalarField3D& piece, RowRange own, const Communicator& comm);
// visible_region() of the joined field (volume_defaults.hpp), the same box on every rank.
// Collective.
bool visible_region_on_ranks(const ScalarField3D& piece, const RenderedRows& rows, const render::TransferFunction& tf,
                             double fraction, const Communicator& comm, Vec3& lo, Vec3& hi);

// The part `rank` casts: the x of its owned rows, from its first row to the first row of the next
// rank that owns any (the first such rank from -inf, the last to +inf). Empty (x_lo = x_hi) for a
// rank that owns no row.
render::RaycastPart rank_part(const RenderedRows& rows, int rank);

// Every rank's partial image (of one camera) composited on root in x order (rank order: the
// slabs lie in x order), by direct send of the rectangle of pixels each one touched. Root gets
// the composite, the other ranks an empty image. Collective.
render::PartialImage composite_on_root(const render::PartialImage& mine, const render::Camera& camera,
                                       const Communicator& comm, int root = 0);

}  // namespace pf::kernels
