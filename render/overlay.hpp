// Overlays drawn onto a finished image with the scene's camera, the same for every renderer:
// bounding box edges, axes along three box edges (from the corner nearest the viewer's lower left)
// with ticks and SI-scaled labels (nm, um, mm, m, km: a "nice" 1-2-5 step, about 5 ticks), and a
// vertical colour bar at the right (left half: the table's colour; right half: that colour at its
// alpha over the background) labelled with the range ends and middle and the value label.
// Text uses the built-in 5 x 7 bitmap font (render/bitmap_font.hpp), scaled by 1 per 400 px of
// image height, with a dark/light halo so it reads over the volume. Lines are 1 px, anti-aliased.
#pragma once

#include <string>

#include "core/data_types.hpp"
#include "render/scene.hpp"

namespace pf::render {

// Draws what scene.overlays asks for; the box is the field's (nothing box-related without a field).
void draw_overlays(Image& image, const VolumeScene& scene);

// A length in metres with an SI prefix chosen for `scale_m` (e.g. 2.5e-6 -> "2.5"), and that unit.
struct SiUnit {
    double factor = 1.0;  // metres per unit
    std::string name;     // "um"
};
SiUnit si_length_unit(double scale_m);
// 1-2-5 step giving about `target` intervals over `span`.
double nice_step(double span, int target);
// Short text of a number: up to 3 significant digits, scientific beyond 1e4 or below 1e-3.
std::string short_number(double v);

}  // namespace pf::render
