// The GL classification kernels equal the contract's quantize(normalized(v)) bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "render/gl/classify.hpp"

namespace pf::test {
namespace {
namespace classify_test {

using render::Scale;
using render::TexturePrecision;

float stored_value(const std::uint8_t* b, TexturePrecision p) {
    switch (p) {
    case TexturePrecision::U8: return float(*b) / 255.0f;
    case TexturePrecision::F16: {
        _Float16 h;
        std::memcpy(&h, b, 2);
        return float(h);
    }
    case TexturePrecision::F32: {
        float f;
        std::memcpy(&f, b, 4);
        return f;
    }
    }
    return 0.0f;
}

TEST(GlClassify, EqualsQuantizedNormalized) {
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    std::vector<double> values{nan, inf, -inf, 0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 0.5, 0.25, 1.0, -1.0, 3.0};
    for (int i = 0; i < 2000; ++i) values.push_back(std::sin(i * 0.37) * std::pow(10.0, (i % 13) - 6));
    std::vector<float> as_float(values.begin(), values.end());
    struct Case {
        Scale scale;
        double lo, hi;
    };
    for (const Case c : {Case{Scale::Linear, -1.0, 1.0}, Case{Scale::Linear, 2.0, 2.0}, Case{Scale::Linear, -1e30, 3e30},
                         Case{Scale::Log, 1e-6, 10.0}, Case{Scale::Symlog, -5.0, 5.0}}) {
        render::TransferFunction tf;
        tf.scale = c.scale;
        tf.lo = c.lo;
        tf.hi = c.hi;
        tf.linear_threshold = 1e-3;
        for (auto p : {TexturePrecision::U8, TexturePrecision::F16, TexturePrecision::F32}) {
            const std::size_t bytes = p == TexturePrecision::U8 ? 1 : p == TexturePrecision::F16 ? 2 : 4;
            std::vector<std::uint8_t> out(values.size() * bytes), out_f(values.size() * bytes);
            render::gl::classify(tf, p, values.data(), values.size(), out.data());
            render::gl::classify(tf, p, as_float.data(), as_float.size(), out_f.data());
            for (std::size_t i = 0; i < values.size(); ++i) {
                const float want = render::quantize(tf.normalized(values[i]), p);
                const float got = stored_value(&out[i * bytes], p);
                if (std::isnan(want)) {
                    EXPECT_TRUE(std::isnan(got)) << values[i];
                } else {
                    EXPECT_EQ(got, want) << "value " << values[i] << " scale " << int(c.scale) << " precision " << int(p);
                }
                const float want_f = render::quantize(tf.normalized(double(as_float[i])), p);
                const float got_f = stored_value(&out_f[i * bytes], p);
                if (!std::isnan(want_f)) {
                    EXPECT_EQ(got_f, want_f) << as_float[i];
                }
            }
        }
    }
}

}  // namespace classify_test
}  // namespace
}  // namespace pf::test
