// An openPMD 1.1.0 file of one iteration: our fields as cartesian mesh records, dataOrder C,
// axisLabels (x, y, z), SI throughout (unitSI = gridUnitSI = timeUnitSI = 1), unitDimension from
// the field's dimension. Strings are fixed-length ASCII (the HDF5 convention of the standard).
#include <chrono>
#include <ctime>

#include "io/hdf5/hdf5_file.hpp"
#include "core/version.hpp"
#include "io/openpmd/openpmd.hpp"
#include "io/provenance/provenance_io.hpp"

namespace pf::opmd {

namespace {

std::string now_text() {
    const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[40];
    std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S +0000", &tm);
    return buf;
}

void mesh_attributes(hid_t obj, const Grid3& g, const std::optional<UnitDimension>& dim, const fs::path& file) {
    h5::write_fixed_string_attribute(obj, "geometry", "cartesian", file);
    h5::write_fixed_string_attribute(obj, "dataOrder", "C", file);
    h5::write_string_array_attribute(obj, "axisLabels", {"x", "y", "z"}, file);
    h5::write_double_array_attribute(obj, "gridSpacing", {g.spacing[0], g.spacing[1], g.spacing[2]}, file);
    h5::write_double_array_attribute(obj, "gridGlobalOffset", {g.origin[0], g.origin[1], g.origin[2]}, file);
    h5::write_double_attribute(obj, "gridUnitSI", 1.0, file);
    const UnitDimension d = dim.value_or(UnitDimension{});
    h5::write_double_array_attribute(obj, "unitDimension", {d.exponents.begin(), d.exponents.end()}, file);
    h5::write_double_attribute(obj, "timeOffset", 0.0, file);
    h5::write_fixed_string_attribute(obj, "fieldSmoothing", "none", file);
}

void component_attributes(hid_t obj, const fs::path& file) {
    h5::write_double_attribute(obj, "unitSI", 1.0, file);
    h5::write_double_array_attribute(obj, "position", {0.0, 0.0, 0.0}, file);
}

void write_samples(hid_t loc, const std::string& path, const Grid3& g, const SampleBuffer& b, const fs::path& file) {
    const std::vector<hsize_t> shape{g.dims[0], g.dims[1], g.dims[2]};
    std::visit(
        [&](const auto& v) {
            using T = typename std::decay_t<decltype(v)>::value_type;
            const bool f32 = std::is_same_v<T, float>;
            h5::Dataset d = h5::create_dataset(loc, path, f32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE, shape, 0, file);
            h5::write_all(d, f32 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE, v.data(), path, file);
            component_attributes(d, file);
        },
        b);
}

}  // namespace

void write_series_file(const fs::path& path, const fs::path& shown, const std::string& file_pattern,
                       std::uint64_t iteration, double time_s, const std::vector<WriteRecord>& records,
                       std::vector<std::string>& warnings, const std::string& provenance) {
    h5::Silence silence;
    h5::File f = h5::create_file(path, shown);
    h5::write_fixed_string_attribute(f, "openPMD", "1.1.0", shown);
    h5::write_uint32_attribute(f, "openPMDextension", 0, shown);
    h5::write_fixed_string_attribute(f, "basePath", "/data/%T/", shown);
    h5::write_fixed_string_attribute(f, "meshesPath", "meshes/", shown);
    const bool file_based = !file_pattern.empty();
    h5::write_fixed_string_attribute(f, "iterationEncoding", file_based ? "fileBased" : "groupBased", shown);
    h5::write_fixed_string_attribute(f, "iterationFormat", file_based ? file_pattern : "/data/%T/", shown);
    h5::write_fixed_string_attribute(f, "software", "plasmaflow", shown);
    h5::write_fixed_string_attribute(f, "softwareVersion", plasmaflow_version(), shown);
    kernels::write_hdf5_provenance(f, provenance, shown);
    h5::write_fixed_string_attribute(f, "date", now_text(), shown);
    const std::string it = "/data/" + std::to_string(iteration);
    h5::PropList lcpl(H5Pcreate(H5P_LINK_CREATE));
    H5Pset_create_intermediate_group(lcpl, 1);
    const std::string meshes = it + "/meshes";
    h5::Group mg(H5Gcreate2(f, meshes.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT));
    if (!mg.valid()) throw h5::file_error(ErrorCode::WriteFailed, h5::failure("cannot create " + meshes), shown);
    h5::Group ig(H5Gopen2(f, it.c_str(), H5P_DEFAULT));
    h5::write_double_attribute(ig, "time", time_s, shown);
    h5::write_double_attribute(ig, "dt", 1.0, shown);
    h5::write_double_attribute(ig, "timeUnitSI", 1.0, shown);
    // ED-PIC is not claimed (openPMDextension 0): these fields are derived, not a PIC state.
    for (const auto& r : records) {
        const std::string path_in = meshes + "/" + r.name;
        // The dimension the field carries, else the one its unit text names, else unknown.
        auto dimension_of = [&](const auto& field) {
            auto d = field.dimension() ? field.dimension() : dimension_from_unit(field.unit());
            if (!d)
                warnings.push_back("record " + r.name + " (unit '" + field.unit() +
                                   "') has no known physical dimension: unitDimension written as 0");
            return d;
        };
        if (r.scalar) {
            const auto dim = dimension_of(*r.scalar);
            write_samples(f, path_in, r.scalar->grid(), r.scalar->samples(), shown);
            h5::Dataset d(H5Dopen2(f, path_in.c_str(), H5P_DEFAULT));
            mesh_attributes(d, r.scalar->grid(), dim, shown);
        } else if (r.vector) {
            const auto dim = dimension_of(*r.vector);
            h5::Group g(H5Gcreate2(f, path_in.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT));
            if (!g.valid()) throw h5::file_error(ErrorCode::WriteFailed, h5::failure("cannot create " + path_in), shown);
            mesh_attributes(g, r.vector->grid(), dim, shown);
            const char* names[3] = {"x", "y", "z"};
            for (int c = 0; c < 3; ++c)
                write_samples(g, names[c], r.vector->grid(), r.vector->component(c), shown);
        }
    }
    ig.reset();
    mg.reset();
    h5::close_written(f, shown);
}

}  // namespace pf::opmd
