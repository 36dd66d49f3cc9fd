// FFT solves on an OpenCL device (see cl_spectral.hpp). Every transform is a VkFFT in-place r2c of
// a padded grid: free space is Hockney's zero padding to an even 7-smooth M >= 2N - 1 with the
// Green's function sampled at min(i, M - i) per axis (its spectrum is real: only the real part is
// kept, cached on the device); periodic is the unpadded grid; Dirichlet is the odd extension of the
// grid to M = 2(N + 1) per axis, whose DFT is the sine transform the CPU path does with RODFT00
// (8x the volume of the CPU's transform: VkFFT has no DST here, and the extension needs none).
#include "nodes/support/opencl/cl_spectral.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "core/errors.hpp"
#include "nodes/support/fft.hpp"
#include "nodes/support/opencl/cl_fft.hpp"

namespace pf::opencl {
namespace {

// OpenCL C 1.2. REAL is the storage and transform precision (float or double); acc_t is double
// where the device has it, for the Green's function and the multipliers.
constexpr const char* kSource = R"CLC(
#ifdef HAVE_FP64
typedef double acc_t;
#else
typedef float acc_t;
#endif

// Compact n0 x n1 x n2 samples into the padded m0 x m1 x pz layout at offset (0, 0, 0).
__kernel void pad_copy(__global REAL* dst, __global const REAL* src, ulong n0, ulong n1, ulong n2, ulong m1,
                       ulong pz) {
    const ulong id = get_global_id(0);
    if (id >= n0 * n1 * n2) return;
    const ulong k = id % n2, j = (id / n2) % n1, i = id / (n1 * n2);
    dst[(i * m1 + j) * pz + k] = src[id];
}

// Position p of an axis of the odd extension of n samples (m = 2(n + 1)): the source index and
// the sign, or sign 0 for the zero planes p = 0 and p = n + 1.
inline int odd_source(ulong p, ulong n, ulong* q) {
    if (p == 0 || p == n + 1) return 0;
    if (p <= n) { *q = p - 1; return 1; }
    *q = 2 * (n + 1) - p - 1;
    return -1;
}

__kernel void pad_odd(__global REAL* dst, __global const REAL* src, ulong n0, ulong n1, ulong n2, ulong pz) {
    const ulong m0 = 2 * (n0 + 1), m1 = 2 * (n1 + 1), m2 = 2 * (n2 + 1);
    const ulong id = get_global_id(0);
    if (id >= m0 * m1 * m2) return;
    const ulong k = id % m2, j = (id / m2) % m1, i = id / (m1 * m2);
    ulong a = 0, b = 0, c = 0;
    const int s = odd_source(i, n0, &a) * odd_source(j, n1, &b) * odd_source(k, n2, &c);
    dst[(i * m1 + j) * pz + k] = s == 0 ? (REAL)0 : (REAL)s * src[(a * n1 + b) * n2 + c];
}

// Complex half spectrum times a real spectrum (the Green's function's), count complex values.
__kernel void multiply_real(__global REAL* buf, __global const REAL* spec, ulong count) {
    const ulong id = get_global_id(0);
    if (id >= count) return;
    buf[2 * id] *= spec[id];
    buf[2 * id + 1] *= spec[id];
}

// a *= b, complex, count values.
__kernel void multiply_complex(__global REAL* a, __global const REAL* b, ulong count) {
    const ulong id = get_global_id(0);
    if (id >= count) return;
    const REAL ar = a[2 * id], ai = a[2 * id + 1], br = b[2 * id], bi = b[2 * id + 1];
    a[2 * id] = ar * br - ai * bi;
    a[2 * id + 1] = ar * bi + ai * br;
}

// Poisson multipliers c0 / (kx2[i] + ky2[j] + kz2[k]) on the m0 x m1 x hz half spectrum, the k^2
// tables scaled to O(1) on the host; a negative entry marks a mode that is zero (k = 0, or the
// Nyquist plane of an odd extension).
__kernel void multiply_modes(__global REAL* buf, __global const REAL* kx2, __global const REAL* ky2,
                             __global const REAL* kz2, ulong m0, ulong m1, ulong hz, REAL c0) {
    const ulong id = get_global_id(0);
    if (id >= m0 * m1 * hz) return;
    const ulong k = id % hz, j = (id / hz) % m1, i = id / (m1 * hz);
    const REAL x = kx2[i], y = ky2[j], z = kz2[k];
    const REAL k2 = x + y + z;
    const REAL f = (x < 0 || y < 0 || z < 0 || k2 == 0) ? (REAL)0 : c0 / k2;
    buf[2 * id] *= f;
    buf[2 * id + 1] *= f;
}

// Antiderivative of 1/r (d^3F/dxdydz = 1/r, F = 0 when any coordinate is 0, odd in each).
inline acc_t as_term(acc_t a, acc_t b, acc_t c) {
    const acc_t rho = hypot(a, b);
    return rho == 0 ? (acc_t)0 : a * b * asinh(c / rho);
}
inline acc_t at_term(acc_t a, acc_t b, acc_t c, acc_t r) {
    return a == 0 ? (acc_t)0 : (acc_t)0.5 * a * a * atan(b * c / (a * r));
}
inline acc_t antiderivative(acc_t x, acc_t y, acc_t z) {
    const acc_t r = sqrt(x * x + y * y + z * z);
    if (r == 0) return 0;
    return as_term(x, y, z) + as_term(y, z, x) + as_term(z, x, y) - at_term(x, y, z, r) - at_term(y, z, x, r) -
           at_term(z, x, y, r);
}

// The stored kernel L <1/r> on the padded m0 x m1 x m2 grid (layout pz), in units of L: the
// spacings h are h / L, `self` is L times the self cell's mean of 1/r. Point: 1/|d|; integrated:
// the exact mean of 1/r over the cell, its multipole form beyond 24 cells (as on the CPU).
__kernel void green_fill(__global REAL* dst, ulong m0, ulong m1, ulong m2, ulong pz, acc_t hx, acc_t hy, acc_t hz,
                         acc_t self, int integrated) {
    const ulong id = get_global_id(0);
    if (id >= m0 * m1 * m2) return;
    const ulong k = id % m2, j = (id / m2) % m1, i = id / (m1 * m2);
    const ulong a = min(i, m0 - i), b = min(j, m1 - j), c = min(k, m2 - k);
    acc_t v;
    const acc_t dx = (acc_t)a * hx, dy = (acc_t)b * hy, dz = (acc_t)c * hz;
    const acc_t r2 = dx * dx + dy * dy + dz * dz;
    if (a == 0 && b == 0 && c == 0) {
        v = self;
    } else if (!integrated) {
        v = 1 / sqrt(r2);
    } else if (r2 > (acc_t)(24.0 * 24.0)) {
        const acc_t r = sqrt(r2), r5 = r2 * r2 * r;
        const acc_t q = hx * hx * (3 * dx * dx - r2) + hy * hy * (3 * dy * dy - r2) + hz * hz * (3 * dz * dz - r2);
        v = 1 / r + q / (24 * r5);
    } else {
        const acc_t lo[3] = {dx - hx / 2, dy - hy / 2, dz - hz / 2};
        const acc_t hi[3] = {dx + hx / 2, dy + hy / 2, dz + hz / 2};
        acc_t sum = 0;
        for (int e = 0; e < 8; ++e) {
            const int uppers = (e & 1) + ((e >> 1) & 1) + ((e >> 2) & 1);
            const acc_t f = antiderivative(e & 1 ? hi[0] : lo[0], e & 2 ? hi[1] : lo[1], e & 4 ? hi[2] : lo[2]);
            sum += ((3 - uppers) % 2) ? -f : f;
        }
        v = sum / (hx * hy * hz);
    }
    dst[(i * m1 + j) * pz + k] = (REAL)v;
}

// The real parts of a half spectrum (count complex values).
__kernel void take_real(__global REAL* spec, __global const REAL* buf, ulong count) {
    const ulong id = get_global_id(0);
    if (id >= count) return;
    spec[id] = buf[2 * id];
}

// out(i, j, k) = buf(i + o0, j + o1, k + o2) * mant * 2^expo; a non-finite result sets *bad.
__kernel void extract(__global REAL* out, __global const REAL* buf, ulong n0, ulong n1, ulong n2, ulong m1, ulong pz,
                      ulong o0, ulong o1, ulong o2, acc_t mant, int expo, __global int* bad) {
    const ulong id = get_global_id(0);
    if (id >= n0 * n1 * n2) return;
    const ulong k = id % n2, j = (id / n2) % n1, i = id / (n1 * n2);
    const REAL r = (REAL)ldexp((acc_t)buf[((i + o0) * m1 + j + o1) * pz + k + o2] * mant, expo);
    if (!isfinite(r)) atomic_or(bad, 1);
    out[id] = r;
}
)CLC";

using Clock = std::chrono::steady_clock;
using Dims = std::array<std::size_t, 3>;

std::size_t real_size(Precision p) { return p == Precision::Float32 ? sizeof(float) : sizeof(double); }

std::string dims_text(const Dims& d) {
    return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

cl_program program(Device& device, Precision p) { return device.program("spectral", kSource, device.real_options(p)); }

std::shared_ptr<RealFft3D> fft_plan(Device& device, const Dims& m, Precision p) {
    return device.cached<RealFft3D>("fft " + dims_text(m) + " " + precision_name(p), [&] {
        try {
            return std::make_shared<RealFft3D>(device.context(), device.id(), device.queue(), m,
                                               p == Precision::Float64);
        } catch (const FftError& e) {
            throw Error(device.where() + ": " + e.what());
        }
    });
}

void run_fft(Device& device, RealFft3D& plan, const Buffer& b, bool inverse) {
    try {
        inverse ? plan.inverse(b.get()) : plan.forward(b.get());
    } catch (const FftError& e) {
        throw Error(device.where() + ": " + e.what());
    }
}

// Samples of f as REAL, times scale, non-finite as zero, in a new device buffer (one copy).
Buffer upload_scaled(Device& device, const ScalarField3D& f, double scale, Precision p, SpectralStats* stats) {
    const std::size_t n = f.size();
    const auto t0 = Clock::now();
    Buffer b(device, n * real_size(p), "the input field");
    auto put = [&](auto zero) {
        using T = decltype(zero);
        std::vector<T> host(n);
        f.visit([&](const auto& src) {
            for (std::size_t i = 0; i < n; ++i) {
                const double v = static_cast<double>(src[i]);
                host[i] = std::isfinite(v) ? static_cast<T>(v * scale) : T(0);
            }
        });
        device.write(b, host.data(), n * sizeof(T));
    };
    p == Precision::Float32 ? put(0.0f) : put(0.0);
    if (stats) {
        stats->uploads.push_back(n * real_size(p));
        stats->upload_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    return b;
}

template <class T>
void write_vector(Device& device, const Buffer& b, const std::vector<double>& v) {
    std::vector<T> t(v.begin(), v.end());
    device.write(b, t.data(), t.size() * sizeof(T));
}

Buffer table(Device& device, const std::vector<double>& v, Precision p) {
    Buffer b(device, v.size() * real_size(p), "a multiplier table");
    p == Precision::Float32 ? write_vector<float>(device, b, v) : write_vector<double>(device, b, v);
    return b;
}

// A real scalar kernel argument in the kernel's acc_t (double with fp64, else float).
struct Acc {
    Kernel& k;
    bool fp64;
    void operator()(double v) const {
        if (fp64) k.arg(v);
        else k.arg(static_cast<float>(v));
    }
};

void arg_real(Kernel& k, double v, Precision p) {
    if (p == Precision::Float64) k.arg(v);
    else k.arg(static_cast<float>(v));
}

// The result: buf(i + o) * factor on n, checked finite, kept on the device.
std::shared_ptr<const DeviceSamples> extract(const std::shared_ptr<Device>& device, const Buffer& buf, const Dims& n,
                                             std::size_t m1, std::size_t pz, const Dims& offset, double factor,
                                             Precision p) {
    Device& d = *device;
    const std::size_t count = n[0] * n[1] * n[2];
    Buffer out(d, count * real_size(p), "the result");
    Buffer bad(d, sizeof(cl_int), "a flag");
    d.fill_zero(bad);
    int expo = 0;
    const double mant = factor == 0 ? 0.0 : std::frexp(factor, &expo);
    Kernel k(d, program(d, p), "extract");
    k.arg(out).arg(buf).arg(cl_ulong(n[0])).arg(cl_ulong(n[1])).arg(cl_ulong(n[2])).arg(cl_ulong(m1)).arg(cl_ulong(pz));
    k.arg(cl_ulong(offset[0])).arg(cl_ulong(offset[1])).arg(cl_ulong(offset[2]));
    Acc{k, d.info().fp64}(mant);
    k.arg(cl_int(expo)).arg(bad);
    k.enqueue(count);
    cl_int flag = 0;
    d.read(bad, &flag, sizeof flag);
    if (flag)
        throw poisson::NotRepresentable(p == Precision::Float32
                                            ? "the potential exceeds the float32 range; use precision float64"
                                            : "the result exceeds the float64 range");
    return keep_on_device(device, std::move(out), count, p);
}

void check_cancel(const poisson::Hooks& h) {
    if (h.cancelled && h.cancelled()) throw Cancelled();
}
void report(const poisson::Hooks& h, double f) {
    if (h.progress) h.progress(f);
}

// The free-space Green's function's spectrum (real parts, m0 x m1 x (m2/2+1)), cached per device.
std::shared_ptr<Buffer> green_spectrum(Device& d, const Dims& m, const Vec3& h, poisson::Kernel kernel, Precision p,
                                       SpectralStats* stats) {
    const double L = std::max({h[0], h[1], h[2]});
    std::ostringstream key;
    key.precision(17);
    key << "green " << dims_text(m) << " " << h[0] / L << " " << h[1] / L << " " << h[2] / L << " "
        << (kernel == poisson::Kernel::Integrated ? "integrated" : "point") << " " << precision_name(p);
    return d.cached<Buffer>(key.str(), [&] {
        const auto t0 = Clock::now();
        auto plan = fft_plan(d, m, p);
        Buffer scratch(d, plan->buffer_bytes(), "the Green's function");
        d.fill_zero(scratch);  // the row padding too: the transform must not read garbage (NaN)
        Kernel fill(d, program(d, p), "green_fill");
        fill.arg(scratch).arg(cl_ulong(m[0])).arg(cl_ulong(m[1])).arg(cl_ulong(m[2])).arg(cl_ulong(plan->padded_z()));
        const Acc acc{fill, d.info().fp64};
        acc(h[0] / L);
        acc(h[1] / L);
        acc(h[2] / L);
        acc(L * poisson::self_average_inv_r(h));
        fill.arg(cl_int(kernel == poisson::Kernel::Integrated));
        fill.enqueue(m[0] * m[1] * m[2]);
        run_fft(d, *plan, scratch, false);
        const std::size_t half = m[0] * m[1] * (m[2] / 2 + 1);
        auto spec = std::make_shared<Buffer>(d, half * real_size(p), "the Green's function spectrum");
        Kernel take(d, program(d, p), "take_real");
        take.arg(*spec).arg(scratch).arg(cl_ulong(half));
        take.enqueue(half);
        d.finish();
        if (stats) stats->kernel_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        return spec;
    });
}

}  // namespace

std::shared_ptr<const DeviceSamples> potential(const std::shared_ptr<Device>& device, const ScalarField3D& rho,
                                               const poisson::Options& opt, const poisson::Hooks& hooks,
                                               SpectralStats* stats) {
    using poisson::Boundary;
    Device& d = *device;
    const Precision p = opt.precision;
    d.require(p, "this precision");
    if (opt.method != poisson::Method::Fft) throw Error(d.where() + ": method 'direct' runs on the CPU only");
    const Grid3& g = rho.grid();
    const Dims n = g.dims;
    const Vec3& h = g.spacing;
    Dims m = n;
    if (opt.boundary == Boundary::Free) m = poisson::free_padded_dims(n);
    if (opt.boundary == Boundary::Dirichlet) m = {2 * (n[0] + 1), 2 * (n[1] + 1), 2 * (n[2] + 1)};
    const std::size_t bytes = RealFft3D::buffer_bytes_for(m, p == Precision::Float64);
    const char* what = opt.boundary == Boundary::Free        ? "the free-space potential's padded grid"
                       : opt.boundary == Boundary::Dirichlet ? "the Dirichlet potential's odd-extended grid"
                                                             : "the periodic potential's grid";
    d.check_allocation(bytes, std::string(what) + " (" + dims_text(m) + ", " + precision_name(p) + ")");

    const poisson::SampleScan scan = poisson::scan_samples(rho);
    auto lock = d.lock();
    if (scan.max_abs == 0) {  // exactly zero, no transforms
        Buffer out(d, rho.size() * real_size(p), "the result");
        d.fill_zero(out);
        return keep_on_device(device, std::move(out), rho.size(), p);
    }
    const int e = scan.max_abs > 0 ? std::ilogb(scan.max_abs) : 0;
    const double s = std::ldexp(1.0, -e);
    report(hooks, 0.05);
    Buffer src = upload_scaled(d, rho, s, p, stats);
    auto plan = fft_plan(d, m, p);
    Buffer buf(d, plan->buffer_bytes(), what);
    d.fill_zero(buf);
    const std::size_t pz = plan->padded_z(), hz = m[2] / 2 + 1, half = m[0] * m[1] * hz;
    const double mtot = static_cast<double>(m[0]) * static_cast<double>(m[1]) * static_cast<double>(m[2]);
    cl_program prog = program(d, p);
    if (opt.boundary == Boundary::Dirichlet) {
        Kernel pad(d, prog, "pad_odd");
        pad.arg(buf).arg(src).arg(cl_ulong(n[0])).arg(cl_ulong(n[1])).arg(cl_ulong(n[2])).arg(cl_ulong(pz));
        pad.enqueue(m[0] * m[1] * m[2]);
    } else {
        Kernel pad(d, prog, "pad_copy");
        pad.arg(buf).arg(src).arg(cl_ulong(n[0])).arg(cl_ulong(n[1])).arg(cl_ulong(n[2])).arg(cl_ulong(m[1]));
        pad.arg(cl_ulong(pz));
        pad.enqueue(rho.size());
    }
    src = Buffer();
    check_cancel(hooks);
    double factor = 0;
    Dims offset{0, 0, 0};
    if (opt.boundary == Boundary::Free) {
        const double L = std::max({h[0], h[1], h[2]});
        auto spec = green_spectrum(d, m, h, opt.kernel, p, stats);
        report(hooks, 0.3);
        check_cancel(hooks);
        run_fft(d, *plan, buf, false);
        Kernel mul(d, prog, "multiply_real");
        mul.arg(buf).arg(*spec).arg(cl_ulong(half));
        mul.enqueue(half);
        factor = std::ldexp(poisson::kCoulomb * (h[0] * h[1] * h[2]) / L, e) / mtot;
    } else {
        // Per-axis k^2 / kmin^2 (O(1)), negative where the mode is zero; c0 = 1 / (eps0 kmin^2 M)
        // normalised by a power of two c, undone in the factor (as the CPU does).
        const bool periodic = opt.boundary == Boundary::Periodic;
        auto k2 = [&](std::size_t a, std::size_t q) {
            const double len = periodic ? static_cast<double>(n[a]) * h[a] : 2.0 * static_cast<double>(n[a] + 1) * h[a];
            const double k = 2 * poisson::kPi * static_cast<double>(q) / len;
            return k * k;
        };
        double kmin2 = std::numeric_limits<double>::infinity();
        for (std::size_t a = 0; a < 3; ++a)
            if (!periodic || n[a] > 1) kmin2 = std::min(kmin2, k2(a, 1));
        if (!periodic) kmin2 = k2(0, 1) + k2(1, 1) + k2(2, 1);
        if (!std::isfinite(kmin2)) kmin2 = 1;  // a 1 x 1 x 1 periodic grid: only the k = 0 mode
        const double norm = periodic ? static_cast<double>(g.size()) : mtot;
        const double c = std::ldexp(1.0, -std::ilogb(1.0 / (poisson::kEps0 * kmin2 * norm)));
        std::array<std::vector<double>, 3> tables;
        for (std::size_t a = 0; a < 3; ++a) {
            const std::size_t len = a == 2 ? hz : m[a];
            tables[a].resize(len);
            for (std::size_t i = 0; i < len; ++i) {
                const std::size_t q = i <= m[a] / 2 ? i : m[a] - i;
                const bool zero_mode = periodic ? false : (q == 0 || q == n[a] + 1);
                tables[a][i] = zero_mode ? -1.0 : k2(a, q) / kmin2;
            }
        }
        const double c0 = c / (poisson::kEps0 * kmin2 * norm);
        Buffer tx = table(d, tables[0], p), ty = table(d, tables[1], p), tz = table(d, tables[2], p);
        report(hooks, 0.3);
        run_fft(d, *plan, buf, false);
        Kernel mul(d, prog, "multiply_modes");
        mul.arg(buf).arg(tx).arg(ty).arg(tz).arg(cl_ulong(m[0])).arg(cl_ulong(m[1])).arg(cl_ulong(hz));
        arg_real(mul, c0, p);
        mul.enqueue(half);
        factor = std::ldexp(1.0, e) / c;
        if (!periodic) offset = {1, 1, 1};
    }
    check_cancel(hooks);
    report(hooks, 0.6);
    run_fft(d, *plan, buf, true);
    check_cancel(hooks);
    auto out = extract(device, buf, n, m[1], pz, offset, factor, p);
    report(hooks, 1.0);
    return out;
}

std::shared_ptr<const DeviceSamples> convolve(const std::shared_ptr<Device>& device, const ScalarField3D& f,
                                              const ScalarField3D& g, Precision p, const std::function<void()>& check,
                                              SpectralStats* stats) {
    Device& d = *device;
    d.require(p, "this precision");
    const Dims nf = f.grid().dims, ng = g.grid().dims;
    Dims m{};
    for (std::size_t a = 0; a < 3; ++a) m[a] = fft::good_size(nf[a] + ng[a] - 1);
    const std::size_t bytes = RealFft3D::buffer_bytes_for(m, p == Precision::Float64);
    d.check_allocation(bytes, "the convolution's padded grid (" + dims_text(m) + ", " + precision_name(p) + ")");
    const double mf = poisson::scan_samples(f).max_abs, mg = poisson::scan_samples(g).max_abs;
    auto lock = d.lock();
    if (mf == 0 || mg == 0) {
        Buffer out(d, f.size() * real_size(p), "the result");
        d.fill_zero(out);
        return keep_on_device(device, std::move(out), f.size(), p);
    }
    const int ef = std::ilogb(mf), eg = std::ilogb(mg);
    auto plan = fft_plan(d, m, p);
    cl_program prog = program(d, p);
    const std::size_t pz = plan->padded_z(), half = m[0] * m[1] * (m[2] / 2 + 1);
    auto padded = [&](const ScalarField3D& field, int e) {
        Buffer src = upload_scaled(d, field, std::ldexp(1.0, -e), p, stats);
        Buffer buf(d, plan->buffer_bytes(), "the convolution's padded grid");
        d.fill_zero(buf);
        const Dims n = field.grid().dims;
        Kernel pad(d, prog, "pad_copy");
        pad.arg(buf).arg(src).arg(cl_ulong(n[0])).arg(cl_ulong(n[1])).arg(cl_ulong(n[2])).arg(cl_ulong(m[1]));
        pad.arg(cl_ulong(pz));
        pad.enqueue(field.size());
        run_fft(d, *plan, buf, false);
        return buf;
    };
    Buffer a = padded(f, ef);
    check();
    Buffer b = padded(g, eg);
    check();
    Kernel mul(d, prog, "multiply_complex");
    mul.arg(a).arg(b).arg(cl_ulong(half));
    mul.enqueue(half);
    b = Buffer();
    run_fft(d, *plan, a, true);
    check();
    const double mtot = static_cast<double>(m[0]) * static_cast<double>(m[1]) * static_cast<double>(m[2]);
    return extract(device, a, nf, m[1], pz, {ng[0] / 2, ng[1] / 2, ng[2] / 2}, std::ldexp(1.0, ef + eg) / mtot, p);
}

}  // namespace pf::opencl
