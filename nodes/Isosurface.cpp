// Isosurface: the surface field = iso of a ScalarField3D as an indexed TriangleMesh (metres), e.g.
// the electron sheath of a wake's charge density. Two methods, both watertight and 2-manifold by
// construction (every interior edge in exactly two triangles, consistently wound):
// - cubes (default): marching cubes whose case table is derived in code
//   (nodes/support/marching_cubes_table.hpp): per cell, segments on its faces, closed loops of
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
#include <memory>
#include <stdexcept>
#include <string>

#include "core/node_type.hpp"
#include "nodes/support/marching_cubes.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kColorField = "color_field";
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
    const std::uint64_t triangles = ctx.string(kMethod) == kTetrahedra ? 4 * planes : 4 * planes / 3;
    MemoryNeed need;
    need.outputs = triangles * 32;
    need.working = triangles * 16;
    need.what = "a mesh estimated at " + std::to_string(triangles) + " triangles";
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
        optional_port(kColorField, ValueType::ScalarField3D,
                      "a field on the same grid sampled (trilinearly) at each vertex, as a vertex scalar named after it"),
    };
    d.outputs = {
        port(kMesh, ValueType::TriangleMesh,
             "vertices in m, shared; normals towards lower values; vertex scalar 'value' (the iso) or the color field"),
        port(kTriangleCount, ValueType::Integer, "number of triangles"),
        port(kIsoValue, ValueType::Number, "the iso-value used, in the field's unit"),
    };
    d.params = {
        enum_param(kMode, kAuto, {kValue, kAuto},
                   "value: use the value parameter; auto: half the 99th percentile of |field|, with the sign of "
                   "the majority of that top 1% tail"),
        number_param(kValue, 0.0, std::nullopt, std::nullopt, "",
                     "the iso-value in the field's unit (mode value); samples >= value are inside"),
        integer_param(kStride, 1, 1, std::nullopt, "use every stride-th sample per axis, for a fast preview"),
        bool_param(kComputeNormals, true, "per-vertex normals from the field's gradient"),
        enum_param(kMethod, kCubes, {kCubes, kTetrahedra},
                   "cubes: marching cubes, one polygon per cell, faces resolved by the asymptotic decider "
                   "(watertight, about a third of the triangles); tetrahedra: 6 tetrahedra per cell, no "
                   "ambiguous case, about 3x the triangles and time"),
    };
    d.request_inputs = request_inputs;
    d.memory = memory_need;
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

void compute(ComputeContext& ctx) {
    auto field = ctx.input<ScalarField3D>(kField);
    auto color = ctx.optional_input<ScalarField3D>(kColorField);
    if (color && color->grid().dims != field->grid().dims)
        throw ctx.error(ErrorCode::BadInput, kColorField, "the color field's dims differ from the field's");
    const kernels::FieldRange range = kernels::field_range(*field);
    const double iso = ctx.string(kMode) == kAuto ? kernels::auto_iso_value(*field, range) : ctx.number(kValue);
    kernels::IsosurfaceOptions opt;
    opt.iso = iso;
    opt.method = ctx.string(kMethod) == kTetrahedra ? kernels::IsosurfaceMethod::Tetrahedra
                                                    : kernels::IsosurfaceMethod::Cubes;
    opt.stride = stride_left(ctx, *field);
    opt.normals = ctx.boolean(kComputeNormals);
    opt.color = color.get();
    if (color) opt.scalar_name = color->name().empty() ? std::string(kColorField) : color->name();
    else opt.scalar_name = kScalarName;
    kernels::IsosurfaceStats stats;
    const kernels::IsosurfacePhases phases{[&](double done) {
                                               ctx.progress(done);
                                               ctx.check_cancelled();
                                           },
                                           [&] { return ctx.cancelled(); }};
    auto mesh = std::make_shared<TriangleMesh>(kernels::isosurface(*field, opt, phases, stats));
    ctx.check_cancelled();
    if (stats.too_many)
        throw ctx.error(ErrorCode::TooLarge, kStride, "the surface has over 2^32 - 1 vertices", {},
                        "raise stride or crop the field");
    if (stats.nan_cells > 0)
        ctx.warn("skipped " + std::to_string(stats.nan_cells) + " cells touching NaN/Inf samples (" +
                 std::to_string(range.nonfinite) + " such samples)");
    if (range.finite > 0 && (iso < range.min || iso > range.max))
        ctx.warn("iso value " + plain_to_string(iso) + " outside the data range [" + plain_to_string(range.min) +
                 ", " + plain_to_string(range.max) + "]: empty mesh");
    ctx.set_output(kTriangleCount, static_cast<std::int64_t>(mesh->triangles.size()));
    ctx.set_output(kIsoValue, iso);
    ctx.set_output(kMesh, std::shared_ptr<const TriangleMesh>(std::move(mesh)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(Isosurface, pf::declare, pf::compute)
