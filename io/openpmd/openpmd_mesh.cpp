// openPMD mesh records into canonical (x, y, z) fields: axis resolution, hyperslabs, constant
// components, unitSI, staggering, thetaMode reconstruction. See openpmd.hpp.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numbers>

#include <oneapi/tbb/parallel_for.h>

#include "core/sample_memory.hpp"
#include "core/value.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/hdf5/hdf5_isolated.hpp"
#include "io/openpmd/openpmd.hpp"
#include "io/openpmd/openpmd_internal.hpp"

namespace pf::opmd {

namespace {

std::string join(const std::vector<std::string>& v, const char* sep = ",") {
    std::string out;
    for (const auto& s : v) out += (out.empty() ? "" : sep) + s;
    return out;
}

std::string numbers_text(const std::vector<double>& v) {
    std::string out;
    for (double x : v) out += (out.empty() ? "" : ",") + plain_to_string(Value{x});
    return out;
}

UserError mesh_error(const MeshInfo& m, const std::string& what) {
    return h5::file_error(ErrorCode::BadFile, m.path + ": " + what, m.file);
}

const ComponentInfo& component_of(const MeshInfo& m, const std::string& component) {
    const std::string want = m.scalar ? "" : component;
    if (const ComponentInfo* c = m.find(want)) return *c;
    std::vector<std::string> names;
    for (const auto& c : m.components) names.push_back(c.name);
    throw UserError(ErrorCode::BadParameter,
                    m.scalar ? "record " + m.name + " is a scalar record: leave the component empty"
                             : "record " + m.name + " has no component '" + component + "' (components: " + join(names) +
                                   ")",
                    ErrorContext{{}, {}, "component", m.file.string(), {}});
}

// Staggering of a component in HDF5 dim order for `n` spatial axes; tolerates a longer list (the
// femm thetaMode files give 3 numbers for 2 axes) with a warning.
std::vector<double> position_of(const MeshInfo& m, const ComponentInfo& c, std::size_t n,
                                std::vector<std::string>& warnings) {
    std::vector<double> p = c.position;
    if (p.empty()) {
        warnings.push_back(c.path + ": no 'position'; assumed the sample sits at the cell start (0)");
        return std::vector<double>(n, 0.0);
    }
    if (p.size() != n) {
        warnings.push_back(c.path + ": 'position' holds " + std::to_string(p.size()) + " numbers for " +
                           std::to_string(n) + " axes; used the first " + std::to_string(std::min(n, p.size())) +
                           " (0 for any missing)");
        p.resize(n, 0.0);
    }
    (void)m;
    return p;
}

struct AxisMap {
    std::vector<int> axis_of_dim;  // HDF5 dim -> canonical axis 0..2
    Dims3 dims{1, 1, 1};           // canonical dims
};

AxisMap cartesian_axes(const MeshInfo& m, const ComponentInfo& c) {
    AxisMap am;
    std::array<bool, 3> used{};
    for (std::size_t h = 0; h < m.axis_labels.size(); ++h) {
        const std::string& l = m.axis_labels[h];
        const int a = l == "x" ? 0 : l == "y" ? 1 : l == "z" ? 2 : -1;
        if (a < 0 || used[static_cast<std::size_t>(a)])
            throw mesh_error(m, "axisLabels [" + join(m.file_labels) + "] are not distinct x/y/z labels of a cartesian mesh");
        used[static_cast<std::size_t>(a)] = true;
        am.axis_of_dim.push_back(a);
        am.dims[static_cast<std::size_t>(a)] = c.shape[h];
    }
    return am;
}

struct Slab {
    Dims3 offset{0, 0, 0}, count{0, 0, 0}, stride{1, 1, 1};
};

Slab plan(const Dims3& dims, const MeshRequest& r) {
    Slab s;
    for (std::size_t a = 0; a < 3; ++a) {
        const auto o = static_cast<std::size_t>(std::max<std::int64_t>(0, r.offset[a]));
        const auto st = static_cast<std::size_t>(std::max<std::int64_t>(1, r.stride[a]));
        const std::string axis = std::string(" on axis ") + "xyz"[a];
        if (o >= dims[a])
            throw UserError(ErrorCode::BadParameter,
                            "offset " + std::to_string(o) + axis + " is outside the mesh's " + std::to_string(dims[a]) +
                                " samples",
                            ErrorContext{{}, {}, "offset", {}, {}});
        const std::size_t fit = (dims[a] - o - 1) / st + 1;
        const std::size_t c = r.count[a] <= 0 ? fit : static_cast<std::size_t>(r.count[a]);
        if (c > fit)
            throw UserError(ErrorCode::BadParameter,
                            "count " + std::to_string(c) + axis + " runs past the mesh (" + std::to_string(fit) +
                                " fit from offset " + std::to_string(o) + " with stride " + std::to_string(st) + ")",
                            ErrorContext{{}, {}, "count", {}, {}});
        s.offset[a] = o;
        s.count[a] = c;
        s.stride[a] = st;
    }
    return s;
}

bool want_float32(const ComponentInfo& c, const MeshRequest& r) {
    if (r.precision == "float32") return true;
    if (r.precision == "float64") return false;
    return c.dtype == "float32";
}

void check_size(std::size_t n, bool f32, const MeshRequest& r, const std::string& what, const fs::path& file) {
    const double bytes = static_cast<double>(n) * (f32 ? 4.0 : 8.0);
    if (bytes > r.max_bytes)
        throw UserError(ErrorCode::TooLarge,
                        "reading " + what + " needs " + plain_to_string(Value{std::ceil(bytes / 1048576.0)}) +
                            " MiB, over max_memory_mb",
                        ErrorContext{{}, {}, "max_memory_mb", file.string(), "read a hyperslab with offset/count/stride"});
}

// Reads a box of the component in HDF5 dim order and returns it in canonical order, in SI.
// In canonical order the read goes in slabs of x-planes (~32 MiB), with progress and
// cancellation between them (with isolation on: in the helper process, into shared memory the
// field keeps; hdf5_isolated.hpp); otherwise one read, then a parallel reorder.
template <class T>
SampleArray<T> read_box(const MeshInfo& m, const ComponentInfo& c, const AxisMap& am, const Slab& s,
                        const MeshRequest& r) {
    const std::size_t n = s.count[0] * s.count[1] * s.count[2];
    if (r.bytes_read && !c.constant) *r.bytes_read += static_cast<std::uint64_t>(n) * (c.bytes ? c.bytes : sizeof(T));
    if (c.constant) return SampleArray<T>(n, static_cast<T>(c.value * c.unit_si));
    const std::size_t rank = am.axis_of_dim.size();
    std::vector<hsize_t> start(rank), stride(rank), count(rank);
    for (std::size_t h = 0; h < rank; ++h) {
        const auto a = static_cast<std::size_t>(am.axis_of_dim[h]);
        start[h] = s.offset[a];
        stride[h] = s.stride[a];
        count[h] = s.count[a];
    }
    h5::File f = h5::open_file(m.file);
    h5::Dataset d = h5::open_dataset(f, c.path, m.file);
    const hid_t mem = std::is_same_v<T, float> ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
    bool identity = true;
    for (std::size_t h = 0; h < rank; ++h) identity = identity && am.axis_of_dim[h] == static_cast<int>(h);
    SampleArray<T> out;
    if (identity && h5::isolation_on()) {
        h5::Watch watch;
        if (r.progress) watch.progress = [&](double x) { r.progress(0.1 + 0.8 * x); };
        watch.check_cancelled = r.check_cancelled;
        out = h5::read_samples_shared<T>(m.file, c.path, start, stride, count, watch);
    } else if (identity) {  // already in canonical order (missing trailing axes have size 1)
        out = uninitialised_samples<T>(n);  // every sample is read into: no zero fill
        const std::size_t plane = std::max<std::size_t>(1, n / std::max<std::size_t>(1, s.count[0]));
        const std::size_t per = std::max<std::size_t>(1, (std::size_t{32} << 20) / (plane * sizeof(T)));
        for (std::size_t i = 0; i < s.count[0]; i += per) {
            if (r.check_cancelled) r.check_cancelled();
            std::vector<hsize_t> st = start, cn = count;
            st[0] = start[0] + i * stride[0];
            cn[0] = std::min(per, s.count[0] - i);
            h5::read_hyperslab(d, mem, st, stride, cn, out.data() + i * plane, m.file);
            if (r.progress) r.progress(0.1 + 0.8 * static_cast<double>(i + cn[0]) / static_cast<double>(s.count[0]));
        }
    } else {
        out = uninitialised_samples<T>(n);  // the reorder writes every sample
        std::vector<T> buf(n);
        h5::read_hyperslab(d, mem, start, stride, count, buf.data(), m.file);
        std::array<std::size_t, 3> step{0, 0, 0};  // buffer step per canonical axis
        std::size_t acc = 1;
        for (std::size_t h = rank; h-- > 0;) {
            step[static_cast<std::size_t>(am.axis_of_dim[h])] = acc;
            acc *= count[h];
        }
        if (r.check_cancelled) r.check_cancelled();
        T* o_data = out.data();
        tbb::parallel_for(std::size_t{0}, s.count[0], [&](std::size_t i) {
            std::size_t o = i * s.count[1] * s.count[2];
            for (std::size_t j = 0; j < s.count[1]; ++j)
                for (std::size_t k = 0; k < s.count[2]; ++k) o_data[o++] = buf[i * step[0] + j * step[1] + k * step[2]];
        });
    }
    if (c.unit_si != 1.0)
        for (auto& v : out) v = static_cast<T>(static_cast<double>(v) * c.unit_si);
    return out;
}

FieldMetadata metadata_of(const MeshInfo& m, const ComponentInfo& c, const std::vector<double>& position) {
    FieldMetadata meta;
    meta.dimension = m.dimension;
    meta.attributes["openpmd.record"] = m.name;
    meta.attributes["openpmd.component"] = c.name;
    meta.attributes["openpmd.axisLabels"] = join(m.file_labels);
    meta.attributes["openpmd.dataOrder"] = m.data_order;
    meta.attributes["openpmd.geometry"] = m.geometry;
    meta.attributes["openpmd.position"] = numbers_text(position);
    meta.attributes["openpmd.unitSI"] = plain_to_string(Value{c.unit_si});
    meta.attributes["openpmd.file"] = m.file.string();
    return meta;
}

std::string unit_of(const MeshInfo& m) { return m.dimension ? dimension_unit_text(*m.dimension) : std::string(); }

// ---- thetaMode ------------------------------------------------------------------------------

struct ThetaData {
    std::size_t modes = 1;          // m = 0 .. modes-1
    double sign = 1.0;              // imag=+ : +1, imag=- : -1
    std::size_t nr = 0, nz = 0;
    double r0 = 0, dr = 1, z0 = 0, dz = 1;  // m
    std::vector<double> v;          // [mode][r][z], SI
    double at(std::size_t l, std::size_t ir, std::size_t iz) const { return v[(l * nr + ir) * nz + iz]; }
};

ThetaData read_theta(const MeshInfo& m, const ComponentInfo& c, std::vector<std::string>& warnings) {
    if (m.axis_labels.size() != 2) throw mesh_error(m, "thetaMode needs 2 axisLabels (r and z)");
    // The mode axis is HDF5's first (slowest) dim in the standard's layout; a Fortran-order
    // thetaMode file would put it last, which no writer seen here does: refuse rather than guess.
    if (m.data_order == "F") throw mesh_error(m, "thetaMode with dataOrder F is not supported");
    const auto hr = static_cast<std::size_t>(std::find(m.axis_labels.begin(), m.axis_labels.end(), "r") - m.axis_labels.begin());
    const auto hz = static_cast<std::size_t>(std::find(m.axis_labels.begin(), m.axis_labels.end(), "z") - m.axis_labels.begin());
    if (hr >= 2 || hz >= 2) throw mesh_error(m, "thetaMode axisLabels [" + join(m.file_labels) + "] are not r and z");
    ThetaData t;
    const std::size_t L = c.shape[0];
    if (L % 2 == 0) throw mesh_error(m, "thetaMode mode axis has even length " + std::to_string(L) + " (expected 2m-1)");
    t.modes = (L + 1) / 2;
    const std::string& gp = m.geometry_parameters;
    if (gp.find("imag=-") != std::string::npos) t.sign = -1.0;
    const auto mpos = gp.find("m=");
    if (mpos != std::string::npos) {
        const long declared = std::strtol(gp.c_str() + mpos + 2, nullptr, 10);
        if (declared > 0 && static_cast<std::size_t>(2 * declared - 1) != L && static_cast<std::size_t>(2 * declared + 1) != L)
            warnings.push_back(m.path + ": geometryParameters '" + gp + "' disagree with the mode axis length " +
                               std::to_string(L) + "; used " + std::to_string(t.modes) + " mode(s) from the data");
    }
    const std::vector<double> pos = position_of(m, c, 2, warnings);
    const double gu = m.grid_unit_si;
    t.nr = c.shape[1 + hr];
    t.nz = c.shape[1 + hz];
    t.dr = m.grid_spacing[hr] * gu;
    t.dz = m.grid_spacing[hz] * gu;
    t.r0 = (m.grid_global_offset[hr] + pos[hr] * m.grid_spacing[hr]) * gu;
    t.z0 = (m.grid_global_offset[hz] + pos[hz] * m.grid_spacing[hz]) * gu;
    t.v.assign(L * t.nr * t.nz, c.constant ? c.value * c.unit_si : 0.0);
    if (!c.constant) {
        std::vector<double> raw(L * c.shape[1] * c.shape[2]);
        h5::File f = h5::open_file(m.file);
        h5::Dataset d = h5::open_dataset(f, c.path, m.file);
        h5::read_hyperslab(d, H5T_NATIVE_DOUBLE, {0, 0, 0}, {1, 1, 1}, {L, c.shape[1], c.shape[2]}, raw.data(), m.file);
        for (std::size_t l = 0; l < L; ++l)
            for (std::size_t a = 0; a < c.shape[1]; ++a)
                for (std::size_t b = 0; b < c.shape[2]; ++b) {
                    const std::size_t ir = hr == 0 ? a : b, iz = hr == 0 ? b : a;
                    t.v[(l * t.nr + ir) * t.nz + iz] = raw[(l * c.shape[1] + a) * c.shape[2] + b] * c.unit_si;
                }
    }
    return t;
}

// The field at radius r, angle theta, axial index iz: modes summed, linear in r; 0 beyond the grid.
double theta_value(const ThetaData& t, double r, double theta, std::size_t iz) {
    const double u = (r - t.r0) / t.dr;
    if (u < -1e-9 || u > static_cast<double>(t.nr - 1) + 1e-9) return 0.0;
    const std::size_t i0 = std::min(static_cast<std::size_t>(std::max(0.0, std::floor(u))), t.nr > 1 ? t.nr - 2 : 0);
    const double w = t.nr > 1 ? std::clamp(u - static_cast<double>(i0), 0.0, 1.0) : 0.0;
    auto radial = [&](std::size_t l) {
        return t.nr > 1 ? (1 - w) * t.at(l, i0, iz) + w * t.at(l, i0 + 1, iz) : t.at(l, 0, iz);
    };
    double sum = radial(0);
    for (std::size_t mm = 1; mm < t.modes; ++mm) {
        const double a = static_cast<double>(mm) * theta;
        sum += radial(2 * mm - 1) * std::cos(a) + t.sign * radial(2 * mm) * std::sin(a);
    }
    return sum;
}

Grid3 theta_grid(const ThetaData& t, const MeshRequest& r) {
    const double rmax = t.r0 + static_cast<double>(t.nr - 1) * t.dr;
    const std::size_t n = r.theta_samples > 1 ? static_cast<std::size_t>(r.theta_samples) : 2 * t.nr - 1;
    Grid3 g;
    const double h = n > 1 ? 2 * rmax / static_cast<double>(n - 1) : 1.0;
    g.dims = {n, r.theta_output == "volume" ? n : 1, t.nz};
    g.spacing = {h > 0 ? h : 1.0, h > 0 ? h : 1.0, t.dz};
    g.origin = {n > 1 ? -rmax : 0.0, r.theta_output == "volume" && n > 1 ? -rmax : 0.0, t.z0};
    return g;
}

void check_theta_request(const MeshRequest& r, const MeshInfo& m) {
    if (r.offset != Int3{0, 0, 0} || r.count != Int3{0, 0, 0} || r.stride != Int3{1, 1, 1})
        throw UserError(ErrorCode::BadParameter,
                        m.name + " is a thetaMode mesh: offset/count/stride do not apply (set theta_samples for the "
                                 "resolution)",
                        ErrorContext{{}, {}, "offset", m.file.string(), {}});
}

// The lattice of a slab of a cartesian component: spacing times stride, origin at the slab's first
// sample (staggering `position` included); axes the mesh lacks (2D) get one sample at the
// smallest spacing.
Grid3 cartesian_grid(const MeshInfo& m, const AxisMap& am, const Slab& s, const std::vector<double>& pos) {
    const std::size_t rank = am.axis_of_dim.size();
    Grid3 g;
    g.dims = s.count;
    double smallest = 0;
    for (std::size_t h = 0; h < rank; ++h) {
        const auto a = static_cast<std::size_t>(am.axis_of_dim[h]);
        const double d = m.grid_spacing[h] * m.grid_unit_si;
        if (!(d > 0) || !std::isfinite(d)) throw mesh_error(m, "gridSpacing " + numbers_text(m.grid_spacing) + " is not positive");
        g.spacing[a] = d * static_cast<double>(s.stride[a]);
        g.origin[a] = (m.grid_global_offset[h] + pos[h] * m.grid_spacing[h]) * m.grid_unit_si +
                      static_cast<double>(s.offset[a]) * d;
        smallest = smallest == 0 ? d : std::min(smallest, d);
    }
    for (std::size_t a = 0; a < 3; ++a)
        if (std::find(am.axis_of_dim.begin(), am.axis_of_dim.end(), static_cast<int>(a)) == am.axis_of_dim.end())
            g.spacing[a] = smallest > 0 ? smallest : 1.0;
    return g;
}

}  // namespace

std::optional<Grid3> mesh_component_grid(const MeshInfo& m, const std::string& component, const MeshRequest& r) {
    if (m.geometry != "cartesian") return std::nullopt;
    const ComponentInfo& c = component_of(m, component);
    const AxisMap am = cartesian_axes(m, c);
    std::vector<std::string> warnings;
    return cartesian_grid(m, am, plan(am.dims, r), position_of(m, c, am.axis_of_dim.size(), warnings));
}

ScalarField3D read_mesh_component(const MeshInfo& m, const std::string& component, const MeshRequest& r,
                                  std::vector<std::string>& warnings) {
    h5::Silence silence;
    const ComponentInfo& c = component_of(m, component);
    const std::string name = m.scalar ? m.name : m.name + "_" + c.name;
    if (m.geometry == "thetaMode") {
        check_theta_request(r, m);
        const ThetaData t = read_theta(m, c, warnings);
        const Grid3 g = theta_grid(t, r);
        check_size(g.size(), false, r, m.name, m.file);
        std::vector<double> v(g.size());
        for (std::size_t i = 0; i < g.dims[0]; ++i) {
            if (r.check_cancelled) r.check_cancelled();
            for (std::size_t j = 0; j < g.dims[1]; ++j) {
                const double x = g.origin[0] + static_cast<double>(i) * g.spacing[0];
                const double y = g.origin[1] + static_cast<double>(j) * g.spacing[1];
                const double rad = std::hypot(x, y), th = std::atan2(y, x);
                for (std::size_t k = 0; k < g.dims[2]; ++k) v[g.index(i, j, k)] = theta_value(t, rad, th, k);
            }
        }
        ScalarField3D field(g, std::move(v), name, unit_of(m));
        FieldMetadata meta = metadata_of(m, c, c.position);
        meta.attributes["openpmd.geometry"] = "thetaMode (" + std::to_string(t.modes) + " modes) reconstructed as " +
                                              (r.theta_output == "volume" ? "a volume" : "the x-z slice at y = 0");
        field.set_metadata(std::move(meta));
        return field;
    }
    if (m.geometry != "cartesian")
        throw mesh_error(m, "geometry '" + m.geometry + "' is not supported (cartesian and thetaMode are)");
    const AxisMap am = cartesian_axes(m, c);
    const Slab s = plan(am.dims, r);
    const bool f32 = want_float32(c, r);
    const std::size_t n = s.count[0] * s.count[1] * s.count[2];
    check_size(n, f32, r, m.name, m.file);
    const std::vector<double> pos = position_of(m, c, am.axis_of_dim.size(), warnings);
    const Grid3 g = cartesian_grid(m, am, s, pos);
    if (r.progress) r.progress(0.1);
    SampleBuffer samples;
    if (f32) {
        // Read as stored, then scale; only if unitSI pushes a value past float32 read again as
        // float64 (Smilei's E has unitSI 4e12 on float32 data: fine; a careless writer's not).
        ComponentInfo raw = c;
        raw.unit_si = 1.0;
        auto v = read_box<float>(m, raw, am, s, r);
        float peak = 0.f;
        for (float x : v)
            if (std::isfinite(x)) peak = std::max(peak, std::abs(x));
        if (static_cast<double>(peak) * std::abs(c.unit_si) < FLT_MAX) {
            if (c.unit_si != 1.0)
                for (auto& x : v) x = static_cast<float>(static_cast<double>(x) * c.unit_si);
            samples = std::move(v);
        } else {
            warnings.push_back(c.path + ": values times unitSI exceed float32; read as float64");
            check_size(n, false, r, m.name, m.file);
            samples = read_box<double>(m, c, am, s, r);
        }
    } else {
        samples = read_box<double>(m, c, am, s, r);
    }
    ScalarField3D field(g, std::move(samples), name, unit_of(m));
    field.set_metadata(metadata_of(m, c, pos));
    return field;
}

VectorField3D read_mesh_vector(const MeshInfo& m, const MeshRequest& r, std::vector<std::string>& warnings) {
    if (m.scalar)
        throw UserError(ErrorCode::BadParameter, "record " + m.name + " is a scalar record, not a vector",
                        ErrorContext{{}, {}, "record", m.file.string(), {}});
    const bool theta = m.geometry == "thetaMode";
    const std::array<std::string, 3> names = theta ? std::array<std::string, 3>{"r", "t", "z"}
                                                   : std::array<std::string, 3>{"x", "y", "z"};
    std::array<std::optional<ScalarField3D>, 3> parts;
    const ScalarField3D* first = nullptr;
    for (std::size_t a = 0; a < 3; ++a)
        if (m.find(names[a])) {
            parts[a] = read_mesh_component(m, names[a], r, warnings);
            if (!first) first = &*parts[a];
        }
    if (!first) throw mesh_error(m, "has none of the components " + names[0] + ", " + names[1] + ", " + names[2]);
    const Grid3 g = first->grid();
    bool f32 = true;
    for (const auto& p : parts) {
        if (!p) continue;
        if (p->grid().dims != g.dims) throw mesh_error(m, "components differ in shape");
        f32 = f32 && p->precision() == Precision::Float32;
    }
    std::array<std::vector<double>, 3> v;
    for (std::size_t a = 0; a < 3; ++a) {
        v[a].assign(g.size(), 0.0);
        if (!parts[a]) {
            warnings.push_back(m.path + ": no component " + names[a] + "; filled with 0");
            continue;
        }
        for (std::size_t i = 0; i < g.size(); ++i) v[a][i] = parts[a]->value(i);
    }
    if (theta) {  // (r, t, z) at angle atan2(y, x) -> (x, y, z)
        for (std::size_t i = 0; i < g.dims[0]; ++i)
            for (std::size_t j = 0; j < g.dims[1]; ++j) {
                const double x = g.origin[0] + static_cast<double>(i) * g.spacing[0];
                const double y = g.origin[1] + static_cast<double>(j) * g.spacing[1];
                const double th = std::atan2(y, x), cs = std::cos(th), sn = std::sin(th);
                for (std::size_t k = 0; k < g.dims[2]; ++k) {
                    const std::size_t q = g.index(i, j, k);
                    const double er = v[0][q], et = v[1][q];
                    v[0][q] = er * cs - et * sn;
                    v[1][q] = er * sn + et * cs;
                }
            }
    }
    std::array<SampleBuffer, 3> comps;
    for (std::size_t a = 0; a < 3; ++a) {
        if (f32)
            comps[a] = std::vector<float>(v[a].begin(), v[a].end());
        else
            comps[a] = std::move(v[a]);
    }
    VectorField3D field(g, std::move(comps), m.name, unit_of(m));
    FieldMetadata meta = first->metadata();
    meta.attributes["openpmd.component"] = "";
    field.set_metadata(std::move(meta));
    return field;
}

}  // namespace pf::opmd
