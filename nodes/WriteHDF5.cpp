// WriteHDF5: writes fields, a vector field, particles and a histogram into one HDF5 file.
// Why: the common exchange format of PIC tools (h5py, ParaView, VisIt); ReadHDF5 and
// ReadHDF5Particles read the result back exactly. The file is written to a temporary file that
// is renamed over the destination only on success, so a failure leaves an existing file intact.
// Layout: field/field2 -> dataset (nx, ny, nz), float32 or float64 as in memory, attributes
// spacing, origin (double[3], m), unit, name; vector -> dataset (3, nx, ny, nz) with the same
// attributes plus components = "x,y,z"; particles -> group with x, y, z (float64, unit "m"), one
// float64 dataset per attribute (attribute unit) and group attributes species, charge, mass;
// histogram -> group with edges (float64), counts (uint64), attributes unit, below, above;
// lines -> group with vertices (N x 3 float32, unit "m"), offsets (uint32, lines + 1: line l is
// vertices [offsets[l], offsets[l+1])), one float32 dataset per vertex scalar and, when xdmf is
// on, xdmf_topology (uint32: per line with vertices 2, its vertex count, its vertex indices; the
// Mixed-topology connectivity XDMF needs for lines of different lengths).
// XDMF: NAME.xdmf (XDMF 3) beside NAME.h5 describes fields, vector, lines and particles (not the
// histogram) for ParaView/VisIt; it names the .h5 without folder, so the pair moves together.
// Axis rule: XDMF readers make a stored array's fastest axis (our z) their X, and no description
// of the data can change that without copying it, so viewer (X, Y, Z) = our (z, y, x) with true
// coordinates in metres; line vertices, particle positions and vector components are listed
// z, y, x too, so the whole scene shares that frame (also stated in the .xdmf's Information).
// The run's provenance record: root attribute plasmaflow_provenance (support/provenance_io.hpp).
// Knobs: file, a dataset/group name per input (empty = "/" + the data's name, or "/<input>" when
// that is taken), compression (gzip level with shuffle, ~1 MiB chunks), xdmf.
// Limits: replaces the whole file (no appending); not cached, runs every time.
#include <algorithm>
#include <fstream>

#include "core/atomic_file.hpp"
#include "core/node_type.hpp"
#include "nodes/support/hdf5_file.hpp"
#include "nodes/support/provenance_io.hpp"
#include "nodes/support/xdmf.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kField = "field";
constexpr const char* kField2 = "field2";
constexpr const char* kVector = "vector";
constexpr const char* kParticles = "particles";
constexpr const char* kHistogram = "histogram";
constexpr const char* kLines = "lines";
constexpr const char* kFile = "file";
constexpr const char* kXdmfFile = "xdmf_file";
constexpr const char* kCompression = "compression";
constexpr const char* kXdmf = "xdmf";

// The parameter naming each input's dataset: "<input>_name".
std::string name_key(const char* input) { return std::string(input) + "_name"; }

NodeDecl declare() {
    NodeDecl d;
    d.type = "WriteHDF5";
    d.label = "Write HDF5";
    d.category = "Writers";
    d.doc = "Writes fields, a vector field, particles and a histogram to one HDF5 file (replaced atomically).";
    d.inputs = {optional_port(kField, ValueType::ScalarField3D, "a scalar field, written as an (nx, ny, nz) dataset"),
                optional_port(kField2, ValueType::ScalarField3D, "a second scalar field"),
                optional_port(kVector, ValueType::VectorField3D, "a vector field, written as a (3, nx, ny, nz) dataset"),
                optional_port(kParticles, ValueType::Particles, "particles, written as a group of 1D datasets"),
                optional_port(kHistogram, ValueType::Histogram, "a histogram, written as a group (edges, counts)"),
                optional_port(kLines, ValueType::Polylines, "polylines (e.g. field lines), written as a group")};
    d.outputs = {port(kFile, ValueType::String, "absolute path of the file written"),
                 port(kXdmfFile, ValueType::String, "absolute path of the XDMF description written (\"\" when xdmf is off)")};
    d.params = {path_param(kFile, "fields.h5", FileRole::Output, "file to write (relative paths: in the output folder)")};
    for (const char* input : {kField, kField2, kVector, kParticles, kHistogram, kLines})
        d.params.push_back(string_param(name_key(input), "",
                                        std::string("dataset or group path for ") + input +
                                            "; empty = \"/\" + the data's own name (\"/" + input + "\" if taken)"));
    d.params.push_back(integer_param(kCompression, 0, 0, 9, "gzip level (with shuffle, ~1 MiB chunks); 0 = none"));
    d.params.push_back(bool_param(kXdmf, true,
                                  "writes NAME.xdmf beside the file, describing its fields for ParaView/VisIt's XDMF readers"));
    d.cacheable = false;
    return d;
}

}  // namespace

namespace kernels {

using Shape = std::vector<hsize_t>;

hid_t file_type(Precision p) { return p == Precision::Float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE; }
hid_t memory_type(const SampleBuffer& b) {
    return std::holds_alternative<SampleArray<float>>(b) ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
}
const void* data_of(const SampleBuffer& b) {
    return std::visit([](const auto& v) -> const void* { return v.data(); }, b);
}

void write_grid_attributes(hid_t ds, const Grid3& g, const std::string& name, const std::string& unit,
                           const fs::path& file) {
    h5::write_vec3_attribute(ds, "spacing", g.spacing, file);
    h5::write_vec3_attribute(ds, "origin", g.origin, file);
    h5::write_string_attribute(ds, "unit", unit, file);
    h5::write_string_attribute(ds, "name", name, file);
}

void write_field(hid_t file, const std::string& path, const ScalarField3D& f, int compression, const fs::path& fpath) {
    const Dims3& n = f.grid().dims;
    h5::Dataset ds = h5::create_dataset(file, path, file_type(f.precision()), {n[0], n[1], n[2]}, compression, fpath);
    if (f.size() > 0) h5::write_all(ds, memory_type(f.samples()), data_of(f.samples()), path, fpath);
    write_grid_attributes(ds, f.grid(), f.name(), f.unit(), fpath);
}

void write_vector(hid_t file, const std::string& path, const VectorField3D& v, int compression, const fs::path& fpath) {
    const Dims3& n = v.grid().dims;
    h5::Dataset ds =
        h5::create_dataset(file, path, file_type(v.precision()), {3, n[0], n[1], n[2]}, compression, fpath, 1);
    for (hsize_t c = 0; c < 3 && v.size() > 0; ++c) {
        const SampleBuffer& b = v.component(static_cast<int>(c));
        h5::write_hyperslab(ds, memory_type(b), {c, 0, 0, 0}, {1, n[0], n[1], n[2]}, data_of(b), path, fpath);
    }
    write_grid_attributes(ds, v.grid(), v.name(), v.unit(), fpath);
    h5::write_string_attribute(ds, "components", "x,y,z", fpath);
}

void write_column(hid_t group, const std::string& name, const std::vector<double>& values, const std::string& unit,
                  int compression, const fs::path& fpath) {
    h5::Dataset ds = h5::create_dataset(group, name, H5T_IEEE_F64LE, {values.size()}, compression, fpath);
    if (!values.empty()) h5::write_all(ds, H5T_NATIVE_DOUBLE, values.data(), name, fpath);
    h5::write_string_attribute(ds, "unit", unit, fpath);
}

h5::Group create_group(hid_t file, const std::string& path, const fs::path& fpath) {
    h5::PropList lcpl(H5Pcreate(H5P_LINK_CREATE));
    H5Pset_create_intermediate_group(lcpl, 1);
    h5::Group g(H5Gcreate2(file, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT));
    if (!g.valid())
        throw h5::file_error(ErrorCode::WriteFailed, h5::failure("cannot create group '" + path + "'"), fpath);
    return g;
}

// Checks the particle set's consistency first (it is written while the file is being filled).
void write_particles(hid_t file, const std::string& path, const Particles& p, int compression, const fs::path& fpath) {
    const std::size_t n = p.count();
    for (std::size_t a = 1; a < 3; ++a)
        if (p.position[a].size() != n)
            throw h5::file_error(ErrorCode::BadInput, "position arrays differ in length", fpath);
    for (const auto& [name, attr] : p.attributes) {
        if (attr.values.size() != n)
            throw h5::file_error(ErrorCode::BadInput,
                                 "attribute '" + name + "' has " + std::to_string(attr.values.size()) +
                                     " values for " + std::to_string(n) + " particles",
                                 fpath);
        if (name.empty() || name == "x" || name == "y" || name == "z" || name.find('/') != std::string::npos)
            throw h5::file_error(ErrorCode::BadInput, "attribute name '" + name + "' cannot be a dataset name", fpath);
    }
    h5::Group g = create_group(file, path, fpath);
    for (std::size_t a = 0; a < 3; ++a) write_column(g, std::string(1, "xyz"[a]), p.position[a], "m", compression, fpath);
    for (const auto& [name, attr] : p.attributes) write_column(g, name, attr.values, attr.unit, compression, fpath);
    h5::write_string_attribute(g, "species", p.species, fpath);
    h5::write_double_attribute(g, "charge", p.charge, fpath);
    h5::write_double_attribute(g, "mass", p.mass, fpath);
}

void write_histogram(hid_t file, const std::string& path, const Histogram& h, const fs::path& fpath) {
    if (h.edges.size() != h.counts.size() + 1)
        throw h5::file_error(ErrorCode::BadInput,
                             "histogram has " + std::to_string(h.edges.size()) + " edges for " +
                                 std::to_string(h.counts.size()) + " bins",
                             fpath);
    h5::Group g = create_group(file, path, fpath);
    h5::Dataset edges = h5::create_dataset(g, "edges", H5T_IEEE_F64LE, {h.edges.size()}, 0, fpath);
    if (!h.edges.empty()) h5::write_all(edges, H5T_NATIVE_DOUBLE, h.edges.data(), "edges", fpath);
    h5::Dataset counts = h5::create_dataset(g, "counts", H5T_STD_U64LE, {h.counts.size()}, 0, fpath);
    if (!h.counts.empty()) h5::write_all(counts, H5T_NATIVE_UINT64, h.counts.data(), "counts", fpath);
    h5::write_string_attribute(g, "unit", h.unit, fpath);
    h5::write_uint64_attribute(g, "below", h.below, fpath);
    h5::write_uint64_attribute(g, "above", h.above, fpath);
}

// XDMF's connectivity for the lines (xdmf::polyline_topology); the name is reserved for it.
void write_xdmf_topology(hid_t group, const Polylines& l, const fs::path& fpath) {
    if (l.vertex_scalars.contains(xdmf::kTopologyDataset))
        throw h5::file_error(ErrorCode::BadInput,
                             std::string("vertex scalar name '") + xdmf::kTopologyDataset + "' is taken by the XDMF description",
                             fpath);
    const std::vector<std::uint32_t> t = xdmf::polyline_topology(l.offsets);
    h5::Dataset d = h5::create_dataset(group, xdmf::kTopologyDataset, H5T_STD_U32LE, {t.size()}, 0, fpath);
    if (!t.empty()) h5::write_all(d, H5T_NATIVE_UINT32, t.data(), xdmf::kTopologyDataset, fpath);
}

// Checks the lines' consistency first (they are written while the file is being filled).
void write_lines(hid_t file, const std::string& path, const Polylines& l, int compression, const fs::path& fpath,
                 bool xdmf_topology) {
    const std::size_t n = l.vertices.size();
    if (l.offsets.empty() || l.offsets.front() != 0 || l.offsets.back() != n ||
        !std::is_sorted(l.offsets.begin(), l.offsets.end()))
        throw h5::file_error(ErrorCode::BadInput, "line offsets must rise from 0 to the vertex count", fpath);
    for (const auto& [name, values] : l.vertex_scalars) {
        if (values.size() != n)
            throw h5::file_error(ErrorCode::BadInput,
                                 "vertex scalar '" + name + "' has " + std::to_string(values.size()) + " values for " +
                                     std::to_string(n) + " vertices",
                                 fpath);
        if (name.empty() || name == "vertices" || name == "offsets" || name.find('/') != std::string::npos)
            throw h5::file_error(ErrorCode::BadInput, "vertex scalar name '" + name + "' cannot be a dataset name", fpath);
    }
    h5::Group g = create_group(file, path, fpath);
    h5::Dataset v = h5::create_dataset(g, "vertices", H5T_IEEE_F32LE, {n, 3}, compression, fpath);
    if (n > 0) h5::write_all(v, H5T_NATIVE_FLOAT, l.vertices.data(), "vertices", fpath);
    h5::write_string_attribute(v, "unit", "m", fpath);
    h5::Dataset o = h5::create_dataset(g, "offsets", H5T_STD_U32LE, {l.offsets.size()}, 0, fpath);
    h5::write_all(o, H5T_NATIVE_UINT32, l.offsets.data(), "offsets", fpath);
    for (const auto& [name, values] : l.vertex_scalars) {
        h5::Dataset d = h5::create_dataset(g, name, H5T_IEEE_F32LE, {n}, compression, fpath);
        if (n > 0) h5::write_all(d, H5T_NATIVE_FLOAT, values.data(), name, fpath);
    }
    if (xdmf_topology) write_xdmf_topology(g, l, fpath);
}

// "/" + name with any '/' in the name replaced, or the fallback when the name is empty.
std::string default_path(const std::string& name, const std::string& fallback) {
    std::string n = name.empty() ? fallback : name;
    for (char& c : n)
        if (c == '/') c = '_';
    return "/" + n;
}

// A user-given path made absolute ("rho" -> "/rho", "/a/b/" -> "/a/b"); "" when it names the root.
std::string normalise_path(std::string p) {
    while (!p.empty() && p.back() == '/') p.pop_back();
    return p.empty() ? p : (p.front() == '/' ? p : "/" + p);
}

}  // namespace kernels

namespace {

// One connected input and the path it is written to.
struct Item {
    const char* input;
    std::string path;
};

std::vector<Item> plan(const ComputeContext& ctx) {
    std::vector<Item> items;
    // The item whose path equals p or contains it (or is contained), if any.
    const auto collision = [&](const std::string& p) -> const Item* {
        for (const Item& other : items) {
            const auto& [a, b] = std::minmax(p, other.path, [](auto& l, auto& r) { return l.size() < r.size(); });
            if (a == b || b.compare(0, a.size() + 1, a + "/") == 0) return &other;
        }
        return nullptr;
    };
    for (const char* input : {kField, kField2, kVector, kParticles, kHistogram, kLines}) {
        if (!ctx.has_input(input)) continue;
        std::string own;
        if (auto f = ctx.optional_input<ScalarField3D>(input)) own = f->name();
        if (auto v = ctx.optional_input<VectorField3D>(input)) own = v->name();
        if (auto p = ctx.optional_input<Particles>(input)) own = p->species;
        const std::string key = name_key(input);
        const std::string& given = ctx.string(key);
        std::string path = given.empty() ? kernels::default_path(own, input) : kernels::normalise_path(given);
        if (path.empty()) throw ctx.error(ErrorCode::BadParameter, key, "'" + given + "' names the file's root group");
        if (given.empty() && collision(path)) path = "/" + std::string(input);  // two fields of one name
        if (const Item* other = collision(path))
            throw ctx.error(ErrorCode::BadParameter, key,
                            "path " + path + " collides with " + other->path + " of input '" + other->input + "'",
                            {}, "set " + key + " to another path");
        items.push_back({input, std::move(path)});
    }
    if (items.empty())
        throw ctx.error(ErrorCode::BadInput, kField, "nothing to write: connect at least one of field, field2, "
                                                     "vector, particles, histogram, lines");
    return items;
}

fs::path xdmf_path(const fs::path& h5_file) { return fs::path(h5_file).replace_extension(".xdmf"); }

int sample_bytes(Precision p) { return p == Precision::Float32 ? 4 : 8; }

// What the .xdmf describes: every item written, as written (histograms are left out there).
xdmf::Contents xdmf_contents(const ComputeContext& ctx, const std::vector<Item>& items, const fs::path& h5_file) {
    xdmf::Contents c;
    c.h5_name = h5_file.filename().string();
    for (const Item& it : items) {
        if (auto s = ctx.optional_input<ScalarField3D>(it.input)) {
            c.fields.push_back({it.path, s->grid(), sample_bytes(s->precision()), false});
        } else if (auto v = ctx.optional_input<VectorField3D>(it.input)) {
            c.fields.push_back({it.path, v->grid(), sample_bytes(v->precision()), true});
        } else if (auto p = ctx.optional_input<Particles>(it.input)) {
            xdmf::ParticlesGroup g{it.path, p->count(), {}};
            for (const auto& [name, attr] : p->attributes) g.attributes.push_back(name);
            c.particles.push_back(std::move(g));
        } else if (auto l = ctx.optional_input<Polylines>(it.input)) {
            xdmf::LinesGroup g{it.path, l->vertices.size(), xdmf::polyline_cells(l->offsets), {}};
            for (const auto& [name, values] : l->vertex_scalars) g.vertex_scalars.push_back(name);
            c.lines.push_back(std::move(g));
        }
    }
    return c;
}

// After the .h5 is in place: a failure here leaves the new .h5 and any older .xdmf intact.
void write_xdmf(const ComputeContext& ctx, const std::vector<Item>& items, const fs::path& h5_file) {
    const fs::path file = xdmf_path(h5_file);
    const std::string text = xdmf::document(xdmf_contents(ctx, items, h5_file));
    h5::for_key(ctx, kXdmf, [&] {
        write_file_atomically(file, [&](const fs::path& tmp) {
            std::ofstream out(tmp, std::ios::binary);
            out << text;
            out.close();
            if (!out) throw ctx.error(ErrorCode::WriteFailed, kXdmf, "cannot write the XDMF description", file.string());
        });
    });
}

void compute(ComputeContext& ctx) {
    h5::Silence silence;
    const std::vector<Item> items = plan(ctx);
    if (ctx.string(kFile).empty()) throw ctx.error(ErrorCode::BadParameter, kFile, "no file set");
    const fs::path dest = fs::absolute(ctx.path(kFile));
    const int level = static_cast<int>(ctx.integer(kCompression));
    const bool xdmf = ctx.boolean(kXdmf);
    if (xdmf && xdmf_path(dest) == dest)
        throw ctx.error(ErrorCode::BadParameter, kFile, "the XDMF description NAME.xdmf would replace the file itself",
                        dest.string(), "name the file NAME.h5, or set xdmf to false");
    const std::string record = ctx.provenance(dest);
    ctx.progress(0.0);
    h5::for_key(ctx, kFile, [&] {
        write_file_atomically(dest, [&](const fs::path& tmp) {
            h5::File f = h5::create_file(tmp, dest);
            kernels::write_hdf5_provenance(f, record, dest);
            for (std::size_t i = 0; i < items.size(); ++i) {
                const Item& it = items[i];
                h5::for_key(ctx, it.input, [&] {
                    if (auto s = ctx.optional_input<ScalarField3D>(it.input))
                        kernels::write_field(f, it.path, *s, level, dest);
                    else if (auto v = ctx.optional_input<VectorField3D>(it.input))
                        kernels::write_vector(f, it.path, *v, level, dest);
                    else if (auto p = ctx.optional_input<Particles>(it.input))
                        kernels::write_particles(f, it.path, *p, level, dest);
                    else if (auto h = ctx.optional_input<Histogram>(it.input))
                        kernels::write_histogram(f, it.path, *h, dest);
                    else if (auto l = ctx.optional_input<Polylines>(it.input))
                        kernels::write_lines(f, it.path, *l, level, dest, xdmf);
                });
                ctx.progress(0.95 * static_cast<double>(i + 1) / static_cast<double>(items.size()));
            }
            h5::close_written(f, dest);
        });
    });
    if (xdmf) write_xdmf(ctx, items, dest);
    ctx.set_output(kFile, dest.string());
    ctx.set_output(kXdmfFile, xdmf ? xdmf_path(dest).string() : std::string());
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(WriteHDF5, pf::declare, pf::compute)
