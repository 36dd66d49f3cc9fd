// What the mesh formats share (io/mesh/ply.cpp, obj.cpp, off.cpp, and the dispatch in
// mesh_io.cpp): errors that name the file, the buffered writer, number text that reads back
// bit-exactly, the provenance comment line, and the line and word reading of text formats.
// Internal to io/mesh/.
#pragma once

#include <algorithm>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/data_types.hpp"
#include "core/errors.hpp"

namespace pf::kernels::mesh_text {

namespace fs = std::filesystem;

UserError file_error(ErrorCode code, std::string message, const fs::path& file, std::string hint = {});
std::string lower(std::string s);

// ---- writing ----

void append_float(std::string& out, float v);
void append_uint(std::string& out, std::uint64_t v);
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
void append_provenance(std::string& b, std::string_view comment, const std::string& provenance, const fs::path& path);
// " x y z" after `prefix`, shortest round-trip text.
void append_triple(std::string& b, const char* prefix, const std::array<float, 3>& v);

// ---- reading ----

// Parses a number of type T from text; false on garbage or overflow.
template <class T>
bool parse(std::string_view s, T& out) {
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    auto r = std::from_chars(s.data(), s.data() + s.size(), out);
    return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Whitespace-separated words of a line.
std::vector<std::string_view> words(std::string_view line);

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
void add_fan(TriangleMesh& m, const std::vector<std::uint32_t>& poly);

// The formats, each in its own file.
void write_ply(Output& o, const TriangleMesh& m, const std::string& provenance, const fs::path& path);
void write_obj(Output& o, const TriangleMesh& m, const std::string& provenance, const fs::path& path);
void write_off(Output& o, const TriangleMesh& m, const std::string& provenance, const fs::path& path);
TriangleMesh read_ply(const Reader& r, std::string_view text);
TriangleMesh read_obj(const Reader& r, std::string_view text);
TriangleMesh read_off(const Reader& r, std::string_view text);

}  // namespace pf::kernels::mesh_text
