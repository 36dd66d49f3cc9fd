// The rendering contract shared by every renderer (CPU ray caster, OpenGL slicing) and by the
// overlays: camera, projection, transfer function, the scene description, and the exact sampling
// and compositing rules. Two renderers that follow this file draw the same picture up to
// sampling/rounding error. Lengths are metres; angles are degrees; colours are linear RGBA in [0,1].
//
// Geometry of a field: sample (i,j,k) sits at origin + (i,j,k) * spacing (node-centred), so the
// volume's box is [origin, origin + (dims - 1) * spacing]. Between samples the field is
// trilinearly interpolated; outside the box it is empty (transparent).
//
// Classification ("pre-classification of the normalised value"): every voxel is first mapped to
// t = TransferFunction::normalized(value) in [0,1] and stored at the scene's TexturePrecision
// (U8: round(t*255)/255; F16: IEEE half; F32: float). A sample interpolates t trilinearly and looks
// up colour and alpha with TransferFunction::lookup_normalized(t). NaN voxels: a sample whose
// interpolation touches a NaN voxel is transparent (F16/F32 keep NaN; U8 cannot store it, so a
// renderer uses F16 instead of U8 when the field has NaNs).
//
// Sampling ("slices"): the view-aligned slice planes are perpendicular to the camera's forward
// direction, at view depths d_k = d_c - r + (k + 0.5) * step for k = 0..slices-1, where d_c is the
// depth of the box centre, r half the box diagonal, step = 2r / slices = diagonal / slices
// (see slice_stack()). GL draws these planes; the ray caster samples each ray where it crosses them,
// so the same `slices` means the same sampling.
//
// Opacity correction: the table's alpha is the opacity of a slab of thickness
// opacity_reference_length_m. A sample stands for the path length L a ray travels between two
// planes (L = step / cos(angle between ray and forward)), so its opacity is
// alpha_L = 1 - (1 - alpha)^(L / opacity_reference_length_m)  (corrected_alpha()).
//
// Slab classification (VolumeScene::compositing; jittered by default, bench_volume_render
// --compositing measures the three):
// - preintegrated (Engel, Kraus, Ertl 2001): the sample at plane k stands for the slab
//   between plane k and plane k+1 along the ray, across which t is taken to vary linearly from t_k
//   to t_{k+1} (t_{k+1} clamped to the box like any sample). Its opacity is
//   1 - exp(-(L / opacity_reference_length_m) * mean extinction over [t_k, t_{k+1}]), the extinction
//   of a table alpha being -ln(1 - alpha) per reference length (alpha capped at 1 - 1e-6), and its
//   colour the extinction-weighted mean colour over [t_k, t_{k+1}] (PreintegratedTable). A thin
//   shell that falls between two planes is still seen, so the wood-grain rings of point sampling
//   go at a fraction of the slices. With t_k = t_{k+1} it equals point sampling. It removes what a
//   sharp transfer function does between samples; what the data do between samples (a sheath
//   thinner than the step) it spreads as a linear ramp, which on the wakefield is biased.
// - point: the sample is classified at plane k alone (opacity correction below).
// - jittered: point sampling with every pixel's planes moved along its ray by
//   (jitter(px, py) - 0.5) * L, jitter = fract(52.9829189 * fract(0.06711056 px + 0.00583715 py))
//   (interleaved gradient noise) of the pixel's column px and row py: rings become fine noise.
//
// Shading (VolumeScene::shading, off by default): a sample's rgb is multiplied by
// 0.35 + 0.65 |n . d|, n the unit gradient of the interpolated t (central differences one voxel
// either side along each axis, per metre) and d the ray's unit direction: a headlight that makes
// the 3D shape of a sheath read. Where |gradient| is below 1e-4 per voxel the sample is unshaded.
//
// Compositing: back-to-front "over" of non-premultiplied colour, C = a*c + (1-a)*C_behind, starting
// from the background colour (the innermost "behind"); equivalently front to back
// C_acc += (1-A_acc)*a*c, A_acc += (1-A_acc)*a, and the pixel = C_acc + (1-A_acc)*background.rgb,
// alpha = A_acc + (1-A_acc)*background.a. Meshes and lines are opaque-or-alpha surfaces composited in
// the same depth order (GL: depth test against the slices). Final 8-bit value = round(clamp(x,0,1)*255),
// no gamma. Pixel (px, py) has its centre at (px + 0.5, py + 0.5); row 0 is the top row.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/data_types.hpp"

namespace pf::render {

using Rgba = std::array<float, 4>;
// Column-major 4x4 matrix, OpenGL convention: element (row r, column c) is m[c * 4 + r].
using Mat4 = std::array<float, 16>;

enum class UpAxis { X, Y, Z };

// A camera looking from `eye` at `target`; `up` need not be orthogonal to the view direction.
struct Camera {
    Vec3 eye{0.0, 0.0, 1.0};     // m
    Vec3 target{0.0, 0.0, 0.0};  // m
    Vec3 up{0.0, 1.0, 0.0};
    double fov_y_deg = 30.0;     // vertical field of view, deg
    double near_m = 0.01;        // m, > 0
    double far_m = 100.0;        // m, > near
};

// Orbit around the box centre. With up axis u and the two other axes (a, b) such that (a, b, u) is
// right-handed (up Z: a=X, b=Y; up Y: a=Z, b=X; up X: a=Y, b=Z), the eye sits in direction
// cos(el) * (cos(az) a + sin(az) b) + sin(el) u from the centre. Example: up Z, azimuth -90,
// elevation 0 looks along +Y with +X to the right of the image.
struct OrbitView {
    double azimuth_deg = 0.0;    // deg
    double elevation_deg = 0.0;  // deg, clamped to [-89.9, 89.9]
    double distance_m = 0.0;     // m from the box centre; 0 = fit the whole box in the view
    UpAxis up_axis = UpAxis::Z;
};

Camera orbit_camera(const Vec3& box_min, const Vec3& box_max, const OrbitView& view, double aspect);
// Distance at which a sphere of `radius` fits the view (both the vertical and horizontal fov).
double fit_distance(double radius, double fov_y_deg, double aspect);

// The box of a field's samples: [origin, origin + (dims-1) * spacing].
void field_box(const Grid3& grid, Vec3& box_min, Vec3& box_max);
// The bounding box of the part of [box_min, box_max] inside the camera's view (its frustum beyond
// the near plane); false when no part is in view.
bool visible_part(const Camera& cam, double aspect, const Vec3& box_min, const Vec3& box_max, Vec3& vis_min,
                  Vec3& vis_max);

Mat4 view_matrix(const Camera& cam);                    // world -> eye (camera looks along -z)
Mat4 projection_matrix(const Camera& cam, double aspect);  // eye -> clip (gluPerspective)
Mat4 multiply(const Mat4& a, const Mat4& b);            // a * b

// Camera frame: forward (unit, eye -> target), right (unit), up (unit, orthogonal).
struct CameraFrame {
    Vec3 forward{};
    Vec3 right{};
    Vec3 up{};
};
CameraFrame camera_frame(const Camera& cam);

// A world point in pixel coordinates of a width x height image: x to the right, y down, pixel
// centres at +0.5; depth = distance along forward from the eye (m). nullopt behind the eye.
struct PixelPoint {
    double x = 0.0;
    double y = 0.0;
    double depth = 0.0;
};
std::optional<PixelPoint> project_to_pixel(const Camera& cam, std::size_t width, std::size_t height,
                                           const Vec3& world);

// Unit direction of the ray from the eye through pixel coordinates (x, y) (pixel centre: +0.5).
Vec3 pixel_ray_direction(const Camera& cam, std::size_t width, std::size_t height, double x, double y);

// The slice planes of the contract (see the top of the file) for a box seen by a camera.
struct SliceStack {
    Vec3 forward{};        // unit normal of the planes, eye -> target direction
    double first_depth = 0.0;  // d_0, m along forward from the eye
    double step = 0.0;     // m between planes
    int count = 0;
};
SliceStack slice_stack(const Camera& cam, const Vec3& box_min, const Vec3& box_max, int slices);

enum class Scale { Linear, Log, Symlog };
enum class Compositing { Preintegrated, Point, Jittered };
enum class TexturePrecision { U8, F16, F32 };

// Value -> RGBA. lut has >= 256 entries (not premultiplied); entry i is the colour at
// normalised position (i + 0.5) / n, linearly interpolated in between and clamped at the ends,
// exactly like an OpenGL 1D texture with GL_LINEAR and GL_CLAMP_TO_EDGE.
struct TransferFunction {
    double lo = 0.0;  // value range, in the unit of the data (lo < hi)
    double hi = 1.0;
    Scale scale = Scale::Linear;
    double linear_threshold = 1.0;  // symlog: |v| below this is linear; > 0
    std::vector<Rgba> lut;
    double opacity_reference_length_m = 1.0;  // alpha of the lut = opacity of a slab this thick

    // Maps a value to [0,1]: linear: (v-lo)/(hi-lo); log: log10 of v, lo, hi (v <= 0 -> 0; lo must
    // be > 0); symlog: f(v) = sign(v) log10(1 + |v|/threshold) applied to v, lo, hi. Clamped.
    // NaN maps to NaN (a renderer draws it transparent). Inline for the linear scale: passes over
    // every sample of a field call it (the visible region).
    float normalized(double value) const {
        if (scale != Scale::Linear) return normalized_nonlinear(value);
        if (std::isnan(value)) return std::numeric_limits<float>::quiet_NaN();
        const double t = (value - lo) / (hi - lo);
        if (std::isnan(t)) return 0.0f;  // degenerate range: everything at the bottom of the table
        return static_cast<float>(std::clamp(t, 0.0, 1.0));
    }
    float normalized_nonlinear(double value) const;  // normalized() for the log and symlog scales
    double denormalized(double t) const;  // inverse of normalized on [0,1] (colour-bar labels)
    Rgba lookup_normalized(float t) const;  // NaN -> {0,0,0,0}
    Rgba lookup(double value) const { return lookup_normalized(normalized(value)); }
    // lookup_normalized(t)[3] alone, inline: for passes over every sample that need only the
    // opacity (the visible region).
    float alpha_normalized(float t) const {
        if (std::isnan(t) || lut.empty()) return 0.0f;
        const LutPosition p = lut_position(t);
        return lut[p.i0][3] + p.w * (lut[p.i1][3] - lut[p.i0][3]);
    }
    // The largest table alpha over normalised values [t0, t1] (0 for an empty table): the table
    // is linear between its entries, so it is the largest entry the range touches.
    float max_alpha(float t0, float t1) const {
        if (lut.empty()) return 0.0f;
        const auto n = static_cast<float>(lut.size());
        const float x0 = std::clamp(std::clamp(t0, 0.0f, 1.0f) * n - 0.5f, 0.0f, n - 1.0f);
        const float x1 = std::clamp(std::clamp(t1, 0.0f, 1.0f) * n - 0.5f, 0.0f, n - 1.0f);
        const auto i1 = std::min(static_cast<std::size_t>(std::ceil(x1)), lut.size() - 1);
        float a = 0.0f;
        for (auto i = static_cast<std::size_t>(std::floor(x0)); i <= i1; ++i) a = std::max(a, lut[i][3]);
        return a;
    }
    // Where t (not NaN; lut not empty) falls in the table: entries i0 and i1, weight w of i1.
    struct LutPosition {
        std::size_t i0, i1;
        float w;
    };
    LutPosition lut_position(float t) const {
        const auto n = static_cast<float>(lut.size());
        const float x = std::clamp(std::clamp(t, 0.0f, 1.0f) * n - 0.5f, 0.0f, n - 1.0f);
        const auto i0 = static_cast<std::size_t>(x);
        return {i0, std::min(i0 + 1, lut.size() - 1), x - static_cast<float>(i0)};
    }
};

// Opacity of a sample that stands for path length `length_m` (see the top of the file).
float corrected_alpha(float alpha, double length_m, double reference_length_m);

// Pre-integrated slab table (see the top of the file): entry (f, b), f and b in 0..n-1 for
// t_front = f / (n-1) and t_back = b / (n-1), holds the extinction-weighted mean colour (rgb) and
// the mean extinction per reference length (a) of the transfer function over [t_front, t_back].
// slab() interpolates bilinearly; a slab's opacity is 1 - exp(-path * a), path = L / reference.
struct PreintegratedTable {
    std::size_t n = 0;
    std::vector<Rgba> entries;  // row f, column b: entries[f * n + b]
    Rgba slab(float t_front, float t_back) const;
};
PreintegratedTable preintegrate(const TransferFunction& tf, std::size_t n = 256);
// The pixel's jitter in [0, 1) of jittered compositing.
float pixel_jitter(std::size_t px, std::size_t py);

// Quantises a normalised value as the texture of that precision stores it (NaN stays NaN for F16/F32).
float quantize(float t, TexturePrecision precision);

// A triangle mesh in the scene: constant colour, or a per-vertex scalar through colour_map (rgb
// of the lookup; alpha from colour[3]).
struct MeshLayer {
    std::shared_ptr<const TriangleMesh> mesh;
    Rgba colour{0.85f, 0.85f, 0.85f, 1.0f};
    std::string scalar;  // key in mesh->vertex_scalars; empty = constant colour
    TransferFunction colour_map;
};

struct LineLayer {
    std::shared_ptr<const Polylines> lines;
    Rgba colour{1.0f, 1.0f, 1.0f, 1.0f};
    std::string scalar;  // key in lines->vertex_scalars; empty = constant colour
    TransferFunction colour_map;
    float width_px = 1.5f;
};

// Drawn onto the finished image by render/overlay.hpp (same code for every renderer).
struct OverlayOptions {
    bool bounding_box = true;
    bool axes = true;        // axis lines along three box edges with SI-scaled tick labels
    bool colour_bar = true;  // the transfer function's colours with the labelled value range
    std::string value_label;  // e.g. "rho [C/m^3]" under the colour bar
    // The box the box/axes overlays outline; when not set, the field's box.
    bool custom_box = false;
    Vec3 box_min{}, box_max{};
};

struct VolumeScene {
    std::shared_ptr<const ScalarField3D> field;  // may be null: meshes/lines only
    TransferFunction transfer;
    Camera camera;
    std::size_t width = 512;   // px
    std::size_t height = 512;  // px
    int slices = 128;
    TexturePrecision precision = TexturePrecision::F32;
    Compositing compositing = Compositing::Jittered;
    bool shading = false;
    // Slicing renderer: leave out the bricks of the box whose samples can change no pixel by more
    // than this many 8-bit levels in all (render/gl/empty_space.hpp); 0 draws the whole box.
    double empty_space_levels = 0.0;
    Rgba background{0.0f, 0.0f, 0.0f, 1.0f};
    std::vector<MeshLayer> meshes;
    std::vector<LineLayer> lines;
    OverlayOptions overlays;
};

// The CPU ray caster (render/raycast.cpp). Draws the volume and, through render/surfaces.hpp, the
// meshes and lines as opaque surfaces the rays stop at (overlays are the caller's job).
// Throws std::invalid_argument for an invalid scene.
Image render_raycast(const VolumeScene& scene);

// ---- Sort-last ray casting: the field in parts along x (the x-slabs of an MPI run), each part
// cast alone into a partial image, the partial images composited in visibility order.
//
// A part composites, of every ray, the samples whose position x lies in [x_lo, x_hi) (world x,
// half-open: parts that tile the x axis give every sample to exactly one of them), at the
// positions render_raycast samples the whole field `whole` at: the slice planes, the jitter, the
// opacity correction, the empty-space blocks and the transfer function are those of the whole
// field's box, and trilinear interpolation and shading read the same voxels. Early ray
// termination stops a ray within its part only. Composited front to back per pixel
// (composite_beyond: the parts' order along a ray is that of x where the ray goes towards +x, the
// reverse where it goes towards -x), then over the background (finish_partial), the parts give
// render_raycast(the scene on `whole`)'s image up to float rounding and early ray termination
// (the accumulated opacity beyond 1 - 1/512 that the whole ray would have stopped at): a level
// at most, on few pixels. Parts draw no meshes or lines: opaque surfaces would need depth
// compositing.
struct RaycastPart {
    Grid3 whole;  // the field render_raycast would draw; the scene's field holds some of its rows
    double x_lo = -std::numeric_limits<double>::infinity();  // m, world x; the part's samples: [x_lo, x_hi)
    double x_hi = std::numeric_limits<double>::infinity();
};

// Premultiplied RGBA per pixel, top row first: the compositing rule's (C_acc, A_acc) of the
// part's samples, no background.
struct PartialImage {
    std::size_t width = 0, height = 0;
    std::vector<float> rgba;
};

// Rows [begin, end) of the whole field.
struct RowSpan {
    std::size_t begin = 0, end = 0;
};
// The rows of part.whole a part reads with this scene (camera, slices, compositing, shading,
// image size): its samples' rows, the ones trilinear interpolation and shading read next to them
// (and the back ends of pre-integrated slabs), rounded out to whole empty-space blocks (8 rows).
// Empty when the part holds no sample.
RowSpan raycast_part_rows(const VolumeScene& scene, const RaycastPart& part);

// One part: scene.field is a piece of part.whole on its lattice (the same y and z samples, the
// same spacing, consecutive rows of it, located by its origin) holding raycast_part_rows(); only
// those rows are classified. scene.precision is used as given: render_raycast uses F16 instead
// of U8 when the field has NaN, which a part cannot see from its rows, so the caller decides.
// Throws std::invalid_argument for an invalid scene, meshes or lines, or a piece off the lattice
// or short of rows.
PartialImage render_raycast_part(const VolumeScene& scene, const RaycastPart& part);

// +1 where the ray of pixel (px, py) goes towards +x, -1 towards -x, 0 along neither (its
// samples then all have one x and lie in one part).
int ray_x_sign(const Camera& cam, std::size_t width, std::size_t height, std::size_t px, std::size_t py);
// Adds `beyond`, a part at larger x than every part composited into `acc` (of the same camera),
// to acc: behind acc where a pixel's ray goes towards +x (or along neither), in front of it where
// it goes towards -x. Starting from the part of smallest x and adding the others in x order gives
// the front-to-back composite of them all. A front whose alpha reached early ray termination's
// 1 - 1/512 hides what lies behind it (the whole ray stops there too).
void composite_beyond(PartialImage& acc, const PartialImage& beyond, const Camera& cam);
// The 8-bit image: the composited partial image over the background, as render_raycast finishes
// a pixel without surfaces.
Image finish_partial(const PartialImage& partial, const Rgba& background);

}  // namespace pf::render
