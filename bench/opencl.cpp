// The OpenCL backend against the CPU path, same process, same run: the free-space float32
// potential of a Gaussian charge (the paper's Table 3 sizes: 20^3, 40^3, 50^3, 171^3 = 8k, 64k,
// 125k, 5000k points, and the full 241 x 401 x 401 grid), and potential + gradient (order 2).
// Columns:
//   cpu       PotentialFromDensity's FFTW + TBB path, warm (plans and kernel spectrum cached)
//   cl cold   the first OpenCL run: VkFFT plan, kernel builds (PoCL caches them on disk), the
//             Green's function spectrum, the upload of the density and the download of V
//   cl warm   the same again, with transfers (density up, V down) and without (device work only:
//             the upload and the download timed separately and taken off)
//   max diff  max |V_cl - V_cpu| / max |V_cpu|
// The device is the one `backend=opencl` picks (`plasmaflow devices`; PLASMAFLOW_OPENCL_DEVICE).
// Run: build/bench/bench_opencl [--quick]   (--quick: skip the full grid)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "backends/opencl/cl_runtime.hpp"
#include "backends/opencl/cl_spectral.hpp"
#include "core/cache.hpp"
#include "kernels/poisson/poisson.hpp"
#include "tests/support/node_harness.hpp"

namespace {

using namespace pf;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::shared_ptr<const ScalarField3D> gaussian(const Dims3& d) {
    const double h = 1e-7, s = 0.08 * h * static_cast<double>(std::min({d[0], d[1], d[2]}));
    const double a = 1e-12 / (std::pow(2 * poisson::kPi, 1.5) * s * s * s);
    Grid3 g{d, {h, h, h}, {}};
    for (std::size_t ax = 0; ax < 3; ++ax) g.origin[ax] = -0.5 * static_cast<double>(d[ax] - 1) * h;
    std::vector<float> v(g.size());
    for (std::size_t i = 0; i < d[0]; ++i)
        for (std::size_t j = 0; j < d[1]; ++j)
            for (std::size_t k = 0; k < d[2]; ++k) {
                const double x = g.origin[0] + static_cast<double>(i) * h, y = g.origin[1] + static_cast<double>(j) * h,
                             z = g.origin[2] + static_cast<double>(k) * h;
                v[g.index(i, j, k)] = static_cast<float>(a * std::exp(-(x * x + y * y + z * z) / (2 * s * s)));
            }
    return std::make_shared<const ScalarField3D>(g, std::move(v), "rho", "C/m^3");
}

double max_rel(const ScalarField3D& a, const ScalarField3D& b) {
    double d = 0, m = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        d = std::max(d, std::abs(a.value(i) - b.value(i)));
        m = std::max(m, std::abs(b.value(i)));
    }
    return d / m;
}

struct DeviceTiming {
    double with_transfers = 0, without = 0;
    std::shared_ptr<const ScalarField3D> result;
};

// One device potential: total (upload, solve, download) and the device part alone.
DeviceTiming device_potential(const std::shared_ptr<opencl::Device>& dev, const ScalarField3D& rho) {
    poisson::Options opt;
    opencl::SpectralStats stats;
    const auto t0 = Clock::now();
    auto samples = opencl::potential(dev, rho, opt, {}, &stats);
    const double solve = seconds_since(t0);
    auto V = std::make_shared<const ScalarField3D>(rho.grid(), std::move(samples), "V", "V");
    const auto t1 = Clock::now();
    V->ensure_host();
    const double down = seconds_since(t1);
    return {solve + down, solve - stats.upload_seconds, V};
}

// Potential + gradient through the nodes, cpu or opencl; the opencl chain stays on the device
// until E is read back (counted in "with transfers").
struct ChainTiming {
    double total = 0, device_only = 0;
};

ChainTiming chain(const std::shared_ptr<const ScalarField3D>& rho, const std::string& backend) {
    const auto t0 = Clock::now();
    auto V = test::run_node("PotentialFromDensity", {{"density", rho}}, {{"backend", backend}})
                 .get<ScalarField3D>("potential");
    auto E = test::run_node("Gradient", {{"field", V}}, {{"backend", backend}}).get<VectorField3D>("gradient");
    const double compute = seconds_since(t0);
    const auto t1 = Clock::now();
    E->ensure_host();
    const double down = seconds_since(t1);
    return {compute + down, compute};
}

}  // namespace

int main(int argc, char** argv) {
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    std::shared_ptr<opencl::Device> dev;
    try {
        dev = opencl::Device::open(*opencl::find_device("", false));
    } catch (const opencl::Error& e) {
        std::printf("no OpenCL device: %s\n", e.what());
        return 0;
    }
    std::printf("device: %s, %zu compute units, fp64 %s\n\n", dev->where().c_str(), dev->info().compute_units,
                dev->info().fp64 ? "yes" : "no");
    std::printf("| grid | cpu (warm) | cl cold | cl warm, with transfers | cl warm, device only | cl / cpu (with, "
                "without) | max diff |\n|---|---|---|---|---|---|---|\n");
    std::vector<Dims3> sizes{{20, 20, 20}, {40, 40, 40}, {50, 50, 50}, {171, 171, 171}};
    if (!quick) sizes.push_back({241, 401, 401});
    for (const Dims3& d : sizes) {
        auto rho = gaussian(d);
        OutputCache cache;  // the kernel spectrum kept as a run's cache keeps it
        poisson::Options opt;
        opt.store = &cache;
        poisson::potential(*rho, opt);  // plans and kernel spectrum
        const auto t0 = Clock::now();
        auto cpu = poisson::potential(*rho, opt);
        const double t_cpu = seconds_since(t0);
        const DeviceTiming cold = device_potential(dev, *rho);
        const DeviceTiming warm = device_potential(dev, *rho);
        std::printf("| %zu x %zu x %zu | %.3f s | %.3f s | %.3f s | %.3f s | %.2fx, %.2fx | %.1e |\n", d[0], d[1], d[2],
                    t_cpu, cold.with_transfers, warm.with_transfers, warm.without, warm.with_transfers / t_cpu,
                    warm.without / t_cpu, max_rel(*warm.result, cpu));
        std::fflush(stdout);
    }
    std::printf("\npotential + gradient (order 2), warm, through the nodes:\n\n| grid | cpu | cl, with transfers "
                "(E read back) | cl, device only | cl / cpu (with, without) |\n|---|---|---|---|---|\n");
    std::vector<Dims3> chain_sizes{{171, 171, 171}};
    if (!quick) chain_sizes.push_back({241, 401, 401});
    for (const Dims3& d : chain_sizes) {
        auto rho = gaussian(d);
        chain(rho, "cpu");
        const ChainTiming c = chain(rho, "cpu");
        chain(rho, "opencl");
        const ChainTiming g = chain(rho, "opencl");
        std::printf("| %zu x %zu x %zu | %.3f s | %.3f s | %.3f s | %.2fx, %.2fx |\n", d[0], d[1], d[2], c.total,
                    g.total, g.device_only, g.total / c.total, g.device_only / c.total);
        std::fflush(stdout);
    }
    return 0;
}
