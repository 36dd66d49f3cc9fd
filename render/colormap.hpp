// Colormaps as tables defined by a few control points (our own, not copied from any package),
// interpolated linearly in RGB to as many entries as asked. RGB in [0,1], linear.
//   sequential: dark violet -> blue -> teal -> green -> yellow, lightness rising monotonically
//               (viridis-like); for one-signed data.
//   diverging:  saturated blue -> light grey-white -> saturated red, symmetric about 0.5; for data of
//               both signs (0.5 = zero).
//   grey:       black -> white.
//   two_colour: the paper's default (sec. 3.2): a straight line between a colour for the minimum
//               (blue) and one for the maximum (red).
//   hot:        black -> red -> yellow -> white; one-signed data on a dark background.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pf::render {

using Rgb = std::array<float, 3>;

enum class Colormap { Sequential, Diverging, Grey, TwoColour, Hot };

const std::vector<std::string>& colormap_names();  // "sequential", "diverging", "grey", "two_colour", "hot"
std::optional<Colormap> colormap_from_name(std::string_view name);
std::string_view colormap_name(Colormap map);
bool is_diverging(Colormap map);

// Entry i is the colour at t = (i + 0.5) / n (the texel centres of an n-entry 1D texture). n >= 2.
std::vector<Rgb> colormap_table(Colormap map, std::size_t n = 256);
// The colour at t in [0,1] (clamped; NaN -> the colour at 0).
Rgb colormap_colour(Colormap map, float t);

}  // namespace pf::render
