// Colormap control points (see render/colormap.hpp).
#include "render/colormap.hpp"

#include <algorithm>
#include <cmath>
#include <span>

namespace pf::render {
namespace {

struct Stop {
    float t;
    Rgb c;
};

// Control points chosen by eye for monotone lightness (sequential, hot) or a symmetric lightness
// profile (diverging: both ends equally dark, the middle light).
constexpr Stop kSequential[] = {
    {0.00f, {0.267f, 0.005f, 0.329f}}, {0.13f, {0.283f, 0.141f, 0.458f}}, {0.25f, {0.254f, 0.265f, 0.530f}},
    {0.38f, {0.207f, 0.372f, 0.553f}}, {0.50f, {0.164f, 0.471f, 0.558f}}, {0.63f, {0.128f, 0.567f, 0.551f}},
    {0.75f, {0.267f, 0.679f, 0.480f}}, {0.88f, {0.560f, 0.800f, 0.300f}}, {1.00f, {0.993f, 0.906f, 0.144f}},
};
constexpr Stop kDiverging[] = {
    {0.00f, {0.05f, 0.20f, 0.85f}}, {0.25f, {0.35f, 0.60f, 1.00f}}, {0.50f, {0.93f, 0.93f, 0.93f}},
    {0.75f, {1.00f, 0.55f, 0.35f}}, {1.00f, {0.85f, 0.08f, 0.05f}},
};
constexpr Stop kGrey[] = {{0.0f, {0.0f, 0.0f, 0.0f}}, {1.0f, {1.0f, 1.0f, 1.0f}}};
constexpr Stop kTwoColour[] = {{0.0f, {0.10f, 0.30f, 1.00f}}, {1.0f, {1.00f, 0.20f, 0.10f}}};
constexpr Stop kHot[] = {
    {0.00f, {0.00f, 0.00f, 0.00f}}, {0.40f, {0.90f, 0.10f, 0.00f}}, {0.75f, {1.00f, 0.80f, 0.10f}},
    {1.00f, {1.00f, 1.00f, 1.00f}},
};

std::span<const Stop> stops(Colormap map) {
    switch (map) {
    case Colormap::Sequential: return kSequential;
    case Colormap::Diverging: return kDiverging;
    case Colormap::Grey: return kGrey;
    case Colormap::TwoColour: return kTwoColour;
    case Colormap::Hot: return kHot;
    }
    return kGrey;
}

}  // namespace

const std::vector<std::string>& colormap_names() {
    static const std::vector<std::string> names{"sequential", "diverging", "grey", "two_colour", "hot"};
    return names;
}

std::optional<Colormap> colormap_from_name(std::string_view name) {
    for (Colormap m : {Colormap::Sequential, Colormap::Diverging, Colormap::Grey, Colormap::TwoColour, Colormap::Hot})
        if (colormap_name(m) == name) return m;
    return std::nullopt;
}

std::string_view colormap_name(Colormap map) {
    switch (map) {
    case Colormap::Sequential: return "sequential";
    case Colormap::Diverging: return "diverging";
    case Colormap::Grey: return "grey";
    case Colormap::TwoColour: return "two_colour";
    case Colormap::Hot: return "hot";
    }
    return "grey";
}

bool is_diverging(Colormap map) { return map == Colormap::Diverging; }

Rgb colormap_colour(Colormap map, float t) {
    const auto s = stops(map);
    const float x = std::isnan(t) ? 0.0f : std::clamp(t, 0.0f, 1.0f);
    std::size_t i = 1;
    while (i + 1 < s.size() && s[i].t < x) ++i;
    const Stop& a = s[i - 1];
    const Stop& b = s[i];
    const float w = b.t > a.t ? std::clamp((x - a.t) / (b.t - a.t), 0.0f, 1.0f) : 0.0f;
    return {a.c[0] + w * (b.c[0] - a.c[0]), a.c[1] + w * (b.c[1] - a.c[1]), a.c[2] + w * (b.c[2] - a.c[2])};
}

std::vector<Rgb> colormap_table(Colormap map, std::size_t n) {
    n = std::max<std::size_t>(n, 2);
    std::vector<Rgb> table(n);
    for (std::size_t i = 0; i < n; ++i)
        table[i] = colormap_colour(map, (static_cast<float>(i) + 0.5f) / static_cast<float>(n));
    return table;
}

}  // namespace pf::render
