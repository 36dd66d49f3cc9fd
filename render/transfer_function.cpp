// Value mapping, table lookup, opacity correction and texture quantisation of the contract.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "render/scene.hpp"

namespace pf::render {
namespace {

double symlog(double v, double threshold) {
    return std::copysign(std::log10(1.0 + std::abs(v) / threshold), v);
}

// Round-to-nearest-even float -> IEEE half -> float, for emulating a GL_R16F texture: in the half's
// normal range drop 13 of the 23 mantissa bits with round-half-even on the bit pattern; below 2^-14
// the half is subnormal with a fixed step of 2^-24.
float round_to_half(float f) {
    if (std::isnan(f) || std::isinf(f)) return f;
    const float a = std::abs(f);
    if (a >= 65520.0f) return std::copysign(std::numeric_limits<float>::infinity(), f);
    if (a < 6.103515625e-05f) return std::copysign(std::nearbyint(a * 16777216.0f) / 16777216.0f, f);
    std::uint32_t bits = std::bit_cast<std::uint32_t>(f);
    bits += 0x0FFFu + ((bits >> 13) & 1u);
    bits &= ~0x1FFFu;
    return std::bit_cast<float>(bits);
}

}  // namespace

float TransferFunction::normalized_nonlinear(double value) const {
    if (std::isnan(value)) return std::numeric_limits<float>::quiet_NaN();
    double t = 0.0;
    switch (scale) {
    case Scale::Linear:
        return normalized(value);
    case Scale::Log: {
        if (!(value > 0.0)) return 0.0f;
        const double l0 = std::log10(lo);
        t = (std::log10(value) - l0) / (std::log10(hi) - l0);
        break;
    }
    case Scale::Symlog: {
        const double f0 = symlog(lo, linear_threshold);
        t = (symlog(value, linear_threshold) - f0) / (symlog(hi, linear_threshold) - f0);
        break;
    }
    }
    if (std::isnan(t)) return 0.0f;  // degenerate range: everything at the bottom of the table
    return static_cast<float>(std::clamp(t, 0.0, 1.0));
}

double TransferFunction::denormalized(double t) const {
    switch (scale) {
    case Scale::Linear:
        return lo + t * (hi - lo);
    case Scale::Log:
        return std::pow(10.0, std::log10(lo) + t * (std::log10(hi) - std::log10(lo)));
    case Scale::Symlog: {
        const double f0 = symlog(lo, linear_threshold);
        const double f = f0 + t * (symlog(hi, linear_threshold) - f0);
        return std::copysign(linear_threshold * (std::pow(10.0, std::abs(f)) - 1.0), f);
    }
    }
    return lo;
}

Rgba TransferFunction::lookup_normalized(float t) const {
    if (std::isnan(t) || lut.empty()) return {0.0f, 0.0f, 0.0f, 0.0f};
    const LutPosition p = lut_position(t);
    Rgba out{};
    for (std::size_t c = 0; c < 4; ++c) out[c] = lut[p.i0][c] + p.w * (lut[p.i1][c] - lut[p.i0][c]);
    return out;
}

float corrected_alpha(float alpha, double length_m, double reference_length_m) {
    if (!(alpha > 0.0f)) return 0.0f;
    if (alpha >= 1.0f) return 1.0f;
    return static_cast<float>(-std::expm1(std::log1p(-static_cast<double>(alpha)) * length_m / reference_length_m));
}

PreintegratedTable preintegrate(const TransferFunction& tf, std::size_t n) {
    PreintegratedTable table;
    if (tf.lut.empty() || n < 2) return table;
    // Running integrals of extinction tau(t) and of colour * tau over a grid finer than the lut,
    // trapezoidal in t; an entry is a difference of two of them over its interval.
    const std::size_t m = std::max<std::size_t>(4096, 8 * tf.lut.size());
    std::vector<double> tau(m), tau_c(m * 3), cum(m, 0.0), cum_c(m * 3, 0.0);
    constexpr double kMaxAlpha = 1.0 - 1e-6;
    for (std::size_t i = 0; i < m; ++i) {
        const Rgba c = tf.lookup_normalized(static_cast<float>(static_cast<double>(i) / static_cast<double>(m - 1)));
        tau[i] = -std::log1p(-std::clamp(static_cast<double>(c[3]), 0.0, kMaxAlpha));
        for (std::size_t ch = 0; ch < 3; ++ch) tau_c[i * 3 + ch] = tau[i] * c[ch];
    }
    const double h = 1.0 / static_cast<double>(m - 1);
    for (std::size_t i = 1; i < m; ++i) {
        cum[i] = cum[i - 1] + 0.5 * h * (tau[i - 1] + tau[i]);
        for (std::size_t ch = 0; ch < 3; ++ch)
            cum_c[i * 3 + ch] = cum_c[(i - 1) * 3 + ch] + 0.5 * h * (tau_c[(i - 1) * 3 + ch] + tau_c[i * 3 + ch]);
    }
    auto at = [&](const std::vector<double>& v, std::size_t stride, std::size_t ch, double t) {
        const double x = std::clamp(t, 0.0, 1.0) * static_cast<double>(m - 1);
        const auto i0 = std::min(static_cast<std::size_t>(x), m - 2);
        const double w = x - static_cast<double>(i0);
        return v[i0 * stride + ch] + w * (v[(i0 + 1) * stride + ch] - v[i0 * stride + ch]);
    };
    table.n = n;
    table.entries.resize(n * n);
    for (std::size_t f = 0; f < n; ++f)
        for (std::size_t b = 0; b < n; ++b) {
            const double tf0 = static_cast<double>(f) / static_cast<double>(n - 1);
            const double tb0 = static_cast<double>(b) / static_cast<double>(n - 1);
            Rgba& e = table.entries[f * n + b];
            const double dt = tb0 - tf0;
            const double d_tau = at(cum, 1, 0, tb0) - at(cum, 1, 0, tf0);
            if (std::abs(dt) * static_cast<double>(m - 1) < 1.0 || !(std::abs(d_tau) > 1e-12 * std::abs(dt))) {
                // A slab of (nearly) one value, or of no extinction: the table at its middle.
                const Rgba c = tf.lookup_normalized(static_cast<float>(0.5 * (tf0 + tb0)));
                e = {c[0], c[1], c[2], static_cast<float>(-std::log1p(-std::clamp(static_cast<double>(c[3]), 0.0, kMaxAlpha)))};
                continue;
            }
            for (std::size_t ch = 0; ch < 3; ++ch)
                e[ch] = static_cast<float>((at(cum_c, 3, ch, tb0) - at(cum_c, 3, ch, tf0)) / d_tau);
            e[3] = static_cast<float>(d_tau / dt);
        }
    return table;
}

Rgba PreintegratedTable::slab(float t_front, float t_back) const {
    const float last = static_cast<float>(n - 1);
    const float x = std::clamp(t_front, 0.0f, 1.0f) * last, y = std::clamp(t_back, 0.0f, 1.0f) * last;
    const auto i = std::min(static_cast<std::size_t>(x), n - 2), j = std::min(static_cast<std::size_t>(y), n - 2);
    const float wx = x - static_cast<float>(i), wy = y - static_cast<float>(j);
    const Rgba& a = entries[i * n + j];
    const Rgba& b = entries[i * n + j + 1];
    const Rgba& c = entries[(i + 1) * n + j];
    const Rgba& d = entries[(i + 1) * n + j + 1];
    Rgba out{};
    for (std::size_t ch = 0; ch < 4; ++ch) {
        const float top = a[ch] + wy * (b[ch] - a[ch]), bottom = c[ch] + wy * (d[ch] - c[ch]);
        out[ch] = top + wx * (bottom - top);
    }
    return out;
}

float pixel_jitter(std::size_t px, std::size_t py) {
    const float v = 0.06711056f * static_cast<float>(px) + 0.00583715f * static_cast<float>(py);
    const float f = v - std::floor(v);
    const float g = 52.9829189f * f;
    return g - std::floor(g);
}

float quantize(float t, TexturePrecision precision) {
    switch (precision) {
    case TexturePrecision::U8:
        if (std::isnan(t)) return 0.0f;
        return std::nearbyint(std::clamp(t, 0.0f, 1.0f) * 255.0f) / 255.0f;
    case TexturePrecision::F16:
        return round_to_half(t);
    case TexturePrecision::F32:
        return t;
    }
    return t;
}

}  // namespace pf::render
