// Transfer-function defaults from the data (paper sec. 3.2): colour interpolated along a colormap
// between the minimum and maximum of the value range, alpha proportional to the normalised
// magnitude; the range from robust percentiles (a few outlier voxels do not wash the picture out);
// a symmetric diverging map when the data has both signs; log (one sign) or symlog (both signs)
// when the magnitudes span many decades.
//
// The rules (choose_transfer()), on the finite samples:
//   both signs  = p0.5 < 0 < p99.5 (each sign holds at least 0.5% of the samples):
//                 diverging map, range [-m, m] with m = p99.5(|v|), alpha = |2t - 1|;
//   otherwise   one sign: sequential map, range [p0.5, p99.5], alpha rising towards the larger
//                 magnitude (t for positive data, 1 - t and the colormap reversed for negative data);
//   many decades = p99.5(|v|) / p25(|v| of the non-zero samples) > 10^3 (kManyDecades):
//                 positive data -> log scale over [p0.5, p99.5] of the positive samples;
//                 otherwise -> symlog with linear threshold p25(|v| non-zero).
//   degenerate  = a zero-width range is widened to v +- |v|/2 (+-0.5 when v = 0), like FieldStatistics.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "render/colormap.hpp"
#include "render/scene.hpp"

namespace pf::render {

inline constexpr double kLowPercentile = 0.5;    // %
inline constexpr double kHighPercentile = 99.5;  // %
inline constexpr double kSmallMagnitudePercentile = 25.0;  // % of the non-zero |v|
inline constexpr double kManyDecades = 1e3;

// The numbers the defaults are chosen from (computed by kernels/volume/volume_defaults.hpp with the
// exact percentiles FieldStatistics uses; tests can fill them by hand).
struct DataSummary {
    std::uint64_t finite = 0;
    std::uint64_t nonfinite = 0;
    double min = 0.0, max = 0.0;          // finite samples
    double low = 0.0, high = 0.0;         // p0.5, p99.5 of the values
    double abs_high = 0.0;                // p99.5 of |v|
    double nonzero_abs_small = 0.0;       // p25 of |v| over the non-zero samples (0: none)
    double positive_low = 0.0;            // p0.5 of the positive samples (0: none)
    double positive_high = 0.0;           // p99.5 of the positive samples (0: none)
};

enum class AlphaRamp { Rising, Falling, FromCentre };  // alpha ~ t, 1 - t, |2t - 1|

// Everything a transfer function is built from; the node lets the user override each part.
struct TransferSpec {
    Colormap colormap = Colormap::Sequential;
    bool reverse_colormap = false;  // negative one-signed data: the bright end at the large magnitude
    double lo = 0.0, hi = 1.0;
    Scale scale = Scale::Linear;
    double linear_threshold = 1.0;
    AlphaRamp ramp = AlphaRamp::Rising;
    double opacity_scale = 1.0;     // alpha = opacity_scale * ramp^opacity_exponent, clamped to 1
    double opacity_exponent = 1.0;
    double opacity_reference_length_m = 1.0;
    std::size_t entries = 256;
    std::string reason;  // one line: why these choices (for the CLI and warnings)
};

// The defaults from the data (rules above). opacity_reference_length_m is left for the caller.
TransferSpec choose_transfer(const DataSummary& s);

// Log scale needs lo > 0; symlog needs threshold > 0. Fixes a spec the user edited so that it is
// valid (returns a message when it had to change something) — e.g. log chosen for data <= 0.
std::optional<std::string> make_valid(TransferSpec& spec, const DataSummary& s);

TransferFunction build_transfer_function(const TransferSpec& spec);

// The ramp that fits a colormap and a range: diverging maps -> FromCentre; else by the sign.
AlphaRamp default_ramp(Colormap map, double lo, double hi);

}  // namespace pf::render
