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

float TransferFunction::normalized(double value) const {
    if (std::isnan(value)) return std::numeric_limits<float>::quiet_NaN();
    double t = 0.0;
    switch (scale) {
    case Scale::Linear:
        t = (value - lo) / (hi - lo);
        break;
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
    const auto n = static_cast<float>(lut.size());
    const float x = std::clamp(std::clamp(t, 0.0f, 1.0f) * n - 0.5f, 0.0f, n - 1.0f);
    const auto i0 = static_cast<std::size_t>(x);
    const std::size_t i1 = std::min(i0 + 1, lut.size() - 1);
    const float w = x - static_cast<float>(i0);
    Rgba out{};
    for (std::size_t c = 0; c < 4; ++c) out[c] = lut[i0][c] + w * (lut[i1][c] - lut[i0][c]);
    return out;
}

float corrected_alpha(float alpha, double length_m, double reference_length_m) {
    if (!(alpha > 0.0f)) return 0.0f;
    if (alpha >= 1.0f) return 1.0f;
    return static_cast<float>(-std::expm1(std::log1p(-static_cast<double>(alpha)) * length_m / reference_length_m));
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
