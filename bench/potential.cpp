// PotentialFromDensity: the speed/accuracy trade of every method, boundary, kernel and precision.
//
// For grids of 20^3, 40^3, 50^3, 171^3 (the paper's Table 3: 8k, 64k, 125k, 5000k points) and the
// full 241 x 401 x 401, each case runs in its own process (so its peak memory is its own) on a
// Gaussian charge (sigma = 8% of the smallest box side, 1 pC): wall time cold (plans, kernel
// spectrum) and warm (cached), peak resident memory, and the error against the reference: the
// float64 direct sum with the same kernel where it is feasible (<= 50^3), the analytic
// V = kQ erf(r / (sqrt(2) sigma)) / r otherwise (which also measures discretisation error; for
// periodic and dirichlet boundaries it measures the boundary's effect as well).
// In the same run: scipy.fft's Hockney convolution (bench/scipy_hockney.py, Debian's python3-scipy),
// FFTW's bare forward + inverse transforms of the padded grid, and a naive single-threaded
// triple loop at 50^3 (timed on a slice of target points and scaled: every target costs the same).
// Run: build/bench/bench_potential [--quick]   (--quick: skip the full grid)
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench/bench_process.hpp"
#include "core/cache.hpp"
#include "kernels/poisson/poisson.hpp"

namespace {

using pf::bench::json_number;
using pf::bench::peak_mb;
using pf::bench::run_capture;
using pf::bench::self_path;

using namespace pf;
using poisson::Boundary;
using poisson::Kernel;
using poisson::Method;

constexpr double kCharge = 1e-12;  // C
constexpr double kCell = 1e-7;     // m

struct Case {
    Dims3 dims;
    Method method;
    Boundary boundary;
    Kernel kernel;
    Precision precision;
};

double sigma_of(const Dims3& d) { return 0.08 * kCell * static_cast<double>(std::min({d[0], d[1], d[2]})); }

Grid3 grid_of(const Dims3& d) {
    Grid3 g{d, {kCell, kCell, kCell}, {}};
    for (std::size_t a = 0; a < 3; ++a) g.origin[a] = -0.5 * static_cast<double>(d[a] - 1) * kCell;
    return g;
}

ScalarField3D gaussian(const Dims3& d, Precision p) {
    const Grid3 g = grid_of(d);
    const double s = sigma_of(d);
    const double a = kCharge / (std::pow(2 * poisson::kPi, 1.5) * s * s * s);
    auto fill = [&](auto& v) {
        for (std::size_t i = 0; i < d[0]; ++i)
            for (std::size_t j = 0; j < d[1]; ++j)
                for (std::size_t k = 0; k < d[2]; ++k) {
                    const double x = g.origin[0] + i * kCell, y = g.origin[1] + j * kCell, z = g.origin[2] + k * kCell;
                    v[g.index(i, j, k)] = static_cast<std::remove_reference_t<decltype(v[0])>>(
                        a * std::exp(-(x * x + y * y + z * z) / (2 * s * s)));
                }
    };
    if (p == Precision::Float32) {
        std::vector<float> v(g.size());
        fill(v);
        return ScalarField3D(g, std::move(v), "rho", "C/m^3");
    }
    std::vector<double> v(g.size());
    fill(v);
    return ScalarField3D(g, std::move(v), "rho", "C/m^3");
}

double analytic(const Grid3& g, std::size_t i, std::size_t j, std::size_t k, double s) {
    const double x = g.origin[0] + i * g.spacing[0], y = g.origin[1] + j * g.spacing[1], z = g.origin[2] + k * g.spacing[2];
    const double r = std::sqrt(x * x + y * y + z * z);
    if (r < 1e-30) return poisson::kCoulomb * kCharge * std::sqrt(2 / poisson::kPi) / s;
    return poisson::kCoulomb * kCharge * std::erf(r / (std::sqrt(2.0) * s)) / r;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// One case, in this process: prints "cold warm peak_mb max_rel rms_rel reference".
int run_case(const Case& c) {
    const ScalarField3D rho = gaussian(c.dims, Precision::Float32);
    // Warm: the kernel spectrum kept in a run's cache, as a second run of a graph finds it.
    OutputCache cache;
    poisson::Options opt{c.boundary, c.kernel, c.precision, c.method, fft::Effort::Estimate, &cache};
    auto t0 = std::chrono::steady_clock::now();
    ScalarField3D v = poisson::potential(rho, opt);
    const double cold = seconds_since(t0);
    double warm = cold;
    if (c.method == Method::Fft) {
        t0 = std::chrono::steady_clock::now();
        v = poisson::potential(rho, opt);
        warm = seconds_since(t0);
    }
    const double peak = peak_mb();
    const bool direct_ref = c.dims[0] * c.dims[1] * c.dims[2] <= 125000 && !(c.method == Method::Direct && c.precision == Precision::Float64);
    std::vector<double> ref(rho.size());
    if (direct_ref) {
        poisson::Options r{Boundary::Free, c.kernel, Precision::Float64, Method::Direct, fft::Effort::Estimate};
        ScalarField3D d = poisson::potential(rho, r);
        for (std::size_t n = 0; n < ref.size(); ++n) ref[n] = d.value(n);
    } else {
        const Grid3& g = rho.grid();
        const double s = sigma_of(c.dims);
        for (std::size_t i = 0; i < g.dims[0]; ++i)
            for (std::size_t j = 0; j < g.dims[1]; ++j)
                for (std::size_t k = 0; k < g.dims[2]; ++k) ref[g.index(i, j, k)] = analytic(g, i, j, k, s);
    }
    double max_ref = 0, max_err = 0, sum2 = 0, ref2 = 0;
    for (std::size_t n = 0; n < ref.size(); ++n) {
        const double e = v.value(n) - ref[n];
        max_ref = std::max(max_ref, std::fabs(ref[n]));
        max_err = std::max(max_err, std::fabs(e));
        sum2 += e * e;
        ref2 += ref[n] * ref[n];
    }
    std::printf("%.6f %.6f %.1f %.3e %.3e %s\n", cold, warm, peak, max_err / max_ref, std::sqrt(sum2 / ref2),
                direct_ref ? "direct-f64" : "analytic");
    return 0;
}

// The paper's CPU baseline done naively: one thread, for each target a loop over every source.
// Timed on `targets` target points; the caller scales to all of them.
double naive_seconds_per_target(const Dims3& d, std::size_t targets) {
    const ScalarField3D rho = gaussian(d, Precision::Float64);
    const auto& q = std::get<SampleArray<double>>(rho.samples());
    const Grid3& g = rho.grid();
    const double self = poisson::self_average_inv_r(g.spacing);
    const double vol = g.spacing[0] * g.spacing[1] * g.spacing[2];
    volatile double sink = 0;
    auto t0 = std::chrono::steady_clock::now();
    for (std::size_t t = 0; t < targets; ++t) {
        const std::size_t ti = t / (d[1] * d[2]), tj = (t / d[2]) % d[1], tk = t % d[2];
        double sum = 0;
        for (std::size_t i = 0; i < d[0]; ++i)
            for (std::size_t j = 0; j < d[1]; ++j)
                for (std::size_t k = 0; k < d[2]; ++k) {
                    const double dx = (double(i) - double(ti)) * g.spacing[0], dy = (double(j) - double(tj)) * g.spacing[1],
                                 dz = (double(k) - double(tk)) * g.spacing[2];
                    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
                    sum += q[g.index(i, j, k)] * (r == 0 ? self : 1.0 / r);
                }
        sink = sink + sum * poisson::kCoulomb * vol;
    }
    return seconds_since(t0) / static_cast<double>(targets);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc == 8 && std::strcmp(argv[1], "--case") == 0) {
        Case c{{std::stoul(argv[2]), std::stoul(argv[3]), std::stoul(argv[4])},
               std::strcmp(argv[5], "direct") == 0 ? Method::Direct : Method::Fft,
               std::strcmp(argv[6], "periodic") == 0    ? Boundary::Periodic
               : std::strcmp(argv[6], "dirichlet") == 0 ? Boundary::Dirichlet
                                                        : Boundary::Free,
               argv[7][0] == 'i' ? Kernel::Integrated : Kernel::Point, Precision::Float32};
        const char* p = std::getenv("PF_BENCH_PRECISION");
        if (p && std::strcmp(p, "float64") == 0) c.precision = Precision::Float64;
        return run_case(c);
    }
    const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
    std::vector<Dims3> sizes{{20, 20, 20}, {40, 40, 40}, {50, 50, 50}, {171, 171, 171}};
    if (!quick) sizes.push_back({241, 401, 401});
    const std::string exe = self_path("bench_potential");

    std::printf("| grid | points | method | boundary | kernel | precision | cold (s) | warm (s) | peak MB | max rel err | rms rel err | reference |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    double free_f32_full = NAN, free_f32_full_mb = NAN, free_f32_171 = NAN, direct_50 = NAN;
    for (const Dims3& d : sizes) {
        const std::size_t n = d[0] * d[1] * d[2];
        const bool full = n > 10'000'000;
        for (const char* method : {"fft", "direct"}) {
            if (std::strcmp(method, "direct") == 0 && n > 125000) continue;
            for (const char* boundary : {"free", "periodic", "dirichlet"}) {
                if (std::strcmp(method, "direct") == 0 && std::strcmp(boundary, "free") != 0) continue;
                for (const char* kernel : {"point", "integrated"}) {
                    if (std::strcmp(boundary, "free") != 0 && std::strcmp(kernel, "integrated") == 0) continue;
                    for (const char* precision : {"float32", "float64"}) {
                        if (full && std::strcmp(precision, "float64") == 0 && std::strcmp(boundary, "free") != 0) continue;
                        char cmd[1024];
                        std::snprintf(cmd, sizeof cmd, "PF_BENCH_PRECISION=%s %s --case %zu %zu %zu %s %s %s", precision,
                                      exe.c_str(), d[0], d[1], d[2], method, boundary, kernel);
                        double cold = 0, warm = 0, peak = 0, max_rel = 0, rms_rel = 0;
                        char ref[32] = "?";
                        std::string out = run_capture(cmd);
                        if (std::sscanf(out.c_str(), "%lf %lf %lf %lf %lf %31s", &cold, &warm, &peak, &max_rel, &rms_rel, ref) != 6) {
                            std::printf("| %zux%zux%zu | %zu | %s | %s | %s | %s | failed: %s |\n", d[0], d[1], d[2], n,
                                        method, boundary, kernel, precision, out.c_str());
                            continue;
                        }
                        std::printf("| %zux%zux%zu | %zu | %s | %s | %s | %s | %.4f | %.4f | %.0f | %.2e | %.2e | %s |\n", d[0],
                                    d[1], d[2], n, method, boundary, kernel, precision, cold, warm, peak, max_rel, rms_rel, ref);
                        std::fflush(stdout);
                        const bool f32_free_point = std::strcmp(method, "fft") == 0 && std::strcmp(boundary, "free") == 0 &&
                                                    std::strcmp(kernel, "point") == 0 && std::strcmp(precision, "float32") == 0;
                        if (f32_free_point && full) {
                            free_f32_full = warm;
                            free_f32_full_mb = peak;
                        }
                        if (f32_free_point && d[0] == 171) free_f32_171 = cold;
                        if (std::strcmp(method, "direct") == 0 && d[0] == 50 && std::strcmp(kernel, "point") == 0 &&
                            std::strcmp(precision, "float64") == 0)
                            direct_50 = cold;
                    }
                }
            }
        }
    }

    std::printf("\nTargets (same run, this machine)\n| figure | plasmaflow | reference | ratio | target |\n|---|---|---|---|---|\n");
    const Dims3 full{241, 401, 401};
    if (!quick) {
        std::string py = run_capture("/usr/bin/python3 " + std::string(PLASMAFLOW_BENCH_DIR) +
                                     "/scipy_hockney.py 241 401 401 1e-7 1e-7 1e-7 2>&1");
        const double sp = json_number(py, "seconds"), sk = json_number(py, "kernel_seconds"), smb = json_number(py, "peak_mb");
        std::printf("| free f32 potential, 241x401x401 (warm) | %.3f s | scipy.fft %.3f s (+%.3f s kernel), %.0f MB | %.2fx | >= 2x |\n",
                    free_f32_full, sp, sk, smb, sp / free_f32_full);
        std::printf("| free f32 potential, 241x401x401: peak memory | %.0f MB | scipy.fft %.0f MB | %.2fx | <= 3000 MB |\n",
                    free_f32_full_mb, smb, smb / free_f32_full_mb);
        const double bare = poisson::bare_transforms_seconds(poisson::free_padded_dims(full), Precision::Float32, fft::Effort::Estimate);
        std::printf("| free f32 potential vs bare FFTW r2c + c2r of the padded grid | %.3f s | %.3f s | %.2fx | <= 1.3x |\n",
                    free_f32_full, bare, free_f32_full / bare);
    }
    std::printf("| 171^3 (5000k points) free f32, cold | %.3f s | paper's GPU %.2f s | %.2fx | <= 0.5 s |\n", free_f32_171,
                1.85, 1.85 / free_f32_171);
    const double naive = naive_seconds_per_target({50, 50, 50}, 400) * 125000;
    std::printf("| direct sum 50^3 (f64, 2 threads) vs naive single-thread loop | %.3f s | %.3f s | %.2fx | >= 4x |\n", direct_50,
                naive, naive / direct_50);
    return 0;
}
