// Wavefront OBJ: written "v", "vn", "f a//a b//b c//c" (1-based); read v/vn/f (a, a/b, a//c,
// a/b/c, negative indices; other statements ignored; per-vertex normals only when every vertex
// gets one).
#include "io/mesh/text_io.hpp"

#include <cctype>
#include <cmath>
#include <iterator>
#include <optional>
#include <set>

namespace pf::kernels::mesh_text {

void write_obj(Output& o, const TriangleMesh& m, const std::string& provenance, const fs::path& path) {
    const bool normals = !m.normals.empty();
    std::string& b = o.buffer();
    b += "# written by plasmaflow WriteMesh: ";
    append_uint(b, m.vertices.size());
    b += " vertices, ";
    append_uint(b, m.triangles.size());
    b += " triangles\n";
    append_provenance(b, "# ", provenance, path);
    for (const auto& v : m.vertices) {
        append_triple(b, "v", v);
        b += '\n';
        o.flush_if_full();
    }
    for (const auto& n : m.normals) {
        append_triple(b, "vn", n);
        b += '\n';
        o.flush_if_full();
    }
    for (const auto& t : m.triangles) {
        b += 'f';
        for (std::uint32_t i : t) {
            b += ' ';
            append_uint(b, std::uint64_t{i} + 1);
            if (normals) {
                b += "//";
                append_uint(b, std::uint64_t{i} + 1);
            }
        }
        b += '\n';
        o.flush_if_full();
    }
}

TriangleMesh read_obj(const Reader& r, std::string_view text) {
    TriangleMesh m;
    std::vector<std::array<float, 3>> vn;
    struct Corner {
        std::int64_t v, n;
    };
    std::vector<std::vector<Corner>> faces;
    Lines lines(text);
    std::string_view line;
    const auto triple = [&](const std::vector<std::string_view>& w, std::array<float, 3>& out) {
        if (w.size() < 4) r.bad("line " + std::to_string(lines.number()) + ": expected 3 numbers after " + std::string(w[0]));
        for (std::size_t a = 0; a < 3; ++a)
            if (!parse(w[a + 1], out[a]))
                r.bad("line " + std::to_string(lines.number()) + ": malformed number '" + std::string(w[a + 1]) + "'");
    };
    std::uint64_t corners = 0;
    while (lines.next(line)) {
        const auto w = words(line);
        if (w.empty() || w[0].front() == '#') continue;
        if (w[0] == "v") {
            triple(w, m.vertices.emplace_back());
        } else if (w[0] == "vn") {
            triple(w, vn.emplace_back());
        } else if (w[0] == "f") {
            if (w.size() < 4) r.bad("line " + std::to_string(lines.number()) + ": a face needs at least 3 vertices");
            auto& f = faces.emplace_back();
            for (std::size_t c = 1; c < w.size(); ++c) {
                const std::string_view s = w[c];
                const std::size_t s1 = s.find('/');
                Corner k{0, 0};
                bool ok = parse(s.substr(0, s1), k.v) && k.v != 0;
                if (ok && s1 != std::string_view::npos) {
                    const std::size_t s2 = s.find('/', s1 + 1);
                    if (s2 != std::string_view::npos && s2 + 1 < s.size()) ok = parse(s.substr(s2 + 1), k.n) && k.n != 0;
                }
                if (!ok) r.bad("line " + std::to_string(lines.number()) + ": malformed face vertex '" + std::string(s) + "'");
                // Negative indices count back from the latest vertex or normal.
                if (k.v < 0) k.v += static_cast<std::int64_t>(m.vertices.size()) + 1;
                if (k.n < 0) k.n += static_cast<std::int64_t>(vn.size()) + 1;
                f.push_back(k);
            }
            corners += f.size();
        }
        if ((lines.number() & 0xffff) == 0) r.check_memory(m.vertices.size() + vn.size(), 3, corners);
    }
    r.check_vertex_count(m.vertices.size());
    r.check_memory(m.vertices.size() + vn.size(), 3, corners);
    const std::uint64_t nv = m.vertices.size();
    std::vector<std::array<float, 3>> normals(vn.empty() ? 0 : nv);
    std::vector<bool> has_normal(normals.size(), false);
    std::vector<std::uint32_t> poly;
    for (std::size_t fi = 0; fi < faces.size(); ++fi) {
        poly.clear();
        for (const Corner& k : faces[fi]) {
            const std::uint32_t v = r.index(k.v - 1, nv, fi);
            poly.push_back(v);
            if (k.n != 0) {
                if (k.n < 1 || static_cast<std::uint64_t>(k.n) > vn.size())
                    r.bad("face " + std::to_string(fi) + ": normal index " + std::to_string(k.n - 1) + " out of range (" +
                          std::to_string(vn.size()) + " normals)");
                if (!has_normal.empty() && !has_normal[v]) {
                    normals[v] = vn[static_cast<std::size_t>(k.n - 1)];
                    has_normal[v] = true;
                }
            }
        }
        add_fan(m, poly);
    }
    if (!normals.empty() && std::all_of(has_normal.begin(), has_normal.end(), [](bool b) { return b; }))
        m.normals = std::move(normals);
    return m;
}

}  // namespace pf::kernels::mesh_text
