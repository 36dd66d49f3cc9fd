// Overlay drawing (see render/overlay.hpp).
#include "render/overlay.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "render/bitmap_font.hpp"

namespace pf::render {
namespace {

struct Canvas {
    Image& img;
    void blend(long x, long y, const Rgba& c, float coverage) {
        if (x < 0 || y < 0 || x >= static_cast<long>(img.width) || y >= static_cast<long>(img.height)) return;
        const float a = std::clamp(c[3] * coverage, 0.0f, 1.0f);
        std::uint8_t* p = &img.rgba[(static_cast<std::size_t>(y) * img.width + static_cast<std::size_t>(x)) * 4];
        for (std::size_t ch = 0; ch < 3; ++ch)
            p[ch] = static_cast<std::uint8_t>(std::nearbyint(a * c[ch] * 255.0f + (1.0f - a) * static_cast<float>(p[ch])));
        p[3] = static_cast<std::uint8_t>(std::nearbyint(a * 255.0f + (1.0f - a) * static_cast<float>(p[3])));
    }
    // Anti-aliased line (Wu-style: coverage split between the two nearest pixels across the line).
    void line(double x0, double y0, double x1, double y1, const Rgba& c) {
        const double dx = x1 - x0, dy = y1 - y0;
        const double len = std::max(std::abs(dx), std::abs(dy));
        if (!(len < 1e6)) return;  // off-screen projections of points near the eye plane
        const int n = std::max(1, static_cast<int>(std::ceil(len)));
        const bool steep = std::abs(dy) > std::abs(dx);
        for (int i = 0; i <= n; ++i) {
            const double t = static_cast<double>(i) / n;
            const double x = x0 + t * dx - 0.5, y = y0 + t * dy - 0.5;  // pixel centres at +0.5
            if (steep) {
                const double fx = std::floor(x);
                blend(static_cast<long>(fx), std::lround(y), c, static_cast<float>(1.0 - (x - fx)));
                blend(static_cast<long>(fx) + 1, std::lround(y), c, static_cast<float>(x - fx));
            } else {
                const double fy = std::floor(y);
                blend(std::lround(x), static_cast<long>(fy), c, static_cast<float>(1.0 - (y - fy)));
                blend(std::lround(x), static_cast<long>(fy) + 1, c, static_cast<float>(y - fy));
            }
        }
    }
    void rect(long x0, long y0, long x1, long y1, const Rgba& c) {
        for (long y = y0; y < y1; ++y)
            for (long x = x0; x < x1; ++x) blend(x, y, c, 1.0f);
    }
    void glyphs(const std::string& s, long x, long y, int scale, const Rgba& c) {
        for (char ch : s) {
            const auto rows = glyph_rows(ch);
            for (int r = 0; r < kGlyphHeight; ++r)
                for (int b = 0; b < kGlyphWidth; ++b)
                    if (rows[static_cast<std::size_t>(r)] & (1u << (4 - b)))
                        rect(x + b * scale, y + r * scale, x + (b + 1) * scale, y + (r + 1) * scale, c);
            x += kGlyphAdvance * scale;
        }
    }
    // Text with a one-pixel halo; (x, y) is the top left corner.
    void text(const std::string& s, long x, long y, int scale, const Rgba& ink, const Rgba& halo) {
        for (int oy = -1; oy <= 1; ++oy)
            for (int ox = -1; ox <= 1; ++ox)
                if (ox || oy) glyphs(s, x + ox, y + oy, scale, halo);
        glyphs(s, x, y, scale, ink);
    }
};


double luminance(const Rgba& c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; }

Vec3 lerp3(const Vec3& a, const Vec3& b, double t) {
    return {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
}

struct Style {
    Rgba ink, halo, faint;
    int scale = 1;
};

Style style_for(const VolumeScene& scene) {
    Style st;
    const bool dark = luminance(scene.background) < 0.5;
    st.ink = dark ? Rgba{0.92f, 0.92f, 0.92f, 1.0f} : Rgba{0.08f, 0.08f, 0.08f, 1.0f};
    st.halo = dark ? Rgba{0.0f, 0.0f, 0.0f, 0.8f} : Rgba{1.0f, 1.0f, 1.0f, 0.8f};
    st.faint = {st.ink[0], st.ink[1], st.ink[2], 0.45f};
    st.scale = std::max(1, static_cast<int>(scene.height / 400));
    return st;
}

void layout_box_and_axes(const VolumeScene& s, int scale, OverlayLayout& out) {
    Vec3 lo, hi;
    field_box(s.field->grid(), lo, hi);
    if (s.overlays.custom_box) lo = s.overlays.box_min, hi = s.overlays.box_max;
    auto corner = [&](int c) { return Vec3{c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]}; };
    auto project = [&](const Vec3& p) { return project_to_pixel(s.camera, s.width, s.height, p); };
    if (s.overlays.bounding_box) {
        for (int c = 0; c < 8; ++c)
            for (int a = 0; a < 3; ++a) {
                if (c & (1 << a)) continue;
                const auto p = project(corner(c)), q = project(corner(c | (1 << a)));
                if (p && q) out.lines.push_back({p->x, p->y, q->x, q->y, true});
            }
    }
    if (!s.overlays.axes) return;
    // The origin corner: the one that projects lowest-left on screen (ties: nearest).
    int origin = 0;
    double best = -1e300;
    for (int c = 0; c < 8; ++c) {
        const auto p = project(corner(c));
        if (!p) continue;
        const double score = p->y - p->x;
        if (score > best) best = score, origin = c;
    }
    const auto centre2 = project(lerp3(lo, hi, 0.5));
    const char* names[3] = {"x", "y", "z"};
    const long glyph_h = kGlyphHeight * scale;
    for (int a = 0; a < 3; ++a) {
        const auto ax = static_cast<std::size_t>(a);
        const Vec3 from = corner(origin), to = corner(origin ^ (1 << a));
        const double length = std::abs(hi[ax] - lo[ax]);
        const auto p = project(from), q = project(to);
        if (!p || !q || !(length > 0.0)) continue;
        out.lines.push_back({p->x, p->y, q->x, q->y, false});
        const double sx = q->x - p->x, sy = q->y - p->y;
        const double slen = std::hypot(sx, sy);
        if (slen < 20.0 * scale) continue;  // seen end-on: no room for ticks
        // Ticks point away from the box centre on screen.
        double nx = -sy / slen, ny = sx / slen;
        if (centre2) {
            const double mx = 0.5 * (p->x + q->x) - centre2->x, my = 0.5 * (p->y + q->y) - centre2->y;
            if (nx * mx + ny * my < 0) nx = -nx, ny = -ny;
        }
        const SiUnit unit = si_length_unit(length);
        const double step = nice_step(length / unit.factor, std::max(2, std::min(5, static_cast<int>(slen / (40.0 * scale))))) * unit.factor;
        const double tick = 4.0 * scale;
        long widest = 0;
        for (double v = std::ceil(lo[ax] / step - 1e-9) * step; v <= hi[ax] + step * 1e-9; v += step) {
            const double f = (v - from[ax]) / (to[ax] - from[ax]);
            const double x = p->x + f * sx, y = p->y + f * sy;
            out.lines.push_back({x, y, x + nx * tick, y + ny * tick, false});
            const std::string label = short_number(std::abs(v / step) < 1e-9 ? 0.0 : v / unit.factor);
            const long w = text_width(label, scale);
            widest = std::max(widest, w);
            const double lx = x + nx * (tick + 3 * scale + 0.5 * w), ly = y + ny * (tick + 3 * scale + 0.5 * glyph_h);
            const OverlayText t{label, std::lround(lx - 0.5 * w), std::lround(ly - 0.5 * glyph_h)};
            // Two axes meet at the origin corner: a tick label over another label is left out.
            const PixelRect r = text_rect(t, scale);
            const bool clashes = std::any_of(out.texts.begin(), out.texts.end(), [&](const OverlayText& o) {
                const PixelRect other = text_rect(o, scale);
                return r.x0 < other.x1 && other.x0 < r.x1 && r.y0 < other.y1 && other.y0 < r.y1;
            });
            if (!clashes) out.texts.push_back(t);
        }
        const std::string name = std::string(names[a]) + " [" + unit.name + "]";
        // Beyond the tick labels: their extent along the normal is at most their width or height.
        const double extent = std::abs(nx) * static_cast<double>(widest) + std::abs(ny) * glyph_h;
        const long w = text_width(name, scale);
        const double off = tick + 8.0 * scale + extent + 0.5 * (std::abs(nx) * w + std::abs(ny) * glyph_h);
        const double lx = p->x + 0.5 * sx + nx * off, ly = p->y + 0.5 * sy + ny * off;
        out.texts.push_back({name, std::lround(lx - 0.5 * w), std::lround(ly - 0.5 * glyph_h)});
    }
}

std::string colour_bar_title(const TransferFunction& tf, const std::string& title) {
    std::string text = title;
    if (tf.scale == Scale::Log) text += " (log)";
    if (tf.scale == Scale::Symlog) text += " (symlog)";
    return text;
}

// Where draw_colour_bar puts the title: centred over the bar, kept inside the image.
long colour_bar_title_x(long image_width, long x0, long bar_w, long title_w) {
    return std::clamp(x0 + bar_w / 2 - title_w / 2, 2L, std::max(2L, image_width - title_w - 2));
}

void layout_colour_bar(const VolumeScene& s, int scale, OverlayLayout& out) {
    const TransferFunction& tf = s.transfer;
    if (tf.lut.empty()) return;
    const long h = static_cast<long>(s.height), w = static_cast<long>(s.width);
    const long bar_h = std::max<long>(h / 2, 16), bar_w = std::max<long>(10 * scale, w / 60);
    long label_w = 0;
    for (double t : {0.0, 0.5, 1.0}) label_w = std::max(label_w, text_width(short_number(tf.denormalized(t)), scale));
    const long x0 = w - bar_w - label_w - 10 * scale, y0 = (h - bar_h) / 2;
    if (x0 < 0) return;
    out.colour_bar = true;
    out.bar_x = x0, out.bar_y = y0, out.bar_w = bar_w, out.bar_h = bar_h;
    const long lh = kGlyphHeight * scale;
    const std::string title = colour_bar_title(tf, s.overlays.value_label);
    const long tw = text_width(title, scale);
    const long tx = title.empty() ? x0 : colour_bar_title_x(w, x0, bar_w, tw);
    // Everything of the bar: the bar, its labels to the right, the title above, their halos.
    out.bar_region = {std::min(x0, tx) - 1, y0 - (title.empty() ? lh / 2 : lh + 6 * scale) - 1,
                      std::max(x0 + bar_w + 5 * scale + label_w, tx + tw) + 1, y0 + bar_h + lh / 2 + 2};
}

}  // namespace

PixelRect text_rect(const OverlayText& t, int scale) {
    return {t.x - 1, t.y - 1, t.x + text_width(t.text, scale) + 1, t.y + kGlyphHeight * scale + 1};
}

OverlayLayout layout_overlays(const VolumeScene& scene) {
    OverlayLayout out;
    out.scale = std::max(1, static_cast<int>(scene.height / 400));
    if (!scene.field) return out;
    if (scene.overlays.bounding_box || scene.overlays.axes) layout_box_and_axes(scene, out.scale, out);
    if (scene.overlays.colour_bar) layout_colour_bar(scene, out.scale, out);
    return out;
}

std::optional<PixelRect> box_and_axes_extent(const OverlayLayout& layout) {
    if (layout.lines.empty() && layout.texts.empty()) return std::nullopt;
    PixelRect r{std::numeric_limits<long>::max(), std::numeric_limits<long>::max(), std::numeric_limits<long>::min(),
                std::numeric_limits<long>::min()};
    auto grow = [&](long x0, long y0, long x1, long y1) {
        r.x0 = std::min(r.x0, x0), r.y0 = std::min(r.y0, y0), r.x1 = std::max(r.x1, x1), r.y1 = std::max(r.y1, y1);
    };
    for (const auto& l : layout.lines) {
        if (!(std::abs(l.x0) < 1e6 && std::abs(l.y0) < 1e6 && std::abs(l.x1) < 1e6 && std::abs(l.y1) < 1e6)) continue;
        // A 1 px anti-aliased line touches the pixels either side of its centre.
        grow(static_cast<long>(std::floor(std::min(l.x0, l.x1) - 1.0)), static_cast<long>(std::floor(std::min(l.y0, l.y1) - 1.0)),
             static_cast<long>(std::ceil(std::max(l.x0, l.x1) + 1.0)), static_cast<long>(std::ceil(std::max(l.y0, l.y1) + 1.0)));
    }
    for (const auto& t : layout.texts) {
        const PixelRect tr = text_rect(t, layout.scale);
        grow(tr.x0, tr.y0, tr.x1, tr.y1);
    }
    return r;
}

PixelRect overlay_free_area(const VolumeScene& scene, const OverlayLayout& layout) {
    const long m = 2 + layout.scale;
    const long w = static_cast<long>(scene.width), h = static_cast<long>(scene.height);
    const long right = layout.colour_bar ? layout.bar_region.x0 - 4 * layout.scale : w - m;
    return {m, m, std::max(m + 1, right), h - m};
}

bool fit_camera_to_overlays(VolumeScene& scene, bool may_zoom) {
    if (!scene.field) return true;
    // A thumbnail keeps its full-size volume: there the labels would take most of the picture.
    if (scene.width < 160 || scene.height < 120) return false;
    const double fov = scene.camera.fov_y_deg * 3.14159265358979323846 / 180.0;
    auto distance_of = [](const Camera& c) {
        return std::sqrt((c.target[0] - c.eye[0]) * (c.target[0] - c.eye[0]) + (c.target[1] - c.eye[1]) * (c.target[1] - c.eye[1]) +
                         (c.target[2] - c.eye[2]) * (c.target[2] - c.eye[2]));
    };
    // Stepping back further would leave a thumbnail (labels as large as the image): stop there.
    const double farthest = 1.6 * distance_of(scene.camera);
    for (int iteration = 0; iteration < 60; ++iteration) {
        const OverlayLayout layout = layout_overlays(scene);
        const auto used = box_and_axes_extent(layout);
        if (!used) return true;
        const PixelRect free = overlay_free_area(scene, layout);
        if (used->x0 >= free.x0 && used->y0 >= free.y0 && used->x1 <= free.x1 && used->y1 <= free.y1) return true;
        Camera& cam = scene.camera;
        const CameraFrame frame = camera_frame(cam);
        double dist = distance_of(cam);
        const double uw = static_cast<double>(used->x1 - used->x0), uh = static_cast<double>(used->y1 - used->y0);
        const double fw = static_cast<double>(free.x1 - free.x0), fh = static_cast<double>(free.y1 - free.y0);
        if (may_zoom && (uw > fw || uh > fh) && dist < farthest) {
            // The box shrinks as 1/distance, the labels keep their size: step out a little at a time.
            const double grow = std::clamp(std::max(uw / fw, uh / fh), 1.02, 1.5);
            const double moved = std::min(dist * (grow - 1.0), farthest - dist);
            for (std::size_t a = 0; a < 3; ++a) cam.eye[a] -= frame.forward[a] * moved;
            cam.near_m = std::max(cam.near_m + moved, (dist + moved) * 1e-3);
            cam.far_m += moved;
            dist += moved;
        }
        // Pan so the overlays' extent is centred in the free area (pixels -> metres at the target).
        const double metres_per_pixel = 2.0 * dist * std::tan(0.5 * fov) / static_cast<double>(scene.height);
        const double dx = 0.5 * (free.x0 + free.x1) - 0.5 * (used->x0 + used->x1);
        const double dy = 0.5 * (free.y0 + free.y1) - 0.5 * (used->y0 + used->y1);
        for (std::size_t a = 0; a < 3; ++a) {
            const double shift = -dx * metres_per_pixel * frame.right[a] + dy * metres_per_pixel * frame.up[a];
            cam.eye[a] += shift;
            cam.target[a] += shift;
        }
    }
    return false;
}

SiUnit si_length_unit(double scale_m) {
    struct P {
        double f;
        const char* n;
    };
    constexpr P prefixes[] = {{1e3, "km"}, {1.0, "m"}, {1e-3, "mm"}, {1e-6, "um"}, {1e-9, "nm"}, {1e-12, "pm"}};
    for (const P& p : prefixes)
        if (std::abs(scale_m) >= p.f) return {p.f, p.n};
    return {1e-12, "pm"};
}

double nice_step(double span, int target) {
    if (!(span > 0.0) || !std::isfinite(span)) return 1.0;
    const double raw = span / std::max(target, 1);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double r = raw / mag;
    const double m = r < 1.5 ? 1.0 : r < 3.5 ? 2.0 : r < 7.5 ? 5.0 : 10.0;
    return m * mag;
}

std::string short_number(double v) {
    char buf[32];
    const double a = std::abs(v);
    if (v == 0.0) return "0";
    if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
    if (a >= 1e4 || a < 1e-3) std::snprintf(buf, sizeof buf, "%.2e", v);
    else std::snprintf(buf, sizeof buf, "%.3g", v);
    std::string s = buf;
    // 1.50e+06 -> 1.5e6: shorter labels.
    const auto e = s.find('e');
    if (e != std::string::npos) {
        std::string mant = s.substr(0, e), ex = s.substr(e + 1);
        if (mant.find('.') != std::string::npos) {
            while (mant.back() == '0') mant.pop_back();
            if (mant.back() == '.') mant.pop_back();
        }
        const bool neg = ex[0] == '-';
        ex = ex.substr(1);
        while (ex.size() > 1 && ex[0] == '0') ex.erase(0, 1);
        s = mant + "e" + (neg ? "-" : "") + ex;
    }
    return s;
}

void draw_overlays(Image& image, const VolumeScene& scene) {
    if (image.width == 0 || image.height == 0) return;
    Canvas cv{image};
    const Style st = style_for(scene);
    const OverlayLayout layout = layout_overlays(scene);
    for (const auto& l : layout.lines) cv.line(l.x0, l.y0, l.x1, l.y1, l.faint ? st.faint : st.ink);
    const long w = static_cast<long>(image.width), h = static_cast<long>(image.height);
    for (const auto& t : layout.texts) {
        // Last resort when fit_camera_to_overlays could not make room (a fixed distance, a tiny
        // image): a label moved inside the image reads, a clipped one does not.
        const long tw = text_width(t.text, layout.scale), th = kGlyphHeight * layout.scale;
        const long x = std::clamp(t.x, 2L, std::max(2L, w - tw - 2)), y = std::clamp(t.y, 2L, std::max(2L, h - th - 2));
        cv.text(t.text, x, y, layout.scale, st.ink, st.halo);
    }
    if (layout.colour_bar)
        draw_colour_bar(image, scene.transfer, scene.overlays.value_label, scene.background, layout.bar_x, layout.bar_y,
                        layout.bar_w, layout.bar_h, TextStyle{st.ink, st.halo, st.scale}, true);
}

}  // namespace pf::render

namespace pf::render {

long text_width(const std::string& s, int scale) {
    return s.empty() ? 0 : static_cast<long>(s.size()) * kGlyphAdvance * scale - scale;
}

TextStyle text_style_for(const Rgba& background, std::size_t image_height) {
    TextStyle t;
    if (luminance(background) >= 0.5) t.ink = {0.08f, 0.08f, 0.08f, 1.0f}, t.halo = {1.0f, 1.0f, 1.0f, 0.8f};
    t.scale = std::max(1, static_cast<int>(image_height / 400));
    return t;
}

void draw_line(Image& image, double x0, double y0, double x1, double y1, const Rgba& colour) {
    Canvas{image}.line(x0, y0, x1, y1, colour);
}

void fill_rect(Image& image, long x0, long y0, long x1, long y1, const Rgba& colour) {
    Canvas{image}.rect(x0, y0, x1, y1, colour);
}

void draw_text(Image& image, const std::string& text, long x, long y, const TextStyle& style) {
    Canvas{image}.text(text, x, y, style.scale, style.ink, style.halo);
}

long draw_colour_bar(Image& img, const TransferFunction& tf, const std::string& title, const Rgba& bg, long x0, long y0,
                     long bar_w, long bar_h, const TextStyle& st, bool with_alpha) {
    if (tf.lut.empty() || bar_h < 2) return 0;
    Canvas cv{img};
    const long split = with_alpha ? bar_w / 2 : bar_w;
    for (long y = 0; y < bar_h; ++y) {
        const float t = 1.0f - (static_cast<float>(y) + 0.5f) / static_cast<float>(bar_h);
        const Rgba c = tf.lookup_normalized(t);
        cv.rect(x0, y0 + y, x0 + split, y0 + y + 1, {c[0], c[1], c[2], 1.0f});
        if (!with_alpha) continue;
        const Rgba over{c[3] * c[0] + (1 - c[3]) * bg[0], c[3] * c[1] + (1 - c[3]) * bg[1], c[3] * c[2] + (1 - c[3]) * bg[2], 1.0f};
        cv.rect(x0 + split, y0 + y, x0 + bar_w, y0 + y + 1, over);
    }
    const Rgba faint{st.ink[0], st.ink[1], st.ink[2], 0.45f};
    cv.line(x0 - 0.5, y0 - 0.5, x0 + bar_w + 0.5, y0 - 0.5, faint);
    cv.line(x0 - 0.5, y0 + bar_h + 0.5, x0 + bar_w + 0.5, y0 + bar_h + 0.5, faint);
    const long lh = kGlyphHeight * st.scale;
    const long ys[3] = {y0, y0 + bar_h / 2, y0 + bar_h};
    const double ts[3] = {1.0, 0.5, 0.0};
    long used = bar_w;
    for (std::size_t i = 0; i < 3; ++i) {
        const std::string label = short_number(tf.denormalized(ts[i]));
        cv.text(label, x0 + bar_w + 5 * st.scale, ys[i] - lh / 2, st.scale, st.ink, st.halo);
        used = std::max(used, bar_w + 5 * st.scale + text_width(label, st.scale));
    }
    const std::string text = colour_bar_title(tf, title);
    if (!text.empty()) {
        const long tx = colour_bar_title_x(static_cast<long>(img.width), x0, bar_w, text_width(text, st.scale));
        cv.text(text, tx, y0 - lh - 6 * st.scale, st.scale, st.ink, st.halo);
    }
    return used;
}

}  // namespace pf::render
