// VolumeRender: a scalar field (and optionally meshes and lines in the same scene) rendered as an
// RGBA image by the render library (render/scene.hpp has the exact sampling and compositing rules
// every method follows). Why: the paper's sec. 3.2 volume rendering with no configuration beyond
// "open the file, press volume" — every parameter has a default from the data.
// Defaults (render/transfer_function_defaults.hpp): colour along a colormap between the ends of a
// robust value range (p0.5..p99.5; +-p99.5(|v|) and a diverging map when the data has both signs),
// alpha rising with the normalised magnitude m, log/symlog when |v| spans over 3 decades. Opacity:
// alpha = opacity_scale * m^opacity_exponent is the opacity of a slab opacity_length thick (0 = 1/30
// of the box diagonal). Exponent 1 is the paper's "alpha proportional to the value"; the default 2
// (with scale 0.6) was picked by eye on the built-in wakefield: with 1, the ion-filled bubble (half
// the sheath's magnitude, ten times its thickness) fogs over the bunch; with 2 the sheath, the
// bubble and the bunch behind it all show.
// Meshes and lines (optional inputs) are drawn as opaque surfaces in the same scene (light grey
// meshes with headlight shading, white lines) by both methods.
// Methods: raycast = the CPU ray caster (TBB over tiles, trilinear, early ray termination,
// empty-space skipping); slicing = OpenGL 3D-texture slicing (headless). `auto` picks one in
// choose_renderer(), the one place that dispatches.
// Camera: orbit around the visible region (fit = visible: the samples whose opacity exceeds 2% of
// the table's peak, so a bubble in a large box of faint plasma fills the picture), or the field's box.
// Knobs: width/height, camera (azimuth/elevation/distance/up_axis/fit), slices (speed vs accuracy:
// the sampling step is diagonal / slices), compositing (pre-integrated slabs, point or jittered
// samples: render/scene.hpp), precision (u8/f16/f32 texture), colour parameters
// shared with Slice, background, overlays (box, axes with SI ticks, colour bar).
// MPI runs (Distribution::Collective, kernels/volume/volume_ranks.hpp): sort-last. Every rank ray
// casts its own x-rows (with the ghost rows its samples read, complete_rows) on the sampling of
// the whole field, rank 0 composites the partial images in visibility order and adds background
// and overlays: the serial image within RMS 0.05 (8-bit levels), from the serial transfer
// function and camera (the data summary, visible region and NaN check reduced over the ranks'
// own rows). Meshes or lines, or method slicing: the field is gathered to rank 0 and rendered
// there as in a serial run (opaque surfaces would need depth compositing).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/node_type.hpp"
#include "core/slabs.hpp"
#include "kernels/volume/volume_defaults.hpp"
#include "nodes/common/colour_params.hpp"
#include "kernels/volume/volume_ranks.hpp"
#include "render/overlay.hpp"
#ifdef PLASMAFLOW_HAVE_GL_RENDERER
#include "render/gl/gl_renderer.hpp"
#endif
#include "render/scene.hpp"
#include "render/transfer_function_defaults.hpp"

namespace pf {
namespace {

constexpr const char* kField = "field";
constexpr const char* kMeshes = "meshes";
constexpr const char* kLines = "lines";
constexpr const char* kImage = "image";
constexpr const char* kRangeLoOut = "value_lo";
constexpr const char* kRangeHiOut = "value_hi";
constexpr const char* kChoice = "choices";
constexpr const char* kWidth = "width";
constexpr const char* kHeight = "height";
constexpr const char* kAzimuth = "azimuth";
constexpr const char* kElevation = "elevation";
constexpr const char* kDistance = "distance";
constexpr const char* kUpAxis = "up_axis";
constexpr const char* kFit = "fit";
constexpr const char* kSlices = "slices";
constexpr const char* kPrecision = "texture_precision";  // formerly "precision"
constexpr const char* kEmptySpace = "empty_space";
constexpr const char* kCompositing = "compositing";
constexpr const char* kShading = "shading";
constexpr const char* kOpacityScale = "opacity_scale";
constexpr const char* kOpacityExponent = "opacity_exponent";
constexpr const char* kOpacityLength = "opacity_length";
constexpr const char* kBackground = "background";
constexpr const char* kOverlays = "overlays";
constexpr const char* kLineColourBy = "line_colour_by";
constexpr const char* kLineColour = "line_colour";
constexpr const char* kMeshColourBy = "mesh_colour_by";
constexpr const char* kMeshColour = "mesh_colour";
constexpr const char* kMethod = "method";
constexpr const char* kAuto = "auto";
constexpr const char* kSlicing = "slicing";
constexpr const char* kRaycast = "raycast";
constexpr const char* kDetail = "detail";
// What the enum parameters' options stand for (read with ctx.choice).
const Choices<render::UpAxis> kUpAxes{{"x", render::UpAxis::X}, {"y", render::UpAxis::Y}, {"z", render::UpAxis::Z}};
// fit: whether distance 0 fits the visible region (true) or the whole box.
const Choices<bool> kFits{{"visible", true}, {"box", false}};
const Choices<render::Compositing> kCompositings{{"jittered", render::Compositing::Jittered},
                                                 {"point", render::Compositing::Point},
                                                 {"preintegrated", render::Compositing::Preintegrated}};
const Choices<bool> kShadings{{"off", false}, {"on", true}};
const Choices<render::TexturePrecision> kTexturePrecisions{{"u8", render::TexturePrecision::U8},
                                                           {"f16", render::TexturePrecision::F16},
                                                           {"f32", render::TexturePrecision::F32}};

void request_inputs(ComputeContext& ctx);

// The normalised texture (and the GL driver's copy of it when slicing), a float frame, the image.
// MPI runs: each rank classifies its share of the rows (and its ghost rows: up to two blocks of 8
// and the reach of a pre-integrated slab, counted as 24 rows) into a float partial image, rank 0
// also the composite and the image; slicing gathers the field to rank 0 and plans it there. With
// meshes or lines (known only when it runs) rank 0 also gathers the field: the plan errs low there.
MemoryNeed memory_need(ComputeContext& ctx) {
    const FieldInfo* in = ctx.input_info(kField);
    if (!in) throw std::runtime_error("the field's grid is unknown");
    const std::string& p = ctx.string(kPrecision);  // its name, for the text below
    const render::TexturePrecision tp = ctx.choice(kPrecision, kTexturePrecisions);
    const std::uint64_t texel = tp == render::TexturePrecision::U8 ? 1 : tp == render::TexturePrecision::F16 ? 2 : 4;
    const auto pixels = static_cast<std::uint64_t>(ctx.integer(kWidth)) * static_cast<std::uint64_t>(ctx.integer(kHeight));
    const Dims3& n = in->grid.dims;
    MemoryNeed need;
    need.outputs = pixels * 4;
    need.working = 2 * in->grid.size() * texel + pixels * 16;
    need.what = "the " + p + " texture of " + std::to_string(n[0]) + " x " + std::to_string(n[1]) + " x " +
                std::to_string(n[2]) + " samples and the GL driver's copy";
    if (const Communicator& comm = ctx.communicator(); comm.distributed()) {
        const bool root = comm.rank() == 0;
        if (ctx.string(kMethod) == kSlicing) {
            need.outputs = root ? pixels * 4 : 0;
            need.working = root ? in->grid.size() * (texel * 2 + 4) + pixels * 16 : 0;
            need.what += ", on rank 0 (the field gathered there: slicing)";
            return need;
        }
        const auto ranks = static_cast<std::uint64_t>(comm.size());
        const std::uint64_t plane = static_cast<std::uint64_t>(n[1]) * n[2];
        const std::uint64_t rows = std::min<std::uint64_t>(n[0], (n[0] + ranks - 1) / ranks + 24);
        need.outputs = root ? pixels * 4 : 0;
        need.working = rows * plane * texel + pixels * 16 + (root ? 2 * pixels * 16 : 0);
        need.what = "the " + p + " texture of this rank's " + std::to_string(rows) + " of " + std::to_string(n[0]) +
                    " rows and its partial image (sort-last on " + std::to_string(ranks) + " ranks)";
    }
    return need;
}

NodeDecl declare() {
    NodeDecl d;
    d.type = "VolumeRender";
    d.label = "Volume render";
    d.category = "Rendering";
    d.doc = "Renders a scalar field as a volume (colour and opacity from the data by default) into an RGBA image.";
    d.inputs = {
        port(kField, ValueType::ScalarField3D, "the field, e.g. the charge density rho"),
        optional_port(kMeshes, ValueType::TriangleMesh, "a surface drawn in the same scene (e.g. an isosurface)", "m"),
        optional_port(kLines, ValueType::Polylines, "lines drawn in the same scene (e.g. field lines)", "m"),
    };
    d.outputs = {
        port(kImage, ValueType::Image, "RGBA8 image, top row first"),
        port(kRangeLoOut, ValueType::Number, "lower end of the value range used (field's unit)"),
        port(kRangeHiOut, ValueType::Number, "upper end of the value range used (field's unit)"),
        port(kChoice, ValueType::String, "what was chosen and why: method, colormap, scale, range"),
    };
    d.params = {
        integer_param(kWidth, 512, 8, 8192, "image width (px)"),
        integer_param(kHeight, 512, 8, 8192, "image height (px)"),
        number_param(kAzimuth, -110.0, -360.0, 360.0, "deg",
                     "orbit angle around the up axis (up z: 0 looks from +x, -90 from -y with +x to the right)"),
        number_param(kElevation, 15.0, -90.0, 90.0, "deg", "angle above the plane normal to the up axis"),
        number_param(kDistance, 0.0, 0.0, std::nullopt, "m", "eye distance from the centre of what is fitted; 0 = fit it in the view (see fit)"),
        enum_param(kUpAxis, "z", kUpAxes, "world axis shown pointing up"),
        enum_param(kFit, "visible", kFits,
                   "what distance 0 fits in the view (and the box overlay outlines): visible = the region whose "
                   "opacity exceeds 2% of the table's peak (e.g. the bubble, not the empty plasma around it), box = the whole field"),
        // 64: with jittered sampling the fewest slices within RMSE 1.0 (8-bit, after a 3 x 3 box
        // filter) of the 2048-slice reference on the wakefield (bench_volume_render --compositing).
        integer_param(kSlices, 64, 1, 8192,
                      "sampling planes across the box diagonal (step = diagonal / slices): the speed/accuracy knob"),
        enum_param(kCompositing, "jittered", kCompositings,
                   "how the ray is sampled between planes: jittered = each pixel's planes moved by its own fraction of "
                   "a step (no wood-grain rings on thin sheaths, a fine dither instead), point = at the planes only "
                   "(rings when a sheath is thinner than the step), preintegrated = each slab through a pre-integrated "
                   "table (best for sharp colour/opacity bands, biased for sheaths thinner than the step)"),
        enum_param(kShading, "off", kShadings,
                   "gradient shading with a headlight (on: the 3D shape of a sheath reads at a glance; costs six "
                   "more samples per sample)"),
        formerly(enum_param(kPrecision, "f16", kTexturePrecisions,
                   "texture precision of the normalised field (u8 is fastest; fields with NaN use at least f16)"),
                 "precision"),
        // 2: the built-in wakefield's quiet plasma (its noise reaches alpha 2.3e-4) is left out, a
        // third of the box drawn at rest (render/gl/empty_space.hpp).
        number_param(kEmptySpace, 2.0, 0.0, 64.0, "8-bit levels",
                     "slicing: leave out the parts of the box whose samples can change no pixel by more than this in "
                     "all (the quiet, noisy plasma around a wake: fewer fragments to draw; the bound holds per channel); "
                     "0 = draw the whole box"),
        number_param(kOpacityScale, 0.6, 0.0, 1e6, "", "multiplies the table's alpha (clamped to 1)"),
        number_param(kOpacityExponent, 2.0, 0.05, 20.0, "",
                     "opacity curve: alpha = scale * (normalised magnitude)^exponent; 1 = proportional (the paper's); "
                     "2 keeps large weak regions (an ion-filled bubble) from hiding the strong ones (sheath, bunch)"),
        number_param(kOpacityLength, 0.0, 0.0, std::nullopt, "m",
                     "thickness whose opacity the table gives; 0 = 1/30 of the box diagonal"),
        vec3_param(kBackground, {0.0, 0.0, 0.0}, 0.0, 1.0, "", "background colour (r, g, b in 0..1), opaque"),
        bool_param(kOverlays, true, "draw the bounding box, axes with SI-scaled ticks and the colour bar"),
        string_param(kLineColourBy, "magnitude",
                     "vertex scalar of the lines to colour them by (the sequential map over its p1..p99 range, log when that "
                     "spans over 3 decades; FieldLines gives 'magnitude' = |E|); empty or absent = line_colour"),
        vec3_param(kLineColour, {1.0, 1.0, 1.0}, 0.0, 1.0, "", "constant line colour (r, g, b in 0..1)"),
        string_param(kMeshColourBy, "",
                     "vertex scalar of the mesh to colour it by (sequential map, as for lines); empty or absent = mesh_colour"),
        vec3_param(kMeshColour, {0.85, 0.85, 0.85}, 0.0, 1.0, "", "constant mesh colour (r, g, b in 0..1)"),
        enum_param(kMethod, kAuto, {kAuto, kSlicing, kRaycast},
                   "renderer: raycast (CPU), slicing (OpenGL 3D texture, headless); auto picks the faster here"),
        string_param(kDetail, kAuto,
                     "what to ask of the field (a reader reads only that): full = every sample; auto = the part in "
                     "view (fit = box) at about one sample per pixel; a number F = samples about F pixels apart "
                     "(2 = coarser, 0.5 = finer than auto). The pixel size is taken at the centre of the box with "
                     "the box fitted in view; fit = visible zooms closer, so its samples look coarser than that"),
    };
    for (auto& p : node::colour_params()) d.params.push_back(std::move(p));
    d.request_inputs = request_inputs;
    d.memory = memory_need;
    // MPI runs: sort-last (each rank casts its rows, rank 0 composites; volume_ranks.hpp).
    d.distribution = Distribution::Collective;
    return d;
}

// detail as pixels per sample spacing; 0 = full.
double detail_pixels(const ComputeContext& ctx) {
    const std::string& d = ctx.string(kDetail);
    if (d == "full") return 0.0;
    if (d == kAuto) return 1.0;
    double f = 0.0;
    std::size_t used = 0;
    try {
        f = std::stod(d, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != d.size() || !(f > 0.0) || !std::isfinite(f) || f > 1e3)
        throw ctx.error(ErrorCode::BadParameter, kDetail, "'" + d + "' is not full, auto or a number of pixels in (0, 1000]");
    return f;
}

render::OrbitView orbit_view_of(const ComputeContext& ctx);

// The part of the box in view at about `detail` pixels per sample (core/data_request.hpp). The
// camera is the one compute builds when fit = box; with fit = visible it depends on the data (the
// region the transfer function shows), which is not known yet: the whole box is asked, and the
// spacing is taken with the box fitted in view. nullopt: the whole field.
std::optional<FieldRequest> field_request(const ComputeContext& ctx) {
    const double px = detail_pixels(ctx);
    const FieldInfo* in = ctx.input_info(kField);
    if (!in || px == 0.0 || in->grid.size() == 0) return std::nullopt;
    Vec3 lo, hi;
    render::field_box(in->grid, lo, hi);
    const double w = static_cast<double>(ctx.integer(kWidth)), h = static_cast<double>(ctx.integer(kHeight));
    const render::Camera cam = render::orbit_camera(lo, hi, orbit_view_of(ctx), w / h);
    FieldRequest r;
    Vec3 vlo, vhi;
    if (!ctx.choice(kFit, kFits)) {
        if (render::visible_part(cam, w / h, lo, hi, vlo, vhi)) {
            r.box.lo = vlo;
            r.box.hi = vhi;
            r.box = r.box.grown(in->grid.spacing);  // the neighbours trilinear sampling reads
        }
    }
    // One pixel's size at the distance of the box centre.
    Vec3 centre{};
    for (int a = 0; a < 3; ++a) centre[a] = 0.5 * (lo[a] + hi[a]);
    const Vec3 d{centre[0] - cam.eye[0], centre[1] - cam.eye[1], centre[2] - cam.eye[2]};
    const double depth = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double pixel = 2.0 * depth * std::tan(0.5 * cam.fov_y_deg * 3.14159265358979323846 / 180.0) / h;
    r.max_spacing = {px * pixel, px * pixel, px * pixel};
    return r;
}

void request_inputs(ComputeContext& ctx) {
    if (const auto r = field_request(ctx)) ctx.request_input(kField, *r);
}

// A colour table for a vertex scalar of lines or a mesh: the sequential (viridis-like) map over the p1..p99 range of
// the finite values (so a few extreme vertices, e.g. |E| at a field line's start, do not flatten
// the rest), log scale when that range is positive and spans over 3 decades (|E| often does).
// Returns nullopt when the scalar has no finite value or the range is empty.
std::optional<render::TransferFunction> scalar_colours(const std::vector<float>& values) {
    std::vector<float> finite;
    finite.reserve(values.size());
    for (float v : values)
        if (std::isfinite(v)) finite.push_back(v);
    if (finite.empty()) return std::nullopt;
    auto at = [&](double q) {
        const auto k = static_cast<std::size_t>(std::lround(q * static_cast<double>(finite.size() - 1)));
        std::nth_element(finite.begin(), finite.begin() + static_cast<std::ptrdiff_t>(k), finite.end());
        return static_cast<double>(finite[k]);
    };
    render::TransferSpec spec;
    spec.colormap = render::Colormap::Sequential;
    spec.lo = at(0.01);
    spec.hi = at(0.99);
    if (!(spec.hi > spec.lo)) return std::nullopt;
    spec.scale = spec.lo > 0.0 && spec.hi / spec.lo > 1e3 ? render::Scale::Log : render::Scale::Linear;
    spec.opacity_scale = 1.0;  // the tables' alpha is not used for surfaces and lines
    return render::build_transfer_function(spec);
}

// Colour of a layer: by the named vertex scalar when present, else constant. A scalar the user
// named but the data lacks is worth a warning; the default name missing (lines without it) is not.
template <class Layer, class Data>
void colour_layer(ComputeContext& ctx, Layer& layer, const Data& data, const char* by_key, const char* colour_key,
                  const std::string& default_by) {
    const Vec3 c = ctx.vec3(colour_key);
    layer.colour = {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2]), 1.0f};
    const std::string& by = ctx.string(by_key);
    if (by.empty()) return;
    const auto it = data.vertex_scalars.find(by);
    if (it == data.vertex_scalars.end()) {
        if (by != default_by) ctx.warn(std::string(by_key) + ": no vertex scalar '" + by + "'; using " + colour_key);
        return;
    }
    if (auto table = scalar_colours(it->second)) {
        layer.scalar = by;
        layer.colour_map = *table;
    }
}

// The one place that picks and runs a renderer; `used` gets the method's name.
// auto: slicing wherever a GL context can be made (EGL on a GPU, else OSMesa), the ray caster
// otherwise (or when GL fails, with a warning). Why slicing even on llvmpipe: on the 2-core
// machine it gave the first image sooner than the ray caster (1.1-2.1x) at every image size
// (512, 1024), slice count (64-512) and precision measured on the full wakefield, and orbit
// frames with the texture kept 1.5-4x faster (bench/README.md, "Volume rendering"); a GPU only
// widens the gap.
Image choose_renderer(ComputeContext& ctx, const render::VolumeScene& scene, std::string& used) {
    const std::string& method = ctx.string(kMethod);
#ifdef PLASMAFLOW_HAVE_GL_RENDERER
    if (method == kSlicing || method == kAuto) {
        try {
            render::SlicingReport report;
            Image image = render::render_slicing(scene, &report);
            for (const std::string& w : report.warnings) ctx.warn(w);
            used = kSlicing;
            return image;
        } catch (const std::runtime_error& e) {
            if (method == kSlicing)
                throw ctx.error(ErrorCode::Internal, kMethod, std::string("OpenGL slicing failed: ") + e.what(), {},
                                "use method raycast (or auto)");
            ctx.warn(std::string("OpenGL slicing unavailable, using the ray caster: ") + e.what());
        }
    }
#else
    if (method == kSlicing)
        throw ctx.error(ErrorCode::BadParameter, kMethod, "the OpenGL slicing renderer is not available in this build",
                        {}, "use method raycast (or auto)");
#endif
    used = kRaycast;
    return render::render_raycast(scene);
}

render::OrbitView orbit_view_of(const ComputeContext& ctx) {
    return {ctx.number(kAzimuth), ctx.number(kElevation), ctx.number(kDistance), ctx.choice(kUpAxis, kUpAxes)};
}

// The scene's parameters that do not depend on the data.
void scene_parameters(const ComputeContext& ctx, render::VolumeScene& scene) {
    scene.width = static_cast<std::size_t>(ctx.integer(kWidth));
    scene.height = static_cast<std::size_t>(ctx.integer(kHeight));
    scene.slices = static_cast<int>(ctx.integer(kSlices));
    scene.precision = ctx.choice(kPrecision, kTexturePrecisions);
    scene.shading = ctx.choice(kShading, kShadings);
    scene.empty_space_levels = ctx.number(kEmptySpace);
    scene.compositing = ctx.choice(kCompositing, kCompositings);
    const Vec3 bg = ctx.vec3(kBackground);
    scene.background = {static_cast<float>(bg[0]), static_cast<float>(bg[1]), static_cast<float>(bg[2]), 1.0f};
}

// The whole field's box (its information): what arrived may be only the part in view, or coarser
// samples that end short of the last one (the request pass); the camera, the opacity length and
// the box overlay stay those of the whole field.
void whole_box(const ComputeContext& ctx, const Grid3& arrived, Vec3& lo, Vec3& hi) {
    const FieldInfo* whole = ctx.input_info(kField);
    render::field_box(whole && whole->grid.size() ? whole->grid : arrived, lo, hi);
}

void opacity(const ComputeContext& ctx, render::TransferSpec& spec, const Vec3& lo, const Vec3& hi) {
    const double diagonal = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                                      (hi[2] - lo[2]) * (hi[2] - lo[2]));
    spec.opacity_scale = ctx.number(kOpacityScale);
    spec.opacity_exponent = ctx.number(kOpacityExponent);
    spec.opacity_reference_length_m =
        ctx.number(kOpacityLength) > 0.0 ? ctx.number(kOpacityLength) : (diagonal > 0.0 ? diagonal / 30.0 : 1.0);
}

void check_spacing(const ComputeContext& ctx, const Grid3& g) {
    for (std::size_t a = 0; a < 3; ++a)
        if (!(g.spacing[a] > 0.0) || !std::isfinite(g.spacing[a]))
            throw ctx.error(ErrorCode::BadInput, kField, "the field's spacing must be positive and finite");
}

constexpr const char* kFlat = "the field is less than 2 samples thick on some axis: its box has no volume and nothing is drawn";

// What the node outputs.
struct Rendered {
    std::shared_ptr<Image> image;
    double lo = 0.0, hi = 0.0;
    std::string choices;
};

void set_outputs(ComputeContext& ctx, Rendered r) {
    ctx.set_output(kRangeLoOut, r.lo);
    ctx.set_output(kRangeHiOut, r.hi);
    ctx.set_output(kChoice, std::move(r.choices));
    ctx.set_output(kImage, std::shared_ptr<const Image>(std::move(r.image)));
}

std::string choices_of(const std::string& method, const render::TransferSpec& spec) {
    return "method " + method + ", colormap " + std::string(render::colormap_name(spec.colormap)) + "; " + spec.reason;
}

// The serial render of the whole field (every run of one rank; rank 0 of an MPI run on gathered
// inputs).
Rendered render_whole(ComputeContext& ctx, const std::shared_ptr<const ScalarField3D>& field) {
    const Grid3& g = field->grid();
    check_spacing(ctx, g);
    if (g.dims[0] < 2 || g.dims[1] < 2 || g.dims[2] < 2) ctx.warn(kFlat);

    detail_pixels(ctx);  // checks the parameter
    render::TransferSpec spec = node::colour_spec(ctx, *field);
    Vec3 lo, hi;
    whole_box(ctx, g, lo, hi);
    opacity(ctx, spec, lo, hi);

    render::VolumeScene scene;
    scene.field = field;
    scene.transfer = render::build_transfer_function(spec);
    scene_parameters(ctx, scene);
    const render::OrbitView view = orbit_view_of(ctx);
    Vec3 fit_lo = lo, fit_hi = hi;
    const bool fit_visible = ctx.choice(kFit, kFits) &&
                             kernels::visible_region(*field, scene.transfer, 0.02, fit_lo, fit_hi);
    scene.camera = render::orbit_camera(fit_lo, fit_hi, view, static_cast<double>(scene.width) / static_cast<double>(scene.height));
    if (auto m = ctx.optional_input<TriangleMesh>(kMeshes)) {
        render::MeshLayer layer;
        layer.mesh = m;
        colour_layer(ctx, layer, *m, kMeshColourBy, kMeshColour, "");
        scene.meshes.push_back(std::move(layer));
    }
    if (auto l = ctx.optional_input<Polylines>(kLines)) {
        render::LineLayer layer;
        layer.lines = l;
        colour_layer(ctx, layer, *l, kLineColourBy, kLineColour, "magnitude");
        scene.lines.push_back(std::move(layer));
    }
    const bool overlays = ctx.boolean(kOverlays);
    scene.overlays = {overlays, overlays, overlays, kernels::value_label(*field), fit_visible, fit_lo, fit_hi};
    // Room for the axes' labels and the colour bar: pan, and step back unless a distance is set.
    if (overlays) render::fit_camera_to_overlays(scene, !(view.distance_m > 0.0));
    ctx.progress(0.3);
    ctx.check_cancelled();

    std::string used;
    auto image = std::make_shared<Image>([&] {
        try {
            return choose_renderer(ctx, scene, used);
        } catch (const UserError&) {
            throw;
        } catch (const Cancelled&) {
            throw;
        } catch (const std::runtime_error& e) {
            throw ctx.error(ErrorCode::Internal, kMethod, std::string("rendering failed: ") + e.what());
        } catch (const std::invalid_argument& e) {
            throw ctx.error(ErrorCode::BadParameter, kMethod, std::string("invalid scene: ") + e.what());
        }
    }());
    render::draw_overlays(*image, scene);
    return {std::move(image), spec.lo, spec.hi, choices_of(used, spec)};
}

void compute_on_ranks(ComputeContext& ctx);

void compute(ComputeContext& ctx) {
    if (ctx.communicator().distributed()) return compute_on_ranks(ctx);
    set_outputs(ctx, render_whole(ctx, ctx.input<ScalarField3D>(kField)));
}

// MPI runs with meshes or lines, or by slicing: the field gathered to rank 0 and rendered there
// as in a serial run. Rank 0's outcome (the range, the choices, or its UserError) goes to every
// rank, so that all raise the same error; the other ranks output an empty image.
void render_gathered(ComputeContext& ctx, const std::shared_ptr<const ScalarField3D>& field,
                     const kernels::RenderedRows& rows, const std::string& why) {
    const Communicator& comm = ctx.communicator();
    // Every rank sends its rows, rank 0 joins them (no rank can fail half-way: rows.error was
    // decided on every rank alike before).
    const std::shared_ptr<const ScalarField3D> all = kernels::gather_rendered(*field, rows, comm);
    std::string error;  // rank 0's: code, key, message, file, hint, separated by '\0'
    Rendered r;
    if (comm.rank() == 0) {
        try {
            r = render_whole(ctx, all);
            r.choices += " (" + why + ")";
        } catch (const UserError& e) {
            const ErrorContext& w = e.where();
            error = std::to_string(static_cast<int>(e.code())) + '\0' + w.key + '\0' + e.message() + '\0' + w.file + '\0' +
                    w.hint;
        }
    }
    const auto exact = [](double v) {
        char buf[40];
        std::snprintf(buf, sizeof buf, "%.17g", v);
        return std::string(buf);
    };
    std::string outcome;
    if (comm.rank() == 0)
        outcome = error.empty() ? "ok" + std::string(1, '\0') + exact(r.lo) + '\0' + exact(r.hi) + '\0' + r.choices
                                : "error" + std::string(1, '\0') + error;
    outcome = comm.broadcast(outcome, 0);
    std::vector<std::string> parts;
    for (std::size_t at = 0;;) {
        const std::size_t end = outcome.find('\0', at);
        parts.push_back(outcome.substr(at, end == std::string::npos ? std::string::npos : end - at));
        if (end == std::string::npos) break;
        at = end + 1;
    }
    if (parts[0] == "error" && parts.size() == 6) {
        ErrorContext where;
        where.node_id = ctx.node_id();
        where.node_type = "VolumeRender";
        where.key = parts[2];
        where.file = parts[4];
        where.hint = parts[5];
        throw UserError(static_cast<ErrorCode>(std::stoi(parts[1])), parts[3], where);
    }
    if (parts.size() != 4) throw std::runtime_error("rank 0 sent a malformed outcome");
    if (comm.rank() != 0) {
        r.image = std::make_shared<Image>();
        r.lo = std::stod(parts[1]);
        r.hi = std::stod(parts[2]);
        r.choices = parts[3];
    }
    set_outputs(ctx, std::move(r));
}

// MPI runs (Distribution::Collective): sort-last over the ranks' x-rows (volume_ranks.hpp). The
// piece is this rank's own rows (the request pass gives a collective node those); what its
// samples read beyond them comes from the neighbours (complete_rows). Everything a UserError is
// decided from is the same on every rank (parameters, the whole field's information, reduced
// numbers); rank 0 alone warns. No cancel half-way: the executor cancels MPI runs between nodes.
void compute_on_ranks(ComputeContext& ctx) {
    const Communicator& comm = ctx.communicator();
    const bool speaks = comm.rank() == 0;
    auto field = ctx.input<ScalarField3D>(kField);
    const FieldInfo* whole_info = ctx.input_info(kField);
    if (!whole_info) throw std::logic_error("a distributed VolumeRender without the field's grid");
    const Grid3 whole = whole_info->grid;
    check_spacing(ctx, whole);
    detail_pixels(ctx);  // checks the parameter
    // The rows this node's request selects: where a crop of x leaves some ranks outside it, their
    // rows lie beyond the crop and are cut away (rendered_rows).
    std::optional<RowRange> crop;
    if (const auto r = field_request(ctx)) {
        const SampleSelection sel = select_samples(whole, *r);
        if (sel.count[0]) crop = RowRange{sel.begin[0], (sel.count[0] - 1) * sel.stride[0] + 1};
    }
    const kernels::RenderedRows rows = kernels::rendered_rows(*field, whole, comm, crop ? &*crop : nullptr);
    if (!rows.error.empty()) throw ctx.error(ErrorCode::BadInput, kField, rows.error);
    const bool surfaces = comm.allreduce(std::int64_t(ctx.optional_input<TriangleMesh>(kMeshes) ||
                                                      ctx.optional_input<Polylines>(kLines)),
                                         ReduceOp::Max) != 0;
    if (surfaces || ctx.string(kMethod) == kSlicing)
        return render_gathered(ctx, field, rows,
                               surfaces ? "the field gathered to rank 0: meshes and lines need depth compositing"
                                        : "the field gathered to rank 0: slicing");
    const Grid3& g = rows.grid;  // what the serial run renders
    if ((g.dims[0] < 2 || g.dims[1] < 2 || g.dims[2] < 2) && speaks) ctx.warn(kFlat);

    const render::DataSummary summary = kernels::summarize_on_ranks(*field, rows.own, comm);
    render::TransferSpec spec = node::colour_spec(
        ctx, summary, g.size(), [&] { return kernels::positive_percentiles_on_ranks(*field, rows.own, comm); }, speaks);
    Vec3 lo, hi;
    whole_box(ctx, g, lo, hi);
    opacity(ctx, spec, lo, hi);

    render::VolumeScene scene;
    scene.field = field;
    scene.transfer = render::build_transfer_function(spec);
    scene_parameters(ctx, scene);
    const render::OrbitView view = orbit_view_of(ctx);
    Vec3 fit_lo = lo, fit_hi = hi;
    const bool fit_visible = ctx.choice(kFit, kFits) &&
                             kernels::visible_region_on_ranks(*field, rows, scene.transfer, 0.02, comm, fit_lo, fit_hi);
    scene.camera = render::orbit_camera(fit_lo, fit_hi, view, static_cast<double>(scene.width) / static_cast<double>(scene.height));
    // The box overlay outlines the serial field's box (or the visible region): given explicitly,
    // since the scene's field here is this rank's piece.
    Vec3 box_lo = fit_lo, box_hi = fit_hi;
    if (!fit_visible) render::field_box(g, box_lo, box_hi);
    const bool overlays = ctx.boolean(kOverlays);
    scene.overlays = {overlays, overlays, overlays, kernels::value_label(*field), true, box_lo, box_hi};
    if (overlays) render::fit_camera_to_overlays(scene, !(view.distance_m > 0.0));
    // render_raycast draws NaN voxels with F16 rather than U8: decided over every rank's rows.
    if (scene.precision == render::TexturePrecision::U8 && kernels::any_nan_on_ranks(*field, rows.own, comm))
        scene.precision = render::TexturePrecision::F16;
    ctx.progress(0.3);

    // This rank's samples, and the rows they read (rounded to whole blocks), from the neighbours.
    const render::RaycastPart part = kernels::rank_part(rows, comm.rank());
    const render::RowSpan need = render::raycast_part_rows(scene, part);
    Box3 wanted = slab_box(whole, comm.rank(), comm.size());
    if (need.end > need.begin) {
        wanted.lo[0] = g.origin[0] + static_cast<double>(need.begin) * g.spacing[0];
        wanted.hi[0] = g.origin[0] + static_cast<double>(need.end - 1) * g.spacing[0];
    }
    const Value full = complete_rows(Value{field}, wanted, whole, comm);
    render::PartialImage mine;
    if (need.end > need.begin) {
        scene.field = value_as<ScalarField3D>(full);
        mine = render::render_raycast_part(scene, part);
    } else {
        mine.width = scene.width, mine.height = scene.height;
        mine.rgba.assign(scene.width * scene.height * 4, 0.0f);
    }
    ctx.progress(0.8);
    const render::PartialImage all = kernels::composite_on_root(mine, scene.camera, comm);
    scene.field = field;
    auto image = std::make_shared<Image>();
    if (speaks) {
        *image = render::finish_partial(all, scene.background);
        render::draw_overlays(*image, scene);
    }
    ctx.progress(1.0);
    set_outputs(ctx, {std::move(image), spec.lo, spec.hi,
                      choices_of("raycast (sort-last on " + std::to_string(comm.size()) +
                                     " ranks: each casts its x-rows, rank 0 composites)",
                                 spec)});
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(VolumeRender, pf::declare, pf::compute)
