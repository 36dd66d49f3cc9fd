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
// The run's provenance record: root attribute plasmaflow_provenance (io/provenance/provenance_io.hpp).
// Knobs: file, a dataset/group name per input (empty = "/" + the data's name, or "/<input>" when
// that is taken), compression (gzip level with shuffle, ~1 MiB chunks), xdmf.
// Limits: replaces the whole file (no appending); not cached, runs every time.
// MPI runs (the MPI flavour): when its fields come from nodes on slabs, every rank writes its own
// rows of them into the one file through parallel HDF5 (io/hdf5/hdf5_parallel.hpp); the file is
// the one the serial writer makes of the whole fields (chunked differently when compressed).
#include <algorithm>
#include <fstream>
#include <map>

#include "core/atomic_file.hpp"
#include "core/node_type.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/provenance/provenance_io.hpp"
#include "io/xdmf/xdmf.hpp"
#include "nodes/common/node_errors.hpp"

#ifdef PLASMAFLOW_MPI
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "core/slabs.hpp"
#include "io/hdf5/hdf5_parallel.hpp"
#endif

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
#ifdef PLASMAFLOW_MPI
    d.distribution = Distribution::Collective;
#endif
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

// The grid each field input was written on, by input, where that is not the input's own grid (an
// MPI run's rank holds a piece of each field).
using WrittenGrids = std::map<std::string, Grid3, std::less<>>;

// One item into an open file, as the serial writer writes it.
void write_item(const ComputeContext& ctx, hid_t f, const Item& it, const fs::path& dest, int level, bool xdmf) {
    node::for_key(ctx, it.input, [&] {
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
}

// What the .xdmf describes: every item written, as written (histograms are left out there).
xdmf::Contents xdmf_contents(const ComputeContext& ctx, const std::vector<Item>& items, const fs::path& h5_file,
                             const WrittenGrids& written) {
    xdmf::Contents c;
    c.h5_name = h5_file.filename().string();
    const auto grid_of = [&](const Item& it, const Grid3& own) {
        auto w = written.find(it.input);
        return w == written.end() ? own : w->second;
    };
    for (const Item& it : items) {
        if (auto s = ctx.optional_input<ScalarField3D>(it.input)) {
            c.fields.push_back({it.path, grid_of(it, s->grid()), sample_bytes(s->precision()), false});
        } else if (auto v = ctx.optional_input<VectorField3D>(it.input)) {
            c.fields.push_back({it.path, grid_of(it, v->grid()), sample_bytes(v->precision()), true});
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
void write_xdmf(const ComputeContext& ctx, const std::vector<Item>& items, const fs::path& h5_file,
                const WrittenGrids& written = {}) {
    const fs::path file = xdmf_path(h5_file);
    const std::string text = xdmf::document(xdmf_contents(ctx, items, h5_file, written));
    node::for_key(ctx, kXdmf, [&] {
        write_file_atomically(file, [&](const fs::path& tmp) {
            std::ofstream out(tmp, std::ios::binary);
            out << text;
            out.close();
            if (!out) throw ctx.error(ErrorCode::WriteFailed, kXdmf, "cannot write the XDMF description", file.string());
        });
    });
}

#ifdef PLASMAFLOW_MPI
// MPI runs: the ranks take the serial writer's steps together on one file. Whatever fails in a
// step, on any rank, is raised on every rank after the step (the ranks must keep making the same
// collective calls); rank 0 alone handles the folder, the temporary name, the rename and the
// XDMF description, and tells the others how that went.

// A UserError as bytes, so that every rank can raise the one some rank found: its code, then each
// text as its length and its bytes (paths need not be UTF-8, so no JSON).
std::string error_text(const UserError& e) {
    const ErrorContext& w = e.where();
    std::string out = std::to_string(static_cast<int>(e.code()));
    for (const std::string* t : {&e.message(), &w.node_id, &w.node_type, &w.key, &w.file, &w.hint})
        out += ' ' + std::to_string(t->size()) + ':' + *t;
    return out;
}

UserError error_from_text(const std::string& text) {
    std::size_t at = 0;
    const auto number = [&](char end) {
        const std::size_t stop = text.find(end, at);
        if (stop == std::string::npos) throw std::runtime_error("a rank sent a malformed error");
        const long long v = std::stoll(text.substr(at, stop - at));
        at = stop + 1;
        return v;
    };
    const auto code = static_cast<ErrorCode>(number(' '));
    std::string t[6];
    for (int i = 0; i < 6; ++i) {
        const auto n = static_cast<std::size_t>(number(':'));
        t[i] = text.substr(at, n);
        at += n + 1;
    }
    return UserError(code, t[0], ErrorContext{t[1], t[2], t[3], t[4], t[5]});
}

// Raises the first failing rank's error on every rank; returns when no rank failed.
void agree(const Communicator& comm, const std::optional<UserError>& mine) {
    for (const std::string& e : comm.allgather(mine ? error_text(*mine) : std::string()))
        if (!e.empty()) throw error_from_text(e);
}

// Rank 0's outcome (the others' argument is not looked at), raised on every rank when it failed.
void announce(const Communicator& comm, const std::optional<UserError>& on_rank_zero) {
    const std::string e = comm.broadcast(on_rank_zero ? error_text(*on_rank_zero) : std::string(), 0);
    if (!e.empty()) throw error_from_text(e);
}

// f() on this rank, then agree(): a UserError from f names the node and `key`.
template <class F>
void on_every_rank(const ComputeContext& ctx, const Communicator& comm, std::string_view key, F&& f) {
    std::optional<UserError> failed;
    try {
        node::for_key(ctx, key, f);
    } catch (const UserError& e) {
        failed = e;
    }
    agree(comm, failed);
}

// One field input as this rank writes it.
struct FieldRows {
    const Item* item = nullptr;
    std::shared_ptr<const void> field;            // the piece, holding the samples below
    std::vector<const SampleBuffer*> components;  // 1 (scalar) or 3 (vector)
    Precision precision = Precision::Float32;
    std::string name, unit;
    std::size_t piece_row = 0, rows = 0;  // rows [piece_row, piece_row + rows) of this rank's piece
    hsize_t file_row = 0;                 // ... are rows [file_row, file_row + rows) of the dataset
    hsize_t most_rows = 0;                // the most rows any rank writes
    std::vector<hsize_t> rank_starts;     // every writing rank's file_row (chunk alignment)
    Grid3 grid;                           // the whole field, as written
};

// What a rank tells the others of its rows of one field (sent as bytes).
struct RowsHeader {
    std::int64_t first = 0, stride = 1;  // its first row, as a row of the whole field; the piece's stride
    std::int64_t rows = 0, ny = 0, nz = 0, components = 0, precision = 0;
    double dx = 0, dy = 0, dz = 0, y0 = 0, z0 = 0;
};

bool same_lattice(const RowsHeader& a, const RowsHeader& b) {
    return a.stride == b.stride && a.ny == b.ny && a.nz == b.nz && a.components == b.components &&
           a.precision == b.precision && a.dy == b.dy && a.dz == b.dz && a.y0 == b.y0 && a.z0 == b.z0;
}

// Each field input's rows on this rank, cut from its piece (which may hold ghost rows another
// consumer asked for) and placed in the whole field from what every rank holds, as gather_rows
// would assemble it (a preview's stride included).
std::vector<FieldRows> rows_on_ranks(const ComputeContext& ctx, const Communicator& comm, const std::vector<Item>& items) {
    std::vector<FieldRows> out(items.size());
    std::vector<RowsHeader> mine(items.size());
    std::vector<Grid3> wholes(items.size());
    on_every_rank(ctx, comm, kFile, [&] {
        for (std::size_t i = 0; i < items.size(); ++i) {
            FieldRows& r = out[i];
            r.item = &items[i];
            Grid3 piece;
            if (auto s = ctx.optional_input<ScalarField3D>(r.item->input)) {
                piece = s->grid();
                r.field = s;
                r.components = {&s->samples()};
                r.precision = s->precision();
                r.name = s->name();
                r.unit = s->unit();
            } else if (auto v = ctx.optional_input<VectorField3D>(r.item->input)) {
                piece = v->grid();
                r.field = v;
                r.components = {&v->component(0), &v->component(1), &v->component(2)};
                r.precision = v->precision();
                r.name = v->name();
                r.unit = v->unit();
            } else {
                // Particles, histograms and lines come from nodes on rank 0, which runs this node then.
                throw ctx.error(ErrorCode::Internal, r.item->input, "only fields are written from several ranks");
            }
            const FieldInfo* info = ctx.input_info(r.item->input);
            if (!info) throw ctx.error(ErrorCode::Internal, r.item->input, "the whole field's grid is unknown");
            wholes[i] = info->grid;
            const Grid3& whole = info->grid;
            const RowRange own = owned_rows(piece, whole, comm.rank(), comm.size());
            r.piece_row = own.begin;
            r.rows = own.count;
            RowsHeader& h = mine[i];
            const double x = piece.origin[0] + static_cast<double>(own.begin) * piece.spacing[0];
            h.first = own.count ? std::llround((x - whole.origin[0]) / whole.spacing[0]) : 0;
            h.stride = std::max<std::int64_t>(1, std::llround(piece.spacing[0] / whole.spacing[0]));
            h.rows = static_cast<std::int64_t>(own.count);
            h.ny = static_cast<std::int64_t>(piece.dims[1]);
            h.nz = static_cast<std::int64_t>(piece.dims[2]);
            h.components = static_cast<std::int64_t>(r.components.size());
            h.precision = r.precision == Precision::Float32 ? 0 : 1;
            h.dx = piece.spacing[0];
            h.dy = piece.spacing[1];
            h.dz = piece.spacing[2];
            h.y0 = piece.origin[1];
            h.z0 = piece.origin[2];
            r.grid = piece;
        }
    });
    std::string bytes(mine.size() * sizeof(RowsHeader), '\0');
    if (!mine.empty()) std::memcpy(bytes.data(), mine.data(), bytes.size());
    const std::vector<std::string> all = comm.allgather(bytes);
    // From here on every rank decides from the same headers, so it decides alike.
    const auto header = [&](int rank, std::size_t i) {
        RowsHeader h;
        if (all[rank].size() != bytes.size()) throw std::runtime_error("a rank sent a malformed header");
        std::memcpy(&h, all[rank].data() + i * sizeof h, sizeof h);
        return h;
    };
    for (std::size_t i = 0; i < items.size(); ++i) {
        FieldRows& r = out[i];
        std::vector<std::pair<RowsHeader, int>> writers;  // the ranks with rows, in x order
        for (int k = 0; k < comm.size(); ++k)
            if (RowsHeader h = header(k, i); h.rows > 0) writers.emplace_back(h, k);
        std::sort(writers.begin(), writers.end(), [](const auto& a, const auto& b) { return a.first.first < b.first.first; });
        if (writers.empty()) {
            r.grid.dims[0] = 0;
            continue;
        }
        const RowsHeader& ref = writers.front().first;
        std::int64_t next = ref.first;
        hsize_t total = 0;
        for (const auto& [h, k] : writers) {
            if (!same_lattice(h, ref) || h.first != next)
                throw ctx.error(ErrorCode::Internal, r.item->input,
                                "the ranks' pieces of the field do not make one field (rank " + std::to_string(k) +
                                    "'s rows do not follow on)");
            if (k == comm.rank()) r.file_row = total;
            r.rank_starts.push_back(total);
            r.most_rows = std::max(r.most_rows, static_cast<hsize_t>(h.rows));
            total += static_cast<hsize_t>(h.rows);
            next += h.rows * h.stride;
        }
        const Grid3& whole = wholes[i];
        r.grid.dims = {static_cast<std::size_t>(total), static_cast<std::size_t>(ref.ny), static_cast<std::size_t>(ref.nz)};
        r.grid.spacing = {ref.dx, ref.dy, ref.dz};
        r.grid.origin = {whole.origin[0] + static_cast<double>(ref.first) * whole.spacing[0], ref.y0, ref.z0};
    }
    return out;
}

// Writes every field's rows into `tmp` together with the other ranks; returns once every rank
// has closed the file (the last step's agreement waits for all of them).
void write_on_ranks(ComputeContext& ctx, const Communicator& comm, const std::vector<FieldRows>& fields,
                    const fs::path& tmp, const fs::path& dest, int level, const std::string& record) {
    h5::File f;
    on_every_rank(ctx, comm, kFile, [&] {
        f = h5::create_file_on_ranks(tmp, comm, dest);
        kernels::write_hdf5_provenance(f, record, dest);
    });
    for (std::size_t i = 0; i < fields.size(); ++i) {
        const FieldRows& r = fields[i];
        const bool vector = r.components.size() == 3;
        const Dims3& n = r.grid.dims;
        const std::vector<hsize_t> shape = vector ? std::vector<hsize_t>{3, n[0], n[1], n[2]} : std::vector<hsize_t>{n[0], n[1], n[2]};
        const std::size_t row_axis = vector ? 1 : 0;
        const auto bytes = static_cast<std::size_t>(sample_bytes(r.precision));
        h5::Dataset ds;
        on_every_rank(ctx, comm, r.item->input, [&] {
            // Compressed fields are written in place too, not gathered to rank 0 (which would need
            // the whole field's memory there): parallel HDF5 1.10.8 writes through filters in
            // collective calls, each chunk compressed by one rank that is sent the others' samples
            // of it, and its file equals the serial one at -np 1 to 4 (tests/mpi). Chunks keep to
            // one rank's rows where that leaves them large enough; as in the serial writer, a
            // vector's chunks hold one component, and a field without samples has none.
            std::vector<hsize_t> chunk;
            if (level > 0 && r.grid.size() > 0)
                chunk = h5::rank_aligned_chunk(shape, bytes, row_axis, r.rank_starts, vector ? 1 : 0);
            ds = h5::create_dataset_on_ranks(f, r.item->path, kernels::file_type(r.precision), shape, chunk, level, dest);
            kernels::write_grid_attributes(ds, r.grid, r.name, r.unit, dest);
            if (vector) h5::write_string_attribute(ds, "components", "x,y,z", dest);
        });
        on_every_rank(ctx, comm, r.item->input, [&] {
            if (r.grid.size() == 0) return;
            std::optional<UserError> failed;  // kept until every component's collective write is made
            for (std::size_t c = 0; c < r.components.size(); ++c) {
                const SampleBuffer& b = *r.components[c];
                const char* first = static_cast<const char*>(kernels::data_of(b)) + r.piece_row * n[1] * n[2] * bytes;
                std::vector<hsize_t> start{r.file_row, 0, 0}, count{r.rows, n[1], n[2]};
                if (vector) {
                    start.insert(start.begin(), c);
                    count.insert(count.begin(), 1);
                }
                try {
                    h5::write_rows(ds, kernels::memory_type(b), start, count, row_axis, r.most_rows, first,
                                   h5::kDefaultTransfer, r.item->path, dest);
                } catch (const UserError& e) {
                    if (!failed) failed = e;
                }
            }
            if (failed) throw *failed;
        });
        ds.reset();
        ctx.progress(0.95 * static_cast<double>(i + 1) / static_cast<double>(fields.size()));
    }
    on_every_rank(ctx, comm, kFile, [&] { h5::close_written(f, dest); });
}

void compute_on_ranks(ComputeContext& ctx, const std::vector<Item>& items, const fs::path& dest_here, int level,
                      bool xdmf) {
    const Communicator& comm = ctx.communicator();
    const bool root = comm.rank() == 0;
    const fs::path dest = comm.broadcast(dest_here.string(), 0);  // rank 0's, should the others' folders differ
    // Fields are written by every rank, its own rows. The other items (particles, histograms,
    // lines) come from distributed nodes, which give every rank the same ones: rank 0 adds them to
    // the file alone, serially, once the collective writes are done.
    std::vector<Item> field_items, other_items;
    for (const Item& it : items)
        (it.input == std::string_view(kField) || it.input == std::string_view(kField2) ||
                 it.input == std::string_view(kVector)
             ? field_items
             : other_items)
            .push_back(it);
    const std::vector<FieldRows> fields = rows_on_ranks(ctx, comm, field_items);
    const std::string record = comm.broadcast(root ? ctx.provenance(dest) : std::string(), 0);
    ctx.progress(0.0);
    if (root) {
        enum class Stage { Starting, Writing, Renaming } stage = Stage::Starting;
        try {
            node::for_key(ctx, kFile, [&] {
                write_file_atomically(dest, [&](const fs::path& tmp) {
                    // MPI-IO's own error for a folder it cannot create files in says little.
                    std::optional<UserError> unwritable;
                    if (!std::ofstream(tmp, std::ios::binary))
                        unwritable = ctx.error(ErrorCode::WriteFailed, kFile, "cannot create a file in the output folder",
                                               dest.string());
                    stage = Stage::Writing;
                    announce(comm, unwritable);
                    comm.broadcast(tmp.string(), 0);
                    write_on_ranks(ctx, comm, fields, tmp, dest, level, record);
                    stage = Stage::Renaming;  // the others wait to hear how the rest went
                    if (!other_items.empty()) {
                        h5::File f = h5::open_to_append(tmp, dest);
                        for (const Item& it : other_items) write_item(ctx, f, it, dest, level, xdmf);
                        h5::close_written(f, dest);
                    }
                });
            });
        } catch (const UserError& e) {
            // Writing: every rank raised it already. Otherwise the others wait to hear it.
            if (stage != Stage::Writing) announce(comm, e);
            throw;
        }
        std::optional<UserError> xdmf_failed;
        if (xdmf) {
            WrittenGrids written;
            for (const FieldRows& r : fields) written[r.item->input] = r.grid;
            try {
                write_xdmf(ctx, items, dest, written);
            } catch (const UserError& e) {
                xdmf_failed = e;
            }
        }
        announce(comm, xdmf_failed);
    } else {
        announce(comm, std::nullopt);  // rank 0 could make the folder and a file in it
        const fs::path tmp = comm.broadcast(std::string(), 0);
        write_on_ranks(ctx, comm, fields, tmp, dest, level, record);
        announce(comm, std::nullopt);  // the rename and the XDMF description
    }
    ctx.set_output(kFile, dest.string());
    ctx.set_output(kXdmfFile, xdmf ? xdmf_path(dest).string() : std::string());
    ctx.progress(1.0);
}
#endif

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
#ifdef PLASMAFLOW_MPI
    if (ctx.communicator().distributed()) return compute_on_ranks(ctx, items, dest, level, xdmf);
#endif
    const std::string record = ctx.provenance(dest);
    ctx.progress(0.0);
    node::for_key(ctx, kFile, [&] {
        write_file_atomically(dest, [&](const fs::path& tmp) {
            h5::File f = h5::create_file(tmp, dest);
            kernels::write_hdf5_provenance(f, record, dest);
            for (std::size_t i = 0; i < items.size(); ++i) {
                write_item(ctx, f, items[i], dest, level, xdmf);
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
