#include "render/image_difference.hpp"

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

}  // namespace pf::render
