// Crop: keeps an axis-aligned box of a scalar field, given in cell indices [begin, end).
// The result's origin moves to the first kept sample, so physical positions are unchanged.
// Cost: one copy of the kept samples. With requests (core/data_request.hpp) its input needs only
// the box, so a reader before it reads only the box. Related: Downsample (coarser sampling), ReadHDF5's
// hyperslab parameters (which avoid reading the rest of the file at all).
#include <algorithm>

#include "core/node_type.hpp"

namespace pf {
namespace {

void describe(ComputeContext& ctx);
void request_inputs(ComputeContext& ctx);

constexpr const char* kField = "field";
constexpr const char* kBegin = "begin";
constexpr const char* kEnd = "end";

NodeDecl declare() {
    NodeDecl d;
    d.type = "Crop";
    d.label = "Crop";
    d.category = "Filters";
    d.doc = "Keeps the cells [begin, end) of a scalar field (indices; -1 in end means the last cell).";
    d.inputs = {port(kField, ValueType::ScalarField3D, "field to crop")};
    d.outputs = {port(kField, ValueType::ScalarField3D, "the cropped field")};
    d.params = {
        int3_param(kBegin, {0, 0, 0}, 0, std::nullopt, "first kept index per axis (x, y, z)"),
        int3_param(kEnd, {-1, -1, -1}, -1, std::nullopt,
                   "one past the last kept index per axis; -1 keeps up to the end"),
    };
    d.describe = [](ComputeContext& ctx) { describe(ctx); };
    d.request_inputs = [](ComputeContext& ctx) { request_inputs(ctx); };
    d.distribution = Distribution::Slabs;  // MPI runs: each rank crops its rows
    return d;
}

// The kept box in cell indices of the whole input field (`dims`), checked.
void kept_box(const ComputeContext& ctx, const Dims3& dims, Dims3& begin, Dims3& end) {
    const Int3 b = ctx.int3(kBegin);
    const Int3 e = ctx.int3(kEnd);
    for (std::size_t a = 0; a < 3; ++a) {
        const auto n = static_cast<std::int64_t>(dims[a]);
        const std::int64_t stop = e[a] < 0 ? n : e[a];
        if (b[a] >= stop || stop > n)
            throw ctx.error(ErrorCode::BadParameter, b[a] >= stop ? kBegin : kEnd,
                            "empty or out-of-bounds box on axis " + std::to_string(a) + ": [" + std::to_string(b[a]) +
                                ", " + std::to_string(stop) + ") of " + std::to_string(n) + " cells");
        begin[a] = static_cast<std::size_t>(b[a]);
        end[a] = static_cast<std::size_t>(stop);
    }
}

// The lattice of the kept cells of a field of grid `g`.
Grid3 kept_grid(const ComputeContext& ctx, const Grid3& g) {
    Dims3 begin{}, end{};
    kept_box(ctx, g.dims, begin, end);
    SampleSelection s;
    for (std::size_t a = 0; a < 3; ++a) {
        s.begin[a] = begin[a];
        s.count[a] = end[a] - begin[a];
    }
    return selected_grid(g, s);
}

void describe(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldInfo out = *in;
    out.grid = kept_grid(ctx, in->grid);
    ctx.set_output_info(kField, out);
}

// Needs only the kept box, at the resolution its consumers need.
void request_inputs(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldRequest r = ctx.request();
    r.box = r.box.intersected(bounds_of(kept_grid(ctx, in->grid)));
    ctx.request_input(kField, r);
}

void compute(ComputeContext& ctx) {
    auto field = ctx.input<ScalarField3D>(kField);
    // The indices refer to the whole input (its information). What arrived may be less (only the
    // box, a coarser stride: the request pass) or more (another consumer needed more), so the box
    // is found by position.
    const FieldInfo* info = ctx.input_info(kField);
    const Grid3& whole = info ? info->grid : field->grid();
    ctx.set_output(kField, restrict_field(field, samples_inside(field->grid(), bounds_of(kept_grid(ctx, whole)))));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(Crop, pf::declare, pf::compute)
