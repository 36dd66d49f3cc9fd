#include "kernels/volume/volume_ranks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <type_traits>

#include "core/sample_memory.hpp"
#include "kernels/statistics/field_statistics.hpp"
#include "kernels/statistics/field_statistics_ranks.hpp"
#include "kernels/isosurface/isosurface_ranks.hpp"
#include "kernels/volume/volume_defaults.hpp"

namespace pf::kernels {
namespace {

// What each rank says of its piece: its owned rows as whole rows, and its lattice.
struct RowsHeader {
    std::int64_t first = 0, count = 0, stride = 1;  // owned: rows first, first + stride, ... of whole
    std::int64_t ny = 0, nz = 0, precision = 0;
    double y0 = 0, z0 = 0, dx = 0, dy = 0, dz = 0;
};

// Rows r of a field as a field viewing its samples (read only, inside the call that made it).
ScalarField3D row_view(const ScalarField3D& f, RowRange r) {
    Grid3 g = f.grid();
    const std::size_t plane = g.dims[1] * g.dims[2];
    g.dims[0] = r.count;
    g.origin[0] += static_cast<double>(r.begin) * g.spacing[0];
    SampleBuffer rows = f.visit([&](const auto& all) -> SampleBuffer {
        using T = typename std::decay_t<decltype(all)>::value_type;
        T* first = const_cast<T*>(all.data()) + r.begin * plane;  // never written
        // No owner to keep alive (the view lives shorter than f): an empty handle aliasing the samples.
        return SampleArray<T>::external(first, r.count * plane, std::shared_ptr<void>(std::shared_ptr<void>{}, first));
    });
    return ScalarField3D(g, std::move(rows), f.name(), f.unit());
}

}  // namespace

namespace {

// Joins the owned rows of the ranks (headers in rank order, rows as whole rows); `error` when they
// are not one run of one lattice.
RenderedRows join_rows(const std::vector<RowsHeader>& all, const Grid3& whole) {
    RenderedRows out;
    const RowsHeader* ref = nullptr;
    std::int64_t next = 0, total = 0;
    out.owned.assign(all.size(), RowRange{});
    for (std::size_t r = 0; r < all.size(); ++r) {
        const RowsHeader& h = all[r];
        if (!h.count) continue;
        if (!ref) {
            ref = &h;
            next = h.first;
        } else if (h.stride != ref->stride || h.ny != ref->ny || h.nz != ref->nz || h.precision != ref->precision || h.y0 != ref->y0 ||
                   h.z0 != ref->z0 || h.dx != ref->dx || h.dy != ref->dy || h.dz != ref->dz) {
            out.error = "the ranks' pieces of the field do not lie on one lattice (different y/z extent, stride or precision)";
            return out;
        }
        if (h.first != next) {
            out.error = "the ranks' rows of the field leave a gap at row " + std::to_string(next);
            return out;
        }
        out.owned[r] = RowRange{static_cast<std::size_t>(total), static_cast<std::size_t>(h.count)};
        next += h.count * h.stride;
        total += h.count;
    }
    if (!ref) {
        out.error = "no rank holds a row of the field";
        return out;
    }
    // As gather_rows assembles it.
    Grid3& g = out.grid;
    g.dims = {static_cast<std::size_t>(total), static_cast<std::size_t>(ref->ny), static_cast<std::size_t>(ref->nz)};
    g.spacing = {ref->dx, ref->dy, ref->dz};
    g.origin = {whole.origin[0] + static_cast<double>(ref->first) * whole.spacing[0], ref->y0, ref->z0};
    return out;
}

}  // namespace

RenderedRows rendered_rows(const ScalarField3D& piece, const Grid3& whole, const Communicator& comm,
                           const RowRange* crop) {
    const Grid3& pg = piece.grid();
    RowRange own = owned_rows(pg, whole, comm.rank(), comm.size());
    RowsHeader mine;
    mine.count = static_cast<std::int64_t>(own.count);
    if (mine.count) {
        const double x = pg.origin[0] + static_cast<double>(own.begin) * pg.spacing[0];
        mine.first = std::llround((x - whole.origin[0]) / whole.spacing[0]);
    }
    mine.stride = pg.dims[0] ? std::max<std::int64_t>(1, std::llround(pg.spacing[0] / whole.spacing[0])) : 1;
    mine.ny = static_cast<std::int64_t>(pg.dims[1]);
    mine.nz = static_cast<std::int64_t>(pg.dims[2]);
    mine.precision = piece.precision() == Precision::Float32 ? 0 : 1;
    mine.y0 = pg.origin[1], mine.z0 = pg.origin[2];
    mine.dx = pg.spacing[0], mine.dy = pg.spacing[1], mine.dz = pg.spacing[2];
    const auto gather = [&] {
        const std::vector<std::string> raw =
            comm.allgather(std::string(reinterpret_cast<const char*>(&mine), sizeof mine));
        std::vector<RowsHeader> all(raw.size());
        for (std::size_t r = 0; r < raw.size(); ++r) {
            if (raw[r].size() != sizeof(RowsHeader)) throw std::runtime_error("a rank sent a malformed rows header");
            std::memcpy(&all[r], raw[r].data(), sizeof(RowsHeader));
        }
        return all;
    };
    // The ranks' owned rows, in rank order, are x order (the slabs): they must be one run of one lattice.
    RenderedRows out = join_rows(gather(), whole);
    if (!out.error.empty() && crop && crop->count) {
        // Every rank cuts its owned rows to the crop (whole rows [crop->begin, crop->end())).
        const std::int64_t s = mine.stride, a = static_cast<std::int64_t>(crop->begin);
        const std::int64_t b = static_cast<std::int64_t>(crop->end());
        std::int64_t first = mine.first, end = mine.first + mine.count * s;
        if (mine.count) {
            while (first < a && first < end) first += s;
            while (end > first && end - s >= b) end -= s;
        }
        own.begin += static_cast<std::size_t>((first - mine.first) / s);
        own.count = mine.count ? static_cast<std::size_t>((end - first) / s) : 0;
        mine.first = first;
        mine.count = static_cast<std::int64_t>(own.count);
        out = join_rows(gather(), whole);
    }
    out.own = own;
    if (!out.error.empty()) {
        out.error += " (a request that crops x away from some ranks' slabs)";
        return out;
    }
    out.piece_first = pg.dims[0] ? std::llround((pg.origin[0] - out.grid.origin[0]) / out.grid.spacing[0]) : 0;
    return out;
}

std::shared_ptr<const ScalarField3D> gather_rendered(const ScalarField3D& piece, const RenderedRows& rows,
                                                     const Communicator& comm, int root) {
    constexpr int kTag = 7302;
    const std::size_t plane = rows.grid.dims[1] * rows.grid.dims[2];
    if (comm.rank() != root) {
        if (rows.own.count)
            piece.visit([&](const auto& v) {
                comm.send(root, v.data() + rows.own.begin * plane, rows.own.count * plane * sizeof(v[0]), kTag);
            });
        return nullptr;
    }
    auto fill = [&](auto* out, std::size_t width) {
        for (int r = 0; r < comm.size(); ++r) {
            const RowRange at = rows.owned[static_cast<std::size_t>(r)];
            if (!at.count) continue;
            char* dst = reinterpret_cast<char*>(out + at.begin * plane);
            if (r == root)
                piece.visit([&](const auto& v) {
                    std::memcpy(dst, v.data() + rows.own.begin * plane, at.count * plane * width);
                });
            else comm.receive(r, dst, at.count * plane * width, kTag);
        }
    };
    SampleBuffer samples;
    if (piece.precision() == Precision::Float32) {
        SampleArray<float> v = uninitialised_samples<float>(rows.grid.size());  // every row is written
        fill(v.data(), sizeof(float));
        samples = SampleBuffer{std::move(v)};
    } else {
        SampleArray<double> v = uninitialised_samples<double>(rows.grid.size());
        fill(v.data(), sizeof(double));
        samples = SampleBuffer{std::move(v)};
    }
    auto out = std::make_shared<ScalarField3D>(rows.grid, std::move(samples), piece.name(), piece.unit());
    out->set_metadata(piece.metadata());
    return out;
}

render::DataSummary summarize_on_ranks(const ScalarField3D& piece, RowRange own, const Communicator& comm) {
    // summarize_for_rendering's steps (volume_defaults.cpp), each over every rank's own rows.
    render::DataSummary s;
    const FieldRange r = field_range_on_ranks(piece, own, comm);
    s.finite = r.finite;
    s.nonfinite = r.nonfinite;
    if (r.finite == 0) return s;
    s.min = r.min;
    s.max = r.max;
    const ScalarField3D rows = row_view(piece, own);
    const auto p3 = field_percentiles_on_ranks(rows,
                                               {{PercentileOf::Value, {render::kLowPercentile, render::kHighPercentile}},
                                                {PercentileOf::Magnitude, {render::kHighPercentile}},
                                                {PercentileOf::NonzeroMagnitude, {render::kSmallMagnitudePercentile}}},
                                               comm);
    if (p3.size() != 3 || p3[0].size() != 2 || p3[1].size() != 1)
        throw std::logic_error("summarize_on_ranks: the percentiles came back short");
    s.low = p3[0][0];
    s.high = p3[0][1];
    s.abs_high = p3[1][0];
    s.nonzero_abs_small = p3[2].empty() ? 0.0 : p3[2][0];
    const bool may_need_log = s.low >= 0.0 && s.nonzero_abs_small > 0.0 &&
                              s.abs_high / s.nonzero_abs_small > render::kManyDecades;
    if (may_need_log && r.max > 0.0) {
        const auto p = positive_percentiles_on_ranks(piece, own, comm);
        if (p.size() == 2) {
            s.positive_low = p[0];
            s.positive_high = p[1];
        }
    }
    return s;
}

std::vector<double> positive_percentiles_on_ranks(const ScalarField3D& piece, RowRange own, const Communicator& comm) {
    const ScalarField3D rows = row_view(piece, own);
    auto p = field_percentiles_on_ranks(rows, {{PercentileOf::Positive, {render::kLowPercentile, render::kHighPercentile}}},
                                        comm);
    return p.empty() ? std::vector<double>{} : p[0];
}

bool any_nan_on_ranks(const ScalarField3D& piece, RowRange own, const Communicator& comm) {
    const std::size_t plane = piece.grid().dims[1] * piece.grid().dims[2];
    const bool mine = piece.visit([&](const auto& v) {
        return std::any_of(v.begin() + static_cast<std::ptrdiff_t>(own.begin * plane),
                           v.begin() + static_cast<std::ptrdiff_t>(own.end() * plane),
                           [](auto x) { return std::isnan(x); });
    });
    return comm.allreduce(std::int64_t(mine ? 1 : 0), ReduceOp::Max) != 0;
}

bool visible_region_on_ranks(const ScalarField3D& piece, const RenderedRows& rows, const render::TransferFunction& tf,
                             double fraction, const Communicator& comm, Vec3& lo, Vec3& hi) {
    const VisibleSamples v = visible_samples(piece, tf, fraction, rows.own.begin, rows.own.end());
    // Max of (any, -lo, hi): the union of the ranks' boxes, x counted in the joined field's rows.
    std::int64_t box[7] = {v.any ? 1 : 0, 0, 0, 0, 0, 0, 0};
    constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::min() / 2;
    for (std::size_t a = 0; a < 3; ++a) {
        const std::int64_t shift = a == 0 ? rows.piece_first : 0;
        box[1 + a] = v.any ? -(static_cast<std::int64_t>(v.lo[a]) + shift) : kNone;
        box[4 + a] = v.any ? static_cast<std::int64_t>(v.hi[a]) + shift : kNone;
    }
    comm.allreduce(box, 7, ReduceOp::Max);
    if (!box[0]) return false;
    VisibleSamples all;
    all.any = true;
    for (std::size_t a = 0; a < 3; ++a) {
        all.lo[a] = static_cast<std::size_t>(-box[1 + a]);
        all.hi[a] = static_cast<std::size_t>(box[4 + a]);
    }
    visible_box(all, rows.grid, lo, hi);
    return true;
}

render::RaycastPart rank_part(const RenderedRows& rows, int rank) {
    render::RaycastPart part;
    part.whole = rows.grid;
    const auto r = static_cast<std::size_t>(rank);
    if (r >= rows.owned.size() || rows.owned[r].count == 0) {
        part.x_lo = part.x_hi = 0.0;
        return part;
    }
    const Grid3& g = rows.grid;
    bool first = true, last = true;
    for (std::size_t q = 0; q < rows.owned.size(); ++q)
        if (rows.owned[q].count) {
            first = first && q >= r;
            last = last && q <= r;
        }
    const RowRange own = rows.owned[r];
    part.x_lo = first ? -std::numeric_limits<double>::infinity()
                      : g.origin[0] + static_cast<double>(own.begin) * g.spacing[0];
    part.x_hi = last ? std::numeric_limits<double>::infinity()
                     : g.origin[0] + static_cast<double>(own.end()) * g.spacing[0];
    return part;
}

namespace {

// The pixels a partial image touched: [x0, x1) x [y0, y1), empty when x0 >= x1.
struct Rect {
    std::int64_t x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

Rect touched(const render::PartialImage& img) {
    const auto w = static_cast<std::int64_t>(img.width), h = static_cast<std::int64_t>(img.height);
    Rect r{w, h, 0, 0};
    for (std::int64_t y = 0; y < h; ++y)
        for (std::int64_t x = 0; x < w; ++x) {
            const float* c = &img.rgba[static_cast<std::size_t>((y * w + x) * 4)];
            if (c[0] == 0.0f && c[1] == 0.0f && c[2] == 0.0f && c[3] == 0.0f) continue;
            r.x0 = std::min(r.x0, x), r.x1 = std::max(r.x1, x + 1);
            r.y0 = std::min(r.y0, y), r.y1 = std::max(r.y1, y + 1);
        }
    if (r.x0 >= r.x1) r = Rect{};
    return r;
}

}  // namespace

render::PartialImage composite_on_root(const render::PartialImage& mine, const render::Camera& camera,
                                       const Communicator& comm, int root) {
    if (!comm.distributed()) return mine;
    constexpr int kTag = 7301;
    const int me = comm.rank();
    const std::size_t w = mine.width;
    if (me != root) {
        const Rect r = touched(mine);
        comm.send(root, &r, sizeof r, kTag);
        if (r.x0 < r.x1) {
            const auto cols = static_cast<std::size_t>(r.x1 - r.x0) * 4;
            std::vector<float> rows(cols * static_cast<std::size_t>(r.y1 - r.y0));
            for (std::int64_t y = r.y0; y < r.y1; ++y)
                std::copy_n(&mine.rgba[(static_cast<std::size_t>(y) * w + static_cast<std::size_t>(r.x0)) * 4], cols,
                            &rows[static_cast<std::size_t>(y - r.y0) * cols]);
            comm.send(root, rows.data(), rows.size() * sizeof(float), kTag);
        }
        return {};
    }
    // Root: the ranks' images in rank order, which is x order; each one beyond those before it.
    render::PartialImage acc, next;
    std::vector<float> rows;
    for (int q = 0; q < comm.size(); ++q) {
        const render::PartialImage* part = &mine;
        if (q != root) {
            Rect r;
            comm.receive(q, &r, sizeof r, kTag);
            next.width = mine.width, next.height = mine.height;
            next.rgba.assign(mine.rgba.size(), 0.0f);
            if (r.x0 < r.x1) {
                if (r.x0 < 0 || r.y0 < 0 || r.x1 > static_cast<std::int64_t>(w) ||
                    r.y1 > static_cast<std::int64_t>(mine.height))
                    throw std::runtime_error("a rank sent a partial image of another size");
                const auto cols = static_cast<std::size_t>(r.x1 - r.x0) * 4;
                rows.resize(cols * static_cast<std::size_t>(r.y1 - r.y0));
                comm.receive(q, rows.data(), rows.size() * sizeof(float), kTag);
                for (std::int64_t y = r.y0; y < r.y1; ++y)
                    std::copy_n(&rows[static_cast<std::size_t>(y - r.y0) * cols], cols,
                                &next.rgba[(static_cast<std::size_t>(y) * w + static_cast<std::size_t>(r.x0)) * 4]);
            }
            part = &next;
        }
        if (q == 0) acc = *part;
        else render::composite_beyond(acc, *part, camera);
    }
    return acc;
}

}  // namespace pf::kernels
