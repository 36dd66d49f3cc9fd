#include "kernels/gradient/gradient.hpp"

#include <algorithm>
#include <cstdint>

#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_invoke.h>

#include "core/sample_memory.hpp"

namespace pf::kernels {

GradientAxis gradient_axis(std::size_t n, double h, int order, double sign) {
    GradientAxis s;
    s.at.resize(n);
    auto set = [&](std::size_t p, std::initializer_list<GradientStencil::Term> terms, double scale) {
        GradientStencil& st = s.at[p];
        for (const auto& t : terms) st.terms[static_cast<std::size_t>(st.count++)] = {t.a, t.b, sign * t.w / (scale * h)};
    };
    if (n < 2) return s;  // one sample: derivative 0
    if (n == 2) {
        set(0, {{1, 0, 1}}, 1);
        set(1, {{0, -1, 1}}, 1);
        s.reach = 1;
        return s;
    }
    if (order == 4 && n >= 5) {
        s.reach = 2;
        for (std::size_t p = 2; p + 2 < n; ++p) set(p, {{1, -1, 8}, {2, -2, -1}}, 12);
        set(0, {{1, 0, 48}, {2, 0, -36}, {3, 0, 16}, {4, 0, -3}}, 12);
        set(1, {{-1, 0, -3}, {1, 0, 18}, {2, 0, -6}, {3, 0, 1}}, 12);
        set(n - 2, {{1, 0, 3}, {-1, 0, -18}, {-2, 0, 6}, {-3, 0, -1}}, 12);
        set(n - 1, {{-1, 0, -48}, {-2, 0, 36}, {-3, 0, -16}, {-4, 0, 3}}, 12);
        return s;
    }
    s.reach = 1;
    for (std::size_t p = 1; p + 1 < n; ++p) set(p, {{1, -1, 1}}, 2);
    set(0, {{1, 0, 4}, {2, 0, -1}}, 2);
    set(n - 1, {{-1, 0, -4}, {-2, 0, 1}}, 2);
    return s;
}

namespace {

// out[k] = sum_t w_t (f[k + a_t * stride] - f[k + b_t * stride]) for k in [0, len); N terms.
template <int N, class T>
void apply_stencil(const T* f, std::ptrdiff_t stride, const GradientStencil& s, T* __restrict out, std::size_t len) {
    const T* pa[N > 0 ? N : 1];
    const T* pb[N > 0 ? N : 1];
    double w[N > 0 ? N : 1];
    for (int t = 0; t < N; ++t) {
        pa[t] = f + s.terms[static_cast<std::size_t>(t)].a * stride;
        pb[t] = f + s.terms[static_cast<std::size_t>(t)].b * stride;
        w[t] = s.terms[static_cast<std::size_t>(t)].w;
    }
    for (std::size_t k = 0; k < len; ++k) {
        double acc = 0;
        for (int t = 0; t < N; ++t) acc += w[t] * (static_cast<double>(pa[t][k]) - static_cast<double>(pb[t][k]));
        out[k] = static_cast<T>(acc);
    }
}

template <class T>
void apply_stencil(const T* f, std::ptrdiff_t stride, const GradientStencil& s, T* __restrict out, std::size_t len) {
    switch (s.count) {
        case 0: std::fill(out, out + len, T(0)); break;
        case 1: apply_stencil<1>(f, stride, s, out, len); break;
        case 2: apply_stencil<2>(f, stride, s, out, len); break;
        case 3: apply_stencil<3>(f, stride, s, out, len); break;
        default: apply_stencil<4>(f, stride, s, out, len); break;
    }
}

// The three derivatives of the x-slabs [i0, i1), rows [j0, j1) into gx, gy, gz.
template <class T>
void gradient_block(const T* f, const Grid3& g, const std::array<GradientAxis, 3>& st, std::size_t i0,
                    std::size_t i1, std::size_t j0, std::size_t j1, std::array<T*, 3> out) {
    const std::size_t ny = g.dims[1], nz = g.dims[2];
    const auto sx = static_cast<std::ptrdiff_t>(ny * nz), sy = static_cast<std::ptrdiff_t>(nz);
    const auto rz = std::min<std::size_t>(static_cast<std::size_t>(st[2].reach), nz);
    for (std::size_t i = i0; i < i1; ++i)
        for (std::size_t j = j0; j < j1; ++j) {
            const std::size_t row = g.index(i, j, 0);
            apply_stencil(f + row, sx, st[0].at[i], out[0] + row, nz);
            apply_stencil(f + row, sy, st[1].at[j], out[1] + row, nz);
            for (std::size_t k = 0; k < rz; ++k) apply_stencil(f + row + k, 1, st[2].at[k], out[2] + row + k, 1);
            if (nz > 2 * rz) apply_stencil(f + row + rz, 1, st[2].at[rz], out[2] + row + rz, nz - 2 * rz);
            for (std::size_t k = std::max(nz - rz, rz); k < nz; ++k)
                apply_stencil(f + row + k, 1, st[2].at[k], out[2] + row + k, 1);
        }
}

}  // namespace

template <class T>
std::array<SampleArray<T>, 3> gradient(const SampleArray<T>& src, const Grid3& g, int order, double sign,
                                       std::size_t chunks, const Progress& progress) {
    progress.report(0.0);
    std::array<GradientAxis, 3> st;
    for (std::size_t a = 0; a < 3; ++a) st[a] = gradient_axis(g.dims[a], g.spacing[a], order, sign);
    std::array<SampleArray<T>, 3> out;  // every sample is written below: no zero fill
    tbb::parallel_invoke([&] { out[0] = uninitialised_samples<T>(src.size()); },
                         [&] { out[1] = uninitialised_samples<T>(src.size()); },
                         [&] { out[2] = uninitialised_samples<T>(src.size()); });
    const std::size_t nx = g.dims[0], ny = g.dims[1];
    chunks = std::clamp<std::size_t>(chunks, 1, std::max<std::size_t>(nx, 1));
    for (std::size_t c = 0; c < chunks; ++c) {
        if (c > 0) progress.report(static_cast<double>(c) / static_cast<double>(chunks));
        const std::size_t i0 = nx * c / chunks, i1 = nx * (c + 1) / chunks;
        tbb::parallel_for(tbb::blocked_range2d<std::size_t>(i0, i1, 1, 0, ny, 16), [&](const auto& r) {
            gradient_block(src.data(), g, st, r.rows().begin(), r.rows().end(), r.cols().begin(), r.cols().end(),
                           {out[0].data(), out[1].data(), out[2].data()});
        });
    }
    progress.report(1.0);
    return out;
}

template std::array<SampleArray<float>, 3> gradient(const SampleArray<float>&, const Grid3&, int, double, std::size_t,
                                                    const Progress&);
template std::array<SampleArray<double>, 3> gradient(const SampleArray<double>&, const Grid3&, int, double,
                                                     std::size_t, const Progress&);

std::string gradient_unit(const std::string& unit) { return (unit.empty() ? std::string("1") : unit) + "/m"; }

}  // namespace pf::kernels
