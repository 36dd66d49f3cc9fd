// Golden images: a picture compared with a PNG committed under tests/data/golden/, within a
// tolerance tight enough to notice a changed picture (per-pixel RMS over RGB <= 1.5 8-bit levels,
// under 0.5% of the pixels off by more than 24 levels) and loose enough for compiler rounding.
// PLASMAFLOW_UPDATE_GOLDEN=1 rewrites the golden instead; check the new picture by eye first.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>

#include "kernels/image/image_difference.hpp"
#include "io/png/png_io.hpp"

namespace pf::test {

// With PLASMAFLOW_UPDATE_GOLDEN set: writes `img` as the golden, sets `updated`, returns nullopt
// (the caller skips). Otherwise the golden image; a missing golden or another size is a test
// failure (and nullopt).
inline std::optional<Image> golden_image(const std::filesystem::path& golden, const Image& img, bool& updated) {
    updated = std::getenv("PLASMAFLOW_UPDATE_GOLDEN") != nullptr;
    if (updated) {
        render::write_png(golden, img);
        return std::nullopt;
    }
    if (!std::filesystem::exists(golden)) {
        ADD_FAILURE() << golden << " is missing (PLASMAFLOW_UPDATE_GOLDEN=1 writes it)";
        return std::nullopt;
    }
    Image ref = render::read_png(golden);
    if (ref.width != img.width || ref.height != img.height) {
        ADD_FAILURE() << golden << " is " << ref.width << "x" << ref.height << ", the picture " << img.width << "x" << img.height;
        return std::nullopt;
    }
    return ref;
}

inline bool within_golden_tolerance(const render::ImageDifference& d) { return d.rms <= 1.5 && d.far_fraction < 0.005; }

}  // namespace pf::test
