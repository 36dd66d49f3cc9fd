#include "kernels/isosurface/marching_cubes_table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace pf::kernels::mc {
namespace {

using P = std::array<double, 3>;

P corner_pos(int c) { return {double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)}; }
P sub(P a, P b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P cross(P a, P b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(P a, P b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

int edge_of(int a, int b) {
    for (int e = 0; e < 12; ++e) {
        const int lo = kEdgeLo[std::size_t(e)], hi = lo + kEdgeDir[std::size_t(e)];
        if ((lo == a && hi == b) || (lo == b && hi == a)) return e;
    }
    std::abort();  // not a cube edge: a bug in the tables above
}

P midpoint(int e) {
    const P a = corner_pos(kEdgeLo[std::size_t(e)]), b = corner_pos(kEdgeLo[std::size_t(e)] + kEdgeDir[std::size_t(e)]);
    return {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
}

// Whether a loop of this cube may be cut along the diagonal between crossings on edges e1 and
// e2. Only two crossings on one face are also crossings of another cube, the one across that
// face; there (an ambiguous face, the crossings on different segments) the two cubes must not
// both use it. Forbidding it to both leaves some loops of three ambiguous faces with no
// triangulation, so each such diagonal belongs to one side: one between parallel edges of the
// face to the cube below it (the face at its coordinate 1), one between adjacent edges to the
// cube above. Every loop of the table can then be cut (an exhaustive search over such rules
// found this one among the simplest that do).
bool may_cut(int e1, int e2) {
    for (std::size_t face = 0; face < 6; ++face) {
        const auto& f = kFaceCorners[face];
        auto on = [&](int e) {
            const int lo = kEdgeLo[std::size_t(e)], hi = lo + kEdgeDir[std::size_t(e)];
            return std::count(f.begin(), f.end(), lo) + std::count(f.begin(), f.end(), hi) == 2;
        };
        if (on(e1) && on(e2)) return (kEdgeDir[std::size_t(e1)] == kEdgeDir[std::size_t(e2)]) == ((face & 1) == 1);
    }
    return true;
}

// Aspect badness of a triangle, 1 for an equilateral one, large for slivers.
double badness(P a, P b, P c) {
    const P n = cross(sub(b, a), sub(c, a));
    const double area2 = std::sqrt(dot(n, n));
    if (!(area2 > 1e-12)) return std::numeric_limits<double>::infinity();
    const double l2 = dot(sub(b, a), sub(b, a)) + dot(sub(c, b), sub(c, b)) + dot(sub(a, c), sub(a, c));
    return l2 / (2 * std::sqrt(3.0) * area2);
}

// Cuts the polygon loop (crossing edges, in order) into triangles with the loop's winding, only
// along diagonals that may_cut allows: the triangulation of least summed squared
// badness of the edge midpoints, by the polygon dynamic programme.
void triangulate(const std::vector<int>& loop, std::vector<std::uint8_t>& out) {
    const std::size_t k = loop.size();
    constexpr double kInf = std::numeric_limits<double>::infinity();
    std::vector<double> best(k * k, kInf);
    std::vector<std::size_t> pick(k * k, 0);
    auto allowed = [&](std::size_t i, std::size_t j) {  // a side, or a diagonal that may be used
        return j == i + 1 || (i == 0 && j == k - 1) || may_cut(loop[i], loop[j]);
    };
    for (std::size_t i = 0; i + 1 < k; ++i) best[i * k + i + 1] = 0;
    for (std::size_t len = 2; len < k; ++len)
        for (std::size_t i = 0; i + len < k; ++i) {
            const std::size_t j = i + len;
            if (!allowed(i, j)) continue;
            for (std::size_t m = i + 1; m < j; ++m) {
                const double b = badness(midpoint(loop[i]), midpoint(loop[m]), midpoint(loop[j]));
                const double c = best[i * k + m] + best[m * k + j] + b * b;
                if (c < best[i * k + j]) best[i * k + j] = c, pick[i * k + j] = m;
            }
        }
    if (!(best[k - 1] < kInf)) std::abort();  // no admissible triangulation: cannot happen (checked by the tests)
    std::vector<std::pair<std::size_t, std::size_t>> todo{{0, k - 1}};
    while (!todo.empty()) {
        const auto [i, j] = todo.back();
        todo.pop_back();
        if (j < i + 2) continue;
        const std::size_t m = pick[i * k + j];
        for (std::size_t v : {i, m, j}) out.push_back(std::uint8_t(loop[v]));
        todo.push_back({i, m});
        todo.push_back({m, j});
    }
}

// The surface of one cube: inside = corners with their bit set in pattern; bits = decisions of
// the ambiguous faces in face order (1: the saddle is inside).
void cube_surface(unsigned pattern, unsigned bits, std::vector<std::uint8_t>& out) {
    auto inside = [&](int c) { return ((pattern >> c) & 1) != 0; };
    std::array<int, 12> next{};
    next.fill(-1);
    int decision = 0;
    for (std::size_t f = 0; f < 6; ++f) {
        const auto& q = kFaceCorners[f];
        // The face's corners around it (00, 10, 11, 01) and its edges between them.
        const std::array<int, 4> ring{q[0], q[1], q[3], q[2]};
        std::array<int, 4> crossed{};
        int n = 0;
        for (std::size_t r = 0; r < 4; ++r)
            if (inside(ring[r]) != inside(ring[(r + 1) % 4])) crossed[std::size_t(n++)] = int(r);
        std::vector<std::pair<int, int>> segments;
        auto ring_edge = [&](std::size_t r) { return edge_of(ring[r % 4], ring[(r + 1) % 4]); };
        if (n == 2) {
            segments.push_back({ring_edge(std::size_t(crossed[0])), ring_edge(std::size_t(crossed[1]))});
        } else if (n == 4) {
            const bool saddle_in = (bits >> decision++) & 1;
            // Cut off each corner on the side the saddle is not: its two face edges.
            for (std::size_t r = 0; r < 4; ++r)
                if (inside(ring[r]) != saddle_in) segments.push_back({ring_edge(r + 3), ring_edge(r)});
        }
        P normal{0, 0, 0};  // out of the cube
        normal[f / 2] = f & 1 ? 1.0 : -1.0;
        for (auto [a, b] : segments) {
            // Counter-clockwise seen from outside the surface: (b - a) x normal points to the
            // inside, where a's inside end lies.
            const int lo = kEdgeLo[std::size_t(a)], hi = lo + kEdgeDir[std::size_t(a)];
            const P in = corner_pos(inside(lo) ? lo : hi);
            const P mid = {(midpoint(a)[0] + midpoint(b)[0]) / 2, (midpoint(a)[1] + midpoint(b)[1]) / 2,
                           (midpoint(a)[2] + midpoint(b)[2]) / 2};
            if (dot(cross(sub(midpoint(b), midpoint(a)), normal), sub(in, mid)) < 0) std::swap(a, b);
            if (next[std::size_t(a)] != -1) std::abort();  // two segments leave one crossing: a bug
            next[std::size_t(a)] = b;
        }
    }
    std::array<bool, 12> seen{};
    for (int e = 0; e < 12; ++e) {
        const int lo = kEdgeLo[std::size_t(e)];
        const bool crossing = inside(lo) != inside(lo + kEdgeDir[std::size_t(e)]);
        if (crossing != (next[std::size_t(e)] != -1)) std::abort();
        if (!crossing || seen[std::size_t(e)]) continue;
        std::vector<int> loop;
        for (int v = e; !seen[std::size_t(v)]; v = next[std::size_t(v)]) seen[std::size_t(v)] = true, loop.push_back(v);
        if (loop.front() != next[std::size_t(loop.back())]) std::abort();  // an open chain: a bug
        triangulate(loop, out);
    }
}

CubeTable make_table() {
    CubeTable t;
    t.begin.push_back(0);
    for (unsigned pattern = 0; pattern < 256; ++pattern) {
        auto inside = [&](int c) { return (pattern >> c) & 1; };
        unsigned count = 0;
        for (std::size_t f = 0; f < 6; ++f) {
            const auto& q = kFaceCorners[f];
            if (inside(q[0]) == inside(q[3]) && inside(q[1]) == inside(q[2]) && inside(q[0]) != inside(q[1]))
                t.ambiguous[pattern] |= std::uint8_t(1u << f), ++count;
        }
        t.first[pattern] = std::uint16_t(t.begin.size() - 1);
        for (unsigned bits = 0; bits < (1u << count); ++bits) {
            const std::size_t before = t.edges.size();
            cube_surface(pattern, bits, t.edges);
            t.max_triangles = std::max(t.max_triangles, (t.edges.size() - before) / 3);
            t.begin.push_back(std::uint16_t(t.edges.size()));
        }
    }
    return t;
}

}  // namespace

const CubeTable& cube_table() {
    static const CubeTable t = make_table();
    return t;
}

}  // namespace pf::kernels::mc
