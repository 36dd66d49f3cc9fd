// FFT solves on an OpenCL device (see cl_spectral.hpp). Every transform is a VkFFT in-place r2c of
// a padded grid: free space is Hockney's zero padding to an even 7-smooth M >= 2N - 1 with the
// Green's function sampled at min(i, M - i) per axis (its spectrum is real: only the real part is
// kept, cached on the device); periodic is the unpadded grid; Dirichlet is the odd extension of the
// grid to M = 2(N + 1) per axis, whose DFT is the sine transform the CPU path does with RODFT00
// (8x the volume of the CPU's transform: VkFFT has no DST here, and the extension needs none).
#include "backends/opencl/cl_spectral.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "core/errors.hpp"
#include "kernels/fft/fft.hpp"
#include "backends/opencl/cl_fft.hpp"
#include "backends/opencl/spectral.cl.hpp"

namespace pf::opencl {
namespace {

using Clock = std::chrono::steady_clock;
using Dims = std::array<std::size_t, 3>;

std::size_t real_size(Precision p) { return p == Precision::Float32 ? sizeof(float) : sizeof(double); }

std::string dims_text(const Dims& d) {
    return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

cl_program program(Device& device, Precision p) { return device.program("spectral", cl_source::kSpectral, device.real_options(p)); }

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

void check_cancel(const kernels::Progress& h) {
    if (h.cancelled && h.cancelled()) throw Cancelled();
}
void report(const kernels::Progress& h, double f) {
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
                                               const poisson::Options& opt, const kernels::Progress& hooks,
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
