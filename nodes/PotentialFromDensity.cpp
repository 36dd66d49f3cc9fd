// PotentialFromDensity: the electric potential V = k * integral rho(r') / |r - r'| dV' (volts,
// k = 1/(4 pi eps0)) of a charge density in C/m^3, on the density's grid (paper section 4.2).
// boundary=free: Hockney & Eastwood's method (Computer Simulation Using Particles, 1981): the
// Green's function on a grid padded per axis to an even 7-smooth size >= 2N-1, linear
// convolution by real FFTs pruned to the non-zero lines, the kernel's real octant spectrum cached.
// periodic: spectral -|k|^2 V = -rho/eps0, k = 0 mode zero (neutralising background). dirichlet:
// V = 0 one spacing outside each face, sine transforms (RODFT00). kernel=point: 1/|r| with the
// self cell's exact mean of 1/r; integrated: exact mean of 1/r over every cell (closed-form
// antiderivative, multipole form beyond 24 cells): better for sharp features, same cost (cached).
// Accuracy (tests, float64): Gaussian charge, 64^3 cells over +-5 sigma: max error 8.8e-4 (point),
// 1.0e-3 (integrated) of max V, order 1.94 as h halves; uniform sphere 40^3: 2.6e-3; fft = direct
// to 1e-13 (float64) / 2e-6 (float32). Cost, 241x401x401 float32 free (padded 486x810x810): 2.3 s
// CPU (1.2-1.5 s wall on 2 cores), 2.2 s CPU more the first time (kernel spectrum), peak RSS 1.2 GB.
// method=direct: O(N^2) TBB sum, the reference (free only). float32 above 3e38 V: error.
// backend=opencl (or auto on a GPU): the same three boundaries and two kernels on an OpenCL device
// (backends/opencl/cl_spectral.cpp: VkFFT, our Green's function and multiply kernels); the
// potential stays on the device for the next device node. Agrees with the CPU to 2e-5 (float32) and
// 1e-11 (float64) of max V (tests/backends/opencl_backend_test.cpp).
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <oneapi/tbb/info.h>

#include "core/node_type.hpp"
#include "backends/opencl/cl_spectral.hpp"
#include "nodes/common/opencl_node.hpp"
#include "kernels/poisson/poisson.hpp"
#ifdef PLASMAFLOW_MPI
#include "core/slabs.hpp"
#include "kernels/poisson/poisson_mpi.hpp"
#endif

namespace pf {
namespace {

constexpr const char* kDensity = "density";
constexpr const char* kPotential = "potential";
constexpr const char* kBoundary = "boundary";
constexpr const char* kKernel = "kernel";
constexpr const char* kPrecision = "precision";
constexpr const char* kMethod = "method";
constexpr const char* kNonfinite = "nonfinite";
constexpr const char* kFftEffort = "fft_effort";
constexpr const char* kResolution = "resolution";
// Whether a NaN/Inf sample is an error (true) or taken as zero; whether the potential follows the
// requested resolution (true) or is computed on the whole grid.
const Choices<bool> kNonfiniteIsError{{"error", true}, {"zero", false}};
const Choices<bool> kFollowsRequest{{"full", false}, {"follow", true}};

// The same grid. A global operator: every sample of the density contributes to every sample of
// the potential, so it asks for the whole density (the default request).
void describe(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kDensity);
    if (!in) return;
    FieldInfo out = *in;
    out.name = "phi";
    out.unit = "V";
    out.dimension = dimension::potential();
    ctx.set_output_info(kPotential, out);
}

MemoryNeed memory_need(ComputeContext& ctx);  // after the kernels' options, below

NodeDecl declare() {
    NodeDecl d;
    d.type = "PotentialFromDensity";
    d.label = "Potential from density";
    d.category = "Analysis";
    d.doc = "Electric potential (V) of a charge density (C/m^3) by FFT convolution with the Coulomb kernel or a Poisson solve.";
    d.inputs = {with_dimension(port(kDensity, ValueType::ScalarField3D,
                                    "charge density on a grid with SI spacing; a field of another physical "
                                    "dimension (e.g. an electric field read from openPMD) is refused",
                                    "C/m^3"),
                               dimension::charge_density())};
    d.outputs = {with_dimension(port(kPotential, ValueType::ScalarField3D, "potential V on the same grid", "V"),
                                dimension::potential())};
    d.params = {
        enum_param(kBoundary, "free", {"free", "periodic", "dirichlet"},
                   "free: isolated charges, V -> 0 at infinity (Hockney, 8x padded volume); periodic: the grid "
                   "repeats, mean charge neutralised, no padding; dirichlet: grounded box V = 0 one spacing outside "
                   "the grid, no padding"),
        enum_param(kKernel, "point", {"point", "integrated"},
                   "Green's function (free boundary): point 1/|r| with the exact self-cell mean of 1/r, or integrated: "
                   "the exact mean of 1/|r| over each cell (better for sharp features)"),
        enum_param(kPrecision, "float32", {"float32", "float64"},
                   "transform precision and output storage: float32 is ~2x faster, relative error ~1e-6"),
        enum_param(kMethod, "fft", {"fft", "direct"},
                   "fft: O(N log N); direct: the O(N^2) sum with the same kernel, the reference for small grids "
                   "(free boundary only)"),
        enum_param(kNonfinite, "error", kNonfiniteIsError,
                   "NaN/Inf in the density: error naming the first bad voxel, or treat as zero charge with a warning"),
        enum_param(kResolution, "full", kFollowsRequest,
                   "full: always solve on every sample of the density; follow: when the consumers need only coarser "
                   "samples (a preview, a strided isosurface, --preview), ask the density for those and solve on them "
                   "(a global operator: the whole box either way)"),
        enum_param(kFftEffort, "estimate", {"estimate", "measure"},
                   "FFTW planning: estimate (instant) or measure (faster transforms; minutes per new size, then "
                   "kept as wisdom in ~/.cache/plasmaflow or $PLASMAFLOW_FFTW_WISDOM)"),
        opencl::backend_param(),
        opencl::device_param(),
    };
    d.describe = describe;
    d.memory = memory_need;
#ifdef PLASMAFLOW_MPI
    d.distribution = Distribution::Collective;  // MPI runs: FFTW-MPI on x-slabs (poisson_mpi.hpp)
#endif
    d.request_inputs = [](ComputeContext& ctx) {
        // The default: the whole density (on several ranks the executor cuts it to each rank's rows,
        // always at full resolution).
        if (!ctx.choice(kResolution, kFollowsRequest) || ctx.communicator().distributed()) return;
        FieldRequest r;
        r.max_spacing = ctx.request().max_spacing;
        ctx.request_input(kDensity, r);
    };
    return d;
}

}  // namespace

namespace kernels {

poisson::Options potential_options(const std::string& boundary, const std::string& kernel, const std::string& precision,
                                   const std::string& method, const std::string& effort) {
    poisson::Options o;
    o.boundary = boundary == "periodic"    ? poisson::Boundary::Periodic
                 : boundary == "dirichlet" ? poisson::Boundary::Dirichlet
                                           : poisson::Boundary::Free;
    o.kernel = kernel == "integrated" ? poisson::Kernel::Integrated : poisson::Kernel::Point;
    o.precision = precision == "float64" ? Precision::Float64 : Precision::Float32;
    o.method = method == "direct" ? poisson::Method::Direct : poisson::Method::Fft;
    o.effort = fft::effort_from_name(effort);
    return o;
}

}  // namespace kernels

namespace {

// The potential in the transform's precision, and the solver's arrays (poisson::working_bytes).
MemoryNeed memory_need(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kDensity);
    if (!in) throw std::runtime_error("the density's grid is unknown");
    const auto opt = kernels::potential_options(ctx.string(kBoundary), ctx.string(kKernel), ctx.string(kPrecision),
                                                ctx.string(kMethod), ctx.string(kFftEffort));
    MemoryNeed need;
    const std::size_t sample = opt.precision == Precision::Float32 ? 4 : 8;
#ifdef PLASMAFLOW_MPI
    if (const Communicator& comm = ctx.communicator(); comm.distributed()) {
        const std::size_t rows = slab_rows(in->grid.dims[0], comm.rank(), comm.size()).count;
        need.outputs = rows * in->grid.dims[1] * in->grid.dims[2] * sample;
        need.working = poisson::distributed_working_bytes(in->grid.dims, opt, comm.rank(), comm.size(), &need.what);
        return need;
    }
#endif
    need.outputs = in->grid.size() * sample;
    need.working = poisson::working_bytes(in->grid.dims, opt, tbb::info::default_concurrency(), &need.what);
    return need;
}

#ifdef PLASMAFLOW_MPI
// On several ranks: each rank solves for its own rows with FFTW-MPI (the executor then brings the
// ghost rows its consumers asked for). Every failure is decided on all ranks alike first.
void compute_on_ranks(ComputeContext& ctx, const poisson::Options& opt, const Communicator& comm) {
    const FieldInfo* info = ctx.input_info(kDensity);
    if (!info) throw std::logic_error("a distributed potential without the density's grid");
    const Grid3& global = info->grid;
    if (opt.method == poisson::Method::Direct)
        throw ctx.error(ErrorCode::BadParameter, kMethod, "method 'direct' runs on one rank only: use method fft");
    if (ctx.string(opencl::kBackendParam) == "opencl")
        throw ctx.error(ErrorCode::BadParameter, opencl::kBackendParam,
                        "the OpenCL backend runs on one rank only: use backend cpu or auto on several ranks");
    auto piece = ctx.input<ScalarField3D>(kDensity);
    const Value own = cut_rows(Value{piece}, owned_rows(piece->grid(), global, comm.rank(), comm.size()));
    auto rho = value_as<ScalarField3D>(own);
    // Non-finite samples: counted over all ranks, the first one in the whole grid's storage order.
    const auto scan = poisson::scan_samples(*rho);
    const std::size_t plane = global.dims[1] * global.dims[2];
    const RowRange rows = slab_rows(global.dims[0], comm.rank(), comm.size());
    const std::int64_t bad = comm.allreduce(static_cast<std::int64_t>(scan.bad), ReduceOp::Sum);
    const std::int64_t first = comm.allreduce(
        scan.bad ? static_cast<std::int64_t>(rows.begin * plane + scan.first_bad) : INT64_MAX, ReduceOp::Min);
    if (bad) {
        const auto f = static_cast<std::size_t>(first);
        const std::string where = "(" + std::to_string(f / plane) + ", " + std::to_string(f / global.dims[2] % global.dims[1]) +
                                  ", " + std::to_string(f % global.dims[2]) + ")";
        const std::string what = std::to_string(bad) + " non-finite sample(s) (NaN or Inf), the first at voxel " + where;
        if (ctx.choice(kNonfinite, kNonfiniteIsError))
            throw ctx.error(ErrorCode::BadInput, kDensity, what, {}, "set nonfinite=zero to treat them as zero charge");
        if (comm.rank() == 0) ctx.warn("input 'density': " + what + " treated as zero charge");
    }
    try {
        // A cancel (Ctrl-C, a scheduler's SIGTERM) stops every rank at the same point between
        // the transform's phases: the kernel agrees on it with an allreduce (agree_on_cancel).
        kernels::Progress hooks{[&](double f) { ctx.progress(f); }, [&] { return ctx.cancelled(); }};
        auto potential = std::make_shared<ScalarField3D>(poisson::potential_distributed(*rho, global, opt, comm, hooks));
        FieldMetadata meta = rho->metadata();
        meta.dimension = dimension::potential();
        potential->set_metadata(std::move(meta));
        ctx.set_output(kPotential, std::shared_ptr<const ScalarField3D>(std::move(potential)));
    } catch (const poisson::NotRepresentable& e) {  // raised on every rank alike
        throw ctx.error(ErrorCode::BadParameter, kPrecision, e.what());
    }
}
#endif

void compute(ComputeContext& ctx) {
    auto rho = ctx.input<ScalarField3D>(kDensity);
    auto opt = kernels::potential_options(ctx.string(kBoundary), ctx.string(kKernel), ctx.string(kPrecision),
                                          ctx.string(kMethod), ctx.string(kFftEffort));
    opt.store = ctx.derived_store();  // the kernel spectrum, kept in the run's cache
    if (opt.method == poisson::Method::Direct && opt.boundary != poisson::Boundary::Free)
        throw ctx.error(ErrorCode::BadParameter, kMethod, "method 'direct' supports boundary 'free' only");
#ifdef PLASMAFLOW_MPI
    if (const Communicator& comm = ctx.communicator(); comm.distributed()) return compute_on_ranks(ctx, opt, comm);
#endif
    const auto scan = poisson::scan_samples(*rho);
    if (scan.bad) {
        const Dims3& n = rho->grid().dims;
        const std::size_t i = scan.first_bad / (n[1] * n[2]), j = scan.first_bad / n[2] % n[1], k = scan.first_bad % n[2];
        const std::string where = "(" + std::to_string(i) + ", " + std::to_string(j) + ", " + std::to_string(k) + ")";
        const std::string what = std::to_string(scan.bad) + " non-finite sample(s) (NaN or Inf), the first at voxel " + where;
        if (ctx.choice(kNonfinite, kNonfiniteIsError))
            throw ctx.error(ErrorCode::BadInput, kDensity, what, {}, "set nonfinite=zero to treat them as zero charge");
        ctx.warn("input 'density': " + what + " treated as zero charge");
    }
    kernels::Progress hooks{[&](double f) { ctx.progress(f); }, [&] { return ctx.cancelled(); }};
    std::shared_ptr<opencl::Device> device;
    if (opt.method == poisson::Method::Direct) {
        if (ctx.string(opencl::kBackendParam) == "opencl")
            throw ctx.error(ErrorCode::BadParameter, kMethod, "method 'direct' runs on the CPU only: use backend cpu or auto");
    } else {
        device = opencl::choose_backend(ctx);
    }
    try {
        std::shared_ptr<ScalarField3D> potential;
        if (device) {
            opencl::SpectralStats stats;
            auto samples = opencl::run_on_device(ctx, [&] { return opencl::potential(device, *rho, opt, hooks, &stats); });
            for (const std::size_t b : stats.uploads) ctx.note_copy_to_device(b);
            potential = std::make_shared<ScalarField3D>(rho->grid(), std::move(samples), "V", "V");
        } else {
            potential = std::make_shared<ScalarField3D>(poisson::potential(*rho, opt, hooks));
        }
        FieldMetadata meta = rho->metadata();  // keeps e.g. the openPMD iteration it came from
        meta.dimension = dimension::potential();
        potential->set_metadata(std::move(meta));
        ctx.set_output(kPotential, std::shared_ptr<const ScalarField3D>(std::move(potential)));
    } catch (const poisson::NotRepresentable& e) {
        throw ctx.error(ErrorCode::BadParameter, kPrecision, e.what());
    }
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(PotentialFromDensity, pf::declare, pf::compute)
