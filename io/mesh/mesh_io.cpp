// Mesh files written and read by hand: the issue suggests CGAL's polygon-soup I/O, but CGAL is not
// in this build and its translation units are slow (~20 s, 1 GB each), while a writer and a
// careful reader of these three small formats are a few hundred lines.
// Written: PLY binary_little_endian 1.0: element vertex (float x y z, float nx ny nz when the mesh
// has normals, one float property per vertex scalar, in name order), element face (list uchar
// uint vertex_indices, always 3). OBJ: "v x y z", "vn nx ny nz" (same order), "f a//a b//b c//c"
// (1-based; "f a b c" without normals). OFF (NOFF with normals: x y z nx ny nz per vertex),
// faces "3 a b c". Floats in text are the shortest text that reads back bit-exactly.
// Read: PLY ascii/binary of either byte order, any scalar types, vertex_indices or vertex_index,
// other elements and properties skipped (extra vertex properties become vertex scalars); OBJ
// v/vn/f (a, a/b, a//c, a/b/c, negative indices; other statements ignored; per-vertex normals
// only when every vertex gets one); OFF/NOFF with '#' comments, colours after faces ignored.
// Polygons become triangle fans. The whole file is read into memory after a size check.
#include "nodes/support/mesh_io.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <system_error>

namespace pf::kernels {
namespace {

namespace fs = std::filesystem;

UserError file_error(ErrorCode code, std::string message, const fs::path& file, std::string hint = {}) {
    return UserError(code, std::move(message), ErrorContext{{}, {}, {}, file.string(), std::move(hint)});
}

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// ---- writing ----

void append_float(std::string& out, float v) {
    char buf[32];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

void append_uint(std::string& out, std::uint64_t v) {
    char buf[24];
    auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

template <class T>
void append_le(std::string& out, T v) {
    static_assert(sizeof(T) == 4 || sizeof(T) == 1);
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
    out.append(b, sizeof(T));
}

class Output {
public:
    explicit Output(const fs::path& path) : path_(path), out_(path, std::ios::binary | std::ios::trunc) {
        if (!out_) throw file_error(ErrorCode::WriteFailed, "cannot open the file for writing", path_);
    }
    std::string& buffer() { return buf_; }
    void flush_if_full() {
        if (buf_.size() >= (1u << 20)) flush();
    }
    void close() {
        flush();
        out_.close();
        if (!out_) throw file_error(ErrorCode::WriteFailed, "writing failed (disk full?)", path_);
    }

private:
    void flush() {
        out_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
        if (!out_) throw file_error(ErrorCode::WriteFailed, "writing failed (disk full?)", path_);
        buf_.clear();
    }
    fs::path path_;
    std::ofstream out_;
    std::string buf_;
};

constexpr std::string_view kProvenanceTag = "plasmaflow-provenance ";

// One comment line holding the record; a record is one line by construction, but a newline in
// it would end the comment and corrupt the file, so it is refused.
void append_provenance(std::string& b, std::string_view comment, const std::string& provenance, const fs::path& path) {
    if (provenance.empty()) return;
    if (provenance.find_first_of("\r\n") != std::string::npos)
        throw file_error(ErrorCode::Internal, "provenance record spans several lines", path);
    b += comment;
    b += kProvenanceTag;
    b += provenance;
    b += '\n';
}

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

void append_triple(std::string& b, const char* prefix, const std::array<float, 3>& v) {
    b += prefix;
    for (std::size_t a = 0; a < 3; ++a) {
        b += ' ';
        append_float(b, v[a]);
    }
}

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

// ---- reading ----

// Parses a number of type T from text; false on garbage or overflow.
template <class T>
bool parse(std::string_view s, T& out) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Whitespace-separated words of a line.
std::vector<std::string_view> words(std::string_view line) {
    std::vector<std::string_view> w;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
        std::size_t j = i;
        while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
        if (j > i) w.push_back(line.substr(i, j - i));
        i = j;
    }
    return w;
}

// Lines of a text (without the '\n' and a trailing '\r').
class Lines {
public:
    explicit Lines(std::string_view text) : text_(text) {}
    bool next(std::string_view& line) {
        if (pos_ >= text_.size()) return false;
        std::size_t end = text_.find('\n', pos_);
        if (end == std::string_view::npos) end = text_.size();
        line = text_.substr(pos_, end - pos_);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos_ = end + 1;
        ++number_;
        return true;
    }
    std::size_t number() const { return number_; }
    std::size_t position() const { return std::min(pos_, text_.size()); }

private:
    std::string_view text_;
    std::size_t pos_ = 0;
    std::size_t number_ = 0;
};

struct Reader {
    fs::path path;
    std::uint64_t max_bytes;

    [[noreturn]] void bad(const std::string& message) const { throw file_error(ErrorCode::BadFile, message, path); }

    void check_memory(std::uint64_t vertices, std::uint64_t floats_per_vertex, std::uint64_t faces) const {
        const long double bytes = static_cast<long double>(vertices) * 4.0L * static_cast<long double>(floats_per_vertex) +
                                  static_cast<long double>(faces) * 12.0L;
        if (bytes > static_cast<long double>(max_bytes))
            throw file_error(ErrorCode::TooLarge,
                             "the file declares " + std::to_string(vertices) + " vertices and " +
                                 std::to_string(faces) + " faces, " +
                                 std::to_string(static_cast<std::uint64_t>(bytes / 1048576.0L)) +
                                 " MiB, over the limit of " + std::to_string(max_bytes / 1048576) + " MiB",
                             path, "raise max_memory_mb if the file is genuine");
    }
    void check_vertex_count(std::uint64_t vertices) const {
        if (vertices > std::numeric_limits<std::uint32_t>::max())
            bad("more than 2^32 - 1 vertices (" + std::to_string(vertices) + "): indices are 32-bit");
    }
    std::uint32_t index(std::int64_t i, std::uint64_t vertices, std::uint64_t face) const {
        if (i < 0 || static_cast<std::uint64_t>(i) >= vertices)
            bad("face " + std::to_string(face) + ": vertex index " + std::to_string(i) + " out of range (" +
                std::to_string(vertices) + " vertices)");
        return static_cast<std::uint32_t>(i);
    }
};

// Adds the fan of polygon `poly` to mesh.triangles.
void add_fan(TriangleMesh& m, const std::vector<std::uint32_t>& poly) {
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) m.triangles.push_back({poly[0], poly[k], poly[k + 1]});
}

// -- PLY --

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

// -- OBJ --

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

// -- OFF --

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

}  // namespace

const char* mesh_format_name(MeshFormat f) {
    switch (f) {
        case MeshFormat::Ply: return "ply";
        case MeshFormat::Obj: return "obj";
        case MeshFormat::Off: return "off";
    }
    return "?";
}

std::optional<MeshFormat> mesh_format_from_name(std::string_view name) {
    for (MeshFormat f : {MeshFormat::Ply, MeshFormat::Obj, MeshFormat::Off})
        if (name == mesh_format_name(f)) return f;
    return std::nullopt;
}

std::optional<MeshFormat> mesh_format_from_extension(const fs::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext.size() < 2) return std::nullopt;
    return mesh_format_from_name(std::string_view(ext).substr(1));
}

std::string mesh_problem(const TriangleMesh& m, MeshFormat format) {
    const std::size_t n = m.vertices.size();
    if (n > std::numeric_limits<std::uint32_t>::max()) return "more than 2^32 - 1 vertices";
    for (std::size_t t = 0; t < m.triangles.size(); ++t)
        for (std::uint32_t i : m.triangles[t])
            if (i >= n)
                return "triangle " + std::to_string(t) + " has vertex index " + std::to_string(i) + " out of range (" +
                       std::to_string(n) + " vertices)";
    if (!m.normals.empty() && m.normals.size() != n)
        return std::to_string(m.normals.size()) + " normals for " + std::to_string(n) + " vertices";
    for (const auto& [name, values] : m.vertex_scalars) {
        if (values.size() != n)
            return "vertex scalar '" + name + "' has " + std::to_string(values.size()) + " values for " +
                   std::to_string(n) + " vertices";
        if (format != MeshFormat::Ply) continue;
        const bool printable = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
            return std::isgraph(static_cast<unsigned char>(c)) != 0;
        });
        static const std::set<std::string> reserved{"x", "y", "z", "nx", "ny", "nz"};
        if (!printable || reserved.count(name))
            return "vertex scalar name '" + name + "' cannot be a PLY property (empty, spaces or x/y/z/nx/ny/nz)";
    }
    return {};
}

std::vector<std::string> dropped_scalars(const TriangleMesh& m, MeshFormat format) {
    std::vector<std::string> names;
    if (format == MeshFormat::Ply) return names;
    for (const auto& [name, values] : m.vertex_scalars) names.push_back(name);
    return names;
}

void write_mesh(const fs::path& path, const TriangleMesh& mesh, MeshFormat format, const std::string& provenance) {
    if (std::string p = mesh_problem(mesh, format); !p.empty()) throw file_error(ErrorCode::BadInput, p, path);
    Output out(path);
    switch (format) {
        case MeshFormat::Ply: write_ply(out, mesh, provenance, path); break;
        case MeshFormat::Obj: write_obj(out, mesh, provenance, path); break;
        case MeshFormat::Off: write_off(out, mesh, provenance, path); break;
    }
    out.close();
}

std::string read_mesh_provenance(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw file_error(ErrorCode::FileNotFound, "cannot open the file", path);
    std::string line;
    bool ply = false;
    // The record sits in the first lines: PLY's header, or the comments before OBJ/OFF data.
    for (int n = 0; n < 64 && std::getline(in, line); ++n) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (n == 0 && line == "ply") {
            ply = true;
            continue;
        }
        std::string_view v(line);
        if (ply) {
            if (v == "end_header") break;
            if (v.starts_with("comment ")) v.remove_prefix(8);
        } else {
            if (n == 0 && (v == "OFF" || v == "NOFF")) continue;
            if (!v.starts_with("#")) break;
            v.remove_prefix(1);
            while (v.starts_with(" ")) v.remove_prefix(1);
        }
        if (v.starts_with(kProvenanceTag)) return std::string(v.substr(kProvenanceTag.size()));
    }
    return {};
}

TriangleMesh read_mesh(const fs::path& path, std::uint64_t max_bytes) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw file_error(ErrorCode::FileNotFound, "file not found", path);
    if (fs::is_directory(path, ec)) throw file_error(ErrorCode::BadFile, "is a folder, not a file", path);
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) throw file_error(ErrorCode::BadFile, "cannot read the file size: " + ec.message(), path);
    if (size > max_bytes)
        throw file_error(ErrorCode::TooLarge,
                         "the file has " + std::to_string(size / 1048576) + " MiB, over the limit of " +
                             std::to_string(max_bytes / 1048576) + " MiB",
                         path, "raise max_memory_mb");
    std::string text(static_cast<std::size_t>(size), '\0');
    std::ifstream in(path, std::ios::binary);
    if (!in || !in.read(text.data(), static_cast<std::streamsize>(size)))
        throw file_error(ErrorCode::BadFile, "cannot read the file", path);
    const Reader r{path, max_bytes};
    const std::string_view t(text);
    if (t.starts_with("ply\n") || t.starts_with("ply\r\n")) return read_ply(r, t);
    // OFF files start with the keyword, possibly after comments.
    std::size_t first = 0;
    while (first < t.size()) {
        while (first < t.size() && std::isspace(static_cast<unsigned char>(t[first]))) ++first;
        if (first < t.size() && t[first] == '#') {
            first = t.find('\n', first);
            if (first == std::string_view::npos) first = t.size();
        } else {
            break;
        }
    }
    if (t.substr(first).starts_with("OFF") || t.substr(first).starts_with("NOFF")) return read_off(r, t);
    const auto ext = mesh_format_from_extension(path);
    if (ext == MeshFormat::Obj) return read_obj(r, t);
    if (ext == MeshFormat::Ply) r.bad("malformed PLY header: the file does not start with 'ply'");
    if (ext == MeshFormat::Off) r.bad("malformed OFF header: the file does not start with 'OFF'");
    r.bad("not a PLY, OBJ or OFF file (no 'ply' or 'OFF' header and no .obj extension)");
}

}  // namespace pf::kernels
