// PLY: written binary little endian 1.0 (vertex x y z, nx ny nz when the mesh has normals, one float
// per vertex scalar in name order; faces as list uchar uint vertex_indices); read ascii or binary
// of either byte order, any scalar types, vertex_indices or vertex_index, other elements skipped
// (extra vertex properties become vertex scalars).
#include "io/mesh/text_io.hpp"

#include <cctype>
#include <cmath>
#include <iterator>
#include <optional>
#include <set>

namespace pf::kernels::mesh_text {

namespace {

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<PlyType> ply_type(std::string_view s) {
    if (s == "char" || s == "int8") return PlyType::Int8;
    if (s == "uchar" || s == "uint8") return PlyType::UInt8;
    if (s == "short" || s == "int16") return PlyType::Int16;
    if (s == "ushort" || s == "uint16") return PlyType::UInt16;
    if (s == "int" || s == "int32") return PlyType::Int32;
    if (s == "uint" || s == "uint32") return PlyType::UInt32;
    if (s == "float" || s == "float32") return PlyType::Float32;
    if (s == "double" || s == "float64") return PlyType::Float64;
    return std::nullopt;
}

std::size_t ply_size(PlyType t) {
    switch (t) {
        case PlyType::Int8:
        case PlyType::UInt8: return 1;
        case PlyType::Int16:
        case PlyType::UInt16: return 2;
        case PlyType::Int32:
        case PlyType::UInt32:
        case PlyType::Float32: return 4;
        case PlyType::Float64: return 8;
    }
    return 0;
}

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::Float32;
    bool list = false;
    PlyType count_type = PlyType::UInt8;
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;
};

enum class PlyEncoding { Ascii, Little, Big };

// Reads values one by one from the data section, ascii or binary; a value is kept as double
// (exact for every PLY type) and, for float32, also as the float read.
class PlyData {
public:
    PlyData(const Reader& r, std::string_view data, PlyEncoding enc) : r_(r), data_(data), enc_(enc) {}

    double value(PlyType t, const char* what) {
        if (enc_ == PlyEncoding::Ascii) return ascii(t, what);
        const std::size_t n = ply_size(t);
        if (data_.size() - pos_ < n) truncated(what);
        unsigned char b[8];
        std::memcpy(b, data_.data() + pos_, n);
        pos_ += n;
        const bool swap = (enc_ == PlyEncoding::Big) != (std::endian::native == std::endian::big);
        if (swap) std::reverse(b, b + n);
        switch (t) {
            case PlyType::Int8: return static_cast<double>(static_cast<std::int8_t>(b[0]));
            case PlyType::UInt8: return b[0];
            case PlyType::Int16: return load<std::int16_t>(b);
            case PlyType::UInt16: return load<std::uint16_t>(b);
            case PlyType::Int32: return load<std::int32_t>(b);
            case PlyType::UInt32: return load<std::uint32_t>(b);
            case PlyType::Float32: return load<float>(b);
            case PlyType::Float64: return load<double>(b);
        }
        return 0;
    }
    // A float32 property read as float directly (ascii: parsed as float, so it is exact).
    float value_float(PlyType t, const char* what) {
        if (enc_ == PlyEncoding::Ascii && t == PlyType::Float32) {
            float f = 0;
            std::string_view w = word(what);
            if (!parse(w, f)) r_.bad("malformed number '" + std::string(w) + "' in the " + what + " data");
            return f;
        }
        return static_cast<float>(value(t, what));
    }
    std::int64_t integer(PlyType t, const char* what) {
        const double v = value(t, what);
        if (!(v == std::floor(v)) || std::fabs(v) > 9e15)
            r_.bad(std::string("non-integer count or index in the ") + what + " data");
        return static_cast<std::int64_t>(v);
    }
    std::size_t remaining() const { return data_.size() - pos_; }

private:
    template <class T>
    static double load(const unsigned char* b) {
        T v;
        std::memcpy(&v, b, sizeof v);
        return static_cast<double>(v);
    }
    [[noreturn]] void truncated(const char* what) const {
        r_.bad(std::string("truncated: the file ends inside the ") + what + " data");
    }
    std::string_view word(const char* what) {
        while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
        const std::size_t start = pos_;
        while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
        if (pos_ == start) truncated(what);
        return data_.substr(start, pos_ - start);
    }
    double ascii(PlyType t, const char* what) {
        std::string_view w = word(what);
        double v = 0;
        if (t == PlyType::Float32) {
            float f = 0;
            if (!parse(w, f)) r_.bad("malformed number '" + std::string(w) + "' in the " + what + " data");
            return f;
        }
        if (!parse(w, v)) r_.bad("malformed number '" + std::string(w) + "' in the " + what + " data");
        return v;
    }

    const Reader& r_;
    std::string_view data_;
    PlyEncoding enc_;
    std::size_t pos_ = 0;
};

}  // namespace

void write_ply(Output& o, const TriangleMesh& m, const std::string& provenance, const fs::path& path) {
    const bool normals = !m.normals.empty();
    std::string& b = o.buffer();
    b += "ply\nformat binary_little_endian 1.0\ncomment written by plasmaflow WriteMesh\n";
    append_provenance(b, "comment ", provenance, path);
    b += "element vertex ";
    append_uint(b, m.vertices.size());
    b += "\nproperty float x\nproperty float y\nproperty float z\n";
    if (normals) b += "property float nx\nproperty float ny\nproperty float nz\n";
    for (const auto& [name, values] : m.vertex_scalars) b += "property float " + name + "\n";
    b += "element face ";
    append_uint(b, m.triangles.size());
    b += "\nproperty list uchar uint vertex_indices\nend_header\n";
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
        for (float x : m.vertices[v]) append_le(b, x);
        if (normals)
            for (float x : m.normals[v]) append_le(b, x);
        for (const auto& [name, values] : m.vertex_scalars) append_le(b, values[v]);
        o.flush_if_full();
    }
    for (const auto& t : m.triangles) {
        append_le(b, std::uint8_t{3});
        for (std::uint32_t i : t) append_le(b, i);
        o.flush_if_full();
    }
}

TriangleMesh read_ply(const Reader& r, std::string_view text) {
    Lines lines(text);
    std::string_view line;
    lines.next(line);  // "ply", checked by the caller
    std::optional<PlyEncoding> enc;
    std::vector<PlyElement> elements;
    bool ended = false;
    while (lines.next(line)) {
        const auto w = words(line);
        const std::string at = "header line " + std::to_string(lines.number());
        if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
        if (w[0] == "end_header") {
            ended = true;
            break;
        }
        if (w[0] == "format") {
            if (w.size() != 3) r.bad("malformed PLY header: " + at + " '" + std::string(line) + "'");
            if (w[1] == "ascii") enc = PlyEncoding::Ascii;
            else if (w[1] == "binary_little_endian") enc = PlyEncoding::Little;
            else if (w[1] == "binary_big_endian") enc = PlyEncoding::Big;
            else r.bad("malformed PLY header: unknown format '" + std::string(w[1]) + "'");
        } else if (w[0] == "element") {
            PlyElement e;
            if (w.size() != 3 || !parse(w[2], e.count))
                r.bad("malformed PLY header: " + at + " '" + std::string(line) + "'");
            e.name = std::string(w[1]);
            elements.push_back(std::move(e));
        } else if (w[0] == "property") {
            if (elements.empty()) r.bad("malformed PLY header: property before any element (" + at + ")");
            PlyProperty p;
            std::optional<PlyType> t, ct;
            if (w.size() == 5 && w[1] == "list" && (ct = ply_type(w[2])) && (t = ply_type(w[3]))) {
                p.list = true;
                p.count_type = *ct;
                p.type = *t;
                p.name = std::string(w[4]);
            } else if (w.size() == 3 && (t = ply_type(w[1]))) {
                p.type = *t;
                p.name = std::string(w[2]);
            } else {
                r.bad("malformed PLY header: " + at + " '" + std::string(line) + "'");
            }
            elements.back().properties.push_back(std::move(p));
        } else {
            r.bad("malformed PLY header: " + at + " '" + std::string(line) + "'");
        }
    }
    if (!ended) r.bad("malformed PLY header: no end_header");
    if (!enc) r.bad("malformed PLY header: no format line");

    // What the vertex and face elements hold.
    const PlyElement* vertex = nullptr;
    const PlyElement* face = nullptr;
    for (const auto& e : elements) {
        if (e.name == "vertex" && !vertex) vertex = &e;
        if (e.name == "face" && !face) face = &e;
    }
    const std::uint64_t nv = vertex ? vertex->count : 0;
    const std::uint64_t nf = face ? face->count : 0;
    r.check_vertex_count(nv);
    const auto find = [](const PlyElement* e, std::string_view name) -> int {
        if (!e) return -1;
        for (std::size_t i = 0; i < e->properties.size(); ++i)
            if (e->properties[i].name == name) return static_cast<int>(i);
        return -1;
    };
    const int px = find(vertex, "x"), py = find(vertex, "y"), pz = find(vertex, "z");
    if (vertex && (px < 0 || py < 0 || pz < 0)) r.bad("malformed PLY header: the vertex element lacks x, y or z");
    const int pnx = find(vertex, "nx"), pny = find(vertex, "ny"), pnz = find(vertex, "nz");
    const bool normals = pnx >= 0 && pny >= 0 && pnz >= 0;
    int pidx = find(face, "vertex_indices");
    if (pidx < 0) pidx = find(face, "vertex_index");
    if (face && (pidx < 0 || !face->properties[static_cast<std::size_t>(pidx)].list))
        r.bad("malformed PLY header: the face element has no vertex_indices list");
    // Vertex properties that become vertex scalars: every other non-list one.
    std::vector<int> scalar_props;
    if (vertex)
        for (std::size_t i = 0; i < vertex->properties.size(); ++i) {
            const auto& p = vertex->properties[i];
            const int ii = static_cast<int>(i);
            if (!p.list && ii != px && ii != py && ii != pz && !(normals && (ii == pnx || ii == pny || ii == pnz)))
                scalar_props.push_back(ii);
        }
    r.check_memory(nv, 3 + (normals ? 3 : 0) + scalar_props.size(), nf);

    // The data must at least hold the declared elements (1 byte or 2 characters per value).
    const std::size_t data_start = lines.position();
    const std::string_view data = text.substr(data_start);
    long double least = 0;
    for (const auto& e : elements) {
        long double per = 0;
        for (const auto& p : e.properties)
            per += *enc == PlyEncoding::Ascii ? 2.0L : static_cast<long double>(p.list ? ply_size(p.count_type) : ply_size(p.type));
        least += per * static_cast<long double>(e.count);
    }
    if (least > static_cast<long double>(data.size()))
        r.bad("truncated: the header declares " + std::to_string(nv) + " vertices and " + std::to_string(nf) +
              " faces but the data has only " + std::to_string(data.size()) + " bytes");

    TriangleMesh m;
    m.vertices.resize(nv);
    if (normals) m.normals.resize(nv);
    std::vector<std::vector<float>*> scalars;
    for (int i : scalar_props) {
        auto& v = m.vertex_scalars[vertex->properties[static_cast<std::size_t>(i)].name];
        v.resize(nv);
        scalars.push_back(&v);
    }
    m.triangles.reserve(nf);
    PlyData d(r, data, *enc);
    std::vector<std::uint32_t> poly;
    for (const auto& e : elements) {
        // An element without properties holds no bytes: nothing to read, however many there are
        // (a header may declare billions of them: found by fuzz_mesh_read).
        if (e.properties.empty()) continue;
        const bool is_vertex = &e == vertex, is_face = &e == face;
        const char* what = is_vertex ? "vertex" : is_face ? "face" : "other element";
        for (std::uint64_t k = 0; k < e.count; ++k) {
            std::size_t scalar = 0;
            for (std::size_t pi = 0; pi < e.properties.size(); ++pi) {
                const PlyProperty& p = e.properties[pi];
                const int ii = static_cast<int>(pi);
                if (p.list) {
                    const std::int64_t n = d.integer(p.count_type, what);
                    if (n < 0) r.bad(std::string("negative list length in the ") + what + " data");
                    if (is_face && ii == pidx) {
                        if (n < 3) r.bad("face " + std::to_string(k) + " has " + std::to_string(n) + " vertices");
                        poly.clear();
                        for (std::int64_t c = 0; c < n; ++c) poly.push_back(r.index(d.integer(p.type, what), nv, k));
                        add_fan(m, poly);
                    } else {
                        for (std::int64_t c = 0; c < n; ++c) d.value(p.type, what);
                    }
                } else if (is_vertex) {
                    const float f = d.value_float(p.type, what);
                    if (ii == px) m.vertices[k][0] = f;
                    else if (ii == py) m.vertices[k][1] = f;
                    else if (ii == pz) m.vertices[k][2] = f;
                    else if (normals && ii == pnx) m.normals[k][0] = f;
                    else if (normals && ii == pny) m.normals[k][1] = f;
                    else if (normals && ii == pnz) m.normals[k][2] = f;
                    else (*scalars[scalar++])[k] = f;
                } else {
                    d.value(p.type, what);
                }
            }
        }
    }
    return m;
}

}  // namespace pf::kernels::mesh_text
