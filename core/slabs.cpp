#include "core/slabs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/sample_memory.hpp"

namespace pf {

RowRange slab_rows(std::size_t n, int rank, int size) {
    const auto r = static_cast<std::size_t>(rank), p = static_cast<std::size_t>(std::max(size, 1));
    const std::size_t b = n * r / p, e = n * (r + 1) / p;
    return {b, e - b};
}

Box3 slab_box(const Grid3& g, int rank, int size) {
    const RowRange r = slab_rows(g.dims[0], rank, size);
    Box3 box;
    if (r.count == 0) return box;
    const double a = g.origin[0] + static_cast<double>(r.begin) * g.spacing[0];
    const double b = g.origin[0] + static_cast<double>(r.end() - 1) * g.spacing[0];
    box.lo[0] = std::min(a, b);
    box.hi[0] = std::max(a, b);
    return box;
}

namespace {

// Row i of `piece` as a row index of `whole` (rounded: pieces lie on whole's lattice).
std::int64_t whole_row(const Grid3& piece, const Grid3& whole, std::size_t i) {
    const double x = piece.origin[0] + static_cast<double>(i) * piece.spacing[0];
    return std::llround((x - whole.origin[0]) / whole.spacing[0]);
}

// A field's samples as 1 or 3 buffers, and how to rebuild it.
struct Parts {
    Grid3 grid;
    std::vector<const SampleBuffer*> buffers;
    Precision precision = Precision::Float32;
};

bool parts_of(const Value& v, Parts& p) {
    if (auto f = value_as<ScalarField3D>(v)) {
        p.grid = f->grid();
        p.buffers = {&f->samples()};
        p.precision = f->precision();
        return true;
    }
    if (auto f = value_as<VectorField3D>(v)) {
        p.grid = f->grid();
        p.buffers = {&f->component(0), &f->component(1), &f->component(2)};
        p.precision = f->precision();
        return true;
    }
    return false;
}

SampleBuffer new_buffer(Precision p, std::size_t n) {
    if (p == Precision::Float32) return SampleBuffer{uninitialised_samples<float>(n)};
    return SampleBuffer{uninitialised_samples<double>(n)};
}
std::size_t sample_bytes(Precision p) { return p == Precision::Float32 ? 4 : 8; }
char* bytes_of(SampleBuffer& b) {
    return std::visit([](auto& a) { return reinterpret_cast<char*>(a.data()); }, b);
}
const char* bytes_of(const SampleBuffer& b) {
    return std::visit([](const auto& a) { return reinterpret_cast<const char*>(a.data()); }, b);
}

// A field like `like` (name, unit, metadata) on `grid` with these buffers.
Value rebuild(const Value& like, const Grid3& grid, std::vector<SampleBuffer> buffers) {
    if (auto f = value_as<ScalarField3D>(like)) {
        auto out = std::make_shared<ScalarField3D>(grid, std::move(buffers[0]), f->name(), f->unit());
        out->set_metadata(f->metadata());
        return Value{std::shared_ptr<const ScalarField3D>(std::move(out))};
    }
    auto f = value_as<VectorField3D>(like);
    std::array<SampleBuffer, 3> c{std::move(buffers[0]), std::move(buffers[1]), std::move(buffers[2])};
    auto out = std::make_shared<VectorField3D>(grid, std::move(c), f->name(), f->unit());
    out->set_metadata(f->metadata());
    return Value{std::shared_ptr<const VectorField3D>(std::move(out))};
}

// What each rank says of its piece, so that all agree on who sends what.
struct PieceHeader {
    std::int64_t first = 0, stride = 1;  // row `first` of whole, every `stride`-th row
    std::int64_t rows = 0;               // rows in the piece
    std::int64_t own_begin = 0, own_count = 0;  // owned rows, as piece rows
    std::int64_t want_first = 0, want_rows = 0;  // complete_rows: the wanted rows, as whole rows
    std::int64_t ny = 0, nz = 0, components = 0, precision = 0;
    double y0 = 0, z0 = 0, dy = 0, dz = 0, dx = 0;
};

std::string to_bytes(const PieceHeader& h) { return std::string(reinterpret_cast<const char*>(&h), sizeof h); }
PieceHeader from_bytes(const std::string& s) {
    PieceHeader h;
    if (s.size() != sizeof h) throw std::runtime_error("a rank sent a malformed piece header");
    std::memcpy(&h, s.data(), sizeof h);
    return h;
}

PieceHeader header_of(const Parts& p, const Grid3& whole, int rank, int size) {
    PieceHeader h;
    h.rows = static_cast<std::int64_t>(p.grid.dims[0]);
    h.first = p.grid.dims[0] ? whole_row(p.grid, whole, 0) : 0;
    h.stride = std::max<std::int64_t>(1, std::llround(p.grid.spacing[0] / whole.spacing[0]));
    const RowRange own = owned_rows(p.grid, whole, rank, size);
    h.own_begin = static_cast<std::int64_t>(own.begin);
    h.own_count = static_cast<std::int64_t>(own.count);
    h.ny = static_cast<std::int64_t>(p.grid.dims[1]);
    h.nz = static_cast<std::int64_t>(p.grid.dims[2]);
    h.components = static_cast<std::int64_t>(p.buffers.size());
    h.precision = p.precision == Precision::Float32 ? 0 : 1;
    h.y0 = p.grid.origin[1];
    h.z0 = p.grid.origin[2];
    h.dy = p.grid.spacing[1];
    h.dz = p.grid.spacing[2];
    h.dx = p.grid.spacing[0];
    return h;
}

void check_same_lattice(const std::vector<PieceHeader>& all) {
    const PieceHeader* ref = nullptr;
    for (const auto& h : all) {
        if (h.rows == 0) continue;
        if (!ref) {
            ref = &h;
            continue;
        }
        if (h.ny != ref->ny || h.nz != ref->nz || h.components != ref->components || h.precision != ref->precision ||
            h.stride != ref->stride || h.y0 != ref->y0 || h.z0 != ref->z0 || h.dy != ref->dy || h.dz != ref->dz)
            throw std::runtime_error("the ranks' pieces of a field do not lie on one lattice (different y/z extent, "
                                     "stride or precision): it cannot be assembled");
    }
}

}  // namespace

RowRange owned_rows(const Grid3& piece, const Grid3& whole, int rank, int size) {
    const RowRange mine = slab_rows(whole.dims[0], rank, size);
    std::size_t a = piece.dims[0], b = 0;
    for (std::size_t i = 0; i < piece.dims[0]; ++i) {
        const std::int64_t g = whole_row(piece, whole, i);
        if (g >= static_cast<std::int64_t>(mine.begin) && g < static_cast<std::int64_t>(mine.end())) {
            a = std::min(a, i);
            b = std::max(b, i + 1);
        }
    }
    return a < b ? RowRange{a, b - a} : RowRange{0, 0};
}

Value cut_rows(const Value& field, RowRange r) {
    Parts p;
    if (!parts_of(field, p)) return field;
    if (r.begin == 0 && r.count == p.grid.dims[0]) return field;
    if (r.end() > p.grid.dims[0]) throw std::out_of_range("cut_rows: rows outside the field");
    const std::size_t plane = p.grid.dims[1] * p.grid.dims[2], w = sample_bytes(p.precision);
    Grid3 g = p.grid;
    g.dims[0] = r.count;
    g.origin[0] += static_cast<double>(r.begin) * g.spacing[0];
    std::vector<SampleBuffer> out;
    for (const SampleBuffer* b : p.buffers) {
        out.push_back(new_buffer(p.precision, r.count * plane));
        std::memcpy(bytes_of(out.back()), bytes_of(*b) + r.begin * plane * w, r.count * plane * w);
    }
    return rebuild(field, g, std::move(out));
}

Value gather_rows(const Value& piece, const Grid3& whole, const Communicator& comm, int root) {
    Parts p;
    if (!parts_of(piece, p)) return piece;
    if (!comm.distributed()) return piece;
    const std::vector<std::string> raw = comm.allgather(to_bytes(header_of(p, whole, comm.rank(), comm.size())));
    std::vector<PieceHeader> all;
    for (const auto& s : raw) all.push_back(from_bytes(s));
    check_same_lattice(all);
    const std::size_t plane = p.grid.dims[1] * p.grid.dims[2], w = sample_bytes(p.precision);
    const int me = comm.rank();
    constexpr int kTag = 7101;
    // The owned rows of all ranks, in x order, must be one run of the lattice. Every rank has
    // every header, so all decide this alike, before anything is sent (a rank sending to a root
    // that gave up would wait forever).
    std::vector<int> ranks;
    for (int r = 0; r < comm.size(); ++r)
        if (all[r].own_count) ranks.push_back(r);
    if (ranks.empty()) return me == root ? piece : Value{};
    const auto first_row = [&](int r) { return all[r].first + all[r].own_begin * all[r].stride; };
    std::sort(ranks.begin(), ranks.end(), [&](int a, int b) { return first_row(a) < first_row(b); });
    const std::int64_t stride = all[ranks[0]].stride;
    std::int64_t expect = first_row(ranks[0]), total = 0;
    for (int r : ranks) {
        if (first_row(r) != expect)
            throw std::runtime_error("the ranks' pieces of a field leave a gap at row " + std::to_string(expect) +
                                     ": it cannot be assembled");
        expect += all[r].own_count * stride;
        total += all[r].own_count;
    }
    if (me != root) {
        const PieceHeader& h = all[me];
        for (const SampleBuffer* b : p.buffers)
            if (h.own_count)
                comm.send(root, bytes_of(*b) + static_cast<std::size_t>(h.own_begin) * plane * w,
                          static_cast<std::size_t>(h.own_count) * plane * w, kTag);
        return {};
    }
    Grid3 g = p.grid;
    g.dims[0] = static_cast<std::size_t>(total);
    g.origin[0] = whole.origin[0] + static_cast<double>(first_row(ranks[0])) * whole.spacing[0];
    std::vector<SampleBuffer> out;
    for (std::size_t c = 0; c < p.buffers.size(); ++c) out.push_back(new_buffer(p.precision, g.size()));
    // Receive in rank order (the senders send in that order too: each sends only to root).
    std::vector<std::size_t> at(comm.size(), 0);
    std::size_t row = 0;
    for (int r : ranks) {
        at[r] = row;
        row += static_cast<std::size_t>(all[r].own_count);
    }
    for (int r = 0; r < comm.size(); ++r) {
        if (!all[r].own_count) continue;
        const std::size_t bytes = static_cast<std::size_t>(all[r].own_count) * plane * w;
        for (std::size_t c = 0; c < p.buffers.size(); ++c) {
            char* dst = bytes_of(out[c]) + at[r] * plane * w;
            if (r == root) std::memcpy(dst, bytes_of(*p.buffers[c]) + static_cast<std::size_t>(all[r].own_begin) * plane * w, bytes);
            else comm.receive(r, dst, bytes, kTag);
        }
    }
    return rebuild(piece, g, std::move(out));
}

Value complete_rows(const Value& piece, const Box3& wanted, const Grid3& whole, const Communicator& comm) {
    Parts p;
    if (!parts_of(piece, p) || !comm.distributed()) return piece;
    PieceHeader mine = header_of(p, whole, comm.rank(), comm.size());
    // The wanted rows on the piece's lattice (multiples of its stride, as select_samples anchors them).
    {
        const double h = whole.spacing[0] * static_cast<double>(mine.stride);
        const auto n = static_cast<std::int64_t>(whole.dims[0]);
        const double tol = 1e-6 * std::abs(h);
        std::int64_t a = 0, b = (n - 1) / mine.stride;  // lattice indices
        if (std::isfinite(wanted.lo[0])) a = std::max<std::int64_t>(a, static_cast<std::int64_t>(std::ceil((wanted.lo[0] - tol - whole.origin[0]) / h)));
        if (std::isfinite(wanted.hi[0])) b = std::min<std::int64_t>(b, static_cast<std::int64_t>(std::floor((wanted.hi[0] + tol - whole.origin[0]) / h)));
        mine.want_first = a * mine.stride;
        mine.want_rows = std::max<std::int64_t>(0, b - a + 1);
    }
    const std::vector<std::string> raw = comm.allgather(to_bytes(mine));
    std::vector<PieceHeader> all;
    for (const auto& s : raw) all.push_back(from_bytes(s));
    check_same_lattice(all);
    // The new row range of each rank: its piece and its wanted rows together (whole rows).
    const int P = comm.size(), me = comm.rank();
    std::vector<std::int64_t> lo(P), hi(P);
    bool missing = false;
    for (int r = 0; r < P; ++r) {
        const auto& h = all[r];
        const std::int64_t pl = h.first, ph = h.first + h.rows * h.stride;
        const std::int64_t wl = h.want_first, wh = h.want_first + h.want_rows * h.stride;
        lo[r] = h.rows ? std::min(pl, wl) : wl;
        hi[r] = h.rows ? std::max(ph, wh) : wh;
        if (h.want_rows && (!h.rows || wl < pl || wh > ph)) missing = true;
    }
    if (!missing) return piece;
    const std::int64_t stride = mine.stride;
    const std::size_t plane = p.grid.dims[1] * p.grid.dims[2], w = sample_bytes(p.precision);
    const auto owned = [&](int r) {  // the owned rows of rank r, as whole rows [a, b)
        return std::pair{all[r].first + all[r].own_begin * stride, all[r].first + (all[r].own_begin + all[r].own_count) * stride};
    };
    // My new piece, filled from what I have.
    Grid3 g = p.grid;
    g.dims[0] = static_cast<std::size_t>((hi[me] - lo[me]) / stride);
    g.origin[0] = whole.origin[0] + static_cast<double>(lo[me]) * whole.spacing[0];
    std::vector<SampleBuffer> out;
    for (std::size_t c = 0; c < p.buffers.size(); ++c) {
        out.push_back(new_buffer(p.precision, g.size()));
        if (mine.rows)
            std::memcpy(bytes_of(out[c]) + static_cast<std::size_t>((mine.first - lo[me]) / stride) * plane * w,
                        bytes_of(*p.buffers[c]), static_cast<std::size_t>(mine.rows) * plane * w);
    }
    // Every rank s lacking rows gets them from their owners r, pair by pair in one order on all
    // ranks (a blocking send meets its receive: no cycle).
    constexpr int kTag = 7102;
    for (int s = 0; s < P; ++s) {
        const std::int64_t have_lo = all[s].first, have_hi = all[s].first + all[s].rows * stride;
        for (int r = 0; r < P; ++r) {
            if (r == s) continue;
            auto [oa, ob] = owned(r);
            // Owned by r, inside s's new range, outside what s has.
            for (auto [a, b] : {std::pair{std::max(oa, lo[s]), std::min(ob, all[s].rows ? have_lo : hi[s])},
                                std::pair{std::max({oa, lo[s], all[s].rows ? have_hi : hi[s]}), std::min(ob, hi[s])}}) {
                if (a >= b) continue;
                const std::size_t bytes = static_cast<std::size_t>((b - a) / stride) * plane * w;
                for (std::size_t c = 0; c < p.buffers.size(); ++c) {
                    if (me == r)
                        comm.send(s, bytes_of(*p.buffers[c]) + static_cast<std::size_t>((a - all[r].first) / stride) * plane * w, bytes, kTag);
                    else if (me == s)
                        comm.receive(r, bytes_of(out[c]) + static_cast<std::size_t>((a - lo[s]) / stride) * plane * w, bytes, kTag);
                }
            }
        }
    }
    return rebuild(piece, g, std::move(out));
}

}  // namespace pf
