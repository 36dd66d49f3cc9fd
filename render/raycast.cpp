// CPU ray caster following render/scene.hpp exactly: the field is classified voxel-wise to the
// normalised value t at the scene's texture precision (U8 stored as bytes: a quarter of the memory
// traffic of float), each ray samples t trilinearly where it crosses the contract's slice planes,
// looks colour and alpha up in the transfer function's table, corrects alpha for the path length
// between planes (from a per-tile table, see Table) and composites front to back. Meshes and lines
// (render/surfaces.hpp) are rasterised first; rays stop at them and composite over their colour.
// Speed: TBB over 16 x 16 pixel tiles; early ray termination once the remaining transmittance is
// below half an 8-bit level (1/512), so the result differs from a full composite by < 0.5/255;
// empty-space skipping with a min/max grid of 8^3-cell blocks: a block whose range of t maps only
// to zero alpha in the table is jumped over in one step (the ray moves to its first plane past the
// block's exit), which is exact because trilinear values inside a block lie within its voxels' range.
// Sort-last parts (render_raycast_part, scene.hpp): the same caster on some rows of the whole
// field. Sample positions stay in the whole field's voxel coordinates (the same floats as
// render_raycast computes), the volume holds a window of its rows and the block grid the whole
// field's blocks over that window, and a ray composites only its samples whose x lies in the part.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include <oneapi/tbb/blocked_range2d.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>

#include "render/scene.hpp"
#include "render/surfaces.hpp"

namespace pf::render {
namespace {

constexpr std::size_t kBlock = 8;  // cells per block edge
constexpr std::size_t kTile = 16;  // pixels per tile edge
constexpr float kOpaque = 1.0f - 1.0f / 512.0f;

// The classified volume: t per voxel (NaN = transparent for float storage). It holds rows
// [x0, x0 + nx) of a field of nx_all rows (all of them, x0 = 0, but for a sort-last part).
template <class T>
struct Volume {
    std::unique_ptr<T[]> t;  // uninitialised on allocation: every voxel is written once
    std::size_t nx = 0, ny = 0, nz = 0;
    std::size_t x0 = 0, nx_all = 0;
    float scale = 1.0f;  // stored value * scale = t
};

// Blocks [bx0, bx0 + bx) along x of the whole field's bx_all (a part holds those over its rows).
struct Blocks {
    std::size_t bx = 0, by = 0, bz = 0;
    std::size_t bx0 = 0, bx_all = 0;
    std::vector<std::uint8_t> visible;  // 1: some t in the block has alpha > 0
    // A block the volume does not hold counts as visible (never skipped).
    bool at(std::size_t i, std::size_t j, std::size_t k) const {
        return i < bx0 || i - bx0 >= bx || visible[((i - bx0) * by + j) * bz + k] != 0;
    }
};

// Rows [first, first + rows) of the field, which are rows [x0, x0 + rows) of a field of nx_all.
template <class T>
Volume<T> classify(const ScalarField3D& field, const TransferFunction& tf, TexturePrecision precision,
                   std::size_t first, std::size_t rows, std::size_t x0, std::size_t nx_all) {
    Volume<T> vol;
    const Grid3& g = field.grid();
    vol.nx = rows, vol.ny = g.dims[1], vol.nz = g.dims[2];
    vol.x0 = x0, vol.nx_all = nx_all;
    const std::size_t plane = vol.ny * vol.nz, begin = first * plane;
    vol.t.reset(new T[rows * plane]);
    if constexpr (std::is_same_v<T, std::uint8_t>) vol.scale = 1.0f / 255.0f;
    field.visit([&](const auto& v) {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows * plane, std::size_t{1} << 16), [&](const auto& r) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const float t = tf.normalized(static_cast<double>(v[begin + i]));
                if constexpr (std::is_same_v<T, std::uint8_t>)
                    vol.t[i] = static_cast<std::uint8_t>(std::nearbyint(std::clamp(std::isnan(t) ? 0.0f : t, 0.0f, 1.0f) * 255.0f));
                else
                    vol.t[i] = quantize(t, precision);
            }
        });
    });
    return vol;
}

template <class T>
Volume<T> classify(const ScalarField3D& field, const TransferFunction& tf, TexturePrecision precision) {
    const std::size_t n = field.grid().dims[0];
    return classify<T>(field, tf, precision, 0, n, 0, n);
}

// The whole field's blocks over the rows the volume holds (block bi: rows bi kBlock to
// (bi + 1) kBlock, both included); a block the volume holds only some rows of gets their range.
template <class T>
Blocks block_grid(const Volume<T>& vol, const TransferFunction& tf) {
    Blocks b;
    const std::size_t cx = std::max<std::size_t>(vol.nx_all, 2) - 1, cy = std::max<std::size_t>(vol.ny, 2) - 1,
                      cz = std::max<std::size_t>(vol.nz, 2) - 1;
    b.bx_all = (cx + kBlock - 1) / kBlock, b.by = (cy + kBlock - 1) / kBlock, b.bz = (cz + kBlock - 1) / kBlock;
    const std::size_t last_row = vol.x0 + vol.nx - 1;  // of the whole field
    b.bx0 = vol.x0 / kBlock;
    b.bx = std::min(b.bx_all, (std::max(last_row, vol.x0 + 1) - 1) / kBlock + 1) - b.bx0;
    b.visible.assign(b.bx * b.by * b.bz, 0);
    tbb::parallel_for(std::size_t{0}, b.bx, [&](std::size_t bl) {
        const std::size_t bi = b.bx0 + bl;
        for (std::size_t bj = 0; bj < b.by; ++bj)
            for (std::size_t bk = 0; bk < b.bz; ++bk) {
                float lo = std::numeric_limits<float>::infinity(), hi = -lo;
                for (std::size_t i = std::max(bi * kBlock, vol.x0); i <= std::min((bi + 1) * kBlock, last_row); ++i)
                    for (std::size_t j = bj * kBlock; j <= std::min((bj + 1) * kBlock, vol.ny - 1); ++j) {
                        const T* row = &vol.t[((i - vol.x0) * vol.ny + j) * vol.nz];
                        for (std::size_t k = bk * kBlock; k <= std::min((bk + 1) * kBlock, vol.nz - 1); ++k) {
                            const float t = static_cast<float>(row[k]) * vol.scale;
                            if (std::isnan(t)) continue;
                            lo = std::min(lo, t);
                            hi = std::max(hi, t);
                        }
                    }
                b.visible[(bl * b.by + bj) * b.bz + bk] = lo <= hi && tf.max_alpha(lo, hi) > 0.0f;
            }
    });
    return b;
}

// The transfer table for one tile of pixels: colour as in the transfer function, alpha already
// corrected for the path length between planes of the tile's centre ray (the exponent varies by
// under 0.1% across a 16 px tile; interpolating corrected instead of raw alpha between entries
// differs at second order in the entry spacing). Saves a log and an exp per sample.
struct Table {
    const std::vector<Rgba>* lut = nullptr;
    std::vector<float> alpha;  // corrected
    float n = 0.0f;
    double exponent = -1.0;
    void correct_for(double e) {
        if (std::abs(e - exponent) <= 1e-12 * e) return;
        exponent = e;
        alpha.resize(lut->size());
        for (std::size_t i = 0; i < alpha.size(); ++i) alpha[i] = corrected_alpha((*lut)[i][3], e, 1.0);
    }
    Rgba at(float t) const {
        const float x = std::clamp(t * n - 0.5f, 0.0f, n - 1.0f);
        const auto i0 = static_cast<std::size_t>(x);
        const std::size_t i1 = std::min(i0 + 1, alpha.size() - 1);
        const float w = x - static_cast<float>(i0);
        const Rgba& a = (*lut)[i0];
        const Rgba& b = (*lut)[i1];
        return {a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2]),
                alpha[i0] + w * (alpha[i1] - alpha[i0])};
    }
};

// x, y, z: voxel coordinates of the whole field (clamped to its box, as render_raycast does); a
// part's volume holds the rows they read (raycast_part_rows), and stays inside its rows otherwise.
template <class T>
float trilinear(const Volume<T>& v, float x, float y, float z) {
    x = std::clamp(x, 0.0f, static_cast<float>(v.nx_all - 1));
    y = std::clamp(y, 0.0f, static_cast<float>(v.ny - 1));
    z = std::clamp(z, 0.0f, static_cast<float>(v.nz - 1));
    const std::size_t i = std::min(static_cast<std::size_t>(x), v.nx_all - 2);
    const std::size_t j = std::min(static_cast<std::size_t>(y), v.ny - 2);
    const std::size_t k = std::min(static_cast<std::size_t>(z), v.nz - 2);
    const float fx = x - static_cast<float>(i), fy = y - static_cast<float>(j), fz = z - static_cast<float>(k);
    const std::size_t sy = v.nz, sx = v.ny * v.nz;
    const std::size_t il = i >= v.x0 ? std::min(i - v.x0, v.nx - 2) : 0;  // the row held
    const T* p = &v.t[il * sx + j * sy + k];
    auto f = [](T s) { return static_cast<float>(s); };
    const float c00 = f(p[0]) + fz * (f(p[1]) - f(p[0]));
    const float c01 = f(p[sy]) + fz * (f(p[sy + 1]) - f(p[sy]));
    const float c10 = f(p[sx]) + fz * (f(p[sx + 1]) - f(p[sx]));
    const float c11 = f(p[sx + sy]) + fz * (f(p[sx + sy + 1]) - f(p[sx + sy]));
    const float c0 = c00 + fy * (c01 - c00);
    const float c1 = c10 + fy * (c11 - c10);
    return (c0 + fx * (c1 - c0)) * v.scale;
}

struct Frame {
    Vec3 box_min{}, box_max{};
    Vec3 spacing{};
    SliceStack stack;
    // The samples a ray composites: x (voxel coordinate of the whole field) in [x_lo, x_hi).
    float x_lo = -std::numeric_limits<float>::infinity(), x_hi = std::numeric_limits<float>::infinity();
    bool part() const { return x_lo > -std::numeric_limits<float>::infinity() || x_hi < std::numeric_limits<float>::infinity(); }
};

Frame frame_of(const VolumeScene& scene, const Grid3& whole) {
    Frame fr;
    field_box(whole, fr.box_min, fr.box_max);
    fr.spacing = whole.spacing;
    fr.stack = slice_stack(scene.camera, fr.box_min, fr.box_max, scene.slices);
    return fr;
}

// How the samples along a ray are classified (render/scene.hpp, "Slab classification").
struct Sampling {
    Compositing mode = Compositing::Preintegrated;
    const PreintegratedTable* slabs = nullptr;  // preintegrated
    float path_over_reference = 0.0f;           // preintegrated: L / reference length of this tile
    float jitter = 0.0f;                        // jittered: this pixel's offset in [0, 1)
    bool shading = false;
    Vec3 inverse_spacing{};                     // shading: voxels per metre
};

template <class T>
Rgba cast(const Volume<T>& vol, const Blocks& blocks, const Table& table, const Frame& fr, const Camera& cam,
          const Vec3& dir, float surface_depth, const Sampling& sampling) {
    // Ray-box intersection (slab method) in world space.
    double t_near = 0.0, t_far = std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < 3; ++a) {
        if (dir[a] == 0.0) {
            if (cam.eye[a] < fr.box_min[a] || cam.eye[a] > fr.box_max[a]) return {0, 0, 0, 0};
            continue;
        }
        double t0 = (fr.box_min[a] - cam.eye[a]) / dir[a], t1 = (fr.box_max[a] - cam.eye[a]) / dir[a];
        if (t0 > t1) std::swap(t0, t1);
        t_near = std::max(t_near, t0);
        t_far = std::min(t_far, t1);
    }
    if (!(t_near <= t_far)) return {0, 0, 0, 0};
    const SliceStack& st = fr.stack;
    const double cos_theta = dir[0] * st.forward[0] + dir[1] * st.forward[1] + dir[2] * st.forward[2];
    if (!(cos_theta > 0.0)) return {0, 0, 0, 0};
    // Plane k at depth first_depth + k step meets the ray at t = depth / cos_theta.
    const double k_first = std::ceil((t_near * cos_theta - st.first_depth) / st.step - 1e-9);
    const double k_last = std::floor((t_far * cos_theta - st.first_depth) / st.step + 1e-9);
    const double k_begin = std::max(k_first, 0.0);
    double k_end = std::min(k_last, static_cast<double>(st.count - 1));
    // Planes at or behind an opaque surface are hidden.
    if (std::isfinite(surface_depth))
        k_end = std::min(k_end, std::ceil((static_cast<double>(surface_depth) - st.first_depth) / st.step) - 1.0);
    if (k_begin > k_end) return {0, 0, 0, 0};
    const double dt = st.step / cos_theta;  // path length between planes
    const double shift = sampling.mode == Compositing::Jittered ? (static_cast<double>(sampling.jitter) - 0.5) * dt : 0.0;
    const double t0 = (st.first_depth + k_begin * st.step) / cos_theta + shift;
    // Voxel coordinates of the first sample and the step between samples.
    float u[3], du[3];
    for (std::size_t a = 0; a < 3; ++a) {
        u[a] = static_cast<float>((cam.eye[a] + t0 * dir[a] - fr.box_min[a]) / fr.spacing[a]);
        du[a] = static_cast<float>(dt * dir[a] / fr.spacing[a]);
    }
    const auto count = static_cast<long>(k_end - k_begin) + 1;
    const float block = static_cast<float>(kBlock);
    float r = 0.0f, g = 0.0f, b = 0.0f, acc = 0.0f;
    const bool slabs = sampling.mode == Compositing::Preintegrated;
    // A part: the samples whose x lies in [x_lo, x_hi), consecutive along the ray (x of sample s is
    // monotonic in s). where(): -1 before them along the ray, 0 among them, 1 past them.
    const bool part = fr.part();
    auto sample_x = [&](long s) { return u[0] + static_cast<float>(s) * du[0]; };
    auto where = [&](float x) {
        if (du[0] >= 0.0f) return x < fr.x_lo ? -1 : x >= fr.x_hi ? 1 : 0;
        return x >= fr.x_hi ? -1 : x < fr.x_lo ? 1 : 0;
    };
    long s_first = 0;
    if (part) {
        long lo = 0, hi = count;  // the first sample not before the part, by bisection
        while (lo < hi) {
            const long mid = lo + (hi - lo) / 2;
            if (where(sample_x(mid)) < 0) lo = mid + 1;
            else hi = mid;
        }
        s_first = lo;
    }
    auto block_index = [&](float x, float y, float z) -> std::array<std::size_t, 3> {
        return {std::min(static_cast<std::size_t>(std::max(x, 0.0f) / block), blocks.bx_all - 1),
                std::min(static_cast<std::size_t>(std::max(y, 0.0f) / block), blocks.by - 1),
                std::min(static_cast<std::size_t>(std::max(z, 0.0f) / block), blocks.bz - 1)};
    };
    auto visible = [&](const std::array<std::size_t, 3>& i) { return blocks.at(i[0], i[1], i[2]); };
    long back_index = -1;  // preintegrated: the plane whose value `back` holds (the next slab's front)
    float back = 0.0f;
    for (long s = s_first; s < count;) {
        const float x = sample_x(s);
        const float y = u[1] + static_cast<float>(s) * du[1];
        const float z = u[2] + static_cast<float>(s) * du[2];
        if (part) {
            const int at = where(x);
            if (at > 0) break;
            if (at < 0) {
                ++s;
                continue;
            }
        }
        const auto idx = block_index(x, y, z);
        // A slab is empty when both its ends lie in empty blocks; a point when its block is empty.
        const bool empty = !visible(idx) && (!slabs || !visible(block_index(x + du[0], y + du[1], z + du[2])));
        if (empty) {
            // Steps to the block's exit along the ray; jump to the first plane past it.
            float k_exit = std::numeric_limits<float>::infinity();
            const float pos[3] = {x, y, z};
            for (std::size_t a = 0; a < 3; ++a) {
                if (du[a] > 0.0f) k_exit = std::min(k_exit, ((static_cast<float>(idx[a]) + 1.0f) * block - pos[a]) / du[a]);
                else if (du[a] < 0.0f) k_exit = std::min(k_exit, (static_cast<float>(idx[a]) * block - pos[a]) / du[a]);
            }
            // Slabs: land on the block's last plane, whose slab reaches into the next block.
            s += std::max<long>(1, static_cast<long>(std::floor(k_exit)) + (slabs ? 0 : 1));
            continue;
        }
        Rgba c;
        if (slabs) {
            const float front = back_index == s ? back : trilinear(vol, x, y, z);
            back = trilinear(vol, x + du[0], y + du[1], z + du[2]);
            back_index = ++s;
            if (std::isnan(front) || std::isnan(back)) continue;
            c = sampling.slabs->slab(front, back);
            c[3] = c[3] > 0.0f ? -std::expm1(-sampling.path_over_reference * c[3]) : 0.0f;
        } else {
            const float t = trilinear(vol, x, y, z);
            ++s;
            if (std::isnan(t)) continue;
            c = table.at(t);
        }
        const float a = c[3];
        if (!(a > 0.0f)) continue;
        if (sampling.shading) {
            const float sx = s > 0 ? static_cast<float>(s - 1) : 0.0f;  // the sample just composited
            const float px = u[0] + sx * du[0], py = u[1] + sx * du[1], pz = u[2] + sx * du[2];
            const float gx = 0.5f * (trilinear(vol, px + 1.0f, py, pz) - trilinear(vol, px - 1.0f, py, pz));
            const float gy = 0.5f * (trilinear(vol, px, py + 1.0f, pz) - trilinear(vol, px, py - 1.0f, pz));
            const float gz = 0.5f * (trilinear(vol, px, py, pz + 1.0f) - trilinear(vol, px, py, pz - 1.0f));
            if (std::abs(gx) + std::abs(gy) + std::abs(gz) >= 1e-4f) {
                const double wx = gx * sampling.inverse_spacing[0], wy = gy * sampling.inverse_spacing[1],
                             wz = gz * sampling.inverse_spacing[2];
                const double n = std::sqrt(wx * wx + wy * wy + wz * wz);
                const auto f = static_cast<float>(0.35 + 0.65 * std::abs((wx * dir[0] + wy * dir[1] + wz * dir[2]) / n));
                c[0] *= f, c[1] *= f, c[2] *= f;
            }
        }
        const float w = (1.0f - acc) * a;
        r += w * c[0], g += w * c[1], b += w * c[2];
        acc += w;
        if (acc >= kOpaque) break;
    }
    return {r, g, b, acc};
}

std::uint8_t to_byte(float v) {
    return static_cast<std::uint8_t>(std::nearbyint(std::clamp(v, 0.0f, 1.0f) * 255.0f));
}

// What lies behind the volume at a pixel: the nearest surface, else the background.
Rgba behind(const SurfaceBuffer& surf, std::size_t i, const Rgba& bg) {
    return !surf.empty && std::isfinite(surf.depth[i]) ? surf.colour[i] : bg;
}

float surface_depth(const SurfaceBuffer& surf, std::size_t i) {
    return surf.empty ? std::numeric_limits<float>::infinity() : surf.depth[i];
}

// Casts every pixel's ray through `vol` in the frame `fr` and hands put(i, c) the composited
// premultiplied colour of pixel i = py * width + px. `surf`: the surfaces rays stop at (or none).
template <class T, class Put>
void cast_pixels(const VolumeScene& scene, const Volume<T>& vol, const Frame& fr, const SurfaceBuffer* surf, Put&& put) {
    const Blocks blocks = block_grid(vol, scene.transfer);
    const std::size_t w = scene.width, h = scene.height;
    const double reference_m = scene.transfer.opacity_reference_length_m;
    const PreintegratedTable slabs =
        scene.compositing == Compositing::Preintegrated ? preintegrate(scene.transfer) : PreintegratedTable{};
    // simple_partitioner: tiles of at most kTile x kTile pixels (the table correction assumes it).
    tbb::parallel_for(tbb::blocked_range2d<std::size_t>(0, h, kTile, 0, w, kTile), [&](const auto& range) {
        Table table{&scene.transfer.lut, {}, static_cast<float>(scene.transfer.lut.size()), -1.0};
        {
            const double cx = 0.5 * static_cast<double>(range.cols().begin() + range.cols().end());
            const double cy = 0.5 * static_cast<double>(range.rows().begin() + range.rows().end());
            const Vec3 d = pixel_ray_direction(scene.camera, w, h, cx, cy);
            const double cos_theta = d[0] * fr.stack.forward[0] + d[1] * fr.stack.forward[1] + d[2] * fr.stack.forward[2];
            table.correct_for(fr.stack.step / std::max(cos_theta, 1e-6) / reference_m);
        }
        Sampling sampling{scene.compositing, &slabs, static_cast<float>(table.exponent), 0.0f, scene.shading,
                          {1.0 / fr.spacing[0], 1.0 / fr.spacing[1], 1.0 / fr.spacing[2]}};
        for (std::size_t py = range.rows().begin(); py != range.rows().end(); ++py)
            for (std::size_t px = range.cols().begin(); px != range.cols().end(); ++px) {
                const Vec3 dir = pixel_ray_direction(scene.camera, w, h, static_cast<double>(px) + 0.5,
                                                     static_cast<double>(py) + 0.5);
                const std::size_t i = py * w + px;
                if (sampling.mode == Compositing::Jittered) sampling.jitter = pixel_jitter(px, py);
                const float depth = surf ? surface_depth(*surf, i) : std::numeric_limits<float>::infinity();
                put(i, cast(vol, blocks, table, fr, scene.camera, dir, depth, sampling));
            }
    }, tbb::simple_partitioner());
}

template <class T>
void render_volume(const VolumeScene& scene, const Volume<T>& vol, const SurfaceBuffer& surf, Image& img) {
    const Frame fr = frame_of(scene, scene.field->grid());
    cast_pixels(scene, vol, fr, &surf, [&](std::size_t i, const Rgba& c) {
        const Rgba bg = behind(surf, i, scene.background);
        std::uint8_t* out = &img.rgba[i * 4];
        for (std::size_t ch = 0; ch < 3; ++ch) out[ch] = to_byte(c[ch] + (1.0f - c[3]) * bg[ch]);
        out[3] = to_byte(c[3] + (1.0f - c[3]) * bg[3]);
    });
}

bool has_nan(const ScalarField3D& field) {
    return field.visit([](const auto& v) { return std::any_of(v.begin(), v.end(), [](auto x) { return std::isnan(x); }); });
}

}  // namespace

Image render_raycast(const VolumeScene& scene) {
    if (scene.width == 0 || scene.height == 0) throw std::invalid_argument("image width and height must be > 0");
    if (scene.slices < 1) throw std::invalid_argument("slices must be >= 1");
    const TransferFunction& tf = scene.transfer;
    if (scene.field && tf.lut.empty()) throw std::invalid_argument("the transfer function has no table");
    if (scene.field && !(tf.opacity_reference_length_m > 0.0))
        throw std::invalid_argument("the opacity reference length must be > 0");
    Image img;
    img.width = scene.width;
    img.height = scene.height;
    img.rgba.resize(scene.width * scene.height * 4);
    const SurfaceBuffer surf = rasterize_surfaces(scene);
    for (std::size_t p = 0; p < scene.width * scene.height; ++p) {
        const Rgba bg = behind(surf, p, scene.background);
        for (std::size_t c = 0; c < 4; ++c) img.rgba[p * 4 + c] = to_byte(bg[c]);
    }
    if (!scene.field) return img;
    const Grid3& g = scene.field->grid();
    // A box without volume (a dimension of 1 sample) has nothing for a ray to cross.
    if (g.dims[0] < 2 || g.dims[1] < 2 || g.dims[2] < 2) return img;
    TexturePrecision precision = scene.precision;
    if (precision == TexturePrecision::U8 && has_nan(*scene.field)) precision = TexturePrecision::F16;
    if (precision == TexturePrecision::U8) render_volume(scene, classify<std::uint8_t>(*scene.field, tf, precision), surf, img);
    else render_volume(scene, classify<float>(*scene.field, tf, precision), surf, img);
    return img;
}

namespace {

void check_scene(const VolumeScene& scene) {
    if (scene.width == 0 || scene.height == 0) throw std::invalid_argument("image width and height must be > 0");
    if (scene.slices < 1) throw std::invalid_argument("slices must be >= 1");
    if (!scene.field) throw std::invalid_argument("a part of a ray cast needs the field's piece");
    if (scene.transfer.lut.empty()) throw std::invalid_argument("the transfer function has no table");
    if (!(scene.transfer.opacity_reference_length_m > 0.0))
        throw std::invalid_argument("the opacity reference length must be > 0");
    if (!scene.meshes.empty() || !scene.lines.empty())
        throw std::invalid_argument("a part of a ray cast draws no meshes or lines (their depth is not composited)");
}

// The part's x range in voxel coordinates of the whole field, as cast() compares sample x with it:
// the same floats for two parts that share a boundary.
float voxel_x(double world_x, const Grid3& whole) {
    return static_cast<float>((world_x - whole.origin[0]) / whole.spacing[0]);
}

}  // namespace

RowSpan raycast_part_rows(const VolumeScene& scene, const RaycastPart& part) {
    const Grid3& g = part.whole;
    const std::size_t n = g.dims[0];
    if (n < 2 || !(part.x_lo < part.x_hi) || !(g.spacing[0] > 0.0)) return {};
    const double last = static_cast<double>(n - 1);
    const double a = std::clamp(static_cast<double>(voxel_x(part.x_lo, g)), 0.0, last);
    const double b = std::clamp(static_cast<double>(voxel_x(part.x_hi, g)), 0.0, last);
    // Preintegrated: each slab's back end, one step along the ray. The step's x extent per ray,
    // step |d_x| / (d . forward), is largest at a corner of the image (d_x / (d . forward) is affine
    // on the image plane).
    double reach = 0.0;
    if (scene.compositing == Compositing::Preintegrated) {
        Vec3 lo, hi;
        field_box(g, lo, hi);
        const SliceStack st = slice_stack(scene.camera, lo, hi, scene.slices);
        for (double y : {0.0, static_cast<double>(scene.height)})
            for (double x : {0.0, static_cast<double>(scene.width)}) {
                const Vec3 d = pixel_ray_direction(scene.camera, scene.width, scene.height, x, y);
                const double c = d[0] * st.forward[0] + d[1] * st.forward[1] + d[2] * st.forward[2];
                if (c > 1e-6) reach = std::max(reach, st.step * std::abs(d[0]) / c / g.spacing[0]);
            }
    }
    // Trilinear samples read rows floor(x) and floor(x) + 1, shading one more either side; one row
    // of margin for rounding.
    const double side = scene.shading ? 1.0 : 0.0;
    const double first = std::max(0.0, std::floor(a - reach) - side - 1.0);
    const double end = std::min(last, std::floor(b + reach) + 2.0 + side) + 1.0;
    // Whole blocks of empty-space skipping, so that the part's blocks are render_raycast's.
    auto lo_row = static_cast<std::size_t>(first), hi_row = static_cast<std::size_t>(end) - 1;  // inclusive
    lo_row -= lo_row % kBlock;
    hi_row = std::min(n - 1, (hi_row + kBlock - 1) / kBlock * kBlock);
    return {lo_row, hi_row + 1};
}

PartialImage render_raycast_part(const VolumeScene& scene, const RaycastPart& part) {
    check_scene(scene);
    PartialImage out;
    out.width = scene.width;
    out.height = scene.height;
    out.rgba.assign(scene.width * scene.height * 4, 0.0f);
    const Grid3& whole = part.whole;
    if (whole.dims[0] < 2 || whole.dims[1] < 2 || whole.dims[2] < 2) return out;  // nothing to cross
    const Grid3& pg = scene.field->grid();
    for (std::size_t a = 0; a < 3; ++a) {
        if (!(whole.spacing[a] > 0.0)) throw std::invalid_argument("the field's spacing must be positive");
        const double tol = 1e-6 * whole.spacing[a];
        if (std::abs(pg.spacing[a] - whole.spacing[a]) > tol || (a > 0 && (pg.dims[a] != whole.dims[a] ||
                                                                           std::abs(pg.origin[a] - whole.origin[a]) > tol)))
            throw std::invalid_argument("the piece does not lie on the whole field's lattice");
    }
    const RowSpan need = raycast_part_rows(scene, part);
    if (need.end <= need.begin) return out;
    const double offset = (pg.origin[0] - whole.origin[0]) / whole.spacing[0];
    const auto first = static_cast<long long>(std::llround(offset));
    if (std::abs(offset - static_cast<double>(first)) > 1e-6)
        throw std::invalid_argument("the piece does not lie on the whole field's lattice");
    if (first > static_cast<long long>(need.begin) ||
        first + static_cast<long long>(pg.dims[0]) < static_cast<long long>(need.end))
        throw std::invalid_argument("the piece lacks rows the part reads (raycast_part_rows)");
    Frame fr = frame_of(scene, whole);
    fr.x_lo = voxel_x(part.x_lo, whole);
    fr.x_hi = voxel_x(part.x_hi, whole);
    const auto local = static_cast<std::size_t>(static_cast<long long>(need.begin) - first);
    const std::size_t rows = need.end - need.begin;
    auto put = [&](std::size_t i, const Rgba& c) { std::copy(c.begin(), c.end(), &out.rgba[i * 4]); };
    const TransferFunction& tf = scene.transfer;
    if (scene.precision == TexturePrecision::U8)
        cast_pixels(scene, classify<std::uint8_t>(*scene.field, tf, scene.precision, local, rows, need.begin, whole.dims[0]),
                    fr, nullptr, put);
    else
        cast_pixels(scene, classify<float>(*scene.field, tf, scene.precision, local, rows, need.begin, whole.dims[0]), fr,
                    nullptr, put);
    return out;
}

int ray_x_sign(const Camera& cam, std::size_t width, std::size_t height, std::size_t px, std::size_t py) {
    const Vec3 d = pixel_ray_direction(cam, width, height, static_cast<double>(px) + 0.5, static_cast<double>(py) + 0.5);
    return d[0] > 0.0 ? 1 : d[0] < 0.0 ? -1 : 0;
}

void composite_beyond(PartialImage& acc, const PartialImage& beyond, const Camera& cam) {
    if (acc.width != beyond.width || acc.height != beyond.height || acc.rgba.size() != beyond.rgba.size())
        throw std::invalid_argument("the partial images differ in size");
    const std::size_t w = acc.width, h = acc.height;
    tbb::parallel_for(std::size_t{0}, h, [&](std::size_t py) {
        for (std::size_t px = 0; px < w; ++px) {
            float* a = &acc.rgba[(py * w + px) * 4];
            const float* b = &beyond.rgba[(py * w + px) * 4];
            if (b[3] == 0.0f && b[0] == 0.0f && b[1] == 0.0f && b[2] == 0.0f) continue;
            // Front over back: C = C_front + (1 - A_front) C_back, the same for alpha. A front that
            // is opaque (its ray terminated) hides the back, as the whole ray stops there.
            if (ray_x_sign(cam, w, h, px, py) >= 0) {
                if (a[3] >= kOpaque) continue;
                const float t = 1.0f - a[3];
                for (int c = 0; c < 4; ++c) a[c] += t * b[c];
            } else if (b[3] >= kOpaque) {
                std::copy(b, b + 4, a);
            } else {
                const float t = 1.0f - b[3];
                for (int c = 0; c < 4; ++c) a[c] = b[c] + t * a[c];
            }
        }
    });
}

Image finish_partial(const PartialImage& partial, const Rgba& background) {
    Image img;
    img.width = partial.width;
    img.height = partial.height;
    img.rgba.resize(partial.width * partial.height * 4);
    for (std::size_t i = 0; i < partial.width * partial.height; ++i) {
        const float* c = &partial.rgba[i * 4];
        std::uint8_t* out = &img.rgba[i * 4];
        for (std::size_t ch = 0; ch < 3; ++ch) out[ch] = to_byte(c[ch] + (1.0f - c[3]) * background[ch]);
        out[3] = to_byte(c[3] + (1.0f - c[3]) * background[3]);
    }
    return img;
}

}  // namespace pf::render
