// Gradient: -grad f (negate, default: E = -grad V of a potential in V gives V/m) or grad f of a
// scalar field as a VectorField3D on the same grid, for field lines and |E| of a potential.
// Finite differences per axis with that axis's spacing: central of order 2 or 4 inside; at the
// edges one-sided of the same order (order 2: the 3-point formula; order 4: 5-point formulas on the
// first and last two samples). An axis too short for the stencil uses the highest order that
// fits (order 4 needs 5 samples, order 2 3; 2 samples: first-order difference; 1: derivative 0).
// Every stencil is a sum of w * (f[a] - f[b]): constants give exactly 0, linear fields are exact
// to round-off, order 2 is exact for quadratics and order 4 for quartics (edges included).
// Sums in double, rounded once to the input's precision. NaN/Inf propagate to the derivatives
// whose stencils hold them (not an error here). Knob: order; on 241 x 401 x 401 float32, 2 threads,
// order 2 takes 0.057 s and order 4 0.075 s, of which ~0.04 s is faulting in the 465 MB of output
// (bench/README.md "Gradient"). Parallel over x-slabs in 8 passes (progress, cancellation between).
// backend=opencl: the same stencil tables on an OpenCL device (backends/opencl/gradient.cl), a field already on
// the device taken where it is and the result left there; equal to the CPU to 1e-14 relative.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "backends/opencl/gradient.hpp"
#include "core/node_type.hpp"
#include "kernels/gradient/gradient.hpp"
#include "nodes/common/opencl_node.hpp"

namespace pf {
namespace {

void describe(ComputeContext& ctx);
void request_inputs(ComputeContext& ctx);

constexpr const char* kField = "field";
constexpr const char* kGradient = "gradient";
constexpr const char* kOrder = "order";
constexpr const char* kNegate = "negate";
constexpr const char* kOrder2 = "2";
constexpr const char* kOrder4 = "4";
// The stencil order each option stands for.
const Choices<int> kOrders{{kOrder2, 2}, {kOrder4, 4}};

NodeDecl declare() {
    NodeDecl d;
    d.type = "Gradient";
    d.label = "Gradient";
    d.category = "Analysis";
    d.doc = "-grad (or grad) of a scalar field by finite differences of order 2 or 4, e.g. E = -grad V.";
    d.inputs = {port(kField, ValueType::ScalarField3D, "scalar field, e.g. the potential V", "V")};
    d.outputs = {port(kGradient, ValueType::VectorField3D,
                      "-grad field (named E) or grad field (named grad_<name>), unit <unit>/m, same precision",
                      "V/m")};
    d.params = {
        enum_param(kOrder, kOrder2, kOrders,
                   "accuracy order of the differences: central inside, one-sided of the same order at the edges"),
        bool_param(kNegate, true, "output -grad field (the electric field of a potential) instead of grad field"),
        opencl::backend_param(),
        opencl::device_param(),
    };
    d.describe = [](ComputeContext& ctx) { describe(ctx); };
    d.request_inputs = [](ComputeContext& ctx) { request_inputs(ctx); };
    d.distribution = Distribution::Slabs;  // MPI runs: the ghost rows come with the request (request_inputs)
    return d;
}

}  // namespace


namespace {

// The same grid, three components.
void describe(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldInfo out = *in;
    out.vector = true;
    out.name = ctx.boolean(kNegate) ? "E" : "grad_" + in->name;
    out.unit = kernels::gradient_unit(in->unit);
    if (out.dimension) out.dimension = out.dimension->over(dimension::length());
    ctx.set_output_info(kGradient, out);
}

// The box asked for plus the stencil's reach (ghost cells: order / 2 samples at the spacing it
// will be read at), so that every sample asked for gets the interior stencil it gets on the whole
// field and the same value; the resolution passes through.
void request_inputs(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldRequest r = ctx.request();
    const double reach = ctx.choice(kOrder, kOrders) / 2;  // samples each side
    Vec3 margin{};
    for (std::size_t a = 0; a < 3; ++a) {
        const double h = std::abs(in->grid.spacing[a]);
        margin[a] = reach * std::max(h, h * std::floor(r.max_spacing[a] / h + 1e-6));
    }
    r.box = r.box.grown(margin);
    ctx.request_input(kField, r);
}

void compute(ComputeContext& ctx) {
    const int order = ctx.choice(kOrder, kOrders);
    const bool negate = ctx.boolean(kNegate);
    const std::string name = negate ? "E" : "grad_" + ctx.device_input<ScalarField3D>(kField)->name();
    if (auto device = opencl::choose_backend(ctx)) {
        auto field = ctx.device_input<ScalarField3D>(kField);  // where it is: on_device reuses or uploads
        auto comps = opencl::run_on_device(ctx, [&] {
            return opencl::gradient_on_device(device, opencl::on_device(*device, *field, ctx), field->grid(), order,
                                               negate ? -1.0 : 1.0);
        });
        auto gradient = std::make_shared<VectorField3D>(field->grid(), std::move(comps), name,
                                                        kernels::gradient_unit(field->unit()));
        FieldMetadata meta = field->metadata();
        if (meta.dimension) meta.dimension = meta.dimension->over(dimension::length());
        gradient->set_metadata(std::move(meta));
        ctx.progress(1.0);
        ctx.set_output(kGradient, std::shared_ptr<const VectorField3D>(std::move(gradient)));
        return;
    }
    auto field = ctx.input<ScalarField3D>(kField);
    const kernels::Progress between{[&](double done) {
        ctx.check_cancelled();
        ctx.progress(done);
    }, {}};
    std::array<SampleBuffer, 3> comps = field->visit([&](const auto& src) {
        auto g = kernels::gradient(src, field->grid(), order, negate ? -1.0 : 1.0, 8, between);
        return std::array<SampleBuffer, 3>{std::move(g[0]), std::move(g[1]), std::move(g[2])};
    });
    auto gradient = std::make_shared<VectorField3D>(field->grid(), std::move(comps), name,
                                                    kernels::gradient_unit(field->unit()));
    FieldMetadata meta = field->metadata();  // keeps e.g. the openPMD iteration it came from
    if (meta.dimension) meta.dimension = meta.dimension->over(dimension::length());
    gradient->set_metadata(std::move(meta));
    ctx.set_output(kGradient, std::shared_ptr<const VectorField3D>(std::move(gradient)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(Gradient, pf::declare, pf::compute)
