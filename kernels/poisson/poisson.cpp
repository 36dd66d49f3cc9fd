// Poisson kernels (see poisson.hpp).
//
// Free space, pruned Hockney convolution on the padded grid M (M_a even, >= 2N_a - 1):
//  A. per x-slab i < N0 (parallel): load rho rows (scaled), r2c along z on the N1 non-zero rows,
//     zero the padded rows, c2c along y. Slabs i >= N0 are never stored (they are zero).
//  B. per y-column j < M1 (parallel): gather the N0 slabs into a thread buffer, zero-extend to
//     M0, c2c along x, multiply by the kernel spectrum, inverse c2c, scatter back rows i < N0.
//  C. per x-slab i < N0: inverse c2c along y, c2r along z of the N1 needed rows only, store.
// The kernel G(d) is even, G(i) = g(min(i, M - i) h) per axis, so its DFT is real and even:
// it is computed as a DCT-I (REDFT00) of the (M/2+1)^3 octant and stored as that real octant,
// 1/8 of a complex spectrum. Spectra are kept in the caller's store (Options::store).
// Extremes: rho is scaled by 2^-e (max |rho| in [1, 2)) and the kernel is stored as
// L <1/r> (L = the largest spacing), so every transform works on O(1) numbers in float32;
// the physical factor k V_cell / L * 2^e / (M0 M1 M2) is applied once, in double.
#include "kernels/poisson/poisson.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>

#include "core/errors.hpp"
#include "core/sample_memory.hpp"
#include "kernels/fft/kept_kernel.hpp"

namespace pf::poisson {

namespace {

using std::size_t;
using fft::Dim;
using fft::Kind;
using fft::PlanSpec;

constexpr double kMultipoleSwitch = 24.0;  // cells (largest spacing) beyond which the integrated
                                           // kernel uses its multipole form (error < 1e-7 there)

// Antiderivative of 1/r: d^3F/dxdydz = 1/r, F = 0 when any coordinate is 0, odd in each.
double antiderivative(double x, double y, double z) {
    const double r = std::sqrt(x * x + y * y + z * z);
    if (r == 0) return 0;
    auto as = [](double a, double b, double c) {
        const double rho = std::hypot(a, b);
        return rho == 0 ? 0.0 : a * b * std::asinh(c / rho);
    };
    auto at = [r](double a, double b, double c) { return a == 0 ? 0.0 : 0.5 * a * a * std::atan(b * c / (a * r)); };
    return as(x, y, z) + as(y, z, x) + as(z, x, y) - at(x, y, z) - at(y, z, x) - at(z, x, y);
}

void check_cancel(const kernels::Progress& h) {
    if (h.cancelled && h.cancelled()) throw Cancelled();
}
void report(const kernels::Progress& h, double f) {
    if (h.progress) h.progress(f);
}
bool stop(const kernels::Progress& h) { return h.cancelled && h.cancelled(); }

// The stored kernel L * <1/r> at displacement d (cells along each axis), for either kernel type.
struct Green {
    Vec3 h;
    Kernel kernel;
    double L, self;
    Green(const Vec3& spacing, Kernel k)
        : h(spacing), kernel(k), L(std::max({spacing[0], spacing[1], spacing[2]})), self(self_average_inv_r(spacing)) {}
    double operator()(size_t a, size_t b, size_t c) const {
        if (a == 0 && b == 0 && c == 0) return L * self;
        const Vec3 d{static_cast<double>(a) * h[0], static_cast<double>(b) * h[1], static_cast<double>(c) * h[2]};
        if (kernel == Kernel::Point) return L / std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        return L * cell_average_inv_r(d, h);
    }
};

int scale_exponent(double max_abs) { return max_abs > 0 ? std::ilogb(max_abs) : 0; }

template <class T>
void check_finite_output(const SampleArray<T>& v) {
    const bool finite = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, v.size(), 1 << 16), true,
        [&](const auto& r, bool ok) {
            for (size_t i = r.begin(); i != r.end() && ok; ++i) ok = std::isfinite(v[i]);
            return ok;
        },
        [](bool a, bool b) { return a && b; });
    if (!finite)
            throw NotRepresentable(std::is_same_v<T, float>
                                       ? "the potential exceeds the float32 range; use precision float64"
                                       : "the potential exceeds the float64 range (about 1.8e308): the density "
                                         "is too large for any floating-point result");
}

// Reads rho scaled by 2^-e into T, non-finite as zero.
template <class T, class S>
inline T load(S v, double s) {
    return std::isfinite(v) ? static_cast<T>(static_cast<double>(v) * s) : T(0);
}

// ---- kernel spectrum ---------------------------------------------------------------------
// The real half-spectrum of the Green's function on padded grid m with spacing h: a pure function
// of (m, h's bits, kernel, precision). Kept in the caller's store (the run's cache: one per run,
// counted in --cache-mb), and on disk when `keep` (kept_kernel.hpp); a kept one is always read
// instead of computed. Two nodes missing at once may both compute it: harmless.
template <class T>
std::string spectrum_key(const Dims3& m, const Vec3& h, Kernel kernel) {
    std::string k = "poisson-spectrum:" + std::to_string(sizeof(T)) + ":" + std::to_string(static_cast<int>(kernel));
    for (std::size_t a = 0; a < 3; ++a) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, &h[a], sizeof bits);
        k += ":" + std::to_string(m[a]) + "/" + std::to_string(bits);
    }
    return k;
}

template <class T>
std::shared_ptr<const fft::Buffer<T>> kernel_spectrum(const Dims3& m, const Vec3& h, Kernel kernel, bool keep,
                                                      DerivedStore* store) {
    const std::string key = spectrum_key<T>(m, h, kernel);
    if (store)
        if (auto found = store->find<fft::Buffer<T>>(key)) return found;
    const Dims3 H{m[0] / 2 + 1, m[1] / 2 + 1, m[2] / 2 + 1};
    auto buf = std::make_shared<fft::Buffer<T>>(H[0] * H[1] * H[2]);
    auto remember = [&](std::shared_ptr<const fft::Buffer<T>> result) {
        if (store) store->keep_derived(key, result, result->size() * sizeof(T));
        return result;
    };
    const kept_kernel::Key kept{m, h, static_cast<int>(kernel), sizeof(T)};
    if (kept_kernel::read(kept, buf->data(), buf->size())) return remember(std::move(buf));
    // Always FFTW_ESTIMATE: measuring this 3D DCT-I took 13 s at 244 x 406 x 406 and its transform
    // was no faster; fft_effort applies to the solver's batched 1D transforms, where measuring pays.
    PlanSpec spec{Kind::Redft00, {}, {}, fft::Effort::Estimate, 0};
    const std::ptrdiff_t st[3] = {static_cast<std::ptrdiff_t>(H[1] * H[2]), static_cast<std::ptrdiff_t>(H[2]), 1};
    for (int a = 0; a < 3; ++a)
        if (H[a] > 1) spec.dims.push_back({static_cast<std::ptrdiff_t>(H[a]), st[a], st[a]});
    fft::Plan<T> plan;
    if (!spec.dims.empty()) plan = fft::plan<T>(spec, buf->data(), buf->data());  // before filling
    const Green g(h, kernel);
    T* out = buf->data();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, H[0]), [&](const auto& r) {
        for (size_t a = r.begin(); a != r.end(); ++a)
            for (size_t b = 0; b < H[1]; ++b)
                for (size_t c = 0; c < H[2]; ++c) out[(a * H[1] + b) * H[2] + c] = static_cast<T>(g(a, b, c));
    });
    if (!spec.dims.empty()) plan.r2r(out, out);
    if (keep) kept_kernel::write(kept, out, buf->size());
    return remember(std::move(buf));
}

// ---- free space by FFT -----------------------------------------------------------------

template <class T>
SampleArray<T> free_fft(const ScalarField3D& rho, double s, const Options& opt, const kernels::Progress& hooks, double& factor) {
    using C = std::complex<T>;
    const Grid3& g = rho.grid();
    const Dims3 n = g.dims;
    const Dims3 m = free_padded_dims(n);
    const size_t h2 = m[2] / 2 + 1;
    const size_t H1 = m[1] / 2 + 1;  // the kernel octant is (M0/2+1) x H1 x h2
    const size_t ss = (m[1] * h2 + 7) / 8 * 8;  // slab stride, a multiple of 64 bytes: one alignment
    const auto P = [](size_t v) { return static_cast<std::ptrdiff_t>(v); };

    auto K = kernel_spectrum<T>(m, g.spacing, opt.kernel, opt.effort == fft::Effort::Measure, opt.store);
    report(hooks, 0.1);
    check_cancel(hooks);

    fft::Buffer<C> work(n[0] * ss);
    C* W = work.data();
    // Plans first (a new MEASURE plan overwrites its arrays), all single-threaded: TBB runs slabs.
    const bool do2 = m[2] > 1, do1 = m[1] > 1, do0 = m[0] > 1;
    fft::Plan<T> r2c, c2r, fwd1, bwd1, fwd0, bwd0;
    T* Wr = reinterpret_cast<T*>(W);
    if (do2) {
        r2c = fft::plan<T>({Kind::R2C, {{P(m[2]), 1, 1}}, {{P(n[1]), P(2 * h2), P(h2)}}, opt.effort, 1}, Wr, W);
        c2r = fft::plan<T>({Kind::C2R, {{P(m[2]), 1, 1}}, {{P(n[1]), P(h2), P(2 * h2)}}, opt.effort, 1}, W, Wr);
    }
    if (do1) {
        fwd1 = fft::plan<T>({Kind::Forward, {{P(m[1]), P(h2), P(h2)}}, {{P(h2), 1, 1}}, opt.effort, 1}, W, W);
        bwd1 = fft::plan<T>({Kind::Backward, {{P(m[1]), P(h2), P(h2)}}, {{P(h2), 1, 1}}, opt.effort, 1}, W, W);
    }
    tbb::enumerable_thread_specific<fft::Buffer<C>> column([&] { return fft::Buffer<C>(m[0] * h2); });
    if (do0) {
        C* b = column.local().data();
        fwd0 = fft::plan<T>({Kind::Forward, {{P(m[0]), P(h2), P(h2)}}, {{P(h2), 1, 1}}, opt.effort, 1}, b, b);
        bwd0 = fft::plan<T>({Kind::Backward, {{P(m[0]), P(h2), P(h2)}}, {{P(h2), 1, 1}}, opt.effort, 1}, b, b);
    }
    report(hooks, 0.15);

    // A: load, r2c along z, c2c along y.
    rho.visit([&](const auto& src) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n[0]), [&](const auto& r) {
            for (size_t i = r.begin(); i != r.end() && !stop(hooks); ++i) {
                C* slab = W + i * ss;
                for (size_t j = 0; j < n[1]; ++j) {
                    T* row = reinterpret_cast<T*>(slab + j * h2);
                    const auto* in = &src[g.index(i, j, 0)];
                    for (size_t k = 0; k < n[2]; ++k) row[k] = load<T>(in[k], s);
                    std::fill(row + n[2], row + 2 * h2, T(0));
                }
                std::fill(slab + n[1] * h2, slab + m[1] * h2, C(0));
                if (do2) r2c.r2c(reinterpret_cast<T*>(slab), slab);
                if (do1) fwd1.c2c(slab, slab);
            }
        });
    });
    check_cancel(hooks);
    report(hooks, 0.4);

    // B: along x, multiply, back along x.
    const T* Kd = K->data();
    tbb::parallel_for(tbb::blocked_range<size_t>(0, m[1]), [&](const auto& r) {
        C* b = column.local().data();
        for (size_t j = r.begin(); j != r.end() && !stop(hooks); ++j) {
            for (size_t i = 0; i < n[0]; ++i) std::copy(W + i * ss + j * h2, W + i * ss + (j + 1) * h2, b + i * h2);
            std::fill(b + n[0] * h2, b + m[0] * h2, C(0));
            if (do0) fwd0.c2c(b, b);
            const size_t q = std::min(j, m[1] - j);
            for (size_t i = 0; i < m[0]; ++i) {
                const T* kr = Kd + (std::min(i, m[0] - i) * H1 + q) * h2;
                C* br = b + i * h2;
                for (size_t k = 0; k < h2; ++k) br[k] *= kr[k];
            }
            if (do0) bwd0.c2c(b, b);
            for (size_t i = 0; i < n[0]; ++i) std::copy(b + i * h2, b + (i + 1) * h2, W + i * ss + j * h2);
        }
    });
    check_cancel(hooks);
    report(hooks, 0.75);

    // C: back along y, c2r along z, store (into uninitialised memory: every sample is written).
    SampleArray<T> out = uninitialised_samples<T>(g.size());
    factor /= static_cast<double>(m[0]) * static_cast<double>(m[1]) * static_cast<double>(m[2]);
    const T f = static_cast<T>(factor);  // may leave float32's normal range: then scale in double
    const bool direct_scale = std::isnormal(f);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n[0]), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end() && !stop(hooks); ++i) {
            C* slab = W + i * ss;
            if (do1) bwd1.c2c(slab, slab);
            if (do2) c2r.c2r(slab, reinterpret_cast<T*>(slab));
            for (size_t j = 0; j < n[1]; ++j) {
                const T* row = reinterpret_cast<const T*>(slab + j * h2);
                T* o = &out[g.index(i, j, 0)];
                if (direct_scale)
                    for (size_t k = 0; k < n[2]; ++k) o[k] = row[k] * f;
                else
                    for (size_t k = 0; k < n[2]; ++k) o[k] = static_cast<T>(static_cast<double>(row[k]) * factor);
            }
        }
    });
    check_cancel(hooks);
    factor = 1;
    return out;
}

// ---- free space by direct summation ----------------------------------------------------

template <class T>
SampleArray<T> free_direct(const ScalarField3D& rho, double s, const Options& opt, const kernels::Progress& hooks,
                           double& factor) {
    const Grid3& g = rho.grid();
    const Dims3 n = g.dims;
    const size_t w = 2 * n[2] - 1;
    // Mirrored table: gm[(a * n1 + b) * w + n2 - 1 + c] = G(a, b, |c|).
    std::vector<T> gm(n[0] * n[1] * w);
    const Green green(g.spacing, opt.kernel);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n[0]), [&](const auto& r) {
        for (size_t a = r.begin(); a != r.end(); ++a)
            for (size_t b = 0; b < n[1]; ++b)
                for (size_t c = 0; c < n[2]; ++c) {
                    const T v = static_cast<T>(green(a, b, c));
                    gm[(a * n[1] + b) * w + n[2] - 1 + c] = v;
                    gm[(a * n[1] + b) * w + n[2] - 1 - c] = v;
                }
    });
    std::vector<T> q(g.size());
    rho.visit([&](const auto& src) {
        for (size_t i = 0; i < q.size(); ++i) q[i] = load<T>(src[i], s);
    });
    check_cancel(hooks);
    SampleArray<T> out = uninitialised_samples<T>(g.size());
    // Each task owns target rows (i, j); the inner loop is an axpy over the target row's k,
    // contiguous in both the accumulator and the mirrored table row: it vectorises. The target
    // x-planes go in chunks so progress is reported (from this thread) while the O(n^2) sum runs.
    const size_t chunks = std::min<size_t>(n[0], 16);
    for (size_t c = 0; c < chunks; ++c) {
        report(hooks, 0.05 + 0.9 * static_cast<double>(c) / static_cast<double>(chunks));
        check_cancel(hooks);
        const size_t i0 = n[0] * c / chunks, i1 = n[0] * (c + 1) / chunks;
        tbb::parallel_for(tbb::blocked_range2d<size_t>(i0, i1, 0, n[1]), [&](const auto& r) {
            std::vector<T> acc(n[2]);
            for (size_t i = r.rows().begin(); i != r.rows().end() && !stop(hooks); ++i)
                for (size_t j = r.cols().begin(); j != r.cols().end(); ++j) {
                    std::fill(acc.begin(), acc.end(), T(0));
                    T* __restrict a = acc.data();
                    for (size_t i2 = 0; i2 < n[0]; ++i2)
                        for (size_t j2 = 0; j2 < n[1]; ++j2) {
                            const size_t di = i > i2 ? i - i2 : i2 - i, dj = j > j2 ? j - j2 : j2 - j;
                            const T* grow = &gm[(di * n[1] + dj) * w + n[2] - 1];
                            const T* src = &q[g.index(i2, j2, 0)];
                            for (size_t k2 = 0; k2 < n[2]; ++k2) {
                                const T sv = src[k2];
                                if (sv == T(0)) continue;
                                const T* __restrict gr = grow - k2;
                                for (size_t k = 0; k < n[2]; ++k) a[k] += sv * gr[k];
                            }
                        }
                    T* o = &out[g.index(i, j, 0)];
                    for (size_t k = 0; k < n[2]; ++k) o[k] = static_cast<T>(static_cast<double>(a[k]) * factor);
                }
        });
    }
    check_cancel(hooks);
    factor = 1;
    return out;
}

// ---- periodic and Dirichlet spectral solves --------------------------------------------

template <class T>
SampleArray<T> periodic_fft(const ScalarField3D& rho, double s, const Options& opt, const kernels::Progress& hooks,
                            double& factor) {
    using C = std::complex<T>;
    const Grid3& g = rho.grid();
    const Dims3 n = g.dims;
    const size_t hh = n[2] / 2 + 1;
    const auto P = [](size_t v) { return static_cast<std::ptrdiff_t>(v); };
    fft::Buffer<C> buf(n[0] * n[1] * hh);
    C* B = buf.data();
    T* R = reinterpret_cast<T*>(B);
    const std::vector<Dim> rd{{P(n[0]), P(n[1] * 2 * hh), P(n[1] * hh)}, {P(n[1]), P(2 * hh), P(hh)}, {P(n[2]), 1, 1}};
    const std::vector<Dim> cd{{P(n[0]), P(n[1] * hh), P(n[1] * 2 * hh)}, {P(n[1]), P(hh), P(2 * hh)}, {P(n[2]), 1, 1}};
    auto fwd = fft::plan<T>({Kind::R2C, rd, {}, opt.effort, 0}, R, B);
    auto bwd = fft::plan<T>({Kind::C2R, cd, {}, opt.effort, 0}, B, R);
    rho.visit([&](const auto& src) {
        for (size_t i = 0; i < n[0]; ++i)
            for (size_t j = 0; j < n[1]; ++j) {
                T* row = R + (i * n[1] + j) * 2 * hh;
                for (size_t k = 0; k < n[2]; ++k) row[k] = load<T>(src[g.index(i, j, k)], s);
            }
    });
    fwd.r2c(R, B);
    check_cancel(hooks);
    report(hooks, 0.5);
    // Multipliers 1 / (eps0 |k|^2 N), normalised by a power of two c so that they are O(1).
    const double N = static_cast<double>(g.size());
    auto kk = [&](size_t a, size_t p) {
        const double f = p <= n[a] / 2 ? static_cast<double>(p) : static_cast<double>(p) - static_cast<double>(n[a]);
        const double k = 2 * kPi * f / (static_cast<double>(n[a]) * g.spacing[a]);
        return k * k;
    };
    double kmin2 = std::numeric_limits<double>::infinity();
    for (size_t a = 0; a < 3; ++a)
        if (n[a] > 1) kmin2 = std::min(kmin2, kk(a, 1));
    const double c = std::isfinite(kmin2) ? std::ldexp(1.0, -std::ilogb(1.0 / (kEps0 * kmin2 * N))) : 1.0;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n[0]), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end(); ++i)
            for (size_t j = 0; j < n[1]; ++j)
                for (size_t k = 0; k < hh; ++k) {
                    const double k2 = kk(0, i) + kk(1, j) + kk(2, k);
                    B[(i * n[1] + j) * hh + k] *= k2 == 0 ? T(0) : static_cast<T>(c / (kEps0 * k2 * N));
                }
    });
    bwd.c2r(B, R);
    check_cancel(hooks);
    factor /= c;
    SampleArray<T> out = uninitialised_samples<T>(g.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n[0]), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end(); ++i)
            for (size_t j = 0; j < n[1]; ++j)
                for (size_t k = 0; k < n[2]; ++k)
                    out[g.index(i, j, k)] = static_cast<T>(static_cast<double>(R[(i * n[1] + j) * 2 * hh + k]) * factor);
    });
    factor = 1;
    return out;
}

template <class T>
SampleArray<T> dirichlet_fft(const ScalarField3D& rho, double s, const Options& opt, const kernels::Progress& hooks,
                             double& factor) {
    const Grid3& g = rho.grid();
    const Dims3 n = g.dims;
    const auto P = [](size_t v) { return static_cast<std::ptrdiff_t>(v); };
    fft::Buffer<T> buf(g.size());
    T* R = buf.data();
    const std::vector<Dim> d{{P(n[0]), P(n[1] * n[2]), P(n[1] * n[2])}, {P(n[1]), P(n[2]), P(n[2])}, {P(n[2]), 1, 1}};
    auto plan = fft::plan<T>({Kind::Rodft00, d, {}, opt.effort, 0}, R, R);
    rho.visit([&](const auto& src) {
        for (size_t i = 0; i < g.size(); ++i) R[i] = load<T>(src[i], s);
    });
    plan.r2r(R, R);
    check_cancel(hooks);
    report(hooks, 0.5);
    double norm = 1;
    for (size_t a = 0; a < 3; ++a) norm *= 2.0 * static_cast<double>(n[a] + 1);
    auto kk = [&](size_t a, size_t p) {
        const double k = kPi * static_cast<double>(p + 1) / (static_cast<double>(n[a] + 1) * g.spacing[a]);
        return k * k;
    };
    const double c = std::ldexp(1.0, -std::ilogb(1.0 / (kEps0 * (kk(0, 0) + kk(1, 0) + kk(2, 0)) * norm)));
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n[0]), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end(); ++i)
            for (size_t j = 0; j < n[1]; ++j)
                for (size_t k = 0; k < n[2]; ++k)
                    R[g.index(i, j, k)] *= static_cast<T>(c / (kEps0 * (kk(0, i) + kk(1, j) + kk(2, k)) * norm));
    });
    plan.r2r(R, R);
    check_cancel(hooks);
    factor /= c;
    SampleArray<T> out = uninitialised_samples<T>(g.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, g.size(), 1 << 16), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) out[i] = static_cast<T>(static_cast<double>(R[i]) * factor);
    });
    factor = 1;
    return out;
}

template <class T>
SampleArray<T> solve(const ScalarField3D& rho, const Options& opt, const kernels::Progress& hooks) {
    const SampleScan sc = scan_samples(rho);
    if (sc.max_abs == 0) return SampleArray<T>(rho.size(), T(0));  // exactly zero, no transforms
    const int e = scale_exponent(sc.max_abs);
    const double s = std::ldexp(1.0, -e);
    const Vec3& h = rho.grid().spacing;
    const double L = std::max({h[0], h[1], h[2]});
    SampleArray<T> out;
    if (opt.boundary == Boundary::Free) {
        // Physical factor k V_cell / L, times 2^e: applied once at the end, in double.
        double factor = std::ldexp(kCoulomb * (h[0] * h[1] * h[2]) / L, e);
        out = opt.method == Method::Direct ? free_direct<T>(rho, s, opt, hooks, factor)
                                           : free_fft<T>(rho, s, opt, hooks, factor);
    } else {
        double factor = std::ldexp(1.0, e);
        out = opt.boundary == Boundary::Periodic ? periodic_fft<T>(rho, s, opt, hooks, factor)
                                                 : dirichlet_fft<T>(rho, s, opt, hooks, factor);
    }
    check_finite_output(out);
    return out;
}

}  // namespace

std::uint64_t working_bytes(const Dims3& n, const Options& opt, int threads, std::string* what) {
    // The same sizes as the solvers below allocate (free_fft, free_direct, periodic_fft, dirichlet_fft).
    const std::uint64_t t = opt.precision == Precision::Float32 ? 4 : 8, c = 2 * t;
    const std::string prec = opt.precision == Precision::Float32 ? "float32" : "float64";
    const auto dims = [](const Dims3& d) {
        return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
    };
    std::uint64_t bytes = 0;
    std::string text;
    if (opt.method == Method::Direct) {
        bytes = (n[0] * n[1] * n[2]) * t + n[0] * n[1] * (n[2] + 1) * t;
        text = "the direct sum's charges and kernel table (" + prec + ")";
    } else if (opt.boundary == Boundary::Free) {
        const Dims3 m = free_padded_dims(n);
        const std::uint64_t h2 = m[2] / 2 + 1, ss = (m[1] * h2 + 7) / 8 * 8;
        const std::uint64_t kernel = (m[0] / 2 + 1) * (m[1] / 2 + 1) * h2 * t;
        bytes = n[0] * ss * c + kernel + static_cast<std::uint64_t>(std::max(1, threads)) * m[0] * h2 * c;
        text = "the padded grid " + dims(m) + " (complex " + prec + ", pruned to " + std::to_string(n[0]) +
               " slabs) and the kernel's octant spectrum";
    } else if (opt.boundary == Boundary::Periodic) {
        bytes = n[0] * n[1] * (n[2] / 2 + 1) * c;
        text = "the half spectrum " + dims({n[0], n[1], n[2] / 2 + 1}) + " (complex " + prec + ")";
    } else {
        bytes = n[0] * n[1] * n[2] * t;
        text = "the sine transform's array " + dims(n) + " (" + prec + ")";
    }
    if (what) *what = text;
    return bytes;
}

Dims3 free_padded_dims(const Dims3& n) {
    return {fft::good_even_size(2 * n[0] - 1), fft::good_even_size(2 * n[1] - 1), fft::good_even_size(2 * n[2] - 1)};
}

double box_integral_inv_r(const Vec3& lo, const Vec3& hi) {
    double sum = 0;
    for (int c = 0; c < 8; ++c) {
        const double x = c & 1 ? hi[0] : lo[0], y = c & 2 ? hi[1] : lo[1], z = c & 4 ? hi[2] : lo[2];
        const int uppers = (c & 1) + ((c >> 1) & 1) + ((c >> 2) & 1);
        sum += ((3 - uppers) % 2 ? -1.0 : 1.0) * antiderivative(x, y, z);
    }
    return sum;
}

double self_average_inv_r(const Vec3& h) {
    return 8.0 * antiderivative(0.5 * h[0], 0.5 * h[1], 0.5 * h[2]) / (h[0] * h[1] * h[2]);
}

double cell_average_inv_r(const Vec3& d, const Vec3& h) {
    const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    const double L = std::max({h[0], h[1], h[2]});
    if (r2 == 0) return self_average_inv_r(h);
    if (r2 > kMultipoleSwitch * kMultipoleSwitch * L * L) {
        const double r = std::sqrt(r2), r5 = r2 * r2 * r;
        double q = 0;
        for (int a = 0; a < 3; ++a) q += h[a] * h[a] * (3 * d[a] * d[a] - r2);
        return 1.0 / r + q / (24.0 * r5);
    }
    const Vec3 lo{d[0] - 0.5 * h[0], d[1] - 0.5 * h[1], d[2] - 0.5 * h[2]};
    const Vec3 hi{d[0] + 0.5 * h[0], d[1] + 0.5 * h[1], d[2] + 0.5 * h[2]};
    return box_integral_inv_r(lo, hi) / (h[0] * h[1] * h[2]);
}

SampleScan scan_samples(const ScalarField3D& f) {
    return f.visit([](const auto& v) {
        return tbb::parallel_reduce(
            tbb::blocked_range<size_t>(0, v.size(), 1 << 16), SampleScan{},
            [&](const auto& r, SampleScan acc) {
                for (size_t i = r.begin(); i != r.end(); ++i) {
                    const double x = static_cast<double>(v[i]);
                    if (std::isfinite(x)) {
                        acc.max_abs = std::max(acc.max_abs, std::abs(x));
                    } else {
                        if (acc.bad == 0 || i < acc.first_bad) acc.first_bad = i;
                        ++acc.bad;
                    }
                }
                return acc;
            },
            [](SampleScan a, const SampleScan& b) {
                a.max_abs = std::max(a.max_abs, b.max_abs);
                if (b.bad && (a.bad == 0 || b.first_bad < a.first_bad)) a.first_bad = b.first_bad;
                a.bad += b.bad;
                return a;
            });
    });
}

ScalarField3D potential(const ScalarField3D& rho, const Options& opt, const kernels::Progress& hooks) {
    if (opt.method == Method::Direct && opt.boundary != Boundary::Free)
        throw std::invalid_argument("method 'direct' supports boundary 'free' only");
    SampleBuffer out;
    if (opt.precision == Precision::Float32)
        out = solve<float>(rho, opt, hooks);
    else
        out = solve<double>(rho, opt, hooks);
    report(hooks, 1.0);
    return ScalarField3D(rho.grid(), std::move(out), "V", "V");
}

double bare_transforms_seconds(const Dims3& m, Precision p, fft::Effort effort) {
    auto run = [&](auto zero) {
        using T = decltype(zero);
        using C = std::complex<T>;
        const size_t hh = m[2] / 2 + 1;
        const auto P = [](size_t v) { return static_cast<std::ptrdiff_t>(v); };
        fft::Buffer<C> buf(m[0] * m[1] * hh);
        C* B = buf.data();
        T* R = reinterpret_cast<T*>(B);
        const std::vector<Dim> rd{{P(m[0]), P(m[1] * 2 * hh), P(m[1] * hh)}, {P(m[1]), P(2 * hh), P(hh)}, {P(m[2]), 1, 1}};
        const std::vector<Dim> cd{{P(m[0]), P(m[1] * hh), P(m[1] * 2 * hh)}, {P(m[1]), P(hh), P(2 * hh)}, {P(m[2]), 1, 1}};
        auto fwd = fft::plan<T>({Kind::R2C, rd, {}, effort, 0}, R, B);
        auto bwd = fft::plan<T>({Kind::C2R, cd, {}, effort, 0}, B, R);
        tbb::parallel_for(tbb::blocked_range<size_t>(0, m[0] * m[1] * hh), [&](const auto& r) {
            for (size_t i = r.begin(); i != r.end(); ++i) B[i] = C(T(1) / T(1 + i % 7), T(0));
        });
        const auto t0 = std::chrono::steady_clock::now();
        fwd.r2c(R, B);
        bwd.c2r(B, R);
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    return p == Precision::Float32 ? run(0.0f) : run(0.0);
}

}  // namespace pf::poisson
