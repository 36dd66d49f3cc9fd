// Small openPMD files written here for the reader tests (independent of WriteOpenPMD): root and
// iteration attributes, mesh records of every layout case (C and F order, 2D, staggering, thetaMode,
// constant components), iteration series and particle species; plus running the reader nodes on them.
#pragma once

#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/hdf5/hdf5_file.hpp"
#include "tests/support/node_harness.hpp"

namespace pf::test::openpmd_files {

namespace fs = std::filesystem;

// ---- a tiny openPMD writer for the tests (independent of WriteOpenPMD) ----------------------

struct MeshSpec {
    std::string name = "rho";
    std::string order = "C";
    std::vector<std::string> labels{"x", "y", "z"};  // as the file lists them
    std::vector<hsize_t> dims{4, 3, 5};              // HDF5 dims
    std::vector<double> spacing{1, 2, 3}, offset{10, 20, 30}, position{0.5, 0, 0};
    double grid_unit = 1e-6, unit_si = 2.0;
    std::vector<double> dimension{-3, 0, 1, 1, 0, 0, 0};
};

inline void root_attributes(hid_t f, const std::string& version = "1.1.0", const std::string& encoding = "groupBased",
                     const std::string& meshes = "meshes/", const std::string& particles = "particles/") {
    h5::write_fixed_string_attribute(f, "openPMD", version, "t");
    h5::write_uint32_attribute(f, "openPMDextension", 0, "t");
    h5::write_fixed_string_attribute(f, "basePath", "/data/%T/", "t");
    if (!meshes.empty()) h5::write_fixed_string_attribute(f, "meshesPath", meshes, "t");
    if (!particles.empty()) h5::write_fixed_string_attribute(f, "particlesPath", particles, "t");
    h5::write_fixed_string_attribute(f, "iterationEncoding", encoding, "t");
    h5::write_fixed_string_attribute(f, "iterationFormat", encoding == "groupBased" ? "/data/%T/" : "data%T.h5", "t");
}

inline hid_t make_group(hid_t f, const std::string& path) {
    h5::Silence silence;
    h5::PropList lcpl(H5Pcreate(H5P_LINK_CREATE));
    H5Pset_create_intermediate_group(lcpl, 1);
    if (H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0) return H5Gopen2(f, path.c_str(), H5P_DEFAULT);
    return H5Gcreate2(f, path.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
}

inline void iteration_group(hid_t f, const std::string& name, double time) {
    h5::Group g(make_group(f, "/data/" + name));
    h5::write_double_attribute(g, "time", time, "t");
    h5::write_double_attribute(g, "dt", 1.0, "t");
    h5::write_double_attribute(g, "timeUnitSI", 1e-15, "t");
}

inline void mesh_attrs(hid_t o, const MeshSpec& m) {
    h5::write_fixed_string_attribute(o, "geometry", "cartesian", "t");
    h5::write_fixed_string_attribute(o, "dataOrder", m.order, "t");
    h5::write_string_array_attribute(o, "axisLabels", m.labels, "t");
    h5::write_double_array_attribute(o, "gridSpacing", m.spacing, "t");
    h5::write_double_array_attribute(o, "gridGlobalOffset", m.offset, "t");
    h5::write_double_attribute(o, "gridUnitSI", m.grid_unit, "t");
    h5::write_double_array_attribute(o, "unitDimension", m.dimension, "t");
}

// A scalar dataset at `path` with values value(index in HDF5 order).
inline void dataset(hid_t f, const std::string& path, const std::vector<hsize_t>& dims, const std::vector<double>& v) {
    h5::Dataset d = h5::create_dataset(f, path, H5T_IEEE_F64LE, dims, 0, "t");
    h5::write_all(d, H5T_NATIVE_DOUBLE, v.data(), path, "t");
}

// f(x, y, z) of canonical indices, stored following the labels' HDF5 dim order.
inline double fxyz(std::size_t x, std::size_t y, std::size_t z) { return 100.0 * x + 10.0 * y + z; }

inline std::vector<double> fill(const MeshSpec& m) {
    std::vector<std::string> h = m.labels;  // labels in HDF5 dim order
    if (m.order == "F") std::reverse(h.begin(), h.end());
    std::vector<double> v;
    const auto n = m.dims.size();
    std::vector<std::size_t> idx(n, 0);
    std::size_t total = 1;
    for (auto d : m.dims) total *= d;
    for (std::size_t q = 0; q < total; ++q) {
        std::size_t rem = q;
        for (std::size_t a = n; a-- > 0;) {
            idx[a] = rem % m.dims[a];
            rem /= m.dims[a];
        }
        std::size_t c[3] = {0, 0, 0};
        for (std::size_t a = 0; a < std::min(n, h.size()); ++a) c[h[a][0] - 'x'] = idx[a];
        v.push_back(fxyz(c[0], c[1], c[2]));
    }
    return v;
}

inline void write_scalar_mesh(hid_t f, const std::string& it, const MeshSpec& m) {
    const std::string path = "/data/" + it + "/meshes/" + m.name;
    h5::Group g(make_group(f, "/data/" + it + "/meshes"));
    dataset(f, path, m.dims, fill(m));
    h5::Dataset d(H5Dopen2(f, path.c_str(), H5P_DEFAULT));
    mesh_attrs(d, m);
    h5::write_double_attribute(d, "unitSI", m.unit_si, "t");
    h5::write_double_array_attribute(d, "position", m.position, "t");
}

inline fs::path mesh_file(const TempDir& dir, const MeshSpec& m, const std::string& version = "1.1.0") {
    const fs::path p = dir / ("mesh_" + m.order + std::to_string(m.dims.size()) + ".h5");
    h5::File f = h5::create_file(p);
    root_attributes(f, version);
    iteration_group(f, "100", 5.0);
    write_scalar_mesh(f, "100", m);
    return p;
}

inline NodeRun read_mesh(const fs::path& file, std::map<std::string, Value> params = {}) {
    params["file"] = file.string();
    return run_node("ReadOpenPMDMesh", {}, params);
}

inline void expect_canonical(const ScalarField3D& f, const MeshSpec& m, Dims3 dims) {
    ASSERT_EQ(f.grid().dims, dims);
    for (std::size_t i = 0; i < dims[0]; ++i)
        for (std::size_t j = 0; j < dims[1]; ++j)
            for (std::size_t k = 0; k < dims[2]; ++k) ASSERT_EQ(f.value(i, j, k), m.unit_si * fxyz(i, j, k));
}

// A vector record E with x constant, y and z datasets.
inline fs::path vector_file(const TempDir& dir) {
    const fs::path p = dir / "vector.h5";
    h5::File f = h5::create_file(p);
    root_attributes(f);
    iteration_group(f, "1", 0.0);
    MeshSpec m;
    m.dimension = {1, 1, -3, -1, 0, 0, 0};
    h5::Group e(make_group(f, "/data/1/meshes/E"));
    mesh_attrs(e, m);
    {
        h5::Group x(make_group(f, "/data/1/meshes/E/x"));
        h5::write_double_attribute(x, "value", 7.0, "t");
        h5::write_uint64_array_attribute(x, "shape", {4, 3, 5}, "t");
        h5::write_double_attribute(x, "unitSI", 3.0, "t");
        h5::write_double_array_attribute(x, "position", {0.5, 0, 0}, "t");
    }
    for (const char* c : {"y", "z"}) {
        const std::string path = std::string("/data/1/meshes/E/") + c;
        dataset(f, path, m.dims, fill(m));
        h5::Dataset d(H5Dopen2(f, path.c_str(), H5P_DEFAULT));
        h5::write_double_attribute(d, "unitSI", 1.0, "t");
        h5::write_double_array_attribute(d, "position", {0.5, 0, 0}, "t");
    }
    return p;
}

// Three iterations, group based, the middle one zero-padded.
inline fs::path series_file(const TempDir& dir) {
    const fs::path p = dir / "series.h5";
    h5::File f = h5::create_file(p);
    root_attributes(f);
    MeshSpec m;
    const char* names[3] = {"100", "0000000200", "300"};
    for (int i = 0; i < 3; ++i) {
        iteration_group(f, names[i], 10.0 * (i + 1));
        m.unit_si = i + 1;
        write_scalar_mesh(f, names[i], m);
    }
    return p;
}

// A thetaMode file: scalar record rho [3 modes, r, z] with Re0 = 1, Re1 = 2, Im1 = 3, and a vector
// record E (one mode) with E_r = 1, E_t = 0, E_z = 5.
inline fs::path theta_file(const TempDir& dir, const std::string& imag) {
    const fs::path p = dir / ("theta" + imag + ".h5");
    h5::File f = h5::create_file(p);
    root_attributes(f);
    iteration_group(f, "1", 0);
    auto attrs = [&](hid_t o) {
        h5::write_fixed_string_attribute(o, "geometry", "thetaMode", "t");
        h5::write_fixed_string_attribute(o, "geometryParameters", "m=2;imag=" + imag, "t");
        h5::write_fixed_string_attribute(o, "dataOrder", "C", "t");
        h5::write_string_array_attribute(o, "axisLabels", {"r", "z"}, "t");
        h5::write_double_array_attribute(o, "gridSpacing", {1, 2}, "t");
        h5::write_double_array_attribute(o, "gridGlobalOffset", {0, 0}, "t");
        h5::write_double_attribute(o, "gridUnitSI", 1e-6, "t");
        h5::write_double_array_attribute(o, "unitDimension", {-3, 0, 1, 1, 0, 0, 0}, "t");
    };
    std::vector<double> v;
    for (double mode : {1.0, 2.0, 3.0}) v.insert(v.end(), 20, mode);
    h5::Group g(make_group(f, "/data/1/meshes"));
    dataset(f, "/data/1/meshes/rho", {3, 5, 4}, v);
    {
        h5::Dataset d(H5Dopen2(f, "/data/1/meshes/rho", H5P_DEFAULT));
        attrs(d);
        h5::write_double_attribute(d, "unitSI", 1.0, "t");
        h5::write_double_array_attribute(d, "position", {0, 0}, "t");
    }
    h5::Group e(make_group(f, "/data/1/meshes/E"));
    attrs(e);
    for (auto [c, value] : {std::pair{"r", 1.0}, std::pair{"t", 0.0}, std::pair{"z", 5.0}}) {
        const std::string path = std::string("/data/1/meshes/E/") + c;
        dataset(f, path, {1, 5, 4}, std::vector<double>(20, value));
        h5::Dataset d(H5Dopen2(f, path.c_str(), H5P_DEFAULT));
        h5::write_double_attribute(d, "unitSI", 1.0, "t");
        h5::write_double_array_attribute(d, "position", {0, 0}, "t");
    }
    return p;
}

// ---- particles ------------------------------------------------------------------------------

inline fs::path particle_file(const TempDir& dir, bool with_offset, bool patches, std::size_t n = 100) {
    const fs::path p = dir / (std::string("particles") + (with_offset ? "_off" : "") + (patches ? "_p" : "") + ".h5");
    h5::File f = h5::create_file(p);
    root_attributes(f, "1.1.0", "groupBased", "", "particles/");
    iteration_group(f, "5", 0);
    const std::string sp = "/data/5/particles/e";
    std::vector<double> x(n), y(n, 0.5), px(n), w(n);
    for (std::size_t i = 0; i < n; ++i) {
        x[i] = static_cast<double>(i);
        px[i] = static_cast<double>(i) * 2.0;  // per macroparticle (macroWeighted 1)
        w[i] = 2.0;
    }
    for (const char* c : {"x", "y", "z"}) {
        dataset(f, sp + "/position/" + c, {n}, c[0] == 'x' ? x : y);
        h5::Dataset d(H5Dopen2(f, (sp + "/position/" + c).c_str(), H5P_DEFAULT));
        h5::write_double_attribute(d, "unitSI", 1e-6, "t");
        if (with_offset) {
            h5::Group g(make_group(f, sp + "/positionOffset/" + c));
            h5::write_double_attribute(g, "value", 1000.0, "t");
            h5::write_uint64_array_attribute(g, "shape", {n}, "t");
            h5::write_double_attribute(g, "unitSI", 1e-9, "t");
        }
        dataset(f, sp + "/momentum/" + c, {n}, c[0] == 'x' ? px : std::vector<double>(n, 0.0));
    }
    {
        h5::Group m(make_group(f, sp + "/momentum"));
        h5::write_double_attribute(m, "macroWeighted", 1, "t");
        h5::write_double_attribute(m, "weightingPower", 1, "t");
    }
    dataset(f, sp + "/weighting", {n}, w);
    h5::Group q(make_group(f, sp + "/charge"));
    h5::write_double_attribute(q, "value", -1.0, "t");
    h5::write_uint64_array_attribute(q, "shape", {n}, "t");
    h5::write_double_attribute(q, "unitSI", 1.602e-19, "t");
    if (patches) {  // two patches: [0, 50) and [50, 100) along x
        dataset(f, sp + "/particlePatches/numParticles", {2}, {50, 50});
        dataset(f, sp + "/particlePatches/numParticlesOffset", {2}, {0, 50});
        dataset(f, sp + "/particlePatches/offset/x", {2}, {0, 50e-6});
        dataset(f, sp + "/particlePatches/extent/x", {2}, {50e-6, 50e-6});
    }
    return p;
}

inline NodeRun read_particles(const fs::path& p, std::map<std::string, Value> params = {}) {
    params["file"] = p.string();
    return run_node("ReadOpenPMDParticles", {}, params);
}


}  // namespace pf::test::openpmd_files
