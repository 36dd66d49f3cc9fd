// FieldLines: lines of a vector field (e.g. E in V/m, the paper's Fig. 6) as Polylines, for viewing.
// Seeds: a lattice of about seed_count points over the box, seed_count random points drawn with
// probability ~ |F| per voxel (counter-based RNG: the same for any thread count), or given points.
// Each line solves dx/ds = F/|F| (s = arc length, m) on a trilinear interpolation of the components,
// forward then backward (budget: half of max_length/max_steps, then the rest); vertices run along F.
// Knobs: rk45 (Dormand-Prince, local error <= tolerance x step length: smaller costs more vertices)
// or rk4 (fixed step); steps in units of the smallest cell. A line stops on leaving the box (last
// segment clipped to the face), where |F| < min_magnitude, at max_length or max_steps, where F turns
// back > 90 deg in one step (sink, source, null), or on closing: coming within closure_distance of
// its seed (or of the forward end, for the backward half) after being max(4, 2 x closure_distance)
// cells away (first vertex = last). NaN/Inf: a step may not sample a cell with a NaN/Inf corner; the
// line ends before it (rk45 homes in to min_step, as at the |F| threshold). One-sample axes: F taken
// constant along them, lines stay in the sampled plane (those components count in |F| only). Lines
// of one vertex are dropped; vertex_scalars "seed" maps lines to seeds. Cost: ~6 (rk45) or 4 (rk4)
// samples per step plus rejected steps, parallel over seeds; random seeding: one pass over the field.
//
// backend (cpu / opencl / auto, device): on an OpenCL device one work-item traces one seed, in an
// OpenCL C copy of the CPU tracer (kernels/field_lines/field_lines.cpp: double inside when the device
// has it, float otherwise); seeds are made on the host as above. A field already on that device
// (e.g. from Gradient with backend opencl) is read there: lattice and point seeding copy nothing
// to the host or the device (min_relative's max |F| is a reduction on the device); random seeding
// copies the field to the host for its |F| weights. Each seed writes its vertices into a slot of
// up to max_steps vertices (64 MiB of slots a batch, at least 256 a seed); lines that fitted are
// compacted on the device, longer ones traced again into slots of their exact length; a line over
// the device's largest allocation is a TooLarge error, never cut short. Output on the host, as
// the CPU's. Agreement (tests/nodes/FieldLinesOpenCL_test.cpp): on PoCL 3.1 (x86-64, double) the
// 363,124 vertices of the tests' analytic fields, both integrators and directions, are bit for
// bit the CPU's, with the same vertex counts, magnitudes, closed and dropped lines. The float
// kernel traces the same curves, not the same vertices: test circles (radius <= 1.5 m) within
// 2.2e-6 m of their radius, rk4 vertices within 1.1e-5 m of the CPU's, rk45 steps elsewhere along
// them. Progress and cancellation between batches of seeds. 1000 lattice seeds on a 64^3 float32
// dipole, 2 busy cores: rk45 0.14-0.17 s CPU (TBB), 0.27-0.30 s PoCL; rk4 0.22-0.30 s and
// 0.35-0.54 s (PoCL checks the kernel; a GPU is the point).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "core/node_type.hpp"
#include "backends/opencl/field_lines.hpp"
#include "kernels/field_lines/field_lines.hpp"
#include "nodes/common/opencl_node.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kSeeds = "seeds";
constexpr const char* kLines = "lines";
constexpr const char* kLineCount = "line_count";
constexpr const char* kVertexCount = "vertex_count";
constexpr const char* kSeeding = "seeding";
constexpr const char* kLattice = "lattice";
constexpr const char* kRandom = "random";
constexpr const char* kPoints = "points";
constexpr const char* kSeedCount = "seed_count";
constexpr const char* kSeed = "seed";
constexpr const char* kDirection = "direction";
constexpr const char* kBoth = "both";
constexpr const char* kForward = "forward";
constexpr const char* kBackward = "backward";
constexpr const char* kIntegrator = "integrator";
constexpr const char* kRK45 = "rk45";
constexpr const char* kRK4 = "rk4";
enum class Seeding { Lattice, Random, Points };
const Choices<Seeding> kSeedings{{kLattice, Seeding::Lattice}, {kRandom, Seeding::Random}, {kPoints, Seeding::Points}};
struct Directions {
    bool forward, backward;
};
const Choices<Directions> kDirections{{kBoth, {true, true}}, {kForward, {true, false}}, {kBackward, {false, true}}};
const Choices<kernels::FieldLineIntegrator> kIntegrators{{kRK45, kernels::FieldLineIntegrator::RK45},
                                                         {kRK4, kernels::FieldLineIntegrator::RK4}};
constexpr const char* kTolerance = "tolerance";
constexpr const char* kMinStep = "min_step";
constexpr const char* kMaxStep = "max_step";
constexpr const char* kStep = "step";
constexpr const char* kMinMagnitude = "min_magnitude";
constexpr const char* kMinRelative = "min_relative";
constexpr const char* kMaxLength = "max_length";
constexpr const char* kMaxSteps = "max_steps";
constexpr const char* kClosureDistance = "closure_distance";

NodeDecl declare() {
    NodeDecl d;
    d.type = "FieldLines";
    d.label = "Field lines";
    d.category = "Analysis";
    d.doc = "Lines of a vector field from lattice, |F|-weighted random or given seeds, by RK45 or RK4.";
    d.inputs = {
        port(kField, ValueType::VectorField3D, "vector field to trace (e.g. E)", "V/m"),
        optional_port(kSeeds, ValueType::Particles, "seed points (their positions) for seeding = points; "
                                                    "ignored otherwise", "m"),
    };
    d.outputs = {
        port(kLines, ValueType::Polylines,
             "one line per seed that moves, in seed order; vertex_scalars magnitude (|F|, field's unit) and seed "
             "(index of the line's seed among the seeds used)", "m"),
        port(kLineCount, ValueType::Integer, "number of lines"),
        port(kVertexCount, ValueType::Integer, "number of vertices of all lines"),
    };
    d.params = {
        enum_param(kSeeding, kLattice, kSeedings,
                   "lattice: regular lattice of about seed_count points over the box; random: seed_count points "
                   "with probability proportional to |F|; points: the positions of input seeds (at most "
                   "seed_count, every k-th when there are more; points outside the box give no line)"),
        integer_param(kSeedCount, 200, 1, 1e6, "number of seeds (lattice: about; random: exactly; points: at most)"),
        integer_param(kSeed, 0, 0, 9.007199254740992e15, "random seeding: random-number seed"),
        enum_param(kDirection, kBoth, kDirections,
                   "trace along F, against F, or both (one line through the seed)"),
        enum_param(kIntegrator, kRK45, kIntegrators,
                   "rk45: adaptive Dormand-Prince 5(4) (tolerance, min_step, max_step); rk4: fixed step"),
        number_param(kTolerance, 1e-6, 1e-12, 0.1, "",
                     "rk45: local position error allowed per step, relative to the step length; smaller costs "
                     "more vertices"),
        number_param(kMinStep, 0.01, 1e-6, 100.0, "", "rk45: smallest step, in units of the smallest cell size"),
        number_param(kMaxStep, 2.0, 1e-6, 100.0, "", "rk45: largest step, in units of the smallest cell size"),
        number_param(kStep, 0.25, 1e-6, 100.0, "", "rk4: the fixed step, in units of the smallest cell size"),
        number_param(kMinMagnitude, 0.0, 0.0, std::nullopt, "V/m",
                     "lines stop where |F| is below this (in the field's unit); 0 = min_relative x max |F|"),
        number_param(kMinRelative, 1e-4, 0.0, 1.0, "",
                     "when min_magnitude is 0: the stopping |F| as a fraction of the field's largest |F|"),
        number_param(kMaxLength, 0.0, 0.0, std::nullopt, "m",
                     "longest line (both directions together); 0 = twice the box diagonal"),
        integer_param(kMaxSteps, 100000, 1, 1e8, "most integration steps of a line (both directions together)"),
        number_param(kClosureDistance, 0.5, 0.0, 100.0, "",
                     "a line that comes back this close to its seed (in units of the smallest cell size) is "
                     "closed and stops; 0 = never"),
        opencl::backend_param(),
        opencl::device_param(),
    };
    return d;
}

}  // namespace


namespace {

// Positions of `p` (at most `limit`, every k-th); points within a rounding slack of the box
// (half a spacing on one-sample axes) are moved onto it, the others counted in `outside` and
// kept (they give no line), so that the line's "seed" is the point's index among those used.
std::vector<Vec3> seeds_from_points(const Particles& p, const Grid3& g, std::size_t limit, std::size_t& outside) {
    Vec3 lo, hi;
    kernels::field_line_box(g, lo, hi);
    const std::size_t n = p.count(), stride = std::max<std::size_t>(1, (n + limit - 1) / limit);
    std::vector<Vec3> out;
    outside = 0;
    for (std::size_t i = 0; i < n && out.size() < limit; i += stride) {
        Vec3 x{p.position[0][i], p.position[1][i], p.position[2][i]};
        bool in = true;
        for (std::size_t a = 0; a < 3; ++a) {
            const double slack = g.dims[a] < 2 ? 0.5 * g.spacing[a] : 1e-9 * g.spacing[a];
            in = in && x[a] >= lo[a] - slack && x[a] <= hi[a] + slack;
        }
        if (in)
            for (std::size_t a = 0; a < 3; ++a) x[a] = std::clamp(x[a], lo[a], hi[a]);
        else
            ++outside;
        out.push_back(x);
    }
    return out;
}

void compute(ComputeContext& ctx) {
    auto device = opencl::choose_backend(ctx);
    const Seeding seeding = ctx.choice(kSeeding, kSeedings);
    // The CPU, and random seeding (|F| per voxel), read the samples on the host; lattice and
    // point seeding on a device use them where they are (a field computed there is not copied).
    auto field = !device || seeding == Seeding::Random ? ctx.input<VectorField3D>(kField)
                                               : ctx.device_input<VectorField3D>(kField);
    const Grid3& g = field->grid();
    const auto count = static_cast<std::size_t>(ctx.integer(kSeedCount));
    kernels::FieldLineOptions opt;
    const Directions direction = ctx.choice(kDirection, kDirections);
    opt.forward = direction.forward;
    opt.backward = direction.backward;
    opt.integrator = ctx.choice(kIntegrator, kIntegrators);
    opt.tolerance = ctx.number(kTolerance);
    opt.min_step = ctx.number(kMinStep);
    opt.max_step = ctx.number(kMaxStep);
    opt.step = ctx.number(kStep);
    opt.max_length = ctx.number(kMaxLength);
    opt.max_steps = static_cast<std::size_t>(ctx.integer(kMaxSteps));
    opt.closure_distance = ctx.number(kClosureDistance);
    if (opt.min_step > opt.max_step)
        throw ctx.error(ErrorCode::BadParameter, kMinStep,
                        "min_step " + plain_to_string(opt.min_step) + " exceeds max_step " +
                            plain_to_string(opt.max_step));
    ctx.progress(0.0);

    std::vector<Vec3> seeds;
    if (seeding == Seeding::Points) {
        auto points = ctx.optional_input<Particles>(kSeeds);
        if (!points) throw ctx.error(ErrorCode::BadInput, kSeeds, "seeding = points needs the seeds input connected");
        std::size_t outside = 0;
        seeds = seeds_from_points(*points, g, count, outside);
        if (outside > 0)
            ctx.warn(std::to_string(outside) + " seed points lie outside the field's box and give no line");
    } else if (seeding == Seeding::Random) {
        seeds = kernels::field_line_random_seeds(*field, count, static_cast<std::uint64_t>(ctx.integer(kSeed)));
    } else {
        seeds = kernels::field_line_lattice_seeds(g, count);
    }
    ctx.progress(0.05);
    // On a device: the components there (copied when the field is on the host only).
    std::array<opencl::DeviceArray, 3> comps;
    if (device)
        opencl::run_on_device(ctx, [&] {
            device->require(field->precision(), "the field's precision");
            for (int c = 0; c < 3; ++c) comps[static_cast<std::size_t>(c)] = opencl::on_device(*device, *field, c, ctx);
        });
    const double min_magnitude = ctx.number(kMinMagnitude);
    const double max_f = device && field->host_pending() ? opencl::run_on_device(ctx, [&] {
        return opencl::field_line_max_magnitude_on_device(*device, comps, field->size());
    })
                                                         : kernels::field_line_max_magnitude(*field);
    opt.min_magnitude = min_magnitude > 0 ? min_magnitude : ctx.number(kMinRelative) * max_f;
    ctx.progress(0.1);

    const kernels::Progress ph{[&](double f) { ctx.progress(0.1 + 0.9 * f); }, [&] { return ctx.cancelled(); }};
    kernels::FieldLineStats stats;
    auto lines = std::make_shared<Polylines>(
        device ? opencl::run_on_device(ctx, [&] {
            return opencl::trace_field_lines_on_device(*device, comps, g, seeds, opt, ph, &stats);
        })
               : kernels::trace_field_lines(*field, seeds, opt, ph, &stats));
    ctx.check_cancelled();
    if (stats.too_many > 0)
        throw ctx.error(ErrorCode::TooLarge, kMaxSteps,
                        std::to_string(stats.too_many) + " vertices exceed the 2^32 - 1 a Polylines can index",
                        {}, "lower seed_count or max_steps, or raise the steps (tolerance, max_step, step)");
    if (!(max_f > 0)) ctx.warn("the field is zero, NaN or Inf everywhere: no lines");
    ctx.set_output(kLineCount, static_cast<std::int64_t>(lines->line_count()));
    ctx.set_output(kVertexCount, static_cast<std::int64_t>(lines->vertices.size()));
    ctx.set_output(kLines, std::shared_ptr<const Polylines>(std::move(lines)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(FieldLines, pf::declare, pf::compute)
