// The shared text and error helpers of the mesh formats (text_io.hpp).
#include "io/mesh/text_io.hpp"

#include <cctype>

namespace pf::kernels::mesh_text {

UserError file_error(ErrorCode code, std::string message, const fs::path& file, std::string hint) {
    return UserError(code, std::move(message), ErrorContext{{}, {}, {}, file.string(), std::move(hint)});
}

std::string lower(std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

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

void append_triple(std::string& b, const char* prefix, const std::array<float, 3>& v) {
    b += prefix;
    for (std::size_t a = 0; a < 3; ++a) {
        b += ' ';
        append_float(b, v[a]);
    }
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

// Adds the fan of polygon `poly` to mesh.triangles.
void add_fan(TriangleMesh& m, const std::vector<std::uint32_t>& poly) {
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) m.triangles.push_back({poly[0], poly[k], poly[k + 1]});
}

}  // namespace pf::kernels::mesh_text
