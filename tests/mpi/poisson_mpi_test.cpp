// The distributed potential (kernels/poisson/poisson_mpi.hpp) against the serial one: every rank
// computes the serial potential of the whole (small) field itself and compares its own rows.
// Errors are relative to max |V| over the whole grid and agreed over the ranks, so every rank
// checks the same number. Run on 1 to 4 ranks by ctest; the grids' x sizes do not divide evenly.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <sys/resource.h>
#include <unistd.h>

#include <oneapi/tbb/info.h>
#include <oneapi/tbb/parallel_for.h>

#include "core/errors.hpp"
#include "core/sample_memory.hpp"
#include "core/slabs.hpp"
#include "kernels/poisson/poisson.hpp"
#include "core/cache.hpp"
#include "kernels/poisson/poisson_mpi.hpp"
#include "tests/mpi/mpi_test_support.hpp"

namespace pf::test {
namespace {

using poisson::Boundary;
using poisson::Kernel;
using poisson::Options;

constexpr double kRho = 1e-3;  // C/m^3, the densities' scale
const Vec3 kCubic{1e-6, 1e-6, 1e-6};
const Vec3 kAnisotropic{1e-6, 2.5e-6, 0.7e-6};

double tolerance(Precision p) { return p == Precision::Float32 ? 1e-5 : 1e-12; }

Grid3 grid_of(const Dims3& n, const Vec3& h) { return Grid3{n, h, {-0.5 * h[0], 2 * h[1], -3 * h[2]}}; }

// A field of the grid's samples f(i, j, k) in precision p.
ScalarField3D make(const Grid3& g, Precision p, const std::function<double(std::size_t, std::size_t, std::size_t)>& f) {
    auto fill = [&](auto zero) {
        using T = decltype(zero);
        SampleArray<T> v(g.size(), T(0));
        for (std::size_t i = 0; i < g.dims[0]; ++i)
            for (std::size_t j = 0; j < g.dims[1]; ++j)
                for (std::size_t k = 0; k < g.dims[2]; ++k) v[g.index(i, j, k)] = static_cast<T>(f(i, j, k));
        return SampleBuffer(std::move(v));
    };
    return ScalarField3D(g, p == Precision::Float32 ? fill(0.0f) : fill(0.0), "rho", "C/m^3");
}

// Random charges of both signs plus a smooth offset, the same on every rank (fixed seed).
ScalarField3D random_rho(const Grid3& g, Precision p, unsigned seed = 7) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<double> r(g.size());
    for (auto& x : r) x = u(gen);
    return make(g, p, [&](std::size_t i, std::size_t j, std::size_t k) {
        return kRho * (r[g.index(i, j, k)] + 0.5 * std::cos(0.7 * static_cast<double>(i + 2 * j + 3 * k)));
    });
}

// Rows [r.begin, r.end()) of a whole field, on their part of its grid.
ScalarField3D rows_of(const ScalarField3D& whole, RowRange r) {
    const Grid3& g = whole.grid();
    Grid3 part = g;
    part.dims[0] = r.count;
    part.origin[0] = g.origin[0] + static_cast<double>(r.begin) * g.spacing[0];
    const std::size_t plane = g.dims[1] * g.dims[2];
    SampleBuffer s = whole.visit([&](const auto& v) {
        using T = std::decay_t<decltype(v[0])>;
        SampleArray<T> out(r.count * plane, T(0));
        std::copy(v.begin() + static_cast<std::ptrdiff_t>(r.begin * plane),
                  v.begin() + static_cast<std::ptrdiff_t>(r.end() * plane), out.begin());
        return SampleBuffer(std::move(out));
    });
    return ScalarField3D(part, std::move(s), whole.name(), whole.unit());
}

RowRange my_rows(std::size_t n0) { return slab_rows(n0, world().rank(), world().size()); }

ScalarField3D distributed(const ScalarField3D& whole, const Options& opt, const kernels::Progress& hooks = {}) {
    return poisson::potential_distributed(rows_of(whole, my_rows(whole.grid().dims[0])), whole.grid(), opt, world(),
                                          hooks);
}

// max |V_distributed - V_serial| over every rank's rows, relative to max |V_serial| (`ref`).
double relative_error(const ScalarField3D& rows, const ScalarField3D& serial, double& ref) {
    const RowRange r = my_rows(serial.grid().dims[0]);
    const std::size_t plane = serial.grid().dims[1] * serial.grid().dims[2];
    double err = 0;
    ref = 0;
    for (std::size_t q = 0; q < serial.size(); ++q) ref = std::max(ref, std::abs(serial.value(q)));
    for (std::size_t q = 0; q < rows.size(); ++q)
        err = std::max(err, std::abs(rows.value(q) - serial.value(r.begin * plane + q)));
    err = world().allreduce(err, ReduceOp::Max);
    return ref > 0 ? err / ref : err;
}

const char* boundary_name(Boundary b) {
    return b == Boundary::Free ? "free" : b == Boundary::Periodic ? "periodic" : "dirichlet";
}

// Solves `rho` both ways and checks the rows, the field's description and the error.
void expect_matches(const ScalarField3D& rho, const Options& opt, const std::string& label) {
    const ScalarField3D serial = poisson::potential(rho, opt);
    const ScalarField3D mine = distributed(rho, opt);
    const RowRange r = my_rows(rho.grid().dims[0]);
    EXPECT_EQ(mine.grid(), rows_of(rho, r).grid()) << label;
    EXPECT_EQ(mine.name(), "V");
    EXPECT_EQ(mine.unit(), "V");
    EXPECT_EQ(mine.precision(), opt.precision) << label;
    double vmax = 0;
    const double e = relative_error(mine, serial, vmax);
    const Dims3& n = rho.grid().dims;
    const std::string what = label + " " + boundary_name(opt.boundary) +
                             (opt.boundary == Boundary::Free ? opt.kernel == Kernel::Point ? "/point" : "/integrated" : "") +
                             " " + precision_name(opt.precision) + " " + std::to_string(n[0]) + "x" +
                             std::to_string(n[1]) + "x" + std::to_string(n[2]);
    if (world().rank() == 0)
        std::printf("  P=%d %-52s max|V| %.2e V, rel err %.2e\n", world().size(), what.c_str(), vmax, e);
    EXPECT_GT(vmax, 0.0) << what;  // a zero potential would make the comparison empty
    EXPECT_LE(e, tolerance(opt.precision)) << what << " on rank " << world().rank();
}

Options options(Boundary b, Precision p, Kernel k = Kernel::Point) {
    Options o;
    o.boundary = b;
    o.kernel = k;
    o.precision = p;
    return o;
}

std::vector<Dims3> grids() {
    return {{13, 10, 9}, {7, 6, 5}, {static_cast<std::size_t>(world().size()), 5, 4}};
}

void expect_boundary_matches(Boundary b, Kernel k = Kernel::Point) {
    for (Precision p : {Precision::Float32, Precision::Float64})
        for (const Dims3& n : grids()) expect_matches(random_rho(grid_of(n, kCubic), p), options(b, p, k), "random");
}

TEST(PoissonMpi, FreePointKernelMatchesSerial) { expect_boundary_matches(Boundary::Free, Kernel::Point); }
TEST(PoissonMpi, FreeIntegratedKernelMatchesSerial) { expect_boundary_matches(Boundary::Free, Kernel::Integrated); }
TEST(PoissonMpi, PeriodicMatchesSerial) { expect_boundary_matches(Boundary::Periodic); }
TEST(PoissonMpi, DirichletMatchesSerial) { expect_boundary_matches(Boundary::Dirichlet); }

void for_every_solver(const std::function<void(const Options&)>& check) {
    for (Precision p : {Precision::Float32, Precision::Float64}) {
        check(options(Boundary::Free, p, Kernel::Point));
        check(options(Boundary::Free, p, Kernel::Integrated));
        check(options(Boundary::Periodic, p));
        check(options(Boundary::Dirichlet, p));
    }
}

TEST(PoissonMpi, AnisotropicSpacingMatchesSerial) {
    for_every_solver([](const Options& o) {
        expect_matches(random_rho(grid_of({9, 7, 11}, kAnisotropic), o.precision), o, "anisotropic");
    });
}

// A long box: the free kernel's integrated form switches to its multipole form beyond 24 cells.
TEST(PoissonMpi, LongBoxMatchesSerial) {
    for (Precision p : {Precision::Float32, Precision::Float64})
        for (Kernel k : {Kernel::Point, Kernel::Integrated})
            expect_matches(random_rho(grid_of({30, 6, 5}, kCubic), p), options(Boundary::Free, p, k), "long");
}

TEST(PoissonMpi, NonFiniteSamplesCountAsZero) {
    for_every_solver([](const Options& o) {
        const Grid3 g = grid_of({13, 10, 9}, kCubic);
        const ScalarField3D clean = random_rho(g, o.precision, 11);
        const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
        const ScalarField3D dirty = make(g, o.precision, [&](std::size_t i, std::size_t j, std::size_t k) {
            if ((i * 7 + j * 3 + k) % 17 == 0) return i % 2 ? nan : -inf;
            return clean.value(i, j, k);
        });
        expect_matches(dirty, o, "nan+inf");
    });
}

TEST(PoissonMpi, AllZeroDensityGivesExactZeros) {
    for_every_solver([](const Options& o) {
        const ScalarField3D rho = make(grid_of({13, 10, 9}, kCubic), o.precision, [](auto, auto, auto) { return 0.0; });
        const ScalarField3D V = distributed(rho, o);
        EXPECT_EQ(V.size(), my_rows(13).count * 90);
        for (std::size_t q = 0; q < V.size(); ++q) ASSERT_EQ(V.value(q), 0.0) << q;
    });
}

// Only the first x-row holds charge: the other ranks' rows are all zero.
TEST(PoissonMpi, ChargeOnOneRankOnly) {
    for_every_solver([](const Options& o) {
        const ScalarField3D rho = make(grid_of({13, 10, 9}, kCubic), o.precision, [](std::size_t i, std::size_t j, std::size_t k) {
            return i == 0 ? kRho * (1.0 + 0.1 * static_cast<double>(j + k)) : 0.0;
        });
        expect_matches(rho, o, "one-row");
    });
}

// At 3 and 4 ranks some ranks own no rows (and, for the free kernel's octant, no columns).
TEST(PoissonMpi, FewerRowsThanRanks) {
    for_every_solver([](const Options& o) { expect_matches(random_rho(grid_of({2, 5, 6}, kCubic), o.precision), o, "two-rows"); });
}

// Axes of one sample: the free kernel's octant has a one-sample axis there.
TEST(PoissonMpi, AxesOfOneSample) {
    for_every_solver([](const Options& o) {
        for (const Dims3& n : {Dims3{6, 1, 7}, Dims3{5, 6, 1}, Dims3{1, 4, 5}})
            expect_matches(random_rho(grid_of(n, kCubic), o.precision), o, "thin");
    });
}

// A density of the other precision than the solve (the load converts).
TEST(PoissonMpi, DensityInTheOtherPrecision) {
    for_every_solver([](const Options& o) {
        const Precision other = o.precision == Precision::Float32 ? Precision::Float64 : Precision::Float32;
        expect_matches(random_rho(grid_of({13, 10, 9}, kCubic), other), o, "rho-other-precision");
    });
}

// FFTW_MEASURE plans (FFTW-MPI must make every rank choose the same plan). Wisdom goes to a folder
// of this process: every rank writing one file would race.
TEST(PoissonMpi, MeasuredPlansMatchSerial) {
    const std::string dir = "/tmp/plasmaflow-poisson-mpi-wisdom-" + std::to_string(::getpid());
    ::setenv("PLASMAFLOW_FFTW_WISDOM", dir.c_str(), 1);
    for_every_solver([](const Options& base) {
        Options o = base;
        o.effort = fft::Effort::Measure;
        expect_matches(random_rho(grid_of({13, 10, 9}, kCubic), o.precision), o, "measure");
    });
    ::unsetenv("PLASMAFLOW_FFTW_WISDOM");
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
}

// The second solve takes the kernel block from the run's cache (Options::store): the same samples
// exactly. A block found on some ranks only (one rank's cache lost it) makes every rank compute
// it, and nothing hangs.
TEST(PoissonMpi, RepeatedSolveIsIdentical) {
    for (Precision p : {Precision::Float32, Precision::Float64}) {
        const ScalarField3D rho = random_rho(grid_of({13, 10, 9}, kCubic), p);
        OutputCache cache(std::size_t{1} << 30);
        Options o = options(Boundary::Free, p, Kernel::Integrated);
        o.store = &cache;
        const ScalarField3D a = distributed(rho, o);
        const std::size_t block = cache.derived_bytes();
        EXPECT_GT(block, 0u);
        const ScalarField3D b = distributed(rho, o);
        EXPECT_EQ(cache.derived_bytes(), block);
        OutputCache empty(std::size_t{1} << 30);
        if (world().rank() == world().size() - 1) o.store = &empty;  // this rank misses
        const ScalarField3D c = distributed(rho, o);
        ASSERT_EQ(a.size(), b.size());
        ASSERT_EQ(a.size(), c.size());
        for (std::size_t q = 0; q < a.size(); ++q) {
            ASSERT_EQ(a.value(q), b.value(q)) << q;
            ASSERT_EQ(a.value(q), c.value(q)) << q;
        }
    }
}

// Cancelled on rank 0 only: every rank throws, none is left waiting in a collective.
TEST(PoissonMpi, CancellingOneRankCancelsAll) {
    for_every_solver([](const Options& o) {
        const ScalarField3D rho = random_rho(grid_of({13, 10, 9}, kCubic), o.precision);
        kernels::Progress hooks;
        hooks.cancelled = [] { return world().rank() == 0; };
        EXPECT_THROW(distributed(rho, o, hooks), Cancelled);
    });
    // Cancelled late (after some checks passed): still together.
    const ScalarField3D rho = random_rho(grid_of({13, 10, 9}, kCubic), Precision::Float32);
    int calls = 0;
    kernels::Progress hooks;
    hooks.cancelled = [&] { return world().rank() == world().size() - 1 && ++calls > 3; };
    EXPECT_THROW(distributed(rho, options(Boundary::Free, Precision::Float32), hooks), Cancelled);
}

TEST(PoissonMpi, ProgressEndsAtOne) {
    const ScalarField3D rho = random_rho(grid_of({13, 10, 9}, kCubic), Precision::Float32);
    std::vector<double> seen;
    kernels::Progress hooks;
    hooks.progress = [&](double f) { seen.push_back(f); };
    distributed(rho, options(Boundary::Free, Precision::Float32), hooks);
    ASSERT_FALSE(seen.empty());
    EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
    EXPECT_EQ(seen.back(), 1.0);
}

// A float32 potential beyond float32's range: NotRepresentable on every rank, as serially.
TEST(PoissonMpi, OverflowThrowsOnEveryRank) {
    for (Boundary b : {Boundary::Free, Boundary::Periodic, Boundary::Dirichlet}) {
        const Grid3 g = grid_of({13, 10, 9}, {1.0, 1.0, 1.0});
        // Not uniform: a periodic solve removes the mean.
        const ScalarField3D rho = make(g, Precision::Float32, [](std::size_t i, std::size_t j, std::size_t k) {
            return 1e36 * (1.0 + 0.5 * std::cos(static_cast<double>(i + j + k)));
        });
        const Options o = options(b, Precision::Float32);
        EXPECT_THROW(poisson::potential(rho, o), poisson::NotRepresentable) << boundary_name(b);
        EXPECT_THROW(distributed(rho, o), poisson::NotRepresentable) << boundary_name(b);
    }
}

TEST(PoissonMpi, RejectsDirectMethodAndForeignRows) {
    const ScalarField3D rho = random_rho(grid_of({13, 10, 9}, kCubic), Precision::Float64);
    Options direct = options(Boundary::Free, Precision::Float64);
    direct.method = poisson::Method::Direct;
    EXPECT_THROW(distributed(rho, direct), std::invalid_argument);
    // Every rank passes the whole field: wrong on all ranks but one at P > 1, so all must throw.
    if (world().size() > 1) {
        EXPECT_THROW(poisson::potential_distributed(rho, rho.grid(), options(Boundary::Free, Precision::Float64), world()),
                     std::invalid_argument);
    }
}

// Each rank's working memory at P = 2 against the serial solver's: about half.
TEST(PoissonMpi, WorkingBytesAtTwoRanksAboutHalf) {
    const int threads = tbb::info::default_concurrency();
    for (const Dims3& n : {Dims3{241, 401, 401}, Dims3{128, 128, 128}})
        for (Precision p : {Precision::Float32, Precision::Float64})
            for (Boundary b : {Boundary::Free, Boundary::Periodic, Boundary::Dirichlet}) {
                const Options o = options(b, p);
                const double serial = static_cast<double>(poisson::working_bytes(n, o, threads));
                for (int r = 0; r < 2; ++r) {
                    std::string what;
                    const double mine = static_cast<double>(poisson::distributed_working_bytes(n, o, r, 2, &what));
                    const double ratio = mine / serial;
                    if (world().rank() == 0 && p == Precision::Float32)
                        std::printf("  %s %zux%zux%zu float32 rank %d of 2: %.1f MB of serial %.1f MB (%.2f): %s\n",
                                    boundary_name(b), n[0], n[1], n[2], r, mine / 1e6, serial / 1e6, ratio, what.c_str());
                    EXPECT_LT(ratio, 0.6) << boundary_name(b) << " rank " << r;
                    EXPECT_GT(ratio, 0.4) << boundary_name(b) << " rank " << r;
                }
                // One rank holds what the serial solver holds, give or take the exchange band.
                const double one = static_cast<double>(poisson::distributed_working_bytes(n, o, 0, 1));
                EXPECT_LT(one / serial, 1.15) << boundary_name(b);
            }
}

// ---- figures (run with --gtest_also_run_disabled_tests) ------------------------------------

// A line of /proc/self/status in MiB ("VmHWM:" the peak resident set, "VmRSS:" the current one).
double status_mib(const std::string& field) {
    std::ifstream status("/proc/self/status");
    std::string key;
    double kb = 0;
    while (status >> key) {
        if (key == field) {
            status >> kb;
            break;
        }
        status.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    }
    return kb / 1024.0;
}
double vm_hwm_mb() { return status_mib("VmHWM:"); }

// CPU seconds of this process, all threads (user + system): on a busy machine, beside the wall time.
double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    const auto sec = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
    return sec(u.ru_utime) + sec(u.ru_stime);
}

// Resets the peak (Linux: "5" to clear_refs), so a later phase's peak can be read on its own.
void reset_hwm() { std::ofstream("/proc/self/clear_refs") << "5"; }

// A Gaussian bunch on 241 x 401 x 401 cells of 0.1 um, rows of this rank only (float32).
ScalarField3D bunch_rows(const Dims3& n, RowRange r) {
    const Vec3 h{1e-7, 1e-7, 1e-7};
    Grid3 g{{r.count, n[1], n[2]}, h, {static_cast<double>(r.begin) * h[0], 0, 0}};
    SampleArray<float> v = uninitialised_samples<float>(g.size());
    const double c[3] = {0.5 * static_cast<double>(n[0]), 0.5 * static_cast<double>(n[1]), 0.5 * static_cast<double>(n[2])};
    tbb::parallel_for(std::size_t{0}, r.count, [&](std::size_t i) {
        const double x = (static_cast<double>(r.begin + i) - c[0]) / 40.0;
        for (std::size_t j = 0; j < n[1]; ++j)
            for (std::size_t k = 0; k < n[2]; ++k) {
                const double y = (static_cast<double>(j) - c[1]) / 60.0, z = (static_cast<double>(k) - c[2]) / 60.0;
                v[(i * n[1] + j) * n[2] + k] = static_cast<float>(kRho * std::exp(-0.5 * (x * x + y * y + z * z)));
            }
    });
    return ScalarField3D(g, std::move(v), "rho", "C/m^3");
}

void print_rank_line(const std::string& line) {
    const auto lines = world().allgather(line);
    if (world().rank() == 0)
        for (const auto& l : lines) std::printf("%s", l.c_str());
}

TEST(PoissonMpiFigures, DISABLED_Full241x401x401) {
    const Dims3 n{241, 401, 401};
    const RowRange r = my_rows(n[0]);
    OutputCache cache(std::size_t{4} << 30);
    Options o = options(Boundary::Free, Precision::Float32);
    o.store = &cache;  // the second run finds the kernel block there
    const ScalarField3D rho = bunch_rows(n, r);
    Grid3 global = rho.grid();
    global.dims = n;
    global.origin[0] = 0;
    const double before = vm_hwm_mb();
    const double working = static_cast<double>(poisson::distributed_working_bytes(n, o, world().rank(), world().size()));
    char buf[512];
    for (int run = 0; run < 2; ++run) {  // the second finds the kernel block in the cache
        world().barrier();
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpu_seconds();
        const ScalarField3D V = poisson::potential_distributed(rho, global, o, world());
        world().barrier();
        const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::snprintf(buf, sizeof buf,
                      "  P=%d rank %d run %d: %.2f s (%.2f s CPU); VmHWM %.0f MiB before (rho rows %.0f MiB), %.0f MiB "
                      "after; estimate %.0f MiB working + %.0f MiB result\n",
                      world().size(), world().rank(), run, sec, cpu_seconds() - c0, before,
                      static_cast<double>(rho.byte_size()) / 1048576.0,
                      vm_hwm_mb(), working / 1048576.0, static_cast<double>(V.byte_size()) / 1048576.0);
        print_rank_line(buf);
    }
    if (world().size() != 1) return;
    // The serial solver in the same process, its peak on its own: the pool's kept buffers released,
    // the peak reset to the resident set (which still holds the distributed kernel block's cache).
    large_pool_release_all();
    reset_hwm();
    const double base = status_mib("VmRSS:");
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    const ScalarField3D V = poisson::potential(rho, o);  // at P = 1 the rows are the whole field
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  serial potential() in the same process: %.2f s (%.2f s CPU); VmRSS %.0f MiB at the start, VmHWM "
                "%.0f MiB after; estimate %.0f MiB working + %.0f MiB result\n",
                sec, cpu_seconds() - c0, base, vm_hwm_mb(),
                static_cast<double>(poisson::working_bytes(n, o, tbb::info::default_concurrency())) / 1048576.0,
                static_cast<double>(V.byte_size()) / 1048576.0);
}

// The serial solver on the same field, for comparison: run at -np 1 in a process of its own.
TEST(PoissonMpiFigures, DISABLED_Full241x401x401Serial) {
    if (world().size() != 1) GTEST_SKIP() << "serial figures at -np 1 only";
    const Dims3 n{241, 401, 401};
    const Options o = options(Boundary::Free, Precision::Float32);
    const ScalarField3D rho = bunch_rows(n, {0, n[0]});
    const double before = vm_hwm_mb();
    for (int run = 0; run < 2; ++run) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpu_seconds();
        const ScalarField3D V = poisson::potential(rho, o);
        const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("  serial run %d: %.2f s (%.2f s CPU); VmHWM %.0f MiB before, %.0f MiB after; estimate %.0f MiB "
                    "working + %.0f MiB result\n",
                    run, sec, cpu_seconds() - c0, before, vm_hwm_mb(),
                    static_cast<double>(poisson::working_bytes(n, o, tbb::info::default_concurrency())) / 1048576.0,
                    static_cast<double>(V.byte_size()) / 1048576.0);
    }
}

}  // namespace
}  // namespace pf::test
