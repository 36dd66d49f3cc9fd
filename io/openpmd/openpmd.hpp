// openPMD series read natively with the HDF5 C API (there is no openPMD-api Debian package):
// opening a series (a file, a folder, or a fileBased pattern like data%T.h5), its iterations,
// mesh records and particle species, reading meshes into our canonical fields and species into
// pf::Particles, and writing an openPMD 1.1.0 file. Checklist followed: shared/docs/openpmd.md.
//
// Canonical axis order: fields are (x, y, z), axis 0 = x, C order (core/data_types.hpp).
// axisLabels are resolved against the HDF5 dims (reversed first when dataOrder = "F"), each label
// x/y/z goes to its axis, a missing axis gets size 1 (2D meshes). The file's labels and order
// are kept in the field's metadata ("openpmd.axisLabels", "openpmd.dataOrder"). Values are
// multiplied by unitSI; spacing and origin by gridUnitSI; the staggering `position` is part of
// the origin (origin = (gridGlobalOffset + position * gridSpacing) * gridUnitSI), so sample
// (i,j,k) sits where the file says it does.
//
// Deviations a real writer makes are accepted with a warning saying what was assumed
// (missing meshesPath group, strings without NUL, missing dataOrder/unitSI/timeUnitSI ...);
// what cannot be read safely (unknown major version, missing required attributes, inconsistent
// shapes) is a UserError naming the file. This header needs no HDF5 include.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/data_types.hpp"

namespace pf::opmd {

namespace fs = std::filesystem;

// Where an iteration's data sit: a file and its iteration group ("/data/544").
struct Location {
    fs::path file;
    std::string group;
};

struct Iteration {
    std::uint64_t number = 0;
    double time = std::numeric_limits<double>::quiet_NaN();     // as stored
    double time_unit_si = std::numeric_limits<double>::quiet_NaN();
    double time_si = std::numeric_limits<double>::quiet_NaN();  // s; NaN when the file has no time
    std::vector<Location> locations;                            // one per file holding it
};

// The root attributes of one file of the series.
struct FileHeader {
    fs::path file;
    std::string version;           // "1.0.0", "1.1.0"
    std::string extension;         // "0", "1 (ED-PIC)" or the 2.0 string form
    std::string base_path;         // "/data/%T/"
    std::optional<std::string> meshes_path;
    std::optional<std::string> particles_path;
    std::string encoding;          // fileBased | groupBased | variableBased
    std::string format;            // iterationFormat
    std::string software;
    bool ed_pic = false;
};

struct Series {
    std::string source;  // what was opened, as given
    std::vector<FileHeader> files;
    std::vector<Iteration> iterations;  // sorted by number
    std::vector<std::string> warnings;

    const FileHeader* header(const fs::path& file) const;
};

// Opens a series: an openPMD HDF5 file; a folder (every openPMD .h5/.hdf5 file in it, iterations
// merged by number so that e.g. Smilei's Fields and TrackParticles files form one series); or a
// pattern with %T in the file name (fileBased; zero-padded numbers match). Throws UserError
// (FileNotFound, BadFile) naming the file.
Series open_series(const fs::path& source);

enum class SelectBy { Iteration, Index, Time };
// The iteration chosen by number, by index (negative counts from the end) or nearest in time (s).
// Throws UserError(BadParameter) listing what exists.
const Iteration& select_iteration(const Series& series, SelectBy by, std::int64_t number, std::int64_t index,
                                  double time_s);

// One component of a record: a dataset, or a constant (group with `value` and `shape`).
struct ComponentInfo {
    std::string name;  // "x", "y", "z", "r", "t" or "" for a scalar record
    std::string path;  // HDF5 path of the dataset or constant group
    bool constant = false;
    double value = 0.0;               // constant components
    std::vector<std::uint64_t> shape; // HDF5 dims (C order), constants' shape reordered the same way
    double unit_si = 1.0;
    std::vector<double> position;     // in HDF5 dim order (spatial dims only)
    std::string dtype;                // "float32", ... or "constant"
    std::size_t bytes = 0;            // per sample in the file; 0 for constants
};

struct MeshInfo {
    std::string name;
    fs::path file;
    std::string path;  // HDF5 path of the record
    bool scalar = true;
    std::vector<ComponentInfo> components;
    std::string geometry = "cartesian";
    std::string geometry_parameters;
    std::string data_order = "C";
    std::vector<std::string> axis_labels;   // in HDF5 dim order (reversed from the file when F)
    std::vector<std::string> file_labels;   // as the file lists them
    std::vector<double> grid_spacing;       // HDF5 dim order, file units
    std::vector<double> grid_global_offset; // HDF5 dim order, file units
    double grid_unit_si = 1.0;
    std::optional<UnitDimension> dimension;

    const ComponentInfo* find(const std::string& component) const;
};

// The mesh records of an iteration (all its locations). Warnings are appended.
std::vector<MeshInfo> list_meshes(const Series& series, const Iteration& it, std::vector<std::string>& warnings);

struct SpeciesInfo {
    std::string name;
    fs::path file;
    std::string path;
    std::uint64_t count = 0;
    std::vector<std::string> records;
    bool has_patches = false;
};
std::vector<SpeciesInfo> list_species(const Series& series, const Iteration& it, std::vector<std::string>& warnings);

// What part of a mesh to read, in canonical (x, y, z) order.
struct MeshRequest {
    Int3 offset{0, 0, 0};
    Int3 count{0, 0, 0};  // 0 = to the end
    Int3 stride{1, 1, 1};
    std::string precision = "auto";  // auto | float32 | float64
    double max_bytes = 8e9;
    // thetaMode only: output = "slice" (the x-z plane through the axis, y = 0) or "volume";
    // samples = points across the diameter (0 = 2 * Nr - 1, the radial spacing).
    std::string theta_output = "slice";
    std::int64_t theta_samples = 0;
    std::function<void(double)> progress;
    std::function<void()> check_cancelled;
    std::uint64_t* bytes_read = nullptr;  // when set, the bytes of samples read are added to it
};

// The grid read_mesh_component would give, from the metadata alone; nullopt for thetaMode (its
// grid depends on the modes' data) and for what it would refuse.
std::optional<Grid3> mesh_component_grid(const MeshInfo& mesh, const std::string& component, const MeshRequest& request);

// Reads one component as a scalar field in SI (unitSI applied; dimension and metadata set).
ScalarField3D read_mesh_component(const MeshInfo& mesh, const std::string& component, const MeshRequest& request,
                                  std::vector<std::string>& warnings);
// Reads a vector record (x, y, z; or r, t, z of thetaMode turned Cartesian) as a vector field.
VectorField3D read_mesh_vector(const MeshInfo& mesh, const MeshRequest& request, std::vector<std::string>& warnings);

// Which particles to read. Selections combine: stride first, then the random subset, then box
// and momentum ranges. The box uses particle patches, when present, to read only the patches it
// touches.
struct ParticleRequest {
    std::uint64_t stride = 1;
    std::int64_t random_count = 0;  // 0 = no random subset
    std::uint64_t seed = 0;
    bool use_box = false;
    Vec3 box_min{}, box_max{};      // m
    bool use_momentum = false;
    Vec3 momentum_min{}, momentum_max{};  // kg m/s, per real particle
    double max_bytes = 8e9;
};

struct ParticleRead {
    Particles particles;
    std::uint64_t total = 0;       // particles in the species
    std::uint64_t considered = 0;  // particles whose records were read
};
ParticleRead read_particles(const Series& series, const SpeciesInfo& species, const ParticleRequest& request,
                            std::vector<std::string>& warnings);

// `plasmaflow inspect`: the series in openPMD terms (files, iterations with times, meshes with
// shape, geometry, axis labels, spacing, unit; species with counts and records; warnings).
std::string inspect_text(const fs::path& source);

// A field to write: a scalar record (scalar) or a vector record (vector) named `name`.
struct WriteRecord {
    std::string name;
    std::shared_ptr<const ScalarField3D> scalar;
    std::shared_ptr<const VectorField3D> vector;
};
// Writes one iteration as an openPMD 1.1.0 file to `path` (errors name `shown`); groupBased, or
// fileBased when `file_pattern` (the name with %T) is given. Records without a dimension get
// unitDimension zero and a warning. A non-empty `provenance` record becomes the root attribute
// plasmaflow_provenance (an extra attribute: the file stays valid openPMD).
void write_series_file(const fs::path& path, const fs::path& shown, const std::string& file_pattern,
                       std::uint64_t iteration, double time_s, const std::vector<WriteRecord>& records,
                       std::vector<std::string>& warnings, const std::string& provenance = {});

}  // namespace pf::opmd
