// Overlay drawing (see render/overlay.hpp).
#include "render/overlay.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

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

void draw_box_and_axes(Canvas& cv, const VolumeScene& s, const Style& st) {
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
                if (p && q) cv.line(p->x, p->y, q->x, q->y, st.faint);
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
    for (int a = 0; a < 3; ++a) {
        const Vec3 from = corner(origin), to = corner(origin ^ (1 << a));
        const double length = std::abs(hi[static_cast<std::size_t>(a)] - lo[static_cast<std::size_t>(a)]);
        const auto p = project(from), q = project(to);
        if (!p || !q || !(length > 0.0)) continue;
        cv.line(p->x, p->y, q->x, q->y, st.ink);
        const double sx = q->x - p->x, sy = q->y - p->y;
        const double slen = std::hypot(sx, sy);
        if (slen < 20.0 * st.scale) continue;  // seen end-on: no room for ticks
        // Ticks point away from the box centre on screen.
        double nx = -sy / slen, ny = sx / slen;
        if (centre2) {
            const double mx = 0.5 * (p->x + q->x) - centre2->x, my = 0.5 * (p->y + q->y) - centre2->y;
            if (nx * mx + ny * my < 0) nx = -nx, ny = -ny;
        }
        const SiUnit unit = si_length_unit(length);
        const double amin = lo[static_cast<std::size_t>(a)], amax = hi[static_cast<std::size_t>(a)];
        const double step = nice_step(length / unit.factor, std::max(2, std::min(5, static_cast<int>(slen / (40.0 * st.scale))))) * unit.factor;
        const double tick = 4.0 * st.scale;
        long widest = 0;
        for (double v = std::ceil(amin / step - 1e-9) * step; v <= amax + step * 1e-9; v += step) {
            const double f = (v - from[static_cast<std::size_t>(a)]) / (to[static_cast<std::size_t>(a)] - from[static_cast<std::size_t>(a)]);
            const double x = p->x + f * sx, y = p->y + f * sy;
            cv.line(x, y, x + nx * tick, y + ny * tick, st.ink);
            const std::string label = short_number(std::abs(v / step) < 1e-9 ? 0.0 : v / unit.factor);
            const long w = text_width(label, st.scale), h = kGlyphHeight * st.scale;
            widest = std::max(widest, w);
            const double lx = x + nx * (tick + 3 * st.scale + 0.5 * w), ly = y + ny * (tick + 3 * st.scale + 0.5 * h);
            cv.text(label, std::lround(lx - 0.5 * w), std::lround(ly - 0.5 * h), st.scale, st.ink, st.halo);
        }
        const std::string name = std::string(names[a]) + " [" + unit.name + "]";
        // Beyond the tick labels: their extent along the normal is at most their width or height.
        const double extent = std::abs(nx) * static_cast<double>(widest) + std::abs(ny) * kGlyphHeight * st.scale;
        const long w = text_width(name, st.scale);
        const double off = tick + 8.0 * st.scale + extent + 0.5 * (std::abs(nx) * w + std::abs(ny) * kGlyphHeight * st.scale);
        const double lx = p->x + 0.5 * sx + nx * off, ly = p->y + 0.5 * sy + ny * off;
        cv.text(name, std::lround(lx - 0.5 * w), std::lround(ly - 0.5 * kGlyphHeight * st.scale), st.scale, st.ink, st.halo);
    }
}

void draw_scene_colour_bar(Image& img, const VolumeScene& s, const Style& st) {
    const TransferFunction& tf = s.transfer;
    if (tf.lut.empty()) return;
    const long h = static_cast<long>(s.height), w = static_cast<long>(s.width);
    const long bar_h = std::max<long>(h / 2, 16), bar_w = std::max<long>(10 * st.scale, w / 60);
    long label_w = 0;
    for (double t : {0.0, 0.5, 1.0}) label_w = std::max(label_w, text_width(short_number(tf.denormalized(t)), st.scale));
    const long x0 = w - bar_w - label_w - 10 * st.scale, y0 = (h - bar_h) / 2;
    if (x0 < 0) return;
    draw_colour_bar(img, tf, s.overlays.value_label, s.background, x0, y0, bar_w, bar_h, TextStyle{st.ink, st.halo, st.scale}, true);
}

}  // namespace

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
    Style st;
    const bool dark = luminance(scene.background) < 0.5;
    st.ink = dark ? Rgba{0.92f, 0.92f, 0.92f, 1.0f} : Rgba{0.08f, 0.08f, 0.08f, 1.0f};
    st.halo = dark ? Rgba{0.0f, 0.0f, 0.0f, 0.8f} : Rgba{1.0f, 1.0f, 1.0f, 0.8f};
    st.faint = {st.ink[0], st.ink[1], st.ink[2], 0.45f};
    st.scale = std::max(1, static_cast<int>(image.height / 400));
    if (scene.field && (scene.overlays.bounding_box || scene.overlays.axes)) draw_box_and_axes(cv, scene, st);
    if (scene.overlays.colour_bar && scene.field) draw_scene_colour_bar(image, scene, st);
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
    std::string text = title;
    if (tf.scale == Scale::Log) text += " (log)";
    if (tf.scale == Scale::Symlog) text += " (symlog)";
    if (!text.empty()) {
        const long w = static_cast<long>(img.width);
        const long tw = text_width(text, st.scale);
        const long tx = std::clamp(x0 + bar_w / 2 - tw / 2, 2L, std::max(2L, w - tw - 2));
        cv.text(text, tx, y0 - lh - 6 * st.scale, st.scale, st.ink, st.halo);
    }
    return used;
}

}  // namespace pf::render
