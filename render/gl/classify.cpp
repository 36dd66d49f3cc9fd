// Classification kernels: the linear scale inlined (vectorisable), the others via normalized().
#include "render/gl/classify.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace pf::render::gl {
namespace {

// The contract's TransferFunction::normalized() for the linear scale, the same double arithmetic
// written inline so that the compiler can vectorise it: (v - lo) / (hi - lo), NaN -> NaN, a NaN
// quotient (degenerate range) -> 0, clamped to [0,1]. Tests compare it with normalized() bit for bit.
template <class T>
inline float normalized_linear(T value, double lo, double range) {
    if (std::isnan(value)) return std::numeric_limits<float>::quiet_NaN();
    const double t = (static_cast<double>(value) - lo) / range;
    if (std::isnan(t)) return 0.0f;
    return static_cast<float>(std::clamp(t, 0.0, 1.0));
}

template <TexturePrecision P, class T>
void classify_typed(const TransferFunction& tf, const T* v, std::size_t n, std::uint8_t* out) {
    constexpr std::size_t bytes = P == TexturePrecision::U8 ? 1 : P == TexturePrecision::F16 ? 2 : 4;
    if (tf.scale == Scale::Linear) {
        const double lo = tf.lo, range = tf.hi - tf.lo;
        for (std::size_t i = 0; i < n; ++i) store_normalized(normalized_linear(v[i], lo, range), P, out + i * bytes);
    } else {
        for (std::size_t i = 0; i < n; ++i) store_normalized(tf.normalized(static_cast<double>(v[i])), P, out + i * bytes);
    }
}

template <class T>
void classify_range(const TransferFunction& tf, TexturePrecision p, const T* v, std::size_t n, std::uint8_t* out) {
    switch (p) {
    case TexturePrecision::U8: return classify_typed<TexturePrecision::U8>(tf, v, n, out);
    case TexturePrecision::F16: return classify_typed<TexturePrecision::F16>(tf, v, n, out);
    case TexturePrecision::F32: return classify_typed<TexturePrecision::F32>(tf, v, n, out);
    }
}

}  // namespace

void classify(const TransferFunction& tf, TexturePrecision p, const float* v, std::size_t n, std::uint8_t* out) {
    classify_range(tf, p, v, n, out);
}
void classify(const TransferFunction& tf, TexturePrecision p, const double* v, std::size_t n, std::uint8_t* out) {
    classify_range(tf, p, v, n, out);
}

}  // namespace pf::render::gl
