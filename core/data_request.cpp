#include "core/data_request.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pf {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Positions computed as origin + i * spacing carry round-off; a box edge within this fraction of
// a spacing from a sample counts as on it.
constexpr double kSnap = 1e-6;
}  // namespace

bool Box3::is_everything() const {
    for (int a = 0; a < 3; ++a)
        if (lo[a] != -kInf || hi[a] != kInf) return false;
    return true;
}

bool Box3::contains(const Box3& o) const {
    for (int a = 0; a < 3; ++a)
        if (o.lo[a] < lo[a] || o.hi[a] > hi[a]) return false;
    return true;
}

Box3 Box3::united(const Box3& o) const {
    Box3 b;
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = std::min(lo[a], o.lo[a]);
        b.hi[a] = std::max(hi[a], o.hi[a]);
    }
    return b;
}

Box3 Box3::intersected(const Box3& o) const {
    Box3 b;
    for (int a = 0; a < 3; ++a) {
        b.lo[a] = std::max(lo[a], o.lo[a]);
        b.hi[a] = std::min(hi[a], o.hi[a]);
    }
    return b;
}

Box3 Box3::grown(const Vec3& m) const {
    Box3 b = *this;
    for (int a = 0; a < 3; ++a) {
        b.lo[a] -= m[a];
        b.hi[a] += m[a];
    }
    return b;
}

Box3 bounds_of(const Grid3& g) {
    Box3 b;
    for (int a = 0; a < 3; ++a) {
        const double end = g.origin[a] + static_cast<double>(g.dims[a] ? g.dims[a] - 1 : 0) * g.spacing[a];
        b.lo[a] = std::min(g.origin[a], end);
        b.hi[a] = std::max(g.origin[a], end);
    }
    return b;
}

FieldInfo field_info_of(const ScalarField3D& f) {
    return FieldInfo{f.grid(), f.precision(), f.name(), f.unit(), f.dimension(), false};
}

FieldInfo field_info_of(const VectorField3D& f) {
    return FieldInfo{f.grid(), f.precision(), f.name(), f.unit(), f.dimension(), true};
}

FieldRequest FieldRequest::merged(const FieldRequest& o) const {
    FieldRequest r;
    r.box = box.united(o.box);
    for (int a = 0; a < 3; ++a) r.max_spacing[a] = std::min(max_spacing[a], o.max_spacing[a]);
    return r;
}

bool FieldRequest::covers(const FieldRequest& o) const {
    if (!box.contains(o.box)) return false;
    for (int a = 0; a < 3; ++a) {
        // A spacing of 0 means "the finest": it serves anything, and only it serves 0.
        if (max_spacing[a] == 0) continue;
        if (o.max_spacing[a] == 0 || o.max_spacing[a] < max_spacing[a]) return false;
    }
    return true;
}

std::string FieldRequest::key() const {
    if (is_full()) return "full";
    std::string s;
    char buf[64];
    auto put = [&](double v) {
        if (std::isinf(v)) s += v < 0 ? "-inf" : "inf";
        else {
            std::snprintf(buf, sizeof buf, "%.17g", v);
            s += buf;
        }
    };
    s += "box[";
    for (int a = 0; a < 3; ++a) {
        put(box.lo[a]);
        s += a < 2 ? "," : "";
    }
    s += "][";
    for (int a = 0; a < 3; ++a) {
        put(box.hi[a]);
        s += a < 2 ? "," : "";
    }
    s += "] spacing[";
    for (int a = 0; a < 3; ++a) {
        put(max_spacing[a]);
        s += a < 2 ? "," : "";
    }
    return s + "]";
}

FieldRequest normalized(const FieldRequest& r, const Grid3& g) {
    if (r.is_full() || g.size() == 0) return FieldRequest::full();
    const SampleSelection s = select_samples(g, r);
    if (s.is_all(g)) return FieldRequest::full();
    // The box of the samples chosen and the spacing of the stride: a request that chooses the same
    // samples gets the same text (a camera that moves a little keeps its cache entries).
    const Grid3 chosen = selected_grid(g, s);
    FieldRequest n;
    n.box = bounds_of(chosen);
    for (int a = 0; a < 3; ++a) {
        if (s.begin[a] == 0 && s.count[a] == g.dims[a] && s.stride[a] == 1) {
            n.box.lo[a] = -kInf;  // the whole axis
            n.box.hi[a] = kInf;
        }
        n.max_spacing[a] = s.stride[a] > 1 ? std::abs(chosen.spacing[a]) : 0.0;
    }
    return n;
}

bool SampleSelection::is_all(const Grid3& g) const {
    for (int a = 0; a < 3; ++a)
        if (begin[a] != 0 || stride[a] != 1 || count[a] != g.dims[a]) return false;
    return true;
}

SampleSelection select_samples(const Grid3& g, const FieldRequest& r) {
    SampleSelection s;
    for (int a = 0; a < 3; ++a) {
        const std::size_t n = g.dims[a];
        if (n == 0) {
            s.count[a] = 0;
            continue;
        }
        const double h = std::abs(g.spacing[a]) > 0 ? std::abs(g.spacing[a]) : 1.0;
        std::size_t stride = 1;
        if (r.max_spacing[a] > 0 && std::isfinite(r.max_spacing[a]))
            stride = static_cast<std::size_t>(std::max(1.0, std::floor(r.max_spacing[a] / h + kSnap)));
        stride = std::min(stride, n);
        // Fractional sample indices of the box edges (the spacing may be negative). A degenerate
        // grid or box (zero or non-finite spacing, NaN edges) selects the whole axis.
        const double last = static_cast<double>(n - 1);
        double f0 = (r.box.lo[a] - g.origin[a]) / g.spacing[a];
        double f1 = (r.box.hi[a] - g.origin[a]) / g.spacing[a];
        if (!(std::abs(g.spacing[a]) > 0) || !std::isfinite(g.spacing[a]) || std::isnan(f0) || std::isnan(f1)) {
            f0 = 0;
            f1 = last;
        }
        if (f0 > f1) std::swap(f0, f1);
        const double lo = std::clamp(std::floor(f0 + kSnap), 0.0, last);
        const double hi = std::clamp(std::ceil(f1 - kSnap), lo, last);
        std::size_t i0 = static_cast<std::size_t>(lo);
        const auto i1 = static_cast<std::size_t>(hi);
        i0 -= i0 % stride;  // anchored at sample 0
        std::size_t count = (i1 - i0 + stride - 1) / stride + 1;
        count = std::min(count, (n - 1 - i0) / stride + 1);
        s.begin[a] = i0;
        s.count[a] = count;
        s.stride[a] = stride;
    }
    return s;
}

SampleSelection samples_inside(const Grid3& g, const Box3& box) {
    FieldRequest cover;
    cover.box = box;
    SampleSelection s = select_samples(g, cover);
    for (int a = 0; a < 3; ++a) {
        if (s.count[a] == 0) continue;
        // Drop an end sample that lies outside the box (select_samples snaps outward).
        auto outside = [&](std::size_t i) {
            const double p = g.origin[a] + static_cast<double>(i) * g.spacing[a];
            const double tol = kSnap * std::abs(g.spacing[a]);
            return p < box.lo[a] - tol || p > box.hi[a] + tol;
        };
        while (s.count[a] > 1 && outside(s.begin[a])) {
            ++s.begin[a];
            --s.count[a];
        }
        while (s.count[a] > 1 && outside(s.begin[a] + s.count[a] - 1)) --s.count[a];
    }
    return s;
}

Grid3 selected_grid(const Grid3& g, const SampleSelection& s) {
    Grid3 out;
    for (int a = 0; a < 3; ++a) {
        out.dims[a] = s.count[a];
        out.spacing[a] = g.spacing[a] * static_cast<double>(s.stride[a]);
        out.origin[a] = g.origin[a] + static_cast<double>(s.begin[a]) * g.spacing[a];
    }
    return out;
}

namespace {

SampleBuffer copy_selection(const SampleBuffer& in, const Grid3& g, const SampleSelection& s) {
    const Grid3 out = selected_grid(g, s);
    return std::visit(
        [&](const auto& src) -> SampleBuffer {
            std::remove_cvref_t<decltype(src)> dst(out.size());
            for (std::size_t i = 0; i < out.dims[0]; ++i)
                for (std::size_t j = 0; j < out.dims[1]; ++j) {
                    const std::size_t row = g.index(s.begin[0] + i * s.stride[0], s.begin[1] + j * s.stride[1], s.begin[2]);
                    auto* d = &dst[out.index(i, j, 0)];
                    if (s.stride[2] == 1) {
                        std::copy(&src[row], &src[row] + out.dims[2], d);
                    } else {
                        for (std::size_t k = 0; k < out.dims[2]; ++k) d[k] = src[row + k * s.stride[2]];
                    }
                }
            return dst;
        },
        in);
}

}  // namespace

std::shared_ptr<const ScalarField3D> restrict_field(const std::shared_ptr<const ScalarField3D>& f,
                                                    const SampleSelection& s) {
    if (!f || s.is_all(f->grid())) return f;
    auto out = std::make_shared<ScalarField3D>(selected_grid(f->grid(), s), copy_selection(f->samples(), f->grid(), s),
                                               f->name(), f->unit());
    out->set_metadata(f->metadata());
    return out;
}

std::shared_ptr<const VectorField3D> restrict_field(const std::shared_ptr<const VectorField3D>& f,
                                                    const SampleSelection& s) {
    if (!f || s.is_all(f->grid())) return f;
    std::array<SampleBuffer, 3> c{copy_selection(f->component(0), f->grid(), s),
                                  copy_selection(f->component(1), f->grid(), s),
                                  copy_selection(f->component(2), f->grid(), s)};
    auto out = std::make_shared<VectorField3D>(selected_grid(f->grid(), s), std::move(c), f->name(), f->unit());
    out->set_metadata(f->metadata());
    return out;
}

namespace {

// The selection of a cached field `g` (itself a selection of the full grid `full`) that a fresh
// computation for `r` would produce: chosen on the full grid's lattice, then expressed in g's
// indices when g holds every chosen sample; otherwise chosen on g directly (finer than asked).
SampleSelection selection_in_cached(const Grid3& g, const FieldRequest& r, const Grid3* full) {
    if (full && full->dims[0] && full->dims[1] && full->dims[2]) {
        const SampleSelection want = select_samples(*full, r);
        SampleSelection local;
        bool exact = true;
        for (int a = 0; a < 3 && exact; ++a) {
            const double h = full->spacing[a];
            if (!(std::abs(h) > 0) || !std::isfinite(h)) {
                exact = false;
                break;
            }
            const double step = g.spacing[a] / h;              // g's stride in full samples
            const double first = (g.origin[a] - full->origin[a]) / h;  // g's first sample, in full samples
            const auto s = static_cast<std::int64_t>(std::llround(step));
            const auto b = static_cast<std::int64_t>(std::llround(first));
            if (s < 1 || std::abs(step - static_cast<double>(s)) > kSnap || std::abs(first - static_cast<double>(b)) > kSnap) {
                exact = false;
                break;
            }
            const auto wb = static_cast<std::int64_t>(want.begin[a]);
            const auto ws = static_cast<std::int64_t>(want.stride[a]);
            if (ws % s != 0 || wb < b || (wb - b) % s != 0) {
                exact = false;
                break;
            }
            local.begin[a] = static_cast<std::size_t>((wb - b) / s);
            local.stride[a] = static_cast<std::size_t>(ws / s);
            if (local.begin[a] >= g.dims[a]) {
                exact = false;
                break;
            }
            local.count[a] = std::min(want.count[a], (g.dims[a] - 1 - local.begin[a]) / local.stride[a] + 1);
        }
        if (exact) return local;
    }
    return select_samples(g, r);
}

}  // namespace

Value serve_request(const Value& cached, const FieldRequest& r, const Grid3* full_grid) {
    if (r.is_full()) return cached;
    if (auto f = value_as<ScalarField3D>(cached))
        return Value{restrict_field(f, selection_in_cached(f->grid(), r, full_grid))};
    if (auto f = value_as<VectorField3D>(cached))
        return Value{restrict_field(f, selection_in_cached(f->grid(), r, full_grid))};
    return cached;
}

}  // namespace pf
