// Slice: an axis-aligned 2D slice of a scalar field as an image with a colormap, axes with
// SI-scaled ticks and a colour bar — the view physicists look at most. Colours use the same
// defaults from the data as VolumeRender (robust range, diverging map for both signs, log/symlog
// for many decades), computed over the one or two planes shown (read = plane, the default: the
// input is asked for only those, so a reader reads one plane) or over the whole field (read =
// field: slices at different positions share one scale).
// Orientation: axis z shows x to the right and y up; axis y shows x right, z up; axis x shows y
// right, z up (the highest coordinate at the top row). Each sample is a square of
// pixels_per_sample pixels (nearest: the cells are shown as they are, no smoothing); a position
// between two sample planes interpolates linearly between them. NaN samples are drawn mid grey.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "core/node_type.hpp"
#include "kernels/volume/volume_defaults.hpp"
#include "nodes/common/colour_params.hpp"
#include "render/overlay.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kImage = "image";
constexpr const char* kRangeLoOut = "value_lo";
constexpr const char* kRangeHiOut = "value_hi";
constexpr const char* kPositionOut = "position_used";
constexpr const char* kAxis = "axis";
constexpr const char* kWhere = "where";
constexpr const char* kPosition = "position";
constexpr const char* kIndex = "index";
constexpr const char* kMiddle = "middle";
constexpr const char* kPixels = "pixels_per_sample";
constexpr const char* kBackground = "background";
constexpr const char* kAnnotate = "overlays";  // formerly "annotate", as VolumeRender calls it
constexpr const char* kRead = "read";
constexpr const char* kPlane = "plane";
constexpr const char* kWholeField = "field";
// read: whether only the plane is read (true) or the whole field.
const Choices<bool> kReadsPlane{{kPlane, true}, {kWholeField, false}};
const Choices<std::size_t> kAxes{{"x", 0}, {"y", 1}, {"z", 2}};
enum class Where { Middle, Position, Index };
const Choices<Where> kWheres{{kMiddle, Where::Middle}, {kPosition, Where::Position}, {kIndex, Where::Index}};

void request_inputs(ComputeContext& ctx);

NodeDecl declare() {
    NodeDecl d;
    d.type = "Slice";
    d.label = "Slice";
    d.category = "Rendering";
    d.doc = "An axis-aligned 2D slice of a scalar field as a colour-mapped image with axes and a colour bar.";
    d.inputs = {port(kField, ValueType::ScalarField3D, "the field to slice")};
    d.outputs = {
        port(kImage, ValueType::Image, "RGBA8 image, top row first"),
        port(kRangeLoOut, ValueType::Number, "lower end of the value range used (field's unit)"),
        port(kRangeHiOut, ValueType::Number, "upper end of the value range used (field's unit)"),
        port(kPositionOut, ValueType::Number, "coordinate of the slice along the axis (m)", "m"),
    };
    d.params = {
        enum_param(kAxis, "z", kAxes, "axis normal to the slice (z: the x-y plane)"),
        enum_param(kWhere, kMiddle, kWheres,
                   "where along the axis: the middle of the box, at position (m), or at sample index"),
        number_param(kPosition, 0.0, std::nullopt, std::nullopt, "m", "coordinate along the axis (where = position)"),
        integer_param(kIndex, 0, 0, std::nullopt, "sample index along the axis (where = index)"),
        integer_param(kPixels, 0, 0, 64, "pixels per sample side; 0 = the most that keeps the longer side <= 1024 px (at least 1)"),
        vec3_param(kBackground, {0.0, 0.0, 0.0}, 0.0, 1.0, "", "margin colour (r, g, b in 0..1)"),
        formerly(bool_param(kAnnotate, true, "draw the axes with SI-scaled ticks and the colour bar"), "annotate"),
        enum_param(kRead, kPlane, kReadsPlane,
                   "plane: ask the input for only the one or two sample planes the slice needs (a reader reads only "
                   "them; auto colours come from the slice); field: the whole field (auto colours from all of it, "
                   "one scale for slices at any position)"),
    };
    for (auto& p : node::colour_params()) d.params.push_back(std::move(p));
    d.request_inputs = request_inputs;
    return d;
}

std::size_t normal_axis(const ComputeContext& ctx) {
    return ctx.choice(kAxis, kAxes);
}

// The plane as a fractional sample index along the axis of the whole field's grid `g`.
double plane_index(const ComputeContext& ctx, const Grid3& g, std::size_t axis) {
    const std::string& axis_name = ctx.string(kAxis);
    const std::size_t n = g.dims[axis];
    double f = 0.5 * static_cast<double>(n - 1);
    const Where where = ctx.choice(kWhere, kWheres);
    if (where == Where::Index) {
        const auto i = ctx.integer(kIndex);
        if (static_cast<std::size_t>(i) >= n)
            throw ctx.error(ErrorCode::BadParameter, kIndex,
                            "index " + std::to_string(i) + " is outside 0.." + std::to_string(n - 1) + " on axis " + axis_name);
        f = static_cast<double>(i);
    } else if (where == Where::Position) {
        const double p = ctx.number(kPosition);
        f = (p - g.origin[axis]) / g.spacing[axis];
        if (!(f >= -1e-9 && f <= static_cast<double>(n - 1) + 1e-9))
            throw ctx.error(ErrorCode::BadParameter, kPosition,
                            "position " + plain_to_string(p) + " m is outside the field's box on axis " + axis_name + ": [" +
                                plain_to_string(g.origin[axis]) + ", " +
                                plain_to_string(g.origin[axis] + static_cast<double>(n - 1) * g.spacing[axis]) + "] m");
        f = std::clamp(f, 0.0, static_cast<double>(n - 1));
    }
    return f;
}

// Only the planes around the slice's position, the whole of them (read = plane).
void request_inputs(ComputeContext& ctx) {
    const FieldInfo* whole = ctx.input_info(kField);
    if (!whole || whole->grid.size() == 0 || !ctx.choice(kRead, kReadsPlane)) return;
    const std::size_t axis = normal_axis(ctx);
    const double p = whole->grid.origin[axis] + plane_index(ctx, whole->grid, axis) * whole->grid.spacing[axis];
    FieldRequest r;
    r.box.lo[axis] = r.box.hi[axis] = p;  // the neighbours interpolated between: floor and ceil
    ctx.request_input(kField, r);
}

void compute(ComputeContext& ctx) {
    auto field = ctx.input<ScalarField3D>(kField);
    const Grid3& g = field->grid();
    if (g.size() == 0) throw ctx.error(ErrorCode::BadInput, kField, "the field has no samples");
    const std::size_t axis = normal_axis(ctx);
    const std::size_t ha = axis == 0 ? 1 : 0;  // horizontal image axis
    const std::size_t va = axis == 2 ? 1 : 2;  // vertical image axis
    // The position refers to the whole field (its information); what arrived may be only the
    // planes around it (the request pass), so the plane is found in it by position.
    const FieldInfo* whole_info = ctx.input_info(kField);
    const Grid3& whole = whole_info && whole_info->grid.size() ? whole_info->grid : g;
    const double at = whole.origin[axis] + plane_index(ctx, whole, axis) * whole.spacing[axis];
    const std::size_t n = g.dims[axis];
    const double f = n > 1 ? std::clamp((at - g.origin[axis]) / g.spacing[axis], 0.0, static_cast<double>(n - 1)) : 0.0;
    const auto i0 = std::min(static_cast<std::size_t>(std::floor(f + 1e-9)), n - 1);
    const std::size_t i1 = std::min(i0 + 1, n - 1);
    const double w = std::max(0.0, f - static_cast<double>(i0));

    // Auto colours from the planes shown (read = plane), so that they do not depend on how much of
    // the field the upstream node gave; or from all of it (read = field: one scale everywhere).
    std::shared_ptr<const ScalarField3D> colour_source = field;
    if (ctx.choice(kRead, kReadsPlane)) {
        FieldRequest planes;
        planes.box.lo[axis] = planes.box.hi[axis] = at;
        colour_source = restrict_field(field, select_samples(g, planes));
    }
    const render::TransferSpec spec = node::colour_spec(ctx, *colour_source);
    const render::TransferFunction tf = render::build_transfer_function(spec);
    const std::size_t nh = g.dims[ha], nv = g.dims[va];
    std::size_t pps = static_cast<std::size_t>(ctx.integer(kPixels));
    if (pps == 0) pps = std::max<std::size_t>(1, 1024 / std::max(nh, nv));
    if (nh * pps > 16384 || nv * pps > 16384)
        throw ctx.error(ErrorCode::TooLarge, kPixels,
                        "the image would be " + std::to_string(nh * pps) + " x " + std::to_string(nv * pps) + " px (limit 16384)",
                        {}, "lower pixels_per_sample");

    const bool annotate = ctx.boolean(kAnnotate);
    const Vec3 bgv = ctx.vec3(kBackground);
    const render::Rgba bg{static_cast<float>(bgv[0]), static_cast<float>(bgv[1]), static_cast<float>(bgv[2]), 1.0f};
    const std::size_t plot_w = nh * pps, plot_h = nv * pps;
    render::TextStyle style = render::text_style_for(bg, std::max<std::size_t>(plot_h, 400));
    const long s = style.scale;
    const long left = annotate ? 60 * s : 0, bottom = annotate ? 34 * s : 0, top = annotate ? 24 * s : 0,
               right = annotate ? 110 * s : 0;
    auto img = std::make_shared<Image>();
    img->width = plot_w + static_cast<std::size_t>(left + right);
    img->height = plot_h + static_cast<std::size_t>(top + bottom);
    img->rgba.assign(img->width * img->height * 4, 0);
    render::fill_rect(*img, 0, 0, static_cast<long>(img->width), static_cast<long>(img->height), bg);

    auto sample = [&](std::size_t h, std::size_t v) {
        std::size_t a[3], b[3];
        a[axis] = i0, b[axis] = i1;
        a[ha] = b[ha] = h;
        a[va] = b[va] = v;
        const double x0 = field->value(a[0], a[1], a[2]);
        return w > 0.0 ? x0 + w * (field->value(b[0], b[1], b[2]) - x0) : x0;
    };
    for (std::size_t v = 0; v < nv; ++v) {
        const std::size_t row0 = static_cast<std::size_t>(top) + (nv - 1 - v) * pps;
        for (std::size_t h = 0; h < nh; ++h) {
            const double x = sample(h, v);
            const render::Rgba c = std::isnan(x) ? render::Rgba{0.5f, 0.5f, 0.5f, 1.0f} : tf.lookup(x);
            std::uint8_t px[3];
            for (std::size_t ch = 0; ch < 3; ++ch)
                px[ch] = static_cast<std::uint8_t>(std::nearbyint(std::clamp(c[ch], 0.0f, 1.0f) * 255.0f));
            for (std::size_t r = 0; r < pps; ++r) {
                std::uint8_t* out = &img->rgba[((row0 + r) * img->width + static_cast<std::size_t>(left) + h * pps) * 4];
                for (std::size_t q = 0; q < pps; ++q, out += 4) out[0] = px[0], out[1] = px[1], out[2] = px[2], out[3] = 255;
            }
        }
        ctx.check_cancelled();
    }

    const double position = at;
    if (annotate) {
        const char* names = "xyz";
        auto axis_ticks = [&](std::size_t a, bool horizontal) {
            const double lo = g.origin[a], len = static_cast<double>(g.dims[a] - 1) * g.spacing[a];
            const render::SiUnit unit = render::si_length_unit(len > 0 ? len : g.spacing[a]);
            const double step = render::nice_step(len / unit.factor, 5) * unit.factor;
            const double px_per_m = static_cast<double>(pps) / g.spacing[a];
            for (double val = std::ceil(lo / step - 1e-9) * step; len > 0 && val <= lo + len + 1e-9 * step; val += step) {
                const double off = (val - lo) * px_per_m + 0.5 * static_cast<double>(pps);  // sample centres
                const std::string label = render::short_number(std::abs(val / step) < 1e-9 ? 0.0 : val / unit.factor);
                if (horizontal) {
                    const double x = static_cast<double>(left) + off, y = static_cast<double>(top + static_cast<long>(plot_h));
                    render::draw_line(*img, x, y, x, y + 4.0 * s, style.ink);
                    render::draw_text(*img, label, std::lround(x) - render::text_width(label, s) / 2, std::lround(y) + 6 * s, style);
                } else {
                    const double y = static_cast<double>(top + static_cast<long>(plot_h)) - off, x = static_cast<double>(left);
                    render::draw_line(*img, x - 4.0 * s, y, x, y, style.ink);
                    render::draw_text(*img, label, left - 6 * s - render::text_width(label, s), std::lround(y) - 3 * s, style);
                }
            }
            const std::string name = std::string(1, names[a]) + " [" + unit.name + "]";
            if (horizontal)
                render::draw_text(*img, name, left + static_cast<long>(plot_w) / 2 - render::text_width(name, s) / 2,
                                  top + static_cast<long>(plot_h) + 20 * s, style);
            else
                render::draw_text(*img, name, 2 * s, top - 14 * s, style);
        };
        axis_ticks(ha, true);
        axis_ticks(va, false);
        const render::SiUnit pu = render::si_length_unit(std::max(static_cast<double>(whole.dims[axis]) - 1.0, 1.0) * whole.spacing[axis]);
        const std::string title = std::string(1, names[axis]) + " = " + render::short_number(position / pu.factor) + " " + pu.name;
        render::draw_text(*img, title, left + static_cast<long>(plot_w) / 2 - render::text_width(title, s) / 2, 6 * s, style);
        const long bar_h = std::max<long>(static_cast<long>(plot_h) * 2 / 3, 16);
        render::draw_colour_bar(*img, tf, kernels::value_label(*field), bg, left + static_cast<long>(plot_w) + 16 * s,
                                top + (static_cast<long>(plot_h) - bar_h) / 2 + 8 * s, 12 * s, bar_h, style, false);
    }
    ctx.set_output(kRangeLoOut, spec.lo);
    ctx.set_output(kRangeHiOut, spec.hi);
    ctx.set_output(kPositionOut, position);
    ctx.set_output(kImage, std::shared_ptr<const Image>(std::move(img)));
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(Slice, pf::declare, pf::compute)
