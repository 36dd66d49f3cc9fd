// Magnitude: |v| = sqrt(vx^2 + vy^2 + vz^2) of a vector field as a scalar field on the same grid,
// named "|<name>|", same unit and precision, e.g. |E| of Gradient's electric field.
// float32: squares summed in double, so no component of float range overflows or underflows;
// the root is rounded once to float. float64: the plain sum when it is safely inside double's
// range (every sample of physical data), otherwise the components scaled by a power of two near
// the largest one first (1e300, 1e-300 and denormal components stay exact to round-off).
// NaN gives NaN; an infinite component gives +Inf (as IEEE hypot). Cost: one parallel pass.
// backend=opencl: one work-item per sample on an OpenCL device, input and result left there.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include "core/node_type.hpp"
#include "kernels/common/progress.hpp"
#include "core/sample_memory.hpp"
#include "backends/opencl/magnitude.hpp"
#include "nodes/common/opencl_node.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kMagnitude = "magnitude";

// Pointwise: the same grid, and what is asked of |v| is asked of v.
void describe(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) return;
    FieldInfo out = *in;
    out.vector = false;
    out.name = "|" + in->name + "|";
    ctx.set_output_info(kMagnitude, out);
}

NodeDecl declare() {
    NodeDecl d;
    d.type = "Magnitude";
    d.label = "Magnitude";
    d.category = "Analysis";
    d.doc = "Length |v| of each vector of a vector field, as a scalar field (overflow-safe).";
    d.inputs = {port(kField, ValueType::VectorField3D, "vector field, e.g. E", "V/m")};
    d.outputs = {port(kMagnitude, ValueType::ScalarField3D, "|v|, named |<name>|, same unit and precision", "V/m")};
    d.params = {opencl::backend_param(), opencl::device_param()};
    d.describe = describe;
    d.request_inputs = [](ComputeContext& ctx) { ctx.request_input(kField, ctx.request()); };
    d.distribution = Distribution::Slabs;  // pointwise
    return d;
}

}  // namespace

namespace {  // the kernel, file-local: nothing outside this node uses it

// |(x, y, z)| without overflow or underflow in the intermediate squares.
inline double vector_norm(double x, double y, double z) {
    const double s = x * x + y * y + z * z;
    if (s > 0x1p-900 && s < 0x1p900) return std::sqrt(s);
    // Huge, tiny, zero, Inf or NaN: scale by a power of two near the largest component (exact).
    if (std::isinf(x) || std::isinf(y) || std::isinf(z)) return std::numeric_limits<double>::infinity();
    if (std::isnan(x) || std::isnan(y) || std::isnan(z)) return std::numeric_limits<double>::quiet_NaN();
    const double m = std::max({std::fabs(x), std::fabs(y), std::fabs(z)});
    if (m == 0) return 0;
    const int e = std::ilogb(m);
    x = std::ldexp(x, -e), y = std::ldexp(y, -e), z = std::ldexp(z, -e);
    return std::ldexp(std::sqrt(x * x + y * y + z * z), e);
}
inline float vector_norm(float x, float y, float z) {
    const double dx = x, dy = y, dz = z;
    return static_cast<float>(std::sqrt(dx * dx + dy * dy + dz * dz));  // cannot leave double's range
}

// |v| per sample, in `chunks` parallel passes; the fraction done is reported between them.
template <class T>
SampleArray<T> vector_magnitude(const SampleArray<T>& x, const SampleArray<T>& y, const SampleArray<T>& z,
                                std::size_t chunks, const kernels::Progress& progress) {
    progress.report(0.0);
    const std::size_t n = x.size();
    SampleArray<T> out = uninitialised_samples<T>(n);  // every sample is written below
    for (std::size_t c = 0; c < chunks; ++c) {
        if (c > 0) progress.report(static_cast<double>(c) / static_cast<double>(chunks));
        tbb::parallel_for(tbb::blocked_range<std::size_t>(n * c / chunks, n * (c + 1) / chunks, 4096),
                          [&](const auto& r) {
                              for (std::size_t i = r.begin(); i != r.end(); ++i) out[i] = vector_norm(x[i], y[i], z[i]);
                          });
    }
    progress.report(1.0);
    return out;
}

}  // namespace

namespace {

void compute(ComputeContext& ctx) {
    if (auto device = opencl::choose_backend(ctx)) {
        auto field = ctx.device_input<VectorField3D>(kField);
        auto samples = opencl::run_on_device(ctx, [&] {
            std::array<opencl::DeviceArray, 3> v;
            for (int c = 0; c < 3; ++c) v[static_cast<std::size_t>(c)] = opencl::on_device(*device, *field, c, ctx);
            return opencl::magnitude_on_device(device, v, field->size());
        });
        auto magnitude = std::make_shared<ScalarField3D>(field->grid(), std::move(samples), "|" + field->name() + "|",
                                                         field->unit());
        magnitude->set_dimension(field->dimension());
        ctx.progress(1.0);
        ctx.set_output(kMagnitude, std::shared_ptr<const ScalarField3D>(std::move(magnitude)));
        return;
    }
    auto field = ctx.input<VectorField3D>(kField);
    const kernels::Progress between{[&](double done) {
        ctx.check_cancelled();
        ctx.progress(done);
    }, {}};
    SampleBuffer samples = std::visit(
        [&](const auto& x) -> SampleBuffer {
            using V = std::remove_cvref_t<decltype(x)>;
            return vector_magnitude(x, std::get<V>(field->component(1)), std::get<V>(field->component(2)), 8,
                                      between);
        },
        field->component(0));
    auto magnitude = std::make_shared<ScalarField3D>(field->grid(), std::move(samples), "|" + field->name() + "|",
                                                     field->unit());
    magnitude->set_dimension(field->dimension());
    ctx.set_output(kMagnitude, std::shared_ptr<const ScalarField3D>(std::move(magnitude)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(Magnitude, pf::declare, pf::compute)
