#include "kernels/image/image_difference.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace pf::render {

ImageDifference image_difference(const Image& a, const Image& b, int far_threshold) {
    if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size())
        throw std::invalid_argument("images of different sizes: " + std::to_string(a.width) + "x" +
                                    std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                                    std::to_string(b.height));
    ImageDifference d;
    const std::size_t pixels = a.rgba.size() / 4;
    if (pixels == 0) return d;
    double sum = 0.0;
    std::size_t far = 0;
    for (std::size_t p = 0; p < pixels; ++p) {
        int worst = 0;
        for (std::size_t c = 0; c < 3; ++c) {
            const int e = std::abs(int(a.rgba[p * 4 + c]) - int(b.rgba[p * 4 + c]));
            sum += double(e) * e;
            worst = std::max(worst, e);
        }
        d.max = std::max(d.max, worst);
        far += worst > far_threshold;
    }
    d.rms = std::sqrt(sum / (3.0 * double(pixels)));
    d.far_fraction = double(far) / double(pixels);
    return d;
}

namespace {

Image box3(const Image& img) {
    Image out = img;
    const long w = static_cast<long>(img.width), h = static_cast<long>(img.height);
    for (long y = 0; y < h; ++y)
        for (long x = 0; x < w; ++x)
            for (std::size_t c = 0; c < 4; ++c) {
                int sum = 0;
                for (long dy = -1; dy <= 1; ++dy)
                    for (long dx = -1; dx <= 1; ++dx) {
                        const long xx = std::clamp(x + dx, 0L, w - 1), yy = std::clamp(y + dy, 0L, h - 1);
                        sum += img.rgba[(static_cast<std::size_t>(yy * w + xx)) * 4 + c];
                    }
                out.rgba[static_cast<std::size_t>(y * w + x) * 4 + c] = static_cast<std::uint8_t>((sum + 4) / 9);
            }
    return out;
}

}  // namespace

ImageDifference smoothed_image_difference(const Image& a, const Image& b, int far_threshold) {
    if (a.width != b.width || a.height != b.height || a.rgba.size() != b.rgba.size()) return image_difference(a, b);
    return image_difference(box3(a), box3(b), far_threshold);
}

}  // namespace pf::render
