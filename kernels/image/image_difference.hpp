// How far apart two images of the same size are, over the RGB channels in 8-bit units: the
// accuracy figure of the benchmarks, the renderer-agreement tests and the golden-image test.
#pragma once

#include "core/data_types.hpp"

namespace pf::render {

struct ImageDifference {
    double rms = 0.0;           // root mean square over every RGB sample
    int max = 0;                // largest absolute difference of one sample
    double far_fraction = 0.0;  // fraction of pixels with a channel off by more than the threshold
};

// Throws std::invalid_argument when the sizes differ (the images are not comparable).
ImageDifference image_difference(const Image& a, const Image& b, int far_threshold = 24);

// The same after a 3 x 3 box filter of both images (edges clamped): what the eye sees at 100 %,
// where the per-pixel dither of jittered sampling averages out but rings and bias stay. The figure
// the slice-count default is chosen by, next to the raw one.
ImageDifference smoothed_image_difference(const Image& a, const Image& b, int far_threshold = 24);

}  // namespace pf::render
