// Classification of field samples for the 3D texture (render/scene.hpp: every voxel is mapped to
// t = TransferFunction::normalized(value) and stored at the texture precision).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "render/scene.hpp"

namespace pf::render::gl {

// One normalised value t stored at precision p (the bytes a texel of that precision holds).
inline void store_normalized(float t, TexturePrecision p, std::uint8_t* out) {
    switch (p) {
    case TexturePrecision::U8:
        *out = static_cast<std::uint8_t>(std::nearbyint(std::clamp(std::isnan(t) ? 0.0f : t, 0.0f, 1.0f) * 255.0f));
        return;
    case TexturePrecision::F16: {
        const auto h = static_cast<_Float16>(t);
        std::memcpy(out, &h, 2);
        return;
    }
    case TexturePrecision::F32:
        std::memcpy(out, &t, 4);
        return;
    }
}

// Normalised values of n samples stored at precision p into out (1, 2 or 4 bytes each: U8 =
// round(t * 255) (NaN -> 0), F16 = IEEE half, F32 = float), exactly quantize(normalized(v), p).
void classify(const TransferFunction& tf, TexturePrecision p, const float* v, std::size_t n, std::uint8_t* out);
void classify(const TransferFunction& tf, TexturePrecision p, const double* v, std::size_t n, std::uint8_t* out);

}  // namespace pf::render::gl
