// Isosurface: the surface field = iso of a ScalarField3D as an indexed TriangleMesh (metres), e.g.
// the electron sheath of a wake's charge density. Two methods, both watertight and 2-manifold by
// construction (every interior edge in exactly two triangles, consistently wound):
// - cubes (default): marching cubes whose case table is derived in code
//   (kernels/isosurface/marching_cubes_table.hpp): per cell, segments on its faces, closed loops of
//   them, k - 2 triangles per loop of k crossings. An ambiguous face (corner signs alternating)
//   is resolved by the asymptotic decider, which both cells of the face evaluate on the same four
//   samples, so they agree and no crack opens; Lorensen & Cline's original table, deciding
//   each case alone, has such holes. The interior ambiguity is left as the face loops give it.
// - tetrahedra: each cube split into the 6 Kuhn tetrahedra around its (0,0,0)-(1,1,1) diagonal
//   (Doi & Koide 1991), no ambiguous case at all; about 3x the triangles and the time.
// One vertex per crossed lattice edge (cubes: the axes; tetrahedra also face and cube diagonals),
// shared; samples >= iso count as above, so an iso equal to grid values cannot crack, and vertices
// stay >= 1e-3 of an edge from samples (no coincident vertices). Orientation: normals (and
// counter-clockwise winding) point towards lower values, -grad f by central differences
// interpolated along the edge. Auto iso-value: half the 99th percentile of |value|, signed by the
// majority of that top 1% tail. Knobs: method, stride (every k-th sample), compute_normals. Cells
// touching NaN/Inf are skipped (one warning). Parallel over x-slabs, deterministic. Built-in
// wakefield (241 x 401 x 401 float32) at iso -1e6 C/m^3: cubes 319,268 triangles (vtkFlyingEdges3D's
// count), tetrahedra 953,136; times in bench/README.md.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/data_request.hpp"
#include "core/node_type.hpp"
#include "core/slabs.hpp"
#include "kernels/isosurface/isosurface_ranks.hpp"
#include "kernels/isosurface/marching_cubes.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kColorField = "colour_field";  // formerly "color_field"
// The vertex scalar's name when the colour field has none (as before the port was renamed).
constexpr const char* kUnnamedColour = "color_field";
constexpr const char* kMesh = "mesh";
constexpr const char* kTriangleCount = "triangle_count";
constexpr const char* kIsoValue = "iso_value";
constexpr const char* kMode = "mode";
constexpr const char* kValue = "value";
constexpr const char* kAuto = "auto";
constexpr const char* kStride = "stride";
constexpr const char* kComputeNormals = "compute_normals";
constexpr const char* kMethod = "method";
constexpr const char* kCubes = "cubes";
constexpr const char* kTetrahedra = "tetrahedra";
const Choices<kernels::IsosurfaceMethod> kMethods{{kCubes, kernels::IsosurfaceMethod::Cubes},
                                                  {kTetrahedra, kernels::IsosurfaceMethod::Tetrahedra}};
// Whether the iso-value comes from the data (true) or from the value parameter.
const Choices<bool> kModes{{kValue, false}, {kAuto, true}};
constexpr const char* kScalarName = "value";

void request_inputs(ComputeContext& ctx);

// The mesh's size depends on the data: estimated per cell of the grid's three mid-planes, 32
// bytes per triangle with shared vertices and normals, the vertex-welding tables about half that
// while it runs. Tetrahedra: 4 triangles per such cell (the built-in wakefield's sheath gives
// 2.7, a ball filling half the box 4.3); cubes make a third of that (0.90 and 1.45): 4/3, the
// same margin over the wakefield.
MemoryNeed memory_need(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) throw std::runtime_error("the field's grid is unknown");
    const auto k = static_cast<std::uint64_t>(ctx.integer(kStride));
    const Dims3& n = in->grid.dims;
    const std::uint64_t a = n[0] / k + 1, b = n[1] / k + 1, c = n[2] / k + 1;
    const std::uint64_t planes = a * b + b * c + a * c;
    const std::uint64_t triangles = ctx.choice(kMethod, kMethods) == kernels::IsosurfaceMethod::Tetrahedra ? 4 * planes : 4 * planes / 3;
    MemoryNeed need;
    need.outputs = triangles * 32;
    need.working = triangles * 16;
    need.what = "a mesh estimated at " + std::to_string(triangles) + " triangles";
    if (const Communicator& comm = ctx.communicator(); comm.distributed()) {
        // MPI runs: each rank extracts its share (the mesh and its tables); rank 0 joins them all.
        const auto p = static_cast<std::uint64_t>(comm.size());
        need.working = triangles * (16 + 32) / p;
        need.outputs = comm.rank() == 0 ? triangles * 32 : 0;
        need.what += ", each rank extracting 1/" + std::to_string(p) + " and rank 0 joining them";
    }
    return need;
}

NodeDecl declare() {
    NodeDecl d;
    d.type = "Isosurface";
    d.label = "Isosurface";
    d.category = "Analysis";
    d.doc = "Watertight isosurface of a scalar field (marching cubes, or tetrahedra) as an indexed triangle mesh.";
    d.inputs = {
        port(kField, ValueType::ScalarField3D, "the field, e.g. the charge density rho", "C/m^3"),
        formerly(optional_port(kColorField, ValueType::ScalarField3D,
                               "a field on the same grid sampled (trilinearly) at each vertex, as a vertex scalar "
                               "named after it"),
                 "color_field"),
    };
    d.outputs = {
        port(kMesh, ValueType::TriangleMesh,
             "vertices in m, shared; normals towards lower values; vertex scalar 'value' (the iso) or the color field"),
        port(kTriangleCount, ValueType::Integer, "number of triangles"),
        port(kIsoValue, ValueType::Number, "the iso-value used, in the field's unit"),
    };
    d.params = {
        enum_param(kMode, kAuto, kModes,
                   "value: use the value parameter; auto: half the 99th percentile of |field|, with the sign of "
                   "the majority of that top 1% tail"),
        number_param(kValue, 0.0, std::nullopt, std::nullopt, "",
                     "the iso-value in the field's unit (mode value); samples >= value are inside"),
        integer_param(kStride, 1, 1, std::nullopt, "use every stride-th sample per axis, for a fast preview"),
        bool_param(kComputeNormals, true, "per-vertex normals from the field's gradient"),
        enum_param(kMethod, kCubes, kMethods,
                   "cubes: marching cubes, one polygon per cell, faces resolved by the asymptotic decider "
                   "(watertight, about a third of the triangles); tetrahedra: 6 tetrahedra per cell, no "
                   "ambiguous case, about 3x the triangles and time"),
    };
    d.request_inputs = request_inputs;
    d.memory = memory_need;
    // MPI runs: each rank extracts the cells of its x-rows and rank 0 joins the pieces, equal to
    // the serial surface (kernels/isosurface/isosurface_ranks.hpp).
    d.distribution = Distribution::Collective;
    return d;
}

// stride k: only every k-th sample is used, so only those are asked for (a reader reads only
// them); the colour field is asked the same so that the two stay on one grid.
void request_inputs(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    const auto k = static_cast<double>(ctx.integer(kStride));
    if (!in || k <= 1) return;
    FieldRequest r;
    for (std::size_t a = 0; a < 3; ++a) r.max_spacing[a] = k * std::abs(in->grid.spacing[a]);
    ctx.request_input(kField, r);
    ctx.request_input(kColorField, r);
}

// The stride left to apply to what arrived: 1 when the samples already are every k-th one.
std::size_t stride_left(const ComputeContext& ctx, const ScalarField3D& field) {
    const auto k = static_cast<std::size_t>(ctx.integer(kStride));
    const FieldInfo* whole = ctx.input_info(kField);
    if (!whole || k <= 1) return k;
    std::size_t left = k;
    for (std::size_t a = 0; a < 3; ++a) {
        if (field.grid().dims[a] <= 1) continue;  // an axis of one sample says nothing
        const double ratio = std::abs(whole->grid.spacing[a] * static_cast<double>(k) / field.grid().spacing[a]);
        left = std::min(left, static_cast<std::size_t>(std::max(1.0, std::floor(ratio + 1e-6))));
    }
    return left;
}

// Every how many samples of its whole grid an input arrived, per axis (1: all of them).
Dims3 arrival_stride(const FieldInfo* whole, const ScalarField3D& f) {
    Dims3 s{1, 1, 1};
    if (!whole) return s;
    for (std::size_t a = 0; a < 3; ++a)
        if (f.grid().dims[a] > 1 && whole->grid.spacing[a] != 0.0)
            s[a] = static_cast<std::size_t>(std::max<long long>(1, std::llround(f.grid().spacing[a] / whole->grid.spacing[a])));
    return s;
}

// The field and the colour field on one lattice. Both are asked for every k-th sample, but a
// reader that another consumer asks for everything delivers everything, so one of them can arrive
// finer than the other: the finer is cut to the coarser's samples (both start at sample 0).
// Fields that are not one lattice apart keep the error they always had.
void on_one_lattice(ComputeContext& ctx, std::shared_ptr<const ScalarField3D>& field,
                    std::shared_ptr<const ScalarField3D>& color) {
    if (!color || color->grid().dims == field->grid().dims) return;
    const Dims3 sf = arrival_stride(ctx.input_info(kField), *field), sc = arrival_stride(ctx.input_info(kColorField), *color);
    SampleSelection cut_field, cut_color;
    bool nested = true;
    for (std::size_t a = 0; a < 3; ++a) {
        const std::size_t t = std::max(sf[a], sc[a]);
        nested = nested && t % sf[a] == 0 && t % sc[a] == 0;
        cut_field.stride[a] = t / sf[a];
        cut_color.stride[a] = t / sc[a];
        cut_field.count[a] = field->grid().dims[a] ? (field->grid().dims[a] - 1) / cut_field.stride[a] + 1 : 0;
        cut_color.count[a] = color->grid().dims[a] ? (color->grid().dims[a] - 1) / cut_color.stride[a] + 1 : 0;
    }
    if (nested && cut_field.count == cut_color.count) {
        field = restrict_field(field, cut_field);
        color = restrict_field(color, cut_color);
    }
    if (color->grid().dims != field->grid().dims)
        throw ctx.error(ErrorCode::BadInput, kColorField, "the color field's dims differ from the field's");
}

kernels::IsosurfaceOptions options(const ComputeContext& ctx, double iso, std::size_t stride,
                                   const ScalarField3D* color) {
    kernels::IsosurfaceOptions opt;
    opt.iso = iso;
    opt.method = ctx.choice(kMethod, kMethods);
    opt.stride = stride;
    opt.normals = ctx.boolean(kComputeNormals);
    opt.color = color;
    if (color) opt.scalar_name = color->name().empty() ? std::string(kUnnamedColour) : color->name();
    else opt.scalar_name = kScalarName;
    return opt;
}

void set_outputs(ComputeContext& ctx, std::shared_ptr<TriangleMesh> mesh, std::int64_t triangles, double iso,
                 const kernels::IsosurfaceStats& stats, const kernels::FieldRange& range);
void compute_on_ranks(ComputeContext& ctx);

void compute(ComputeContext& ctx) {
    if (ctx.communicator().distributed()) return compute_on_ranks(ctx);
    auto field = ctx.input<ScalarField3D>(kField);
    auto color = ctx.optional_input<ScalarField3D>(kColorField);
    on_one_lattice(ctx, field, color);
    const kernels::FieldRange range = kernels::field_range(*field);
    const double iso = ctx.choice(kMode, kModes) ? kernels::auto_iso_value(*field, range) : ctx.number(kValue);
    const kernels::IsosurfaceOptions opt = options(ctx, iso, stride_left(ctx, *field), color.get());
    kernels::IsosurfaceStats stats;
    const kernels::Progress phases{[&](double done) {
                                               ctx.progress(done);
                                               ctx.check_cancelled();
                                           },
                                           [&] { return ctx.cancelled(); }};
    auto mesh = std::make_shared<TriangleMesh>(kernels::isosurface(*field, opt, phases, stats));
    ctx.check_cancelled();
    const auto triangles = static_cast<std::int64_t>(mesh->triangles.size());
    set_outputs(ctx, std::move(mesh), triangles, iso, stats, range);
}

// MPI runs (Distribution::Collective): every rank extracts the slabs of its rows from its piece
// and the ghost rows they read; rank 0 joins the pieces (kernels/isosurface/isosurface_ranks.hpp).
// Errors are decided from what all ranks know alike, so all raise them. No cancel half-way: the
// executor cancels MPI runs between nodes.
void compute_on_ranks(ComputeContext& ctx) {
    const Communicator& comm = ctx.communicator();
    auto field = ctx.input<ScalarField3D>(kField);
    auto color = ctx.optional_input<ScalarField3D>(kColorField);
    const FieldInfo* whole_info = ctx.input_info(kField);
    if (!whole_info) throw std::logic_error("a distributed Isosurface without the field's grid");
    const Grid3 whole = whole_info->grid;
    if (color) {
        const FieldInfo* c = ctx.input_info(kColorField);
        if (!c || c->grid.dims != whole.dims)
            throw ctx.error(ErrorCode::BadInput, kColorField, "the color field's dims differ from the field's");
    }
    // The lattice the pieces lie on: every lattice_stride-th row of the whole (the request's stride).
    const auto piece_stride = [&](const ScalarField3D& f) {
        return f.grid().dims[0] ? std::max<std::int64_t>(1, std::llround(f.grid().spacing[0] / whole.spacing[0])) : 1;
    };
    const std::int64_t lattice_stride = comm.allreduce(piece_stride(*field), ReduceOp::Max);
    if (color && comm.allreduce(std::int64_t(piece_stride(*color) != lattice_stride), ReduceOp::Max))
        throw ctx.error(ErrorCode::BadInput, kColorField, "the color field arrived at another resolution than the field");
    const auto t = static_cast<std::size_t>(lattice_stride);
    Grid3 lattice = field->grid();
    lattice.dims[0] = (whole.dims[0] - 1) / t + 1;
    lattice.origin[0] = whole.origin[0];
    lattice.spacing[0] = whole.spacing[0] * static_cast<double>(t);
    if (field->grid().dims[0]) lattice.spacing[0] = field->grid().spacing[0];  // as the serial field has it

    const RowRange own = owned_rows(field->grid(), whole, comm.rank(), comm.size());
    const kernels::FieldRange range = kernels::field_range_on_ranks(*field, own, comm);
    const double iso =
        ctx.choice(kMode, kModes) ? kernels::auto_iso_value_on_ranks(*field, own, range, comm) : ctx.number(kValue);

    const std::size_t s = stride_left(ctx, *field);
    const std::size_t planes = kernels::isosurface_dims(lattice.dims, s)[0];
    const auto [first, end] = kernels::isosurface_rank_planes(whole.dims[0], t, s, planes, comm.rank(), comm.size());
    // The rows these slabs read, as a box of the whole grid (the rank's own rows when none).
    Box3 wanted = slab_box(whole, comm.rank(), comm.size());
    if (first < end) {
        const auto [lo, hi] = kernels::isosurface_piece_rows(lattice.dims[0], s, first, end);
        const double a = whole.origin[0] + static_cast<double>(lo * t) * whole.spacing[0];
        const double b = whole.origin[0] + static_cast<double>((hi - 1) * t) * whole.spacing[0];
        wanted.lo[0] = std::min(a, b);
        wanted.hi[0] = std::max(a, b);
    }
    const Value full = complete_rows(Value{field}, wanted, whole, comm);
    const Value full_color = color ? complete_rows(Value{color}, wanted, whole, comm) : Value{};
    const auto piece = value_as<ScalarField3D>(full);
    const auto piece_color = color ? value_as<ScalarField3D>(full_color) : nullptr;
    const auto row_of = [&](const ScalarField3D& f) {
        return f.grid().dims[0] ? static_cast<std::size_t>(std::llround((f.grid().origin[0] - whole.origin[0]) /
                                                                        lattice.spacing[0]))
                                : 0;
    };
    const kernels::IsosurfaceOptions opt = options(ctx, iso, s, piece_color.get());
    const kernels::IsosurfacePiece where{lattice, row_of(*piece), piece_color ? row_of(*piece_color) : 0, first, end};
    kernels::IsosurfaceStats stats;
    const kernels::Progress phases{[&](double done) { ctx.progress(0.9 * done); }, {}};
    TriangleMesh mine = kernels::isosurface_planes(*piece, opt, where, phases, stats);
    std::int64_t totals[3] = {static_cast<std::int64_t>(mine.vertices.size()),
                              static_cast<std::int64_t>(mine.triangles.size()), static_cast<std::int64_t>(stats.nan_cells)};
    comm.allreduce(totals, 3, ReduceOp::Sum);
    stats.nan_cells = static_cast<std::size_t>(totals[2]);
    stats.too_many = comm.allreduce(std::int64_t(stats.too_many), ReduceOp::Max) != 0 ||
                     totals[0] > std::int64_t{std::numeric_limits<std::uint32_t>::max()};
    auto mesh = std::make_shared<TriangleMesh>();
    if (!stats.too_many) {
        *mesh = kernels::gather_surface(mine, comm);
        if (comm.rank() == 0 && stats.nan_cells > 0) kernels::drop_unused_vertices(*mesh);
    }
    ctx.progress(1.0);
    set_outputs(ctx, std::move(mesh), totals[1], iso, stats, range);
}

// The outputs, and the errors and warnings of what the surface came out as. MPI runs: the
// numbers are every rank's alike, the mesh is rank 0's (the others have an empty one).
void set_outputs(ComputeContext& ctx, std::shared_ptr<TriangleMesh> mesh, std::int64_t triangles, double iso,
                 const kernels::IsosurfaceStats& stats, const kernels::FieldRange& range) {
    const bool speaks = ctx.communicator().rank() == 0;
    if (stats.too_many)
        throw ctx.error(ErrorCode::TooLarge, kStride, "the surface has over 2^32 - 1 vertices", {},
                        "raise stride or crop the field");
    if (stats.nan_cells > 0 && speaks)
        ctx.warn("skipped " + std::to_string(stats.nan_cells) + " cells touching NaN/Inf samples (" +
                 std::to_string(range.nonfinite) + " such samples)");
    if (range.finite > 0 && (iso < range.min || iso > range.max) && speaks)
        ctx.warn("iso value " + plain_to_string(iso) + " outside the data range [" + plain_to_string(range.min) +
                 ", " + plain_to_string(range.max) + "]: empty mesh");
    ctx.set_output(kTriangleCount, triangles);
    ctx.set_output(kIsoValue, iso);
    ctx.set_output(kMesh, std::shared_ptr<const TriangleMesh>(std::move(mesh)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(Isosurface, pf::declare, pf::compute)
