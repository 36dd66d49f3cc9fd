#include "kernels/field_lines/field_lines.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <variant>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>

namespace pf::kernels {
namespace {

using Vertex = std::array<float, 3>;

constexpr std::uint64_t mix64(std::uint64_t z) {  // splitmix64 finaliser
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

// A counter-based uniform number in [0, 1): the same for (seed, index, stream) on any thread.
double uniform01(std::uint64_t seed, std::uint64_t index, std::uint64_t stream) {
    const std::uint64_t h = mix64(mix64(seed * 0x9e3779b97f4a7c15ULL + stream) ^ (index + 0x632be59bd9b4e019ULL));
    return static_cast<double>(h >> 11) * 0x1.0p-53;
}

Vec3 add(const Vec3& a, double s, const Vec3& b) { return {a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double dist2(const Vec3& a, const Vec3& b) {
    const Vec3 d{a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    return dot(d, d);
}
// Squared distance from p to the segment [a, b].
double segment_dist2(const Vec3& p, const Vec3& a, const Vec3& b) {
    const Vec3 ab{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, ap{p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    const double l2 = dot(ab, ab);
    const double t = l2 > 0 ? std::clamp(dot(ap, ab) / l2, 0.0, 1.0) : 0.0;
    return dist2(p, add(a, t, ab));
}
Vertex to_vertex(const Vec3& p) {
    return {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
}

// The field at one point: the unit direction of its in-box part (components on one-sample
// axes left out) and |F| (all components).
struct Sample {
    Vec3 dir{0, 0, 0};
    double mag = 0;
    bool finite = false;
    bool moves = false;  // dir is defined (the in-box part is not zero)
};

// Trilinear interpolation of the three components; a point outside the box is clamped onto it.
template <class T>
class Sampler {
public:
    explicit Sampler(const VectorField3D& f) : g_(f.grid()) {
        for (int c = 0; c < 3; ++c) c_[c] = std::get<SampleArray<T>>(f.component(c)).data();
        field_line_box(g_, lo_, hi_);
        const std::size_t stride[3] = {g_.dims[1] * g_.dims[2], g_.dims[2], 1};
        for (std::size_t a = 0; a < 3; ++a) {
            flat_[a] = g_.dims[a] < 2;
            inv_[a] = 1.0 / g_.spacing[a];
            stride_[a] = stride[a];
        }
    }
    const Vec3& lo() const { return lo_; }
    const Vec3& hi() const { return hi_; }
    bool flat(std::size_t a) const { return flat_[a]; }

    Sample operator()(const Vec3& p) const {
        std::size_t base = 0;
        double w[3];
        std::size_t d[3];
        for (std::size_t a = 0; a < 3; ++a) {
            if (flat_[a]) {
                w[a] = 0, d[a] = 0;
                continue;
            }
            const double top = static_cast<double>(g_.dims[a] - 1);
            const double u = std::clamp((p[a] - lo_[a]) * inv_[a], 0.0, top);
            const std::size_t i = std::min(static_cast<std::size_t>(u), g_.dims[a] - 2);
            w[a] = u - static_cast<double>(i);
            d[a] = stride_[a];
            base += i * stride_[a];
        }
        Sample s;
        Vec3 v{};
        for (std::size_t c = 0; c < 3; ++c) {
            const T* q = c_[c] + base;
            const auto at = [&](std::size_t o) { return static_cast<double>(q[o]); };
            const double x00 = at(0) + w[2] * (at(d[2]) - at(0));
            const double x01 = at(d[1]) + w[2] * (at(d[1] + d[2]) - at(d[1]));
            const double x10 = at(d[0]) + w[2] * (at(d[0] + d[2]) - at(d[0]));
            const double x11 = at(d[0] + d[1]) + w[2] * (at(d[0] + d[1] + d[2]) - at(d[0] + d[1]));
            const double y0 = x00 + w[1] * (x01 - x00), y1 = x10 + w[1] * (x11 - x10);
            v[c] = y0 + w[0] * (y1 - y0);
        }
        s.finite = std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
        if (!s.finite) return s;
        s.mag = std::sqrt(dot(v, v));
        for (std::size_t a = 0; a < 3; ++a)
            if (flat_[a]) v[a] = 0;
        const double n = std::sqrt(dot(v, v));
        s.moves = n > 0;
        if (s.moves)
            for (std::size_t a = 0; a < 3; ++a) s.dir[a] = v[a] / n;
        return s;
    }

private:
    Grid3 g_;
    const T* c_[3] = {nullptr, nullptr, nullptr};
    Vec3 lo_{}, hi_{};
    bool flat_[3] = {false, false, false};
    double inv_[3] = {1, 1, 1};
    std::size_t stride_[3] = {0, 0, 0};
};

// One direction from the seed (the seed itself not included).
struct Half {
    std::vector<Vertex> vertices;
    std::vector<float> magnitude;
    double length = 0;
    std::size_t steps = 0;
    bool closed = false;
    bool budget = false;  // stopped by max_length or max_steps
};

// A point a half may close onto (besides its seed): the end of the other half.
struct End {
    Vec3 p{};
    float magnitude = 0;
};

struct TraceConsts {
    double cell;          // m
    double min_magnitude; // absolute
    double close2;        // squared closure distance, m^2 (0: off)
    double away2;         // squared distance to have gone away before a closure counts
};

// Dormand-Prince 5(4) tableau; the 5th-order weights are the 7th row (FSAL).
constexpr double kA[7][6] = {
    {0, 0, 0, 0, 0, 0},
    {1.0 / 5, 0, 0, 0, 0, 0},
    {3.0 / 40, 9.0 / 40, 0, 0, 0, 0},
    {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0, 0},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0, 0},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656, 0},
    {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
};
// 5th minus 4th order weights: the local error estimate.
constexpr double kE[7] = {71.0 / 57600, 0, -71.0 / 16695, 71.0 / 1920, -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

// Where the segment a -> b leaves the box: a + t (b - a), snapped onto the face it crosses.
Vec3 clip_to_box(const Vec3& a, const Vec3& b, const Vec3& lo, const Vec3& hi) {
    double t = 1;
    for (std::size_t x = 0; x < 3; ++x) {
        if (b[x] > hi[x] && b[x] != a[x]) t = std::min(t, (hi[x] - a[x]) / (b[x] - a[x]));
        if (b[x] < lo[x] && b[x] != a[x]) t = std::min(t, (lo[x] - a[x]) / (b[x] - a[x]));
    }
    t = std::clamp(t, 0.0, 1.0);
    Vec3 p{};
    for (std::size_t x = 0; x < 3; ++x) p[x] = std::clamp(a[x] + t * (b[x] - a[x]), lo[x], hi[x]);
    return p;
}

bool inside(const Vec3& p, const Vec3& lo, const Vec3& hi) {
    for (std::size_t x = 0; x < 3; ++x)
        if (!(p[x] >= lo[x] && p[x] <= hi[x])) return false;
    return true;
}

// Traces from `seed` (where the field is s0) along sign * F, within the length and step budgets.
// The OpenCL kernel in nodes/FieldLines.cpp repeats this operation for operation: change both.
// The step factor's (.)^(1/4) is sqrt(sqrt(.)), correctly rounded everywhere (pow is not: PoCL's
// differs from glibc's in the last bit, enough for the step controller to take other steps).
template <class T>
void trace_half(const Sampler<T>& field, const Vec3& seed, const Sample& s0, double sign, double max_length,
                std::size_t max_steps, const FieldLineOptions& opt, const TraceConsts& k, const End* other,
                const std::function<bool()>& cancelled, Half& out) {
    const bool adaptive = opt.integrator == FieldLineIntegrator::RK45;
    const double hmin = opt.min_step * k.cell, hmax = opt.max_step * k.cell;
    double h = adaptive ? std::min(hmax, std::max(hmin, 0.5 * k.cell)) : opt.step * k.cell;
    const auto dir = [&](const Sample& s) { return Vec3{sign * s.dir[0], sign * s.dir[1], sign * s.dir[2]}; };
    Vec3 y = seed;
    Vec3 f0 = dir(s0);
    double away2 = 0;  // largest squared distance from the seed so far
    const double end = max_length * (1 - 1e-12);
    Vec3 kk[7];
    while (out.steps < max_steps && out.length < end) {
        if ((out.steps & 63) == 0 && cancelled()) return;
        const double hh = std::min(h, max_length - out.length);
        Vec3 yn{};
        Sample sn;
        double err = 0;
        kk[0] = f0;
        bool bad = false;
        if (adaptive) {
            for (int st = 1; st < 7 && !bad; ++st) {
                Vec3 p = y;
                for (int j = 0; j < st; ++j) p = add(p, hh * kA[st][j], kk[j]);
                const Sample s = field(p);
                bad = !s.finite;
                kk[st] = dir(s);
                if (st == 6) yn = p, sn = s;
            }
            if (bad) {  // a stage sampled a cell with a NaN/Inf corner: home in on it, then stop
                if (hh > hmin * (1 + 1e-9)) {
                    h = std::max(hmin, 0.25 * hh);
                    continue;
                }
                return;
            }
            Vec3 e{0, 0, 0};
            for (int j = 0; j < 7; ++j) e = add(e, hh * kE[j], kk[j]);
            err = std::sqrt(dot(e, e));
            if (err > opt.tolerance * hh && hh > hmin * (1 + 1e-9)) {
                h = std::max(hmin, hh * std::max(0.2, 0.9 * std::sqrt(std::sqrt(opt.tolerance * hh / err))));
                continue;  // rejected
            }
        } else {
            const Sample s1 = field(add(y, 0.5 * hh, kk[0]));
            kk[1] = dir(s1);
            const Sample s2 = field(add(y, 0.5 * hh, kk[1]));
            kk[2] = dir(s2);
            const Sample s3 = field(add(y, hh, kk[2]));
            kk[3] = dir(s3);
            if (!s1.finite || !s2.finite || !s3.finite) return;
            yn = y;
            for (int j = 0; j < 4; ++j) yn = add(yn, hh * (j == 0 || j == 3 ? 1.0 : 2.0) / 6, kk[j]);
            sn = field(yn);
            if (!sn.finite) return;
        }
        const bool leaves = !inside(yn, field.lo(), field.hi());
        double step = hh;
        if (leaves) {
            const Vec3 c = clip_to_box(y, yn, field.lo(), field.hi());
            step = std::sqrt(dist2(c, y));
            sn = field(c);
            yn = c;
            if (!sn.finite || step <= 1e-9 * k.cell) return;
        }
        if (k.close2 > 0 && away2 > k.away2) {
            const bool home = segment_dist2(seed, y, yn) <= k.close2;
            if (home || (other && segment_dist2(other->p, y, yn) <= k.close2)) {
                const End e = home ? End{seed, static_cast<float>(s0.mag)} : *other;
                out.length += std::sqrt(dist2(e.p, y));
                out.vertices.push_back(to_vertex(e.p));
                out.magnitude.push_back(e.magnitude);
                out.closed = true;
                ++out.steps;
                return;
            }
        }
        if (sn.mag < k.min_magnitude) {  // the weak-field point is not kept
            if (adaptive && hh > hmin * (1 + 1e-9)) {
                h = std::max(hmin, 0.25 * hh);  // home in on where |F| falls below the threshold
                continue;
            }
            return;
        }
        out.vertices.push_back(to_vertex(yn));
        out.magnitude.push_back(static_cast<float>(sn.mag));
        out.length += step;
        ++out.steps;
        away2 = std::max(away2, dist2(seed, yn));
        const Vec3 fn = dir(sn);
        // Stop: left the box, the in-box field vanished, or it turned back (a sink, source or null).
        if (leaves || !sn.moves || dot(fn, f0) < 0) return;
        y = yn;
        f0 = fn;
        if (adaptive) {
            const double grow = err > 0 ? 0.9 * std::sqrt(std::sqrt(opt.tolerance * hh / err)) : 5.0;
            h = std::clamp(hh * std::clamp(grow, 0.2, 5.0), hmin, hmax);
        }
    }
    out.budget = true;
}

Polylines empty_lines() {
    Polylines p;
    p.vertex_scalars["magnitude"];
    p.vertex_scalars["seed"];
    return p;
}

template <class T>
struct Tracer {
    const Sampler<T>& field;
    const FieldLineOptions& opt;
    TraceConsts k;
    double max_length;
    const std::function<bool()>& cancelled;

    // The line of one seed: vertices in the field's direction. Empty when it does not move.
    void line(const Vec3& seed, Half& fwd, Half& bwd, Sample& s0) const {
        if (!inside(seed, field.lo(), field.hi())) return;
        s0 = field(seed);
        if (!s0.finite || !s0.moves || s0.mag < k.min_magnitude) return;
        const bool both = opt.forward && opt.backward;
        const std::size_t fsteps = both ? (opt.max_steps + 1) / 2 : opt.max_steps;
        const double flen = both ? 0.5 * max_length : max_length;
        if (opt.forward) trace_half(field, seed, s0, 1.0, flen, fsteps, opt, k, nullptr, cancelled, fwd);
        if (!opt.backward || fwd.closed) return;
        // A loop longer than the forward half's budget closes where the backward half meets its end.
        End end;
        const bool open_loop = fwd.budget && !fwd.vertices.empty();
        if (open_loop) {
            const Vertex& v = fwd.vertices.back();
            end = {{v[0], v[1], v[2]}, fwd.magnitude.back()};
        }
        trace_half(field, seed, s0, -1.0, max_length - fwd.length, opt.max_steps - fwd.steps, opt, k,
                   open_loop ? &end : nullptr, cancelled, bwd);
    }
};

template <class T>
Polylines trace(const VectorField3D& f, const std::vector<Vec3>& seeds, const FieldLineOptions& opt,
                const Progress& ph, FieldLineStats* stats) {
    const Sampler<T> field(f);
    const double cell = field_line_cell(f.grid());
    double max_length = opt.max_length;
    if (max_length <= 0) max_length = 2 * std::sqrt(dist2(field.lo(), field.hi()));
    const double close = opt.closure_distance * cell;
    const double away = std::max(4.0, 2.0 * opt.closure_distance) * cell;
    const Tracer<T> tracer{field, opt, {cell, opt.min_magnitude, close * close, away * away}, max_length, ph.cancelled};

    struct Line {
        std::vector<Vertex> v;
        std::vector<float> m;
        bool closed = false;
    };
    const std::size_t n = seeds.size();
    std::vector<Line> lines(n);
    const std::size_t chunk = std::max<std::size_t>(64, (n + 49) / 50);
    for (std::size_t first = 0; first < n; first += chunk) {
        const std::size_t last = std::min(n, first + chunk);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last, 1), [&](const auto& r) {
            for (std::size_t i = r.begin(); i != r.end() && !ph.cancelled(); ++i) {
                Half fwd, bwd;
                Sample s0;
                tracer.line(seeds[i], fwd, bwd, s0);
                if (fwd.vertices.empty() && bwd.vertices.empty()) continue;
                Line& l = lines[i];
                l.v.reserve(fwd.vertices.size() + bwd.vertices.size() + 1);
                l.v.assign(bwd.vertices.rbegin(), bwd.vertices.rend());
                l.m.assign(bwd.magnitude.rbegin(), bwd.magnitude.rend());
                l.v.push_back(to_vertex(seeds[i]));
                l.m.push_back(static_cast<float>(s0.mag));
                l.v.insert(l.v.end(), fwd.vertices.begin(), fwd.vertices.end());
                l.m.insert(l.m.end(), fwd.magnitude.begin(), fwd.magnitude.end());
                l.closed = fwd.closed || bwd.closed;
            }
        });
        if (ph.cancelled()) return empty_lines();
        if (ph.progress) ph.progress(static_cast<double>(last) / static_cast<double>(n));
    }
    Polylines out = empty_lines();
    std::size_t total = 0;
    for (const Line& l : lines) total += l.v.size();
    if (total > std::numeric_limits<std::uint32_t>::max()) {  // Polylines offsets are 32-bit
        if (stats) *stats = {0, 0, total};
        return empty_lines();
    }
    out.vertices.reserve(total);
    auto& mag = out.vertex_scalars["magnitude"];
    auto& index = out.vertex_scalars["seed"];
    mag.reserve(total);
    index.reserve(total);
    FieldLineStats st;
    for (std::size_t i = 0; i < n; ++i) {
        Line& l = lines[i];
        if (l.v.size() < 2) {
            ++st.dropped;
            continue;
        }
        st.closed += l.closed ? 1 : 0;
        out.vertices.insert(out.vertices.end(), l.v.begin(), l.v.end());
        mag.insert(mag.end(), l.m.begin(), l.m.end());
        index.insert(index.end(), l.v.size(), static_cast<float>(i));
        out.offsets.push_back(static_cast<std::uint32_t>(out.vertices.size()));
        l = Line{};
    }
    if (stats) *stats = st;
    return out;
}

template <class T>
double max_magnitude(const VectorField3D& f) {
    const T* c[3];
    for (int a = 0; a < 3; ++a) c[a] = std::get<SampleArray<T>>(f.component(a)).data();
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(0, f.size(), 1 << 16), 0.0,
        [&](const auto& r, double m) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const double x = c[0][i], y = c[1][i], z = c[2][i];
                const double v = std::sqrt(x * x + y * y + z * z);
                if (std::isfinite(v)) m = std::max(m, v);
            }
            return m;
        },
        [](double a, double b) { return std::max(a, b); });
}

template <class T>
std::vector<Vec3> random_seeds(const VectorField3D& f, std::size_t count, std::uint64_t seed) {
    const T* c[3];
    for (int a = 0; a < 3; ++a) c[a] = std::get<SampleArray<T>>(f.component(a)).data();
    const auto weight = [&](std::size_t i) {
        const double x = c[0][i], y = c[1][i], z = c[2][i];
        const double v = std::sqrt(x * x + y * y + z * z);
        return std::isfinite(v) ? v : 0.0;
    };
    // Sums of blocks of kBlock voxels (each summed in order), then their running total.
    constexpr std::size_t kBlock = 256;
    const std::size_t n = f.size(), blocks = (n + kBlock - 1) / kBlock;
    std::vector<double> cum(blocks + 1, 0.0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 64), [&](const auto& r) {
        for (std::size_t b = r.begin(); b != r.end(); ++b) {
            double s = 0;
            for (std::size_t i = b * kBlock, e = std::min(n, i + kBlock); i < e; ++i) s += weight(i);
            cum[b + 1] = s;
        }
    });
    std::size_t last_positive = 0;
    for (std::size_t b = 0; b < blocks; ++b) {
        if (cum[b + 1] > 0) last_positive = b;
        cum[b + 1] += cum[b];
    }
    const double total = cum[blocks];
    if (!(total > 0) || !std::isfinite(total)) return {};
    const Grid3& g = f.grid();
    Vec3 lo, hi;
    field_line_box(g, lo, hi);
    std::vector<Vec3> out(count);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 256), [&](const auto& r) {
        for (std::size_t s = r.begin(); s != r.end(); ++s) {
            const double target = uniform01(seed, s, 0) * total;
            const auto it = std::upper_bound(cum.begin() + 1, cum.end(), target);
            std::size_t b = static_cast<std::size_t>(it - cum.begin()) - 1;
            if (b >= blocks || !(cum[b + 1] > cum[b])) b = last_positive;
            double acc = cum[b];
            std::size_t voxel = b * kBlock, chosen = voxel;
            for (std::size_t e = std::min(n, voxel + kBlock); voxel < e; ++voxel) {
                const double w = weight(voxel);
                if (w <= 0) continue;
                chosen = voxel;
                acc += w;
                if (acc > target) break;
            }
            const std::size_t idx[3] = {chosen / (g.dims[1] * g.dims[2]), chosen / g.dims[2] % g.dims[1],
                                        chosen % g.dims[2]};
            for (std::size_t a = 0; a < 3; ++a) {
                const double x = g.origin[a] + static_cast<double>(idx[a]) * g.spacing[a];
                const double l = std::max(lo[a], x - 0.5 * g.spacing[a]), h = std::min(hi[a], x + 0.5 * g.spacing[a]);
                out[s][a] = g.dims[a] < 2 ? lo[a] : std::clamp(l + uniform01(seed, s, 1 + a) * (h - l), lo[a], hi[a]);
            }
        }
    });
    return out;
}

}  // namespace

void field_line_box(const Grid3& g, Vec3& lo, Vec3& hi) {
    for (std::size_t a = 0; a < 3; ++a) {
        lo[a] = g.origin[a];
        hi[a] = g.origin[a] + static_cast<double>(g.dims[a] > 0 ? g.dims[a] - 1 : 0) * g.spacing[a];
    }
}

double field_line_cell(const Grid3& g) {
    double cell = std::numeric_limits<double>::infinity();
    for (std::size_t a = 0; a < 3; ++a)
        if (g.dims[a] > 1) cell = std::min(cell, g.spacing[a]);
    if (std::isinf(cell)) cell = std::min({g.spacing[0], g.spacing[1], g.spacing[2]});
    return cell;
}

double field_line_max_magnitude(const VectorField3D& f) {
    if (f.precision() == Precision::Float32) return max_magnitude<float>(f);
    return max_magnitude<double>(f);
}

std::vector<Vec3> field_line_lattice_seeds(const Grid3& g, std::size_t count) {
    Vec3 lo, hi;
    field_line_box(g, lo, hi);
    Vec3 ext{};
    double volume = 1;
    int dims = 0;
    for (std::size_t a = 0; a < 3; ++a) {
        ext[a] = hi[a] - lo[a];
        if (ext[a] > 0) volume *= ext[a], ++dims;
    }
    std::array<std::size_t, 3> m{1, 1, 1};
    if (dims > 0 && count > 1) {
        // Same spacing c on every axis with extent; search c around (volume / count)^(1/dims)
        // for the lattice whose size is nearest to count.
        const double c0 = std::pow(volume / static_cast<double>(count), 1.0 / dims);
        const auto counts = [&](double c) {
            std::array<std::size_t, 3> r{1, 1, 1};
            for (std::size_t a = 0; a < 3; ++a)
                if (ext[a] > 0) r[a] = static_cast<std::size_t>(std::clamp(std::round(ext[a] / c), 1.0, 1e7));
            return r;
        };
        double best = std::numeric_limits<double>::infinity();
        for (int s = -480; s <= 480; ++s) {
            const auto r = counts(c0 * std::exp2(s / 48.0));
            const double size = static_cast<double>(r[0]) * static_cast<double>(r[1]) * static_cast<double>(r[2]);
            const double miss = std::abs(std::log(size / static_cast<double>(count)));
            if (miss < best - 1e-12) best = miss, m = r;
        }
    }
    std::vector<Vec3> out;
    out.reserve(m[0] * m[1] * m[2]);
    const auto coord = [&](std::size_t a, std::size_t j) {
        return ext[a] > 0 ? lo[a] + (static_cast<double>(j) + 0.5) * ext[a] / static_cast<double>(m[a]) : lo[a];
    };
    for (std::size_t i = 0; i < m[0]; ++i)
        for (std::size_t j = 0; j < m[1]; ++j)
            for (std::size_t l = 0; l < m[2]; ++l) out.push_back({coord(0, i), coord(1, j), coord(2, l)});
    return out;
}

std::vector<Vec3> field_line_random_seeds(const VectorField3D& f, std::size_t count, std::uint64_t seed) {
    if (f.size() == 0 || count == 0) return {};
    if (f.precision() == Precision::Float32) return random_seeds<float>(f, count, seed);
    return random_seeds<double>(f, count, seed);
}

Polylines trace_field_lines(const VectorField3D& f, const std::vector<Vec3>& seeds, const FieldLineOptions& opt,
                            const Progress& ph, FieldLineStats* stats) {
    if (f.size() == 0 || seeds.empty()) {
        if (stats) *stats = {0, seeds.size(), 0};
        return empty_lines();
    }
    if (f.precision() == Precision::Float32) return trace<float>(f, seeds, opt, ph, stats);
    return trace<double>(f, seeds, opt, ph, stats);
}

}  // namespace pf::kernels
