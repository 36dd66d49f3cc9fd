// The case table of the Isosurface node's marching cubes, derived in code on first use (no
// published table is copied: Lorensen & Cline's has holes, and a table with a face decider needs
// entries per face decision anyway).
//
// A cube's corner c = bx + 2 by + 4 bz is inside when its sample is >= iso. Each face whose
// corners alternate in sign around it (4 crossed edges) is ambiguous; the caller resolves it with
// the asymptotic decider (saddle_inside) and passes one bit per such face. The entry for (corner
// signs, face bits) is the cube's surface: on each face, segments between its crossed edges that
// separate its inside corners from its outside ones (an ambiguous face: the two corners of the
// side that the bilinear saddle is not on are cut off); the segments, oriented, form closed
// loops; each loop of k crossings is cut into k - 2 triangles. Why this is watertight and
// 2-manifold: the two cubes of a face see the same four samples, so they make the same segments
// there, in opposite directions; loops share no crossing; and a loop is never cut along a
// diagonal joining two crossings of one face, the only pairs of crossings that a neighbouring
// cube also has. The interior ambiguity (a tunnel through the cube's middle, cases 4, 6, 7, 10,
// 12, 13 of the original table) is left as the loops give it: consistent with every face, which
// is what closedness needs, though it may split what the trilinear interpolant joins inside.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace pf::kernels::mc {

// Edge e runs from corner kEdgeLo[e] along axis bit kEdgeDir[e] (1 x, 2 y, 4 z).
inline constexpr std::array<std::uint8_t, 12> kEdgeLo{0, 2, 4, 6, 0, 1, 4, 5, 0, 1, 2, 3};
inline constexpr std::array<std::uint8_t, 12> kEdgeDir{1, 1, 1, 1, 2, 2, 2, 2, 4, 4, 4, 4};

// Face f lies at coordinate f & 1 of axis f / 2. Its corners in its own (u, v) order (u, v the
// other two axes, lower first): 00, 10, 01, 11. Opposite faces share the order, so the two
// cubes of a face evaluate the decider with the same arithmetic.
inline constexpr std::array<std::array<std::uint8_t, 4>, 6> kFaceCorners{{
    {0, 2, 4, 6}, {1, 3, 5, 7},  // x = 0, 1: u = y, v = z
    {0, 1, 4, 5}, {2, 3, 6, 7},  // y = 0, 1: u = x, v = z
    {0, 1, 2, 3}, {4, 5, 6, 7},  // z = 0, 1: u = x, v = y
}};

struct CubeTable {
    std::array<std::uint8_t, 256> ambiguous{};  // per sign pattern: bit f set when face f is ambiguous
    std::array<std::uint16_t, 256> first{};     // entry of (pattern, face bits) = first[pattern] + bits
    std::vector<std::uint16_t> begin;           // per entry, and one past the last: into edges
    std::vector<std::uint8_t> edges;            // 3 edge numbers per triangle
    std::size_t max_triangles = 0;              // over all entries
};

// Face bits of a pattern: bit r is face r's decision, r counting the ambiguous faces from face 0.
const CubeTable& cube_table();

// The asymptotic decider: with a = sample - iso at the face's corners in kFaceCorners order, is
// the bilinear interpolant's saddle inside (>= iso), joining the inside corners? For alternating
// signs the saddle value minus iso is (a00 a11 - a10 a01) / (a00 + a11 - a10 - a01), whose
// denominator has the sign of the inside diagonal's values: so the saddle is inside exactly when
// the inside diagonal's product is at least the outside one's. Symmetric in the corners of each
// diagonal, so both cubes of the face get the same answer bit for bit.
inline bool saddle_inside(double a00, double a10, double a01, double a11) {
    const double main = a00 * a11, anti = a10 * a01;
    return a00 >= 0 ? main >= anti : anti >= main;
}

}  // namespace pf::kernels::mc
