// Classification kernels: the linear scale inlined (vectorisable), the others via normalized().
#include "render/gl/classify.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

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

// float -> IEEE half, round to nearest even (what a _Float16 cast does), 8 at a time with the F16C
// instruction where the CPU has it: the compiler's scalar conversion is a library call per value,
// which made f16 classification twice as slow as u8 or f32.
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx,f16c"))) void to_half_f16c(const float* in, std::size_t n, std::uint8_t* out) {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m128i h = _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * i), h);
    }
    for (; i < n; ++i) store_normalized(in[i], TexturePrecision::F16, out + 2 * i);
}
bool has_f16c() {
    static const bool yes = __builtin_cpu_supports("f16c") && __builtin_cpu_supports("avx");  // immutable once set
    return yes;
}
#else
bool has_f16c() { return false; }
void to_half_f16c(const float*, std::size_t, std::uint8_t*) {}
#endif

template <class T>
void classify_half(const TransferFunction& tf, const T* v, std::size_t n, std::uint8_t* out) {
    constexpr std::size_t kChunk = 2048;
    float t[kChunk];
    const bool linear = tf.scale == Scale::Linear;
    const double lo = tf.lo, range = tf.hi - tf.lo;
    for (std::size_t base = 0; base < n; base += kChunk) {
        const std::size_t m = std::min(kChunk, n - base);
        for (std::size_t i = 0; i < m; ++i)
            t[i] = linear ? normalized_linear(v[base + i], lo, range) : tf.normalized(static_cast<double>(v[base + i]));
        to_half_f16c(t, m, out + 2 * base);
    }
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
    case TexturePrecision::F16:
        if (has_f16c()) return classify_half(tf, v, n, out);
        return classify_typed<TexturePrecision::F16>(tf, v, n, out);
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
