// ReadHDF5Particles: reads particle positions (m) and per-particle attributes from an HDF5 file.
// Why: PIC codes dump particles as an (N x 3) position dataset or as separate x, y, z arrays;
// WriteHDF5 writes a group (x, y, z, one dataset per attribute, group attributes species/charge/
// mass) that `group` reads back exactly.
// Knobs: one layout: group | positions (N x 3) | x, y, z (1D); attributes ("name=/path, /path2",
// each 1D of length N; relative paths are inside `group` when set); stride (every k-th particle,
// read through a strided hyperslab); position_scale; species/charge/mass (empty/0 = from the
// group's attributes); max_memory_mb (checked before anything is allocated).
// No file: the built-in wakefield's particles (SyntheticWakefield's defaults, 200000 per species:
// species electrons, the default, or protons), so a saved graph runs with nothing to download;
// stride and max_memory_mb apply as to a file, the dataset parameters do not.
// Limits: values are read as float64 (integers converted); compound (structured) datasets are refused.
#include <algorithm>
#include <cmath>
#include <new>
#include <set>

#include "core/node_type.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "kernels/synthetic/synthetic_wakefield.hpp"
#include "nodes/common/node_errors.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;

constexpr const char* kFile = "file";
constexpr const char* kGroup = "group";
constexpr const char* kPositions = "positions";
constexpr const char* kX = "x";
constexpr const char* kY = "y";
constexpr const char* kZ = "z";
constexpr const char* kPositionScale = "position_scale";
constexpr const char* kAttributes = "attributes";
constexpr const char* kStride = "stride";
constexpr const char* kSpecies = "species";
constexpr const char* kCharge = "charge";
constexpr const char* kMass = "mass";
constexpr const char* kMaxMemory = "max_memory_mb";
constexpr const char* kParticles = "particles";
constexpr std::size_t kBuiltinCount = 200000;  // SyntheticWakefield's default particles_per_species

NodeDecl declare() {
    NodeDecl d;
    d.type = "ReadHDF5Particles";
    d.label = "Read HDF5 particles";
    d.category = "Readers";
    d.doc = "Reads particle positions and per-particle attributes from an HDF5 file (N x 3, x/y/z or a WriteHDF5 group).";
    d.outputs = {port(kParticles, ValueType::Particles, "positions in metres plus the attributes read")};
    d.params = {
        path_param(kFile, "", FileRole::Input,
                   "HDF5 file to read (relative paths: from the graph's folder); empty = the built-in synthetic "
                   "wakefield's particles (SyntheticWakefield's defaults, 200000 per species; species picks them)"),
        string_param(kGroup, "", "group in the WriteHDF5 layout (x, y, z and attribute datasets), e.g. /electrons"),
        string_param(kPositions, "", "N x 3 dataset of positions (one x, y, z row per particle)"),
        string_param(kX, "", "1D dataset of x positions (with y and z, instead of positions)"),
        string_param(kY, "", "1D dataset of y positions"),
        string_param(kZ, "", "1D dataset of z positions"),
        number_param(kPositionScale, 1, 0, std::nullopt, "m", "metres per stored position unit (0.01 for cm)"),
        string_param(kAttributes, "",
                     "comma-separated 1D datasets of length N, as name=/path or /path (name = base name); "
                     "with group set, empty = every other 1D dataset of the group"),
        integer_param(kStride, 1, 1, std::nullopt, "keep every k-th particle (read with a strided hyperslab)"),
        string_param(kSpecies, "",
                     "species name; empty = the group's species attribute; with no file: electrons (default) or protons"),
        number_param(kCharge, 0, std::nullopt, std::nullopt, "C",
                     "charge per real particle; 0 = the group's charge attribute (else 0)"),
        number_param(kMass, 0, 0, std::nullopt, "kg", "mass per real particle; 0 = the group's mass attribute (else 0)"),
        number_param(kMaxMemory, 8192, 1, std::nullopt, "MiB",
                     "largest amount of particle data read (float64 values after stride); larger is refused"),
    };
    return d;
}

}  // namespace

namespace kernels {

// One requested attribute: its name in the Particles and the dataset path.
struct AttributeSource {
    std::string name;
    std::string path;
};

// Parses "name=/path, /other/path" (the name of a bare path is its base name). Returns false with
// `why` on an empty name or a name given twice.
bool parse_attribute_list(const std::string& text, std::vector<AttributeSource>& out, std::string& why) {
    std::size_t begin = 0;
    std::set<std::string> seen;
    while (begin <= text.size()) {
        const std::size_t end = std::min(text.find(',', begin), text.size());
        std::string item = text.substr(begin, end - begin);
        begin = end + 1;
        const auto trim = [](std::string s) {
            const auto b = s.find_first_not_of(" \t");
            return b == std::string::npos ? std::string() : s.substr(b, s.find_last_not_of(" \t") - b + 1);
        };
        item = trim(item);
        if (item.empty()) continue;
        const auto eq = item.find('=');
        AttributeSource a;
        a.path = trim(eq == std::string::npos ? item : item.substr(eq + 1));
        a.name = eq == std::string::npos ? h5::base_name(a.path) : trim(item.substr(0, eq));
        if (a.name.empty() || a.path.empty()) {
            why = "entry '" + item + "' needs a name and a dataset path (name=/path or /path)";
            return false;
        }
        if (!seen.insert(a.name).second) {
            why = "attribute name '" + a.name + "' is given twice";
            return false;
        }
        out.push_back(std::move(a));
    }
    return true;
}

// Every `stride`-th value of a 1D dataset, or of the column layout (N x 3) into three arrays.
std::vector<double> read_strided(hid_t ds, std::size_t n, std::size_t stride, const fs::path& file) {
    std::vector<double> out((n + stride - 1) / stride);
    if (!out.empty()) h5::read_hyperslab(ds, H5T_NATIVE_DOUBLE, {0}, {stride}, {out.size()}, out.data(), file);
    return out;
}

std::array<std::vector<double>, 3> read_strided_rows(hid_t ds, std::size_t n, std::size_t stride, const fs::path& file) {
    const std::size_t m = (n + stride - 1) / stride;
    std::vector<double> rows(3 * m);
    if (m > 0) h5::read_hyperslab(ds, H5T_NATIVE_DOUBLE, {0, 0}, {stride, 1}, {m, 3}, rows.data(), file);
    std::array<std::vector<double>, 3> out;
    for (std::size_t a = 0; a < 3; ++a) {
        out[a].resize(m);
        for (std::size_t i = 0; i < m; ++i) out[a][i] = rows[3 * i + a];
    }
    return out;
}

}  // namespace kernels

namespace {

// One dataset to read: the parameter it came from, its path, and (after opening) its handle and shape.
struct Source {
    const char* key;
    std::string path;
    h5::Dataset ds;
    std::vector<hsize_t> shape;
};

Source open_source(const ComputeContext& ctx, hid_t loc, const char* key, std::string path, const fs::path& file) {
    Source s{key, std::move(path), {}, {}};
    s.ds = node::for_key(ctx, key, [&] { return h5::open_dataset(loc, s.path, file); });
    std::string what;
    if (!h5::numeric_type(s.ds, &what))
        throw ctx.error(ErrorCode::BadFile, key, s.path + " holds " + what + " data, not numbers", file.string());
    s.shape = h5::shape_of(s.ds);
    return s;
}

// The number of particles, checking that each source has the layout it needs.
std::size_t check_layout(const ComputeContext& ctx, const std::vector<Source>& sources, bool rows, const fs::path& file) {
    const std::size_t n = sources.front().shape.empty() ? 0 : sources.front().shape[0];
    for (std::size_t i = 0; i < sources.size(); ++i) {
        const Source& s = sources[i];
        const bool want_rows = rows && i == 0;
        const bool ok = want_rows ? s.shape.size() == 2 && s.shape[1] == 3 : s.shape.size() == 1;
        if (!ok)
            throw ctx.error(ErrorCode::BadFile, s.key,
                            s.path + " has shape " + h5::shape_text(s.shape) + "; expected " +
                                (want_rows ? "N x 3" : "a 1D dataset"),
                            file.string());
        if (s.shape[0] != n)
            throw ctx.error(ErrorCode::BadFile, s.key,
                            s.path + " has " + std::to_string(s.shape[0]) + " values but " + sources.front().path +
                                " has " + std::to_string(n),
                            file.string());
    }
    return n;
}

// The datasets named by the parameters (positions first, then attributes) and the group, if any.
std::vector<Source> open_sources(ComputeContext& ctx, hid_t file, const fs::path& fpath, h5::Group& group,
                                 std::vector<kernels::AttributeSource>& attrs, bool& rows) {
    const std::string& g = ctx.string(kGroup);
    const std::string& pos = ctx.string(kPositions);
    const bool xyz = !ctx.string(kX).empty() || !ctx.string(kY).empty() || !ctx.string(kZ).empty();
    if (int(!g.empty()) + int(!pos.empty()) + int(xyz) != 1)
        throw ctx.error(ErrorCode::BadParameter, g.empty() ? kPositions : kGroup,
                        "set exactly one of: group, positions (N x 3), or x, y and z");
    hid_t loc = file;
    if (!g.empty()) {
        H5O_info_t info{};
        const bool exists = H5Oget_info_by_name2(file, g.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) >= 0;
        if (!exists || info.type != H5O_TYPE_GROUP)
            throw ctx.error(ErrorCode::BadFile, kGroup,
                            exists ? "'" + g + "' is not a group" : "no group '" + g + "' in the file", fpath.string());
        group = h5::Group(H5Gopen2(file, g.c_str(), H5P_DEFAULT));
        loc = group;
    }
    std::string why;
    if (!kernels::parse_attribute_list(ctx.string(kAttributes), attrs, why))
        throw ctx.error(ErrorCode::BadParameter, kAttributes, why);
    std::vector<Source> sources;
    rows = !pos.empty();
    if (rows) {
        sources.push_back(open_source(ctx, loc, kPositions, pos, fpath));
    } else {
        for (const char* key : {kX, kY, kZ}) {
            if (g.empty() && ctx.string(key).empty())
                throw ctx.error(ErrorCode::BadParameter, key, "x, y and z must all be set");
            sources.push_back(open_source(ctx, loc, g.empty() ? key : kGroup, g.empty() ? ctx.string(key) : key, fpath));
        }
    }
    for (const auto& a : attrs) sources.push_back(open_source(ctx, loc, kAttributes, a.path, fpath));
    if (!g.empty() && attrs.empty()) {  // every other numeric 1D dataset of length N in the group
        const auto& xs = sources[0].shape;
        for (const auto& name : h5::child_datasets(group)) {
            if (name == "x" || name == "y" || name == "z") continue;
            Source s{kGroup, name, node::for_key(ctx, kGroup, [&] { return h5::open_dataset(group, name, fpath); }), {}};
            s.shape = h5::shape_of(s.ds);
            if (!h5::numeric_type(s.ds) || s.shape.size() != 1 || xs.size() != 1 || s.shape[0] != xs[0]) {
                ctx.warn("skipped " + g + "/" + name + " (shape " + h5::shape_text(s.shape) +
                         "): not one number per particle");
                continue;
            }
            attrs.push_back({name, name});
            sources.push_back(std::move(s));
        }
    }
    return sources;
}

// Reads every source (positions first) into p, reporting progress after each dataset.
void read_all(ComputeContext& ctx, const std::vector<Source>& sources, const std::vector<kernels::AttributeSource>& attrs,
              bool rows, std::size_t n, std::size_t stride, const fs::path& fpath, Particles& p) {
    const std::size_t first_attribute = rows ? 1 : 3;
    for (std::size_t i = 0; i < sources.size(); ++i) {
        const Source& s = sources[i];
        node::for_key(ctx, s.key, [&] {
            try {
                if (rows && i == 0)
                    p.position = kernels::read_strided_rows(s.ds, n, stride, fpath);
                else if (i < first_attribute)
                    p.position[i] = kernels::read_strided(s.ds, n, stride, fpath);
                else
                    p.attributes[attrs[i - first_attribute].name] = ParticleAttribute{
                        kernels::read_strided(s.ds, n, stride, fpath),
                        h5::read_string_attribute(s.ds, "unit", fpath).value_or("")};
            } catch (const std::bad_alloc&) {
                throw h5::file_error(ErrorCode::TooLarge, "not enough memory to read " + s.path, fpath);
            }
        });
        ctx.progress(0.05 + 0.9 * static_cast<double>(i + 1) / static_cast<double>(sources.size()));
    }
}

// Refuses a read over max_memory_mb (float64 values, plus the row buffer of N x 3) before allocating.
void check_memory(const ComputeContext& ctx, std::size_t n, std::size_t stride, std::size_t attributes, bool rows,
                  const fs::path& fpath) {
    const double m = std::ceil(static_cast<double>(n) / static_cast<double>(stride));
    const double bytes = m * 8.0 * static_cast<double>(3 + attributes + (rows ? 3 : 0));
    if (bytes > ctx.number(kMaxMemory) * 1048576.0)
        throw ctx.error(ErrorCode::TooLarge, kMaxMemory,
                        "reading " + plain_to_string(m) + " particles with " + std::to_string(attributes) +
                            " attributes needs " + plain_to_string(std::ceil(bytes / 1048576.0)) +
                            " MiB, over the limit of " + plain_to_string(ctx.number(kMaxMemory)) + " MiB",
                        fpath.string(), "raise stride, or raise max_memory_mb");
}

// Species, charge and mass: the parameters, else (when reading a group) the group's attributes.
void set_species(const ComputeContext& ctx, const h5::Group& group, const fs::path& fpath, Particles& p) {
    const auto group_number = [&](const char* key) {
        const double v = ctx.number(key);
        if (v != 0.0 || !group.valid()) return v;
        return node::for_key(ctx, kGroup, [&] { return h5::read_double_attribute(group, key, fpath); }).value_or(0.0);
    };
    p.charge = group_number(kCharge);
    p.mass = group_number(kMass);
    p.species = ctx.string(kSpecies);
    if (p.species.empty() && group.valid())
        p.species = node::for_key(ctx, kGroup, [&] { return h5::read_string_attribute(group, kSpecies, fpath); })
                        .value_or(h5::base_name(ctx.string(kGroup)));
}

// No file: the built-in wakefield's electrons or protons; stride and the memory limit apply.
void read_builtin(ComputeContext& ctx) {
    const std::string& species = ctx.string(kSpecies);
    const bool electrons = species.empty() || species == "electrons" || species == "electron";
    if (!electrons && species != "protons" && species != "proton")
        throw ctx.error(ErrorCode::BadParameter, kSpecies,
                        "the built-in wakefield has species 'electrons' and 'protons', not '" + species + "'", {},
                        "set file to read another data set");
    const auto stride = static_cast<std::size_t>(ctx.integer(kStride));
    check_memory(ctx, kBuiltinCount, stride, 4, false, {});
    ctx.progress(0.0);
    const kernels::WakefieldParams params;  // SyntheticWakefield's defaults
    const auto progress = [&](double f) { ctx.progress(0.9 * f); };
    Particles all = electrons ? kernels::wakefield_electrons(params, kBuiltinCount, progress)
                                           : kernels::wakefield_protons(params, kBuiltinCount, progress);
    if (stride > 1) {
        const auto keep = [stride](const std::vector<double>& v) {
            std::vector<double> out;
            out.reserve((v.size() + stride - 1) / stride);
            for (std::size_t i = 0; i < v.size(); i += stride) out.push_back(v[i]);
            return out;
        };
        for (auto& axis : all.position) axis = keep(axis);
        for (auto& [name, a] : all.attributes) a.values = keep(a.values);
    }
    if (ctx.number(kCharge) != 0.0) all.charge = ctx.number(kCharge);
    if (ctx.number(kMass) != 0.0) all.mass = ctx.number(kMass);
    ctx.set_output(kParticles, std::make_shared<const Particles>(std::move(all)));
    ctx.progress(1.0);
}

void compute(ComputeContext& ctx) {
    h5::Silence silence;
    const fs::path fpath = ctx.path(kFile);
    if (fpath.empty()) return read_builtin(ctx);
    const double scale = ctx.number(kPositionScale);
    if (scale <= 0) throw ctx.error(ErrorCode::BadParameter, kPositionScale, "must be greater than 0");
    ctx.progress(0.0);
    h5::File f = node::for_key(ctx, kFile, [&] { return h5::open_file(fpath); });
    h5::Group group;
    std::vector<kernels::AttributeSource> attrs;
    bool rows = false;
    const std::vector<Source> sources = open_sources(ctx, f, fpath, group, attrs, rows);
    const std::size_t n = check_layout(ctx, sources, rows, fpath);
    const auto stride = static_cast<std::size_t>(ctx.integer(kStride));
    check_memory(ctx, n, stride, attrs.size(), rows, fpath);
    const auto unit = node::for_key(ctx, sources[0].key, [&] { return h5::read_string_attribute(sources[0].ds, "unit", fpath); });
    if (unit && !unit->empty() && *unit != "m" && scale == 1.0)
        ctx.warn("positions have unit '" + *unit + "' in the file and are taken as metres; set position_scale to convert");

    auto p = std::make_shared<Particles>();
    read_all(ctx, sources, attrs, rows, n, stride, fpath, *p);
    if (scale != 1.0)
        for (auto& axis : p->position)
            for (double& x : axis) x *= scale;
    set_species(ctx, group, fpath, *p);
    ctx.set_output(kParticles, std::shared_ptr<const Particles>(std::move(p)));
    ctx.progress(1.0);
}

}  // namespace
}  // namespace pf

PLASMAFLOW_REGISTER_NODE(ReadHDF5Particles, pf::declare, pf::compute)
