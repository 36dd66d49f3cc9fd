// Overlays drawn onto a finished image with the scene's camera, the same for every renderer:
// bounding box edges, axes along three box edges (from the corner nearest the viewer's lower left)
// with ticks and SI-scaled labels (nm, um, mm, m, km: a "nice" 1-2-5 step, about 5 ticks), and a
// vertical colour bar at the right (left half: the table's colour; right half: that colour at its
// alpha over the background) labelled with the range ends and middle and the value label.
// Text uses the built-in 5 x 7 bitmap font (render/bitmap_font.hpp), scaled by 1 per 400 px of
// image height, with a dark/light halo so it reads over the volume. Lines are 1 px, anti-aliased.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/data_types.hpp"
#include "render/scene.hpp"

namespace pf::render {

// Draws what scene.overlays asks for; the box is the field's (nothing box-related without a field).
void draw_overlays(Image& image, const VolumeScene& scene);

// Where the overlays go, in pixels (x right, y down): what draw_overlays draws, so that the camera
// can make room for them before rendering and tests can check that nothing clips or overlaps.
struct PixelRect {
    long x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // [x0, x1) x [y0, y1)
};
struct OverlayLine {
    double x0, y0, x1, y1;
    bool faint;  // box edges (faint) or axes and ticks
};
struct OverlayText {
    std::string text;
    long x, y;  // top left
};
struct OverlayLayout {
    int scale = 1;  // font pixels per glyph pixel
    std::vector<OverlayLine> lines;  // box, axes, ticks
    std::vector<OverlayText> texts;  // tick labels, axis names
    bool colour_bar = false;
    long bar_x = 0, bar_y = 0, bar_w = 0, bar_h = 0;
    PixelRect bar_region;  // the bar with its labels and title, halos included
};
OverlayLayout layout_overlays(const VolumeScene& scene);
PixelRect text_rect(const OverlayText& text, int scale);  // halo included
// The pixels the box, axes and their labels touch; nullopt when there are none.
std::optional<PixelRect> box_and_axes_extent(const OverlayLayout& layout);
// The part of the image the box and axes may use: inside a small margin, left of the colour bar.
PixelRect overlay_free_area(const VolumeScene& scene, const OverlayLayout& layout);
// Pans the camera (and, with may_zoom, steps it back) until the box, axes and labels lie in the
// free area: no label clipped at the border, none over the colour bar, for any box aspect and
// view. Call before rendering. It steps back at most to 1.6 times the distance it started from
// (beyond that the box would be a thumbnail); false when that or 60 steps did not make room
// (a fixed distance; images under 160 x 120 are not refitted): draw_overlays then moves the
// labels inside the image.
bool fit_camera_to_overlays(VolumeScene& scene, bool may_zoom);

// 2D drawing primitives the overlays use, for other image makers (the Slice node).
struct TextStyle {
    Rgba ink{0.92f, 0.92f, 0.92f, 1.0f};
    Rgba halo{0.0f, 0.0f, 0.0f, 0.8f};
    int scale = 1;  // glyph pixels per font pixel
};
TextStyle text_style_for(const Rgba& background, std::size_t image_height);
void draw_line(Image& image, double x0, double y0, double x1, double y1, const Rgba& colour);
void fill_rect(Image& image, long x0, long y0, long x1, long y1, const Rgba& colour);
void draw_text(Image& image, const std::string& text, long x, long y, const TextStyle& style);  // top left
long text_width(const std::string& text, int scale);
// Vertical colour bar with its top left at (x, y): left half the colours, right half at their alpha
// over `background` (with_alpha; else the full width is colour), labels at both ends and the middle
// to the right of the bar, `title` above it. Returns the width used including labels.
long draw_colour_bar(Image& image, const TransferFunction& tf, const std::string& title, const Rgba& background,
                     long x, long y, long bar_width, long bar_height, const TextStyle& style, bool with_alpha);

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
