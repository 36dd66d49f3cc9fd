#include "kernels/isosurface/marching_cubes.hpp"

#include "core/sample_memory.hpp"
#include "kernels/isosurface/marching_cubes_table.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>

namespace pf::kernels {
namespace {

// ---- data range and automatic iso-value ----

template <class T>
FieldRange range_of(const SampleArray<T>& v, std::size_t begin, std::size_t end) {
    auto join = [](FieldRange a, const FieldRange& b) {
        if (b.finite) {
            a.min = a.finite ? std::min(a.min, b.min) : b.min;
            a.max = a.finite ? std::max(a.max, b.max) : b.max;
        }
        a.max_abs = std::max(a.max_abs, b.max_abs);
        a.finite += b.finite;
        a.nonfinite += b.nonfinite;
        return a;
    };
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(begin, end, std::size_t{1} << 16), FieldRange{},
        [&](const auto& r, FieldRange acc) {
            double lo = std::numeric_limits<double>::infinity(), hi = -lo;
            std::size_t finite = 0;
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const double x = static_cast<double>(v[i]);
                if (!std::isfinite(x)) continue;
                lo = std::min(lo, x), hi = std::max(hi, x), ++finite;
            }
            FieldRange part;
            if (finite) part.min = lo, part.max = hi, part.max_abs = std::max(-lo, hi);
            part.finite = finite;
            part.nonfinite = r.size() - finite;
            return join(acc, part);
        },
        join);
}

constexpr std::size_t kBins = 4096;

// Counts of |v| in kBins bins over [0, max_abs]: [0, kBins) negative values, [kBins, 2 kBins) the others.
template <class T>
std::vector<std::uint64_t> abs_histogram(const SampleArray<T>& v, double max_abs, std::size_t begin, std::size_t end) {
    using Hist = std::vector<std::uint64_t>;
    const double scale = static_cast<double>(kBins) / max_abs;
    return tbb::parallel_reduce(
        tbb::blocked_range<std::size_t>(begin, end, std::size_t{1} << 18), Hist(2 * kBins, 0),
        [&](const auto& r, Hist h) {
            for (std::size_t i = r.begin(); i != r.end(); ++i) {
                const double x = static_cast<double>(v[i]);
                if (!std::isfinite(x)) continue;
                const auto b = std::min(kBins - 1, static_cast<std::size_t>(std::abs(x) * scale));
                ++h[b + (x < 0 ? 0 : kBins)];
            }
            return h;
        },
        [](Hist a, const Hist& b) {
            for (std::size_t i = 0; i < a.size(); ++i) a[i] += b[i];
            return a;
        });
}

// ---- the triangulation: 6 tetrahedra per cube ----

// Cube corner c = bx + 2 by + 4 bz. Tetrahedron p (a permutation of the axes a, b, c) has the
// corners 0, e_a, e_a + e_b, 7: a chain, so every edge joins a corner to a superset of its bits
// and runs along one of the 7 positive lattice directions d (bit mask, 1..7) from its lower end.
// Neighbouring cubes split their common face along the same diagonal: the mesh is conforming.
constexpr std::array<std::array<int, 3>, 6> kPermutations{
    {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};

// An edge: lower corner lo and direction d.
struct Edge {
    std::uint8_t lo = 0;
    std::uint8_t d = 0;
};

struct TetCase {
    std::array<std::array<Edge, 3>, 2> tri{};
    int count = 0;
};

// tables[t][m]: triangles of tetrahedron t when its corners with bit r of m set are above.
using TetTables = std::array<std::array<TetCase, 16>, 6>;

Vec3 corner_pos(int c) { return {double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)}; }
Vec3 sub(Vec3 a, Vec3 b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(Vec3 a, Vec3 b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(Vec3 a, Vec3 b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

TetTables make_tables() {
    TetTables tables{};
    for (std::size_t t = 0; t < 6; ++t) {
        const auto& p = kPermutations[t];
        const std::array<int, 4> corner{0, 1 << p[0], (1 << p[0]) | (1 << p[1]), 7};
        auto edge = [&](int r, int s) {
            const int a = std::min(corner[std::size_t(r)], corner[std::size_t(s)]);
            const int b = std::max(corner[std::size_t(r)], corner[std::size_t(s)]);
            return Edge{std::uint8_t(a), std::uint8_t(b - a)};
        };
        auto mid = [&](Edge e) {
            const Vec3 a = corner_pos(e.lo), b = corner_pos(e.lo + e.d);
            return Vec3{(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
        };
        auto mean = [&](const std::vector<int>& rs) {
            Vec3 m{0, 0, 0};
            for (int r : rs)
                for (std::size_t a = 0; a < 3; ++a) m[a] += corner_pos(corner[std::size_t(r)])[a] / double(rs.size());
            return m;
        };
        for (int m = 1; m < 15; ++m) {
            std::vector<int> in, out;
            for (int r = 0; r < 4; ++r) ((m >> r) & 1 ? in : out).push_back(r);
            TetCase& tc = tables[t][std::size_t(m)];
            const Vec3 outward = sub(mean(out), mean(in));  // from above (inside) to below
            if (in.size() == 1 || in.size() == 3) {
                const int apex = in.size() == 1 ? in[0] : out[0];
                const auto& others = in.size() == 1 ? out : in;
                std::array<Edge, 3> tri{edge(apex, others[0]), edge(apex, others[1]), edge(apex, others[2])};
                if (dot(cross(sub(mid(tri[1]), mid(tri[0])), sub(mid(tri[2]), mid(tri[0]))), outward) < 0)
                    std::swap(tri[1], tri[2]);
                tc.tri[0] = tri;
                tc.count = 1;
            } else {
                std::array<Edge, 4> q{edge(in[0], out[0]), edge(in[0], out[1]), edge(in[1], out[1]), edge(in[1], out[0])};
                if (dot(cross(sub(mid(q[2]), mid(q[0])), sub(mid(q[3]), mid(q[1]))), outward) < 0) std::swap(q[1], q[3]);
                tc.tri[0] = {q[0], q[1], q[2]};
                tc.tri[1] = {q[0], q[2], q[3]};
                tc.count = 2;
            }
        }
    }
    return tables;
}

const TetTables& tet_tables() {
    static const TetTables t = make_tables();
    return t;
}

// Vertex slots per lattice point, one per lattice direction d (bit mask) whose edges can cross:
// in-plane directions (no x bit) first, then those with x. Tetrahedra use the 7 directions of
// their edges, cubes the 3 axes.
template <bool Cubes>
struct Layout {
    static constexpr std::size_t kInPlane = 3, kSlots = 7;
    static constexpr std::array<std::uint8_t, 7> kDir{2, 4, 6, 1, 3, 5, 7};
    static constexpr std::array<int, 8> kSlotOf{-1, 3, 0, 4, 1, 5, 2, 6};  // [d]
};
template <>
struct Layout<true> {
    static constexpr std::size_t kInPlane = 2, kSlots = 3;
    static constexpr std::array<std::uint8_t, 3> kDir{2, 4, 1};
    static constexpr std::array<int, 8> kSlotOf{-1, 2, 0, -1, 1, -1, -1, -1};
};
constexpr std::uint8_t kBelow = 0, kAbove = 1, kInvalid = 2;
constexpr double kMinT = 1e-3;  // vertices stay this fraction of an edge away from its ends

struct Slab {
    std::vector<std::array<float, 3>> pos, nrm;
    std::vector<float> scalar;
    std::vector<std::array<std::uint32_t, 3>> tris;  // < own: this slab's vertex, else next slab's own - own
    std::uint32_t own = 0;
    std::size_t nan_cells = 0;
};

// The cells [lo, hi) of a lattice row (along z) whose two samples differ or are invalid; outside
// it the row is constant (empty: lo >= hi).
struct RowSpan {
    std::uint32_t lo = 0, hi = 0;
};

// A thread's per-plane arrays, left uninitialised: every entry a slab reads it wrote first (signs
// and spans of a whole plane; vertex numbers of the edges that cross, the only ones read). Value-
// initialised vectors cost a zero fill and its page faults of some MB per thread and call.
template <class T>
class PlaneBuffer {
public:
    void resize(std::size_t n) {
        if (n > capacity_) data_ = std::make_unique_for_overwrite<T[]>(n), capacity_ = n;
        size_ = n;
    }
    std::size_t size() const { return size_; }
    T* data() const { return data_.get(); }
    T& operator[](std::size_t i) const { return data_[i]; }
    friend void swap(PlaneBuffer& a, PlaneBuffer& b) noexcept {
        std::swap(a.data_, b.data_), std::swap(a.size_, b.size_), std::swap(a.capacity_, b.capacity_);
    }

private:
    std::unique_ptr<T[]> data_;
    std::size_t size_ = 0, capacity_ = 0;
};

struct Scratch {
    PlaneBuffer<std::uint8_t> sign0, sign1;
    PlaneBuffer<std::uint8_t> row0, row1;  // per row: OR of (1 << sign) over its samples
    PlaneBuffer<RowSpan> span0, span1;
    PlaneBuffer<std::uint32_t> idx0, idx1;
    std::size_t plane1 = std::numeric_limits<std::size_t>::max();  // the lattice plane sign1 holds
    // The previous slab's sizes on this thread: the next one's, about (neighbouring slabs cut
    // the surface alike), reserved up front instead of grown by doubling.
    std::size_t last_vertices = 0, last_triangles = 0;
};

template <class T, class C, bool Cubes>
class Extractor {
    using L = Layout<Cubes>;

public:
    // g: the whole field's grid; f (and color) hold its rows from row0 (color_row0) on.
    Extractor(const SampleArray<T>& f, const Grid3& g, const IsosurfaceOptions& opt, const SampleArray<C>* color,
              std::size_t row0, std::size_t color_row0)
        : f_(f), g_(g), opt_(opt), color_(color), s_(opt.stride), n_(isosurface_dims(g.dims, opt.stride)),
          threshold_(threshold(opt.iso)), row0_(row0), color_row0_(color_row0) {
        sx_ = g.dims[1] * g.dims[2];
        sy_ = g.dims[2];
    }

    const Dims3& dims() const { return n_; }

    // Slab i: the vertices of the edges owned by lattice plane i (in-plane ones, then for i < nx - 1
    // the ones towards plane i + 1) and the triangles of the cells between planes i and i + 1.
    void run(std::size_t i, Slab& out, Scratch& sc) const {
        const std::size_t ny = n_[1], nz = n_[2], np = ny * nz;
        const bool cells = i + 1 < n_[0];
        sc.sign0.resize(np), sc.idx0.resize(L::kSlots * np), sc.row0.resize(ny), sc.span0.resize(ny);
        if (sc.plane1 == i && sc.sign1.size() == np) {  // this thread's previous slab was i - 1: reuse its plane i
            swap(sc.sign0, sc.sign1);
            swap(sc.row0, sc.row1);
            swap(sc.span0, sc.span1);
        } else {
            signs(i, sc.sign0, sc.row0, sc.span0);
        }
        sc.plane1 = std::numeric_limits<std::size_t>::max();
        if (cells) {
            sc.sign1.resize(np), sc.idx1.resize(L::kInPlane * np), sc.row1.resize(ny), sc.span1.resize(ny);
            signs(i + 1, sc.sign1, sc.row1, sc.span1);
            sc.plane1 = i + 1;
        }
        // The samples k of rows j, j + 1 (of plane i and/or i + 1) where an edge from (j, k) can
        // cross: outside the rows' spans each row is constant, and when those constants agree
        // between the rows nothing crosses there (flying edges' trimming, per row pair).
        auto range = [&](std::size_t j, bool p0, bool p1) {
            std::uint32_t lo = std::uint32_t(nz), hi = 0;
            int left = -1, right = -1;
            bool agree = true, agree_right = true;
            auto take = [&](const PlaneBuffer<std::uint8_t>& sign, const PlaneBuffer<RowSpan>& span, std::size_t r) {
                lo = std::min(lo, span[r].lo), hi = std::max(hi, span[r].hi);
                const int l = sign[r * nz], rt = sign[r * nz + nz - 1];
                agree = agree && (left < 0 || left == l), agree_right = agree_right && (right < 0 || right == rt);
                left = l, right = rt;
            };
            for (std::size_t r = j; r < std::min(j + 2, ny); ++r) {
                if (p0) take(sc.sign0, sc.span0, r);
                if (p1) take(sc.sign1, sc.span1, r);
            }
            if (!agree) lo = 0;
            if (!agree_right) hi = std::uint32_t(nz);
            return std::pair<std::size_t, std::size_t>(lo, std::max(lo, hi));
        };
        const std::size_t reserve_v = sc.last_vertices + sc.last_vertices / 4 + 16;
        out.pos.reserve(reserve_v), out.scalar.reserve(reserve_v);
        if (opt_.normals) out.nrm.reserve(reserve_v);
        out.tris.reserve(sc.last_triangles + sc.last_triangles / 4 + 16);
        // Own vertices: in-plane slots of plane i, then the x slots.
        std::uint32_t count = 0;
        for (int pass = 0; pass < (cells ? 2 : 1); ++pass)
            for (std::size_t j = 0; j < ny; ++j) {
                const auto [from, to] = range(j, true, pass == 1);
                for (std::size_t k = from; k < to; ++k) {
                    const std::uint8_t sp = sc.sign0[j * nz + k];
                    if (sp == kInvalid) continue;
                    for (std::size_t slot = pass ? L::kInPlane : 0; slot < (pass ? L::kSlots : L::kInPlane); ++slot) {
                        const int d = L::kDir[slot];
                        const std::size_t qj = j + ((d >> 1) & 1), qk = k + ((d >> 2) & 1);
                        if (qj >= ny || qk >= nz) continue;
                        const std::uint8_t sq = (d & 1 ? sc.sign1 : sc.sign0)[qj * nz + qk];
                        if (sq == kInvalid || sq == sp) continue;
                        sc.idx0[(j * nz + k) * L::kSlots + slot] = count++;
                        add_vertex({i, j, k}, {i + (d & 1), qj, qk}, out);
                    }
                }
            }
        out.own = count;
        sc.last_vertices = count;
        if (!cells) return;
        // Plane i + 1's in-plane vertices, numbered as slab i + 1 numbers them (after our own).
        std::uint32_t next = count;
        for (std::size_t j = 0; j < ny; ++j) {
            const auto [from, to] = range(j, false, true);
            for (std::size_t k = from; k < to; ++k) {
                const std::uint8_t sp = sc.sign1[j * nz + k];
                if (sp == kInvalid) continue;
                for (std::size_t slot = 0; slot < L::kInPlane; ++slot) {
                    const int d = L::kDir[slot];
                    const std::size_t qj = j + ((d >> 1) & 1), qk = k + ((d >> 2) & 1);
                    if (qj >= ny || qk >= nz) continue;
                    const std::uint8_t sq = sc.sign1[qj * nz + qk];
                    if (sq != kInvalid && sq != sp) sc.idx1[(j * nz + k) * L::kInPlane + slot] = next++;
                }
            }
        }
        // Triangles, cell by cell.
        std::array<std::ptrdiff_t, 64> offset{};  // [lo * 8 + d]: index into idx0 / idx1
        for (int lo = 0; lo < 8; ++lo)
            for (int d = 1; d < 8; ++d) {
                const int slot = L::kSlotOf[std::size_t(d)];
                if (slot < 0) continue;
                const auto at = static_cast<std::ptrdiff_t>(((lo >> 1) & 1) * nz + ((lo >> 2) & 1));
                offset[std::size_t(lo * 8 + d)] = at * std::ptrdiff_t(lo & 1 ? L::kInPlane : L::kSlots) + slot;
            }
        auto vertex = [&](std::size_t a, int lo, int d) {
            const std::ptrdiff_t o = offset[std::size_t(lo * 8 + d)];
            return lo & 1 ? sc.idx1[std::size_t(std::ptrdiff_t(a * L::kInPlane) + o)]
                          : sc.idx0[std::size_t(std::ptrdiff_t(a * L::kSlots) + o)];
        };
        for (std::size_t j = 0; j + 1 < ny; ++j) {
            const auto [from, to] = range(j, true, true);
            for (std::size_t k = from; k < std::min(to, nz - 1); ++k) {
                const std::size_t a = j * nz + k;
                const std::array<std::uint8_t, 8> c{sc.sign0[a],      sc.sign1[a],      sc.sign0[a + nz],
                                                    sc.sign1[a + nz], sc.sign0[a + 1],  sc.sign1[a + 1],
                                                    sc.sign0[a + nz + 1], sc.sign1[a + nz + 1]};
                unsigned cube = 0, bad = 0;
                for (unsigned r = 0; r < 8; ++r) cube |= unsigned(c[r] & 1) << r, bad |= c[r] & 2;
                if (bad) {
                    ++out.nan_cells;
                    continue;
                }
                if (cube == 0 || cube == 255) continue;
                if constexpr (Cubes) {
                    const mc::CubeTable& table = mc::cube_table();
                    std::size_t entry = table.first[cube];
                    if (const unsigned amb = table.ambiguous[cube]) entry += face_decisions(i, j, k, amb);
                    for (std::size_t t = table.begin[entry]; t < table.begin[entry + 1]; t += 3) {
                        std::array<std::uint32_t, 3> tri{};
                        for (std::size_t v = 0; v < 3; ++v) {
                            const std::uint8_t e = table.edges[t + v];
                            tri[v] = vertex(a, mc::kEdgeLo[e], mc::kEdgeDir[e]);
                        }
                        out.tris.push_back(tri);
                    }
                } else {
                    const TetTables& tables = tet_tables();
                    for (std::size_t t = 0; t < 6; ++t) {
                        const auto& p = kPermutations[t];
                        const unsigned c1 = 1u << p[0], c2 = c1 | (1u << p[1]);
                        const unsigned m =
                            (cube & 1) | ((cube >> c1) & 1) << 1 | ((cube >> c2) & 1) << 2 | (cube >> 7) << 3;
                        const TetCase& tc = tables[t][m];
                        for (int r = 0; r < tc.count; ++r) {
                            std::array<std::uint32_t, 3> tri{};
                            for (std::size_t v = 0; v < 3; ++v) {
                                const Edge e = tc.tri[std::size_t(r)][v];
                                tri[v] = vertex(a, e.lo, e.d);
                            }
                            out.tris.push_back(tri);
                        }
                    }
                }
            }
        }
        sc.last_triangles = out.tris.size();
    }

private:
    double at(std::size_t i, std::size_t j, std::size_t k) const {  // fine indices
        return static_cast<double>(f_[(i - row0_) * sx_ + j * sy_ + k]);
    }

    // The asymptotic decider of each ambiguous face (bit f of faces) of cell (i, j, k) (coarse
    // indices), packed as mc::CubeTable's face bits.
    unsigned face_decisions(std::size_t i, std::size_t j, std::size_t k, unsigned faces) const {
        unsigned bits = 0, r = 0;
        for (std::size_t f = 0; f < 6; ++f) {
            if (!((faces >> f) & 1)) continue;
            std::array<double, 4> a{};
            for (std::size_t q = 0; q < 4; ++q) {
                const unsigned c = mc::kFaceCorners[f][q];
                a[q] = at((i + (c & 1)) * s_, (j + ((c >> 1) & 1)) * s_, (k + (c >> 2)) * s_) - opt_.iso;
            }
            bits |= unsigned(mc::saddle_inside(a[0], a[1], a[2], a[3])) << r++;
        }
        return bits;
    }

    // Signs of lattice plane i; per row the OR of 1 << sign and the span of its changes.
    void signs(std::size_t i, PlaneBuffer<std::uint8_t>& out, PlaneBuffer<std::uint8_t>& rows,
               PlaneBuffer<RowSpan>& spans) const {
        const T thr = threshold_;
        const std::size_t nz = n_[2], s = s_;
        for (std::size_t j = 0; j < n_[1]; ++j) {
            const T* row = f_.data() + (i * s_ - row0_) * sx_ + j * s_ * sy_;
            std::uint8_t* o = out.data() + j * nz;
            unsigned any = 0;
            for (std::size_t k = 0; k < nz; ++k) {  // branch-free: x - x is 0 exactly when x is finite
                const T x = row[k * s];
                const auto b = static_cast<std::uint8_t>(x - x == T(0) ? (x >= thr ? 2 : 1) : 4);  // 1 << sign
                o[k] = static_cast<std::uint8_t>(b >> 1);
                any |= b;
            }
            rows[j] = static_cast<std::uint8_t>(any);
            RowSpan sp{std::uint32_t(nz), 0};
            if (any != 1u << kBelow && any != 1u << kAbove) {
                auto change = [&](std::size_t k) { return o[k] != o[k + 1] || o[k] == kInvalid; };
                std::size_t lo = 0, hi = nz - 1;
                while (lo + 1 < nz && !change(lo)) ++lo;
                while (hi > lo && !change(hi - 1)) --hi;
                sp = {std::uint32_t(lo), std::uint32_t(hi)};
            }
            spans[j] = sp;
        }
    }

    // The least T that is >= iso: for float samples x >= iso then is one float comparison.
    static T threshold(double iso) {
        if constexpr (std::is_same_v<T, double>) {
            return iso;
        } else {
            if (!(std::abs(iso) <= double(std::numeric_limits<T>::max())))
                return iso > 0 ? std::numeric_limits<T>::infinity()
                               : iso < 0 ? -std::numeric_limits<T>::infinity() : std::numeric_limits<T>::quiet_NaN();
            T t = static_cast<T>(iso);
            if (double(t) < iso) t = std::nextafter(t, std::numeric_limits<T>::infinity());
            return t;
        }
    }

    // d f / d x_a at fine sample (i, j, k): central differences, one-sided at the ends.
    Vec3 gradient(std::size_t i, std::size_t j, std::size_t k) const {
        const std::array<std::size_t, 3> p{i, j, k}, stride{sx_, sy_, 1};
        const std::size_t here = (i - row0_) * sx_ + j * sy_ + k;
        Vec3 gr{0, 0, 0};
        for (std::size_t a = 0; a < 3; ++a) {
            const std::size_t n = g_.dims[a];
            if (n < 2) continue;
            const std::size_t lo = p[a] > 0 ? here - stride[a] : here, hi = p[a] + 1 < n ? here + stride[a] : here;
            const double steps = (p[a] > 0 ? 1.0 : 0.0) + (p[a] + 1 < n ? 1.0 : 0.0);
            gr[a] = (static_cast<double>(f_[hi]) - static_cast<double>(f_[lo])) / (steps * g_.spacing[a]);
        }
        return gr;
    }

    // Trilinear sample of the color field at fine fractional index x.
    double color_at(const Vec3& x) const {
        std::array<std::size_t, 3> i0{};
        Vec3 w{};
        for (std::size_t a = 0; a < 3; ++a) {
            const std::size_t n = g_.dims[a];
            const double c = std::clamp(x[a], 0.0, double(n - 1));
            i0[a] = std::min(static_cast<std::size_t>(c), n > 1 ? n - 2 : 0);
            w[a] = n > 1 ? c - double(i0[a]) : 0.0;
        }
        double sum = 0;
        for (int c = 0; c < 8; ++c) {
            double wt = 1;
            std::array<std::size_t, 3> q{};
            for (std::size_t a = 0; a < 3; ++a) {
                const bool up = (c >> a) & 1;
                wt *= up ? w[a] : 1 - w[a];
                q[a] = std::min(i0[a] + (up ? 1 : 0), g_.dims[a] - 1);
            }
            if (wt != 0) sum += wt * static_cast<double>((*color_)[(q[0] - color_row0_) * sx_ + q[1] * sy_ + q[2]]);
        }
        return sum;
    }

    // The vertex on the edge between lattice points p and q (coarse indices); exactly one is above.
    void add_vertex(const std::array<std::size_t, 3>& p, const std::array<std::size_t, 3>& q, Slab& out) const {
        const double fp = at(p[0] * s_, p[1] * s_, p[2] * s_), fq = at(q[0] * s_, q[1] * s_, q[2] * s_);
        const double t = std::clamp((opt_.iso - fp) / (fq - fp), kMinT, 1 - kMinT);
        Vec3 x{}, dir{};
        std::array<float, 3> pos{};
        for (std::size_t a = 0; a < 3; ++a) {
            const double d = double(q[a]) - double(p[a]);
            x[a] = (double(p[a]) + t * d) * double(s_);
            dir[a] = d * double(s_) * g_.spacing[a];
            pos[a] = static_cast<float>(g_.origin[a] + x[a] * g_.spacing[a]);
        }
        out.pos.push_back(pos);
        if (opt_.normals) {
            const Vec3 gp = gradient(p[0] * s_, p[1] * s_, p[2] * s_), gq = gradient(q[0] * s_, q[1] * s_, q[2] * s_);
            Vec3 n{-(gp[0] * (1 - t) + gq[0] * t), -(gp[1] * (1 - t) + gq[1] * t), -(gp[2] * (1 - t) + gq[2] * t)};
            double len = std::sqrt(dot(n, n));
            if (!(len > 0) || !std::isfinite(len)) {  // flat or non-finite gradient: along the edge, downhill
                const double sign = fq > fp ? -1.0 : 1.0;
                n = {sign * dir[0], sign * dir[1], sign * dir[2]};
                len = std::sqrt(dot(n, n));
            }
            out.nrm.push_back({float(n[0] / len), float(n[1] / len), float(n[2] / len)});
        }
        out.scalar.push_back(static_cast<float>(color_ ? color_at(x) : opt_.iso));
    }

    const SampleArray<T>& f_;
    const Grid3& g_;
    const IsosurfaceOptions& opt_;
    const SampleArray<C>* color_;
    std::size_t s_;
    Dims3 n_;
    T threshold_;
    std::size_t row0_ = 0, color_row0_ = 0;
    std::size_t sx_ = 0, sy_ = 0;
};

template <bool Cubes, class T, class C>
TriangleMesh extract(const SampleArray<T>& f, const IsosurfaceOptions& opt, const SampleArray<C>* color,
                     const IsosurfacePiece& where, const Progress& ph, IsosurfaceStats& stats) {
    TriangleMesh mesh;
    const Extractor<T, C, Cubes> ex(f, where.lattice, opt, color, where.row0, where.color_row0);
    const Dims3 n = ex.dims();
    auto between = [&](double done) {
        ph.report(done);
    };
    auto cancelled = [&] { return ph.cancelled && ph.cancelled(); };
    between(0.0);
    if (n[0] < 2 || n[1] < 2 || n[2] < 2) return mesh;
    const std::size_t first = std::min(where.first_plane, n[0]), end = std::clamp(where.end_plane, first, n[0]);
    const std::size_t count = end - first;
    if (count == 0) return mesh;
    std::vector<Slab> slabs(count);
    tbb::enumerable_thread_specific<Scratch> scratch;
    const std::size_t chunks = std::clamp<std::size_t>(opt.chunks, 1, count);
    for (std::size_t c = 0; c < chunks; ++c) {
        if (c > 0) between(0.9 * double(c) / double(chunks));
        tbb::parallel_for(tbb::blocked_range<std::size_t>(first + count * c / chunks, first + count * (c + 1) / chunks, 1),
                          [&](const auto& r) {
                              for (std::size_t i = r.begin(); i != r.end() && !cancelled(); ++i)
                                  ex.run(i, slabs[i - first], scratch.local());
                          });
    }
    between(0.9);
    if (cancelled()) return mesh;
    // Numbering: a prefix sum over the slabs. The last slab's references to the next plane's
    // vertices (when planes follow that another piece extracts) land at count and beyond.
    std::vector<std::uint64_t> vfirst(count + 1, 0), tfirst(count + 1, 0);
    for (std::size_t i = 0; i < count; ++i) {
        vfirst[i + 1] = vfirst[i] + slabs[i].own;
        tfirst[i + 1] = tfirst[i] + slabs[i].tris.size();
        stats.nan_cells += slabs[i].nan_cells;
    }
    if (vfirst.back() > std::numeric_limits<std::uint32_t>::max()) {
        stats.too_many = true;
        return mesh;
    }
    // Huge pages faulted in by all threads (core/sample_memory.hpp): 4 KiB faults of these arrays
    // were a visible share of the time.
    mesh.vertices = large_sample_vector<std::array<float, 3>>(vfirst.back());
    if (opt.normals) mesh.normals = large_sample_vector<std::array<float, 3>>(vfirst.back());
    std::vector<float> scalar = large_sample_vector<float>(vfirst.back());
    mesh.triangles = large_sample_vector<std::array<std::uint32_t, 3>>(tfirst.back());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 1), [&](const auto& r) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
            Slab& s = slabs[i];
            std::copy(s.pos.begin(), s.pos.end(), mesh.vertices.begin() + std::ptrdiff_t(vfirst[i]));
            if (opt.normals) std::copy(s.nrm.begin(), s.nrm.end(), mesh.normals.begin() + std::ptrdiff_t(vfirst[i]));
            std::copy(s.scalar.begin(), s.scalar.end(), scalar.begin() + std::ptrdiff_t(vfirst[i]));
            const auto own = s.own, here = std::uint32_t(vfirst[i]), next = std::uint32_t(vfirst[i + 1]);
            auto* dst = mesh.triangles.data() + tfirst[i];
            for (const auto& t : s.tris) {
                for (std::size_t v = 0; v < 3; ++v) (*dst)[v] = t[v] < own ? here + t[v] : next + (t[v] - own);
                ++dst;
            }
            s = Slab{};
        }
    });
    mesh.vertex_scalars[opt.scalar_name] = std::move(scalar);
    between(1.0);
    return mesh;
}

}  // namespace

FieldRange field_range(const ScalarField3D& f, std::size_t begin, std::size_t end) {
    return f.visit([&](const auto& v) { return range_of(v, std::min(begin, v.size()), std::clamp(end, begin, v.size())); });
}

std::vector<std::uint64_t> abs_value_histogram(const ScalarField3D& f, double max_abs, std::size_t begin, std::size_t end) {
    if (!(max_abs > 0)) return std::vector<std::uint64_t>(2 * kBins, 0);
    return f.visit([&](const auto& v) {
        return abs_histogram(v, max_abs, std::min(begin, v.size()), std::clamp(end, begin, v.size()));
    });
}

double iso_from_abs_histogram(const std::vector<std::uint64_t>& h, const FieldRange& range) {
    if (range.finite == 0 || !(range.max_abs > 0) || h.size() != 2 * kBins) return 0.0;
    const double target = std::ceil(0.99 * double(range.finite));
    const double width = range.max_abs / double(kBins);
    double cum = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
        const double count = double(h[b] + h[b + kBins]);
        if (cum + count < target) {
            cum += count;
            continue;
        }
        const double p = width * (double(b) + (target - cum) / count);
        std::uint64_t neg = 0, pos = 0;
        for (std::size_t c = b; c < kBins; ++c) neg += h[c], pos += h[c + kBins];
        return 0.5 * (neg > pos ? -p : p);
    }
    return 0.5 * range.max_abs;  // not reached: the bins hold every finite sample
}

double auto_iso_value(const ScalarField3D& f, const FieldRange& range) {
    if (range.finite == 0 || !(range.max_abs > 0)) return 0.0;
    return iso_from_abs_histogram(abs_value_histogram(f, range.max_abs), range);
}

Dims3 isosurface_dims(const Dims3& dims, std::size_t stride) {
    Dims3 n{};
    for (std::size_t a = 0; a < 3; ++a) n[a] = dims[a] == 0 ? 0 : (dims[a] - 1) / std::max<std::size_t>(stride, 1) + 1;
    return n;
}

std::pair<std::size_t, std::size_t> isosurface_piece_rows(std::size_t rows, std::size_t stride, std::size_t first_plane,
                                                          std::size_t end_plane) {
    if (rows == 0 || end_plane <= first_plane) return {0, 0};
    const std::size_t s = std::max<std::size_t>(stride, 1);
    const std::size_t lo = first_plane * s, hi = std::min(rows - 1, end_plane * s + 1);
    return {lo > 0 ? lo - 1 : 0, hi + 1};
}

TriangleMesh isosurface_planes(const ScalarField3D& piece, const IsosurfaceOptions& opt, const IsosurfacePiece& where,
                               const Progress& phases, IsosurfaceStats& stats) {
    stats = {};
    auto run = [&](const auto& v, const auto* c) {
        return opt.method == IsosurfaceMethod::Cubes ? extract<true>(v, opt, c, where, phases, stats)
                                                     : extract<false>(v, opt, c, where, phases, stats);
    };
    return piece.visit([&](const auto& v) {
        if (!opt.color) return run(v, static_cast<const SampleArray<float>*>(nullptr));
        return opt.color->visit([&](const auto& c) { return run(v, &c); });
    });
}

void drop_unused_vertices(TriangleMesh& mesh) {
    std::vector<std::uint32_t> remap(mesh.vertices.size(), std::numeric_limits<std::uint32_t>::max());
    for (const auto& t : mesh.triangles)
        for (auto v : t) remap[v] = 0;
    std::uint32_t kept = 0;
    const bool normals = mesh.normals.size() == mesh.vertices.size();
    for (std::size_t v = 0; v < remap.size(); ++v) {
        if (remap[v] != 0) continue;
        remap[v] = kept;
        mesh.vertices[kept] = mesh.vertices[v];
        if (normals) mesh.normals[kept] = mesh.normals[v];
        for (auto& [name, values] : mesh.vertex_scalars) values[kept] = values[v];
        ++kept;
    }
    for (auto& t : mesh.triangles)
        for (auto& v : t) v = remap[v];
    mesh.vertices.resize(kept);
    if (normals) mesh.normals.resize(kept);
    for (auto& [name, values] : mesh.vertex_scalars) values.resize(kept);
}

TriangleMesh isosurface(const ScalarField3D& f, const IsosurfaceOptions& opt, const Progress& phases,
                        IsosurfaceStats& stats) {
    const IsosurfacePiece whole{f.grid(), 0, 0, 0, isosurface_dims(f.grid().dims, opt.stride)[0]};
    TriangleMesh mesh = isosurface_planes(f, opt, whole, phases, stats);
    if (stats.nan_cells > 0) drop_unused_vertices(mesh);
    return mesh;
}

}  // namespace pf::kernels
