#include "io/xdmf/xdmf.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <system_error>
#include <type_traits>

namespace pf::xdmf {
namespace {

// Shortest text that reads back as the same double, independent of the locale.
std::string number(double v) {
    std::array<char, 32> buf{};
    const auto [end, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
    return ec == std::errc() ? std::string(buf.data(), end) : std::string("nan");
}

std::string escape(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

template <class T>
std::string joined(const std::vector<T>& values) {
    std::string out;
    for (const T& v : values) {
        if (!out.empty()) out += ' ';
        if constexpr (std::is_same_v<T, double>)
            out += number(v);
        else
            out += std::to_string(v);
    }
    return out;
}

// The name viewers show: the HDF5 path without its leading '/' (unique, unlike the base name).
std::string display_name(const std::string& path) { return path.empty() || path[0] != '/' ? path : path.substr(1); }

// Appends indented lines of XML.
class Xml {
public:
    void line(int depth, const std::string& text) {
        out_ += std::string(2 * static_cast<std::size_t>(depth), ' ') + text + "\n";
    }
    std::string take() { return std::move(out_); }

private:
    std::string out_;
};

struct Heavy {
    std::string file_path;  // "NAME.h5:/dataset"
    std::vector<std::size_t> dims;
    std::string number_type;  // "Float" or "UInt"
    int bytes = 8;
};

void heavy_item(Xml& x, int depth, const Heavy& h) {
    x.line(depth, "<DataItem Dimensions=\"" + joined(h.dims) + "\" NumberType=\"" + h.number_type + "\" Precision=\"" +
                      std::to_string(h.bytes) + "\" Format=\"HDF\">" + escape(h.file_path) + "</DataItem>");
}

// One axis-`axis` slice at index `index` of a source dataset, described without copying it.
void hyperslab(Xml& x, int depth, const Heavy& source, std::size_t axis, std::size_t index) {
    const std::size_t rank = source.dims.size();
    std::vector<std::size_t> start(rank, 0), stride(rank, 1), count = source.dims;
    start[axis] = index;
    count[axis] = 1;
    std::vector<std::size_t> result;
    for (std::size_t a = 0; a < rank; ++a)
        if (a != axis) result.push_back(source.dims[a]);
    x.line(depth, "<DataItem ItemType=\"HyperSlab\" Dimensions=\"" + joined(result) + "\" Type=\"HyperSlab\">");
    x.line(depth + 1, "<DataItem Dimensions=\"3 " + std::to_string(rank) + "\" NumberType=\"UInt\" Format=\"XML\">" +
                          joined(start) + "  " + joined(stride) + "  " + joined(count) + "</DataItem>");
    heavy_item(x, depth + 1, source);
    x.line(depth, "</DataItem>");
}

// Columns z, y, x of an (N, 3) dataset, or three 1D datasets z, y, x: the axis rule's order.
void xyz_geometry_from_columns(Xml& x, int depth, const Heavy& vertices) {
    x.line(depth, "<Geometry GeometryType=\"X_Y_Z\">");
    for (std::size_t column : {2, 1, 0}) hyperslab(x, depth + 1, vertices, 1, column);
    x.line(depth, "</Geometry>");
}

void xyz_geometry_from_datasets(Xml& x, int depth, const std::array<Heavy, 3>& xyz) {
    x.line(depth, "<Geometry GeometryType=\"X_Y_Z\">");
    for (std::size_t a : {2, 1, 0}) heavy_item(x, depth + 1, xyz[a]);
    x.line(depth, "</Geometry>");
}

void node_scalar(Xml& x, int depth, const std::string& name, const Heavy& data) {
    x.line(depth, "<Attribute Name=\"" + escape(name) + "\" AttributeType=\"Scalar\" Center=\"Node\">");
    heavy_item(x, depth + 1, data);
    x.line(depth, "</Attribute>");
}

// Components joined z, y, x, so the vector's viewer X component is our z component (axis rule).
void node_vector(Xml& x, int depth, const std::string& name, const Heavy& data) {
    std::vector<std::size_t> dims(data.dims.begin() + 1, data.dims.end());
    dims.push_back(3);
    x.line(depth, "<Attribute Name=\"" + escape(name) + "\" AttributeType=\"Vector\" Center=\"Node\">");
    x.line(depth + 1, "<DataItem ItemType=\"Function\" Function=\"JOIN($0, $1, $2)\" Dimensions=\"" + joined(dims) + "\">");
    for (std::size_t component : {2, 1, 0}) hyperslab(x, depth + 2, data, 0, component);
    x.line(depth + 1, "</DataItem>");
    x.line(depth, "</Attribute>");
}

std::vector<std::size_t> dims_of(const Grid3& g) { return {g.dims[0], g.dims[1], g.dims[2]}; }

// Dimensions, origin and spacing all listed slowest first (x, y, z) as stored: the axis rule.
void field_grid(Xml& x, int depth, const std::string& h5, const std::vector<const FieldDataset*>& fields) {
    const Grid3& g = fields.front()->grid;
    std::string name;
    for (const FieldDataset* f : fields) name += (name.empty() ? "" : ", ") + display_name(f->path);
    x.line(depth, "<Grid Name=\"" + escape(name) + "\" GridType=\"Uniform\">");
    x.line(depth + 1, "<Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" + joined(dims_of(g)) + "\"/>");
    x.line(depth + 1, "<Geometry GeometryType=\"ORIGIN_DXDYDZ\">");
    const std::vector<double> origin(g.origin.begin(), g.origin.end()), spacing(g.spacing.begin(), g.spacing.end());
    x.line(depth + 2, "<DataItem Name=\"Origin\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">" +
                          joined(origin) + "</DataItem>");
    x.line(depth + 2, "<DataItem Name=\"Spacing\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">" +
                          joined(spacing) + "</DataItem>");
    x.line(depth + 1, "</Geometry>");
    for (const FieldDataset* f : fields) {
        std::vector<std::size_t> dims = dims_of(g);
        if (f->is_vector) dims.insert(dims.begin(), 3);
        const Heavy data{h5 + ":" + f->path, dims, "Float", f->bytes};
        if (f->is_vector)
            node_vector(x, depth + 1, display_name(f->path), data);
        else
            node_scalar(x, depth + 1, display_name(f->path), data);
    }
    x.line(depth, "</Grid>");
}

void lines_grid(Xml& x, int depth, const std::string& h5, const LinesGroup& l) {
    const std::string group = h5 + ":" + l.path + "/";
    x.line(depth, "<Grid Name=\"" + escape(display_name(l.path)) + "\" GridType=\"Uniform\">");
    x.line(depth + 1, "<Topology TopologyType=\"Mixed\" NumberOfElements=\"" + std::to_string(l.cells) + "\">");
    heavy_item(x, depth + 2, {group + kTopologyDataset, {2 * l.cells + l.vertices}, "UInt", 4});
    x.line(depth + 1, "</Topology>");
    xyz_geometry_from_columns(x, depth + 1, {group + "vertices", {l.vertices, 3}, "Float", 4});
    for (const std::string& s : l.vertex_scalars) node_scalar(x, depth + 1, s, {group + s, {l.vertices}, "Float", 4});
    x.line(depth, "</Grid>");
}

// One vertex cell per particle; readers number the nodes themselves when no connectivity is given.
void particles_grid(Xml& x, int depth, const std::string& h5, const ParticlesGroup& p) {
    const std::string group = h5 + ":" + p.path + "/";
    const auto column = [&](const std::string& name) { return Heavy{group + name, {p.count}, "Float", 8}; };
    x.line(depth, "<Grid Name=\"" + escape(display_name(p.path)) + "\" GridType=\"Uniform\">");
    x.line(depth + 1, "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + std::to_string(p.count) +
                          "\" NodesPerElement=\"1\"/>");
    xyz_geometry_from_datasets(x, depth + 1, {column("x"), column("y"), column("z")});
    for (const std::string& a : p.attributes) node_scalar(x, depth + 1, a, column(a));
    x.line(depth, "</Grid>");
}

constexpr const char* kAxisRule =
    "Arrays are stored in C order (nx, ny, nz), z fastest, and XDMF readers make the fastest axis "
    "their X. So viewer X = z, Y = y, Z = x, in metres (axes relabelled, coordinates true). Polyline "
    "vertices, particle positions and vector components are given in the same z, y, x order, so the "
    "whole scene shares this frame. Open with ParaView's XDMF Reader (Xdmf3ReaderS of ParaView 5.11 "
    "shows only the scalar fields).";

}  // namespace

std::string document(const Contents& c) {
    Xml x;
    x.line(0, "<?xml version=\"1.0\" encoding=\"utf-8\"?>");
    x.line(0, "<Xdmf Version=\"3.0\">");
    x.line(1, "<Domain>");
    x.line(2, "<Information Name=\"axes\" Value=\"" + escape(kAxisRule) + "\"/>");
    // Histograms are not described: XDMF has no place for data without points in space.
    std::vector<std::vector<const FieldDataset*>> grids;
    for (const FieldDataset& f : c.fields) {
        if (f.grid.size() == 0) continue;
        auto same = std::find_if(grids.begin(), grids.end(), [&](const auto& g) { return g.front()->grid == f.grid; });
        if (same == grids.end())
            grids.push_back({&f});
        else
            same->push_back(&f);
    }
    for (const auto& g : grids) field_grid(x, 2, c.h5_name, g);
    for (const LinesGroup& l : c.lines)
        if (l.vertices > 0) lines_grid(x, 2, c.h5_name, l);
    for (const ParticlesGroup& p : c.particles)
        if (p.count > 0) particles_grid(x, 2, c.h5_name, p);
    x.line(1, "</Domain>");
    x.line(0, "</Xdmf>");
    return x.take();
}

std::size_t polyline_cells(const std::vector<std::uint32_t>& offsets) {
    std::size_t cells = 0;
    for (std::size_t l = 0; l + 1 < offsets.size(); ++l) cells += offsets[l + 1] > offsets[l] ? 1 : 0;
    return cells;
}

std::vector<std::uint32_t> polyline_topology(const std::vector<std::uint32_t>& offsets) {
    constexpr std::uint32_t kPolylineCell = 2;
    std::vector<std::uint32_t> t;
    if (offsets.empty()) return t;
    t.reserve(2 * polyline_cells(offsets) + offsets.back());
    for (std::size_t l = 0; l + 1 < offsets.size(); ++l) {
        if (offsets[l + 1] == offsets[l]) continue;
        t.push_back(kPolylineCell);
        t.push_back(offsets[l + 1] - offsets[l]);
        for (std::uint32_t v = offsets[l]; v < offsets[l + 1]; ++v) t.push_back(v);
    }
    return t;
}

}  // namespace pf::xdmf
