// OFF: written OFF (NOFF with normals: x y z nx ny nz per vertex), faces "3 a b c"; read OFF/NOFF
// with '#' comments, colours after faces ignored.
#include "io/mesh/text_io.hpp"

#include <cctype>
#include <cmath>
#include <iterator>
#include <optional>
#include <set>

namespace pf::kernels::mesh_text {

void write_off(Output& o, const TriangleMesh& m, const std::string& provenance, const fs::path& path) {
    const bool normals = !m.normals.empty();
    std::string& b = o.buffer();
    b += normals ? "NOFF\n" : "OFF\n";
    append_provenance(b, "# ", provenance, path);
    append_uint(b, m.vertices.size());
    b += ' ';
    append_uint(b, m.triangles.size());
    b += " 0\n";
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
        for (std::size_t a = 0; a < 3; ++a) {
            if (a > 0) b += ' ';
            append_float(b, m.vertices[v][a]);
        }
        if (normals) append_triple(b, "", m.normals[v]);
        b += '\n';
        o.flush_if_full();
    }
    for (const auto& t : m.triangles) {
        b += '3';
        for (std::uint32_t i : t) {
            b += ' ';
            append_uint(b, i);
        }
        b += '\n';
        o.flush_if_full();
    }
}

TriangleMesh read_off(const Reader& r, std::string_view text) {
    Lines lines(text);
    std::string_view line;
    // The next line with content, comments removed.
    const auto content = [&](const char* what) {
        while (lines.next(line)) {
            const std::size_t hash = line.find('#');
            auto w = words(hash == std::string_view::npos ? line : line.substr(0, hash));
            if (!w.empty()) return w;
        }
        r.bad(std::string("truncated: the file ends before the ") + what);
    };
    auto w = content("header");
    const bool normals = w[0] == "NOFF";
    if (w[0] != "OFF" && w[0] != "NOFF") r.bad("malformed OFF header: '" + std::string(w[0]) + "'");
    w.erase(w.begin());
    if (w.empty()) w = content("counts");
    std::uint64_t nv = 0, nf = 0, ne = 0;
    if (w.size() < 2 || !parse(w[0], nv) || !parse(w[1], nf) || (w.size() > 2 && !parse(w[2], ne)))
        r.bad("malformed OFF header: expected 'vertices faces edges' on line " + std::to_string(lines.number()));
    r.check_vertex_count(nv);
    r.check_memory(nv, normals ? 6 : 3, nf);
    const std::size_t rest = text.size() - lines.position();
    if (static_cast<long double>(nv) * 6.0L + static_cast<long double>(nf) * 8.0L > static_cast<long double>(rest))
        r.bad("truncated: the header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
              " faces but only " + std::to_string(rest) + " bytes follow");
    TriangleMesh m;
    m.vertices.resize(nv);
    if (normals) m.normals.resize(nv);
    const std::size_t need = normals ? 6 : 3;
    for (std::uint64_t v = 0; v < nv; ++v) {
        w = content("vertex data");
        if (w.size() < need) r.bad("line " + std::to_string(lines.number()) + ": expected " + std::to_string(need) + " numbers");
        for (std::size_t a = 0; a < need; ++a) {
            float& dst = a < 3 ? m.vertices[v][a] : m.normals[v][a - 3];
            if (!parse(w[a], dst))
                r.bad("line " + std::to_string(lines.number()) + ": malformed number '" + std::string(w[a]) + "'");
        }
    }
    m.triangles.reserve(nf);
    std::vector<std::uint32_t> poly;
    for (std::uint64_t f = 0; f < nf; ++f) {
        w = content("face data");
        std::uint64_t n = 0;
        const std::uint64_t given = w.size() - 1;  // indices on the line after the count
        const bool ok = parse(w[0], n) && n >= 3 && n <= given;
        if (!ok) r.bad("line " + std::to_string(lines.number()) + ": malformed face '" + std::string(line) + "'");
        poly.clear();
        for (std::size_t c = 1; c <= static_cast<std::size_t>(n) && c < w.size(); ++c) {
            std::int64_t i = 0;
            if (!parse(w[c], i)) r.bad("line " + std::to_string(lines.number()) + ": malformed index '" + std::string(w[c]) + "'");
            poly.push_back(r.index(i, nv, f));
        }
        add_fan(m, poly);
    }
    return m;
}

}  // namespace pf::kernels::mesh_text
