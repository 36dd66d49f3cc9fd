#include "kernels/isosurface/isosurface_ranks.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace pf::kernels {

FieldRange field_range_on_ranks(const ScalarField3D& piece, RowRange own, const Communicator& comm) {
    const std::size_t plane = piece.grid().dims[1] * piece.grid().dims[2];
    const FieldRange mine = field_range(piece, own.begin * plane, own.end() * plane);
    const double inf = std::numeric_limits<double>::infinity();
    double lo = mine.finite ? mine.min : inf, hi = mine.finite ? mine.max : -inf, big = mine.max_abs;
    comm.allreduce(&lo, 1, ReduceOp::Min);
    comm.allreduce(&hi, 1, ReduceOp::Max);
    comm.allreduce(&big, 1, ReduceOp::Max);
    std::int64_t counts[2] = {static_cast<std::int64_t>(mine.finite), static_cast<std::int64_t>(mine.nonfinite)};
    comm.allreduce(counts, 2, ReduceOp::Sum);
    FieldRange all;
    all.finite = static_cast<std::size_t>(counts[0]);
    all.nonfinite = static_cast<std::size_t>(counts[1]);
    if (all.finite) all.min = lo, all.max = hi;
    all.max_abs = big;
    return all;
}

double auto_iso_value_on_ranks(const ScalarField3D& piece, RowRange own, const FieldRange& range,
                               const Communicator& comm) {
    if (range.finite == 0 || !(range.max_abs > 0)) return 0.0;
    const std::size_t plane = piece.grid().dims[1] * piece.grid().dims[2];
    // The same bins on every rank (one max_abs), so the sums are the serial histogram.
    std::vector<std::uint64_t> h = abs_value_histogram(piece, range.max_abs, own.begin * plane, own.end() * plane);
    std::vector<std::int64_t> counts(h.begin(), h.end());
    comm.allreduce(counts.data(), counts.size(), ReduceOp::Sum);
    std::copy(counts.begin(), counts.end(), h.begin());
    return iso_from_abs_histogram(h, range);
}

std::pair<std::size_t, std::size_t> isosurface_rank_planes(std::size_t whole_rows, std::size_t lattice_stride,
                                                           std::size_t stride, std::size_t planes, int rank, int size) {
    const RowRange rows = slab_rows(whole_rows, rank, size);
    const std::size_t step = std::max<std::size_t>(lattice_stride, 1) * std::max<std::size_t>(stride, 1);
    auto first_plane_at_or_after = [&](std::size_t row) { return std::min(planes, (row + step - 1) / step); };
    return {first_plane_at_or_after(rows.begin), first_plane_at_or_after(rows.end())};
}

namespace {

// What each rank tells the others of its piece.
struct PieceSize {
    std::uint64_t vertices = 0, triangles = 0, normals = 0, scalars = 0;
};

template <class T>
const char* bytes(const std::vector<T>& v) {
    return reinterpret_cast<const char*>(v.data());
}

}  // namespace

TriangleMesh gather_surface(const TriangleMesh& piece, const Communicator& comm, int root) {
    if (!comm.distributed()) return piece;
    PieceSize mine{piece.vertices.size(), piece.triangles.size(),
                   piece.normals.size() == piece.vertices.size() && !piece.vertices.empty() ? 1u : 0u,
                   piece.vertex_scalars.size()};
    std::string my_names;  // the scalars' names, so that root joins the same arrays
    for (const auto& [name, values] : piece.vertex_scalars) my_names += name + '\n';
    const std::vector<std::string> sizes =
        comm.allgather(std::string(reinterpret_cast<const char*>(&mine), sizeof mine) + my_names);
    std::vector<PieceSize> all(sizes.size());
    std::vector<std::string> all_names(sizes.size());
    for (std::size_t r = 0; r < sizes.size(); ++r) {
        if (sizes[r].size() < sizeof(PieceSize)) throw std::runtime_error("a rank sent a malformed surface header");
        std::memcpy(&all[r], sizes[r].data(), sizeof(PieceSize));
        all_names[r] = sizes[r].substr(sizeof(PieceSize));
    }
    constexpr int kTag = 7201;
    const int me = comm.rank();
    if (me != root) {
        if (mine.vertices) {
            comm.send(root, bytes(piece.vertices), piece.vertices.size() * sizeof(piece.vertices[0]), kTag);
            if (mine.normals) comm.send(root, bytes(piece.normals), piece.normals.size() * sizeof(piece.normals[0]), kTag);
            for (const auto& [name, values] : piece.vertex_scalars)
                comm.send(root, bytes(values), values.size() * sizeof(float), kTag);
        }
        if (mine.triangles)
            comm.send(root, bytes(piece.triangles), piece.triangles.size() * sizeof(piece.triangles[0]), kTag);
        return {};
    }
    std::uint64_t vertices = 0, triangles = 0;
    for (const auto& p : all) vertices += p.vertices, triangles += p.triangles;
    if (vertices > std::numeric_limits<std::uint32_t>::max())
        throw std::runtime_error("the joined surface has over 2^32 - 1 vertices");
    // Every piece with vertices has the same normals and scalars (one set of options); a rank that
    // extracted nothing may have none.
    const std::string* names = nullptr;
    bool normals = false;
    for (std::size_t r = 0; r < all.size(); ++r) {
        if (!names && !all_names[r].empty()) names = &all_names[r];
        if (all[r].vertices) normals = all[r].normals != 0;
    }
    for (std::size_t r = 0; r < all.size(); ++r)
        if (all[r].vertices && ((all[r].normals != 0) != normals || all_names[r] != *names))
            throw std::runtime_error("the ranks' surfaces differ in their normals or vertex scalars");
    TriangleMesh mesh;
    mesh.vertices.resize(vertices);
    if (normals) mesh.normals.resize(vertices);
    std::vector<std::string> order;  // the senders' (sorted) name order
    if (names)
        for (std::size_t at = 0; at < names->size();) {
            const std::size_t end = names->find('\n', at);
            order.push_back(names->substr(at, end - at));
            mesh.vertex_scalars[order.back()].resize(vertices);
            at = end + 1;
        }
    mesh.triangles.resize(triangles);
    std::uint64_t v0 = 0, t0 = 0;
    for (int r = 0; r < comm.size(); ++r) {
        const PieceSize& p = all[r];
        const std::size_t nv = p.vertices, nt = p.triangles;
        auto take = [&](void* dst, const void* src, std::size_t n) {
            if (r == root) std::memcpy(dst, src, n);
            else comm.receive(r, dst, n, kTag);
        };
        if (nv) {
            take(mesh.vertices.data() + v0, piece.vertices.data(), nv * sizeof(mesh.vertices[0]));
            if (normals) take(mesh.normals.data() + v0, piece.normals.data(), nv * sizeof(mesh.normals[0]));
            for (const auto& name : order)
                take(mesh.vertex_scalars[name].data() + v0,
                     r == root ? piece.vertex_scalars.at(name).data() : nullptr, nv * sizeof(float));
        }
        if (nt) {
            take(mesh.triangles.data() + t0, piece.triangles.data(), nt * sizeof(mesh.triangles[0]));
            const auto shift = static_cast<std::uint32_t>(v0);
            for (std::size_t t = t0; t < t0 + nt; ++t)
                for (auto& v : mesh.triangles[t]) v += shift;
        }
        v0 += nv, t0 += nt;
    }
    for (const auto& t : mesh.triangles)
        for (auto v : t)
            if (v >= vertices) throw std::runtime_error("the last rank's surface refers to vertices past the end");
    return mesh;
}

}  // namespace pf::kernels
