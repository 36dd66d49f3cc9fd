#include "io/hdf5/hdf5_file.hpp"

#include <algorithm>
#include <functional>
#include <system_error>

#include "io/hdf5/hdf5_error_text.hpp"
#include "io/hdf5/hdf5_isolated.hpp"

namespace pf::h5 {

namespace fs = std::filesystem;

Silence::Silence() {
    saved_ = H5Eget_auto2(H5E_DEFAULT, &func_, &data_) >= 0;
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

Silence::~Silence() {
    if (saved_) H5Eset_auto2(H5E_DEFAULT, func_, data_);
}

namespace {

UserError write_error(const std::string& what, const fs::path& file) {
    return file_error(ErrorCode::WriteFailed, failure(what), file);
}

// Opens an attribute that exists; nullopt when it does not.
std::optional<Attribute> open_attribute(hid_t obj, const std::string& name) {
    if (!has_attribute(obj, name)) return std::nullopt;
    Attribute a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
    if (!a.valid()) return std::nullopt;
    return a;
}

hssize_t attribute_points(hid_t attr) {
    Dataspace s(H5Aget_space(attr));
    return s.valid() ? H5Sget_simple_extent_npoints(s) : -1;
}

// Reads `n` numbers of a numeric attribute as double.
std::optional<std::vector<double>> read_numbers(hid_t obj, const std::string& name, hssize_t n, const fs::path& file) {
    auto a = open_attribute(obj, name);
    if (!a) return std::nullopt;
    Datatype t(H5Aget_type(*a));
    const H5T_class_t c = H5Tget_class(t);
    if (c != H5T_INTEGER && c != H5T_FLOAT)
        throw file_error(ErrorCode::BadFile, "attribute '" + name + "' is not numeric", file);
    const hssize_t points = attribute_points(*a);
    if (points != n)
        throw file_error(ErrorCode::BadFile,
                         "attribute '" + name + "' holds " + std::to_string(points) + " values; expected " +
                             std::to_string(n),
                         file);
    std::vector<double> v(static_cast<std::size_t>(n));
    if (H5Aread(*a, H5T_NATIVE_DOUBLE, v.data()) < 0)
        throw file_error(ErrorCode::BadFile, failure("cannot read attribute '" + name + "'"), file);
    return v;
}

Attribute create_attribute(hid_t obj, const std::string& name, hid_t type, hid_t space, const fs::path& file) {
    if (has_attribute(obj, name)) H5Adelete(obj, name.c_str());
    Attribute a(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT));
    if (!a.valid()) throw write_error("cannot create attribute '" + name + "'", file);
    return a;
}

void write_numbers(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type, const void* values,
                   hsize_t n, bool scalar, const fs::path& file) {
    Dataspace space(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr));
    Attribute a = create_attribute(obj, name, file_type, space, file);
    if (H5Awrite(a, mem_type, values) < 0) throw write_error("cannot write attribute '" + name + "'", file);
}

}  // namespace

std::string innermost_error() { return innermost_message(); }

std::string failure(const std::string& what) {
    const std::string inner = innermost_error();
    return inner.empty() ? what : what + ": " + inner;
}

UserError file_error(ErrorCode code, std::string message, const fs::path& file) {
    return UserError(code, std::move(message), ErrorContext{{}, {}, {}, file.string(), {}});
}

File open_file(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw file_error(ErrorCode::FileNotFound, "file not found", path);
    if (fs::is_directory(path, ec)) throw file_error(ErrorCode::BadFile, "is a folder, not an HDF5 file", path);
    const htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
    if (is_hdf5 == 0) throw file_error(ErrorCode::BadFile, "not an HDF5 file (no HDF5 signature found)", path);
    if (is_hdf5 < 0) throw file_error(ErrorCode::BadFile, failure("cannot read the file"), path);
    // H5Fis_hdf5 only looks for the signature; what H5Fopen and the readers decode next (the
    // superblock, object headers, attributes, chunk indexes) is walked in the helper process
    // first, where a crash of libhdf5 on a damaged file costs that process alone.
    check_file(path);
    PropList fapl(H5Pcreate(H5P_FILE_ACCESS));
    H5Pset_file_locking(fapl, 1, 1);  // lock where the file system can, ignore where it cannot
    File f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl));
    if (!f.valid()) throw file_error(ErrorCode::BadFile, failure("HDF5 cannot open the file"), path);
    return f;
}

File create_file(const fs::path& path, const fs::path& shown) {
    PropList fapl(H5Pcreate(H5P_FILE_ACCESS));
    H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
    H5Pset_file_locking(fapl, 1, 1);
    File f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl));
    if (!f.valid()) throw write_error("HDF5 cannot create the file", shown.empty() ? path : shown);
    return f;
}

File open_to_append(const fs::path& path, const fs::path& shown) {
    PropList fapl(H5Pcreate(H5P_FILE_ACCESS));
    H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
    H5Pset_file_locking(fapl, 1, 1);
    File f(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl));
    if (!f.valid()) throw write_error("HDF5 cannot reopen the file to add to it", shown.empty() ? path : shown);
    return f;
}

void close_written(File& file, const fs::path& path) {
    if (!file.close()) throw write_error("HDF5 could not finish writing the file", path);
}

Dataset open_dataset(hid_t loc, const std::string& path, const fs::path& file) {
    H5O_info_t info{};
    if (path.empty() || H5Oget_info_by_name2(loc, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0)
        throw file_error(ErrorCode::BadFile, "no dataset '" + path + "' in the file", file);
    if (info.type != H5O_TYPE_DATASET)
        throw file_error(ErrorCode::BadFile,
                         "'" + path + "' is a " + (info.type == H5O_TYPE_GROUP ? "group" : "named type") +
                             ", not a dataset",
                         file);
    Dataset d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT));
    if (!d.valid()) throw file_error(ErrorCode::BadFile, failure("cannot open dataset '" + path + "'"), file);
    return d;
}

namespace {
struct ListState {
    int rank;
    std::vector<std::string> found;
};

herr_t visit_dataset(hid_t obj, const char* name, const H5O_info_t* info, void* data) noexcept {
    if (!info || info->type != H5O_TYPE_DATASET) return 0;
    auto* state = static_cast<ListState*>(data);
    try {
        if (state->rank >= 0) {
            Dataset d(H5Dopen2(obj, name, H5P_DEFAULT));
            if (!d.valid() || shape_of(d).size() != static_cast<std::size_t>(state->rank)) return 0;
        }
        state->found.push_back(std::string("/") + name);
    } catch (...) {
        return -1;
    }
    return 0;
}

herr_t collect_child(hid_t group, const char* name, const H5L_info_t*, void* data) noexcept {
    H5O_info_t info{};
    if (H5Oget_info_by_name2(group, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return 0;
    if (info.type != H5O_TYPE_DATASET) return 0;
    try {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
    } catch (...) {
        return -1;
    }
    return 0;
}
}  // namespace

std::vector<std::string> list_datasets(hid_t file, int rank) {
    ListState state{rank, {}};
    H5Ovisit2(file, H5_INDEX_NAME, H5_ITER_INC, visit_dataset, &state, H5O_INFO_BASIC);
    return std::move(state.found);
}

std::vector<std::string> child_datasets(hid_t group) {
    std::vector<std::string> names;
    hsize_t idx = 0;
    H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_child, &names);
    return names;
}

std::vector<hsize_t> shape_of(hid_t dataset) {
    Dataspace s(H5Dget_space(dataset));
    const int n = s.valid() ? H5Sget_simple_extent_ndims(s) : -1;
    if (n <= 0) return {};
    std::vector<hsize_t> dims(static_cast<std::size_t>(n));
    H5Sget_simple_extent_dims(s, dims.data(), nullptr);
    return dims;
}

std::string shape_text(const std::vector<hsize_t>& shape) {
    if (shape.empty()) return "scalar";
    std::string out;
    for (hsize_t d : shape) out += (out.empty() ? "" : " x ") + std::to_string(d);
    return out;
}

std::optional<NumericType> numeric_type(hid_t dataset, std::string* description) {
    Datatype t(H5Dget_type(dataset));
    const H5T_class_t c = t.valid() ? H5Tget_class(t) : H5T_NO_CLASS;
    NumericType n;
    n.bytes = t.valid() ? H5Tget_size(t) : 0;
    const std::string bits = std::to_string(n.bytes * 8);
    if (c == H5T_INTEGER) {
        n.name = (H5Tget_sign(t) == H5T_SGN_NONE ? "uint" : "int") + bits;
        return n;
    }
    if (c == H5T_FLOAT) {
        n.is_float = true;
        n.name = "float" + bits;
        return n;
    }
    if (description) {
        switch (c) {
            case H5T_STRING: *description = "string"; break;
            case H5T_COMPOUND: *description = "compound"; break;
            case H5T_ENUM: *description = "enum"; break;
            case H5T_ARRAY: *description = "array"; break;
            case H5T_VLEN: *description = "variable-length"; break;
            case H5T_OPAQUE: *description = "opaque"; break;
            case H5T_BITFIELD: *description = "bitfield"; break;
            case H5T_REFERENCE: *description = "reference"; break;
            default: *description = "unknown"; break;
        }
    }
    return std::nullopt;
}

bool has_attribute(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

std::optional<std::string> read_string_attribute(hid_t obj, const std::string& name, const fs::path& file) {
    auto a = open_attribute(obj, name);
    if (!a) return std::nullopt;
    Datatype t(H5Aget_type(*a));
    if (H5Tget_class(t) != H5T_STRING)
        throw file_error(ErrorCode::BadFile, "attribute '" + name + "' is not a string", file);
    if (attribute_points(*a) != 1)
        throw file_error(ErrorCode::BadFile, "attribute '" + name + "' does not hold exactly one string", file);
    const auto bad_read = [&] {
        return file_error(ErrorCode::BadFile, failure("cannot read attribute '" + name + "'"), file);
    };
    if (H5Tis_variable_str(t) > 0) {
        Datatype mem(H5Tcopy(H5T_C_S1));
        H5Tset_size(mem, H5T_VARIABLE);
        H5Tset_cset(mem, H5Tget_cset(t));
        char* p = nullptr;
        if (H5Aread(*a, mem, &p) < 0) throw bad_read();
        std::string out = p ? p : "";
        Dataspace scalar(H5Screate(H5S_SCALAR));
        H5Dvlen_reclaim(mem, scalar, H5P_DEFAULT, &p);
        return out;
    }
    std::string buf(H5Tget_size(t), '\0');
    if (!buf.empty() && H5Aread(*a, t, buf.data()) < 0) throw bad_read();
    buf.resize(std::min(buf.size(), buf.find('\0')));
    if (H5Tget_strpad(t) == H5T_STR_SPACEPAD) buf.erase(buf.find_last_not_of(' ') + 1);
    return buf;
}

std::optional<double> read_double_attribute(hid_t obj, const std::string& name, const fs::path& file) {
    auto v = read_numbers(obj, name, 1, file);
    if (!v) return std::nullopt;
    return (*v)[0];
}

std::optional<Vec3> read_vec3_attribute(hid_t obj, const std::string& name, const fs::path& file) {
    auto v = read_numbers(obj, name, 3, file);
    if (!v) return std::nullopt;
    return Vec3{(*v)[0], (*v)[1], (*v)[2]};
}

void write_string_attribute(hid_t obj, const std::string& name, const std::string& value, const fs::path& file) {
    Datatype type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    Dataspace space(H5Screate(H5S_SCALAR));
    Attribute a = create_attribute(obj, name, type, space, file);
    const char* p = value.c_str();
    if (H5Awrite(a, type, &p) < 0) throw write_error("cannot write attribute '" + name + "'", file);
}

void write_double_attribute(hid_t obj, const std::string& name, double value, const fs::path& file) {
    write_numbers(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value, 1, true, file);
}

void write_vec3_attribute(hid_t obj, const std::string& name, const Vec3& value, const fs::path& file) {
    write_numbers(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, value.data(), 3, false, file);
}

void write_uint64_attribute(hid_t obj, const std::string& name, std::uint64_t value, const fs::path& file) {
    write_numbers(obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value, 1, true, file);
}

void read_hyperslab(hid_t dataset, hid_t mem_type, const std::vector<hsize_t>& start,
                    const std::vector<hsize_t>& stride, const std::vector<hsize_t>& count, void* buf,
                    const fs::path& file) {
    fs::path name;
    std::string dataset_path;
    if (isolatable(dataset, mem_type, count.size(), name, dataset_path)) {
        // Through the helper, as a damaged chunk index can crash H5Dread.
        const bool f64 = H5Tequal(mem_type, H5T_NATIVE_DOUBLE) > 0;
        try {
            read_into(name, dataset_path, f64, start, stride, count, buf);
        } catch (UserError& e) {
            e.where().file = file.string();  // as the caller names it
            throw;
        }
        return;
    }
    const auto bad = [&] { return file_error(ErrorCode::BadFile, failure("reading the dataset failed"), file); };
    Dataspace fspace(H5Dget_space(dataset));
    if (!fspace.valid() ||
        H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), stride.data(), count.data(), nullptr) < 0)
        throw bad();
    Dataspace mspace(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
    if (!mspace.valid() || H5Dread(dataset, mem_type, mspace, fspace, H5P_DEFAULT, buf) < 0) throw bad();
}

std::vector<hsize_t> chunk_shape(const std::vector<hsize_t>& shape, std::size_t element_bytes,
                                 std::size_t target_bytes) {
    std::vector<hsize_t> c(shape);
    for (auto& d : c) d = std::max<hsize_t>(d, 1);
    const auto bytes = [&] {
        hsize_t b = element_bytes;
        for (hsize_t d : c) b *= d;
        return b;
    };
    while (bytes() > target_bytes) {
        auto largest = std::max_element(c.begin(), c.end());
        if (*largest <= 1) break;
        *largest = (*largest + 1) / 2;
    }
    return c;
}

Dataset create_dataset(hid_t loc, const std::string& path, hid_t file_type, const std::vector<hsize_t>& shape,
                       int compression, const fs::path& file, hsize_t chunk_axis0) {
    PropList lcpl(H5Pcreate(H5P_LINK_CREATE));
    H5Pset_create_intermediate_group(lcpl, 1);
    PropList dcpl(H5Pcreate(H5P_DATASET_CREATE));
    const bool empty = std::find(shape.begin(), shape.end(), hsize_t{0}) != shape.end();
    if (compression > 0 && !empty) {
        if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
            throw file_error(ErrorCode::WriteFailed, "this HDF5 library has no gzip filter; set compression to 0",
                             file);
        std::vector<hsize_t> chunk = chunk_shape(shape, H5Tget_size(file_type));
        if (chunk_axis0 > 0) chunk[0] = std::min(chunk[0], chunk_axis0);
        if (H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()) < 0 || H5Pset_shuffle(dcpl) < 0 ||
            H5Pset_deflate(dcpl, static_cast<unsigned>(compression)) < 0)
            throw write_error("cannot set up compression for '" + path + "'", file);
    }
    Dataspace space(H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr));
    Dataset d(H5Dcreate2(loc, path.c_str(), file_type, space, lcpl, dcpl, H5P_DEFAULT));
    if (!d.valid()) throw write_error("cannot create dataset '" + path + "'", file);
    return d;
}

void write_all(hid_t dataset, hid_t mem_type, const void* buf, const std::string& what, const fs::path& file) {
    if (H5Dwrite(dataset, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0)
        throw write_error("cannot write " + what, file);
}

void write_hyperslab(hid_t dataset, hid_t mem_type, const std::vector<hsize_t>& start,
                     const std::vector<hsize_t>& count, const void* buf, const std::string& what,
                     const fs::path& file) {
    Dataspace fspace(H5Dget_space(dataset));
    Dataspace mspace(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
    if (!fspace.valid() || !mspace.valid() ||
        H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0 ||
        H5Dwrite(dataset, mem_type, mspace, fspace, H5P_DEFAULT, buf) < 0)
        throw write_error("cannot write " + what, file);
}

std::optional<std::vector<double>> read_number_array_attribute(hid_t obj, const std::string& name, const fs::path& file) {
    auto a = open_attribute(obj, name);
    if (!a) return std::nullopt;
    const hssize_t n = attribute_points(*a);
    if (n < 0) throw file_error(ErrorCode::BadFile, "attribute '" + name + "' has no readable shape", file);
    return read_numbers(obj, name, n, file);
}

namespace {
// Fixed-length strings: each of the n elements is `size` raw bytes (read with the file's own type,
// so nothing is converted or cut).
std::vector<std::string> split_fixed(const std::string& raw, std::size_t size, std::size_t n, H5T_str_t pad,
                                     bool* unterminated) {
    std::vector<std::string> out;
    for (std::size_t i = 0; i < n; ++i) {
        std::string s = raw.substr(i * size, size);
        const auto nul = s.find('\0');
        if (nul == std::string::npos && pad == H5T_STR_NULLTERM && unterminated) *unterminated = true;
        s.resize(std::min(s.size(), nul));
        if (pad == H5T_STR_SPACEPAD) s.erase(s.find_last_not_of(' ') + 1);
        out.push_back(std::move(s));
    }
    return out;
}
}  // namespace

std::optional<std::vector<std::string>> read_string_array_attribute(hid_t obj, const std::string& name,
                                                                    const fs::path& file, bool* unterminated) {
    auto a = open_attribute(obj, name);
    if (!a) return std::nullopt;
    Datatype t(H5Aget_type(*a));
    if (H5Tget_class(t) != H5T_STRING)
        throw file_error(ErrorCode::BadFile, "attribute '" + name + "' is not a string", file);
    const hssize_t n = attribute_points(*a);
    if (n < 0) throw file_error(ErrorCode::BadFile, "attribute '" + name + "' has no readable shape", file);
    const auto count = static_cast<std::size_t>(n);
    const auto bad_read = [&] {
        return file_error(ErrorCode::BadFile, failure("cannot read attribute '" + name + "'"), file);
    };
    if (H5Tis_variable_str(t) > 0) {
        Datatype mem(H5Tcopy(H5T_C_S1));
        H5Tset_size(mem, H5T_VARIABLE);
        H5Tset_cset(mem, H5Tget_cset(t));
        std::vector<char*> p(count, nullptr);
        if (count && H5Aread(*a, mem, p.data()) < 0) throw bad_read();
        std::vector<std::string> out;
        for (char* c : p) out.emplace_back(c ? c : "");
        Dataspace space(H5Aget_space(*a));
        H5Dvlen_reclaim(mem, space, H5P_DEFAULT, p.data());
        return out;
    }
    const std::size_t size = H5Tget_size(t);
    std::string raw(size * count, '\0');
    if (!raw.empty() && H5Aread(*a, t, raw.data()) < 0) throw bad_read();
    return split_fixed(raw, size, count, H5Tget_strpad(t), unterminated);
}

std::optional<std::string> read_text_attribute(hid_t obj, const std::string& name, const fs::path& file,
                                               bool* unterminated) {
    auto v = read_string_array_attribute(obj, name, file, unterminated);
    if (!v) return std::nullopt;
    if (v->size() != 1)
        throw file_error(ErrorCode::BadFile, "attribute '" + name + "' does not hold exactly one string", file);
    return (*v)[0];
}

void write_string_array_attribute(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                                  const fs::path& file) {
    std::size_t size = 1;
    for (const auto& v : values) size = std::max(size, v.size() + 1);
    Datatype type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type, size);
    H5Tset_strpad(type, H5T_STR_NULLTERM);
    H5Tset_cset(type, H5T_CSET_ASCII);
    std::string raw(size * values.size(), '\0');
    for (std::size_t i = 0; i < values.size(); ++i) raw.replace(i * size, values[i].size(), values[i]);
    const hsize_t n = values.size();
    Dataspace space(H5Screate_simple(1, &n, nullptr));
    Attribute a = create_attribute(obj, name, type, space, file);
    if (H5Awrite(a, type, raw.data()) < 0) throw write_error("cannot write attribute '" + name + "'", file);
}

void write_fixed_string_attribute(hid_t obj, const std::string& name, const std::string& value, const fs::path& file) {
    Datatype type(H5Tcopy(H5T_C_S1));
    H5Tset_size(type, value.size() + 1);
    H5Tset_strpad(type, H5T_STR_NULLTERM);
    H5Tset_cset(type, H5T_CSET_ASCII);
    Dataspace space(H5Screate(H5S_SCALAR));
    Attribute a = create_attribute(obj, name, type, space, file);
    if (H5Awrite(a, type, value.c_str()) < 0) throw write_error("cannot write attribute '" + name + "'", file);
}

void write_double_array_attribute(hid_t obj, const std::string& name, const std::vector<double>& values,
                                  const fs::path& file) {
    write_numbers(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, values.data(), values.size(), false, file);
}

void write_uint32_attribute(hid_t obj, const std::string& name, std::uint32_t value, const fs::path& file) {
    write_numbers(obj, name, H5T_STD_U32LE, H5T_NATIVE_UINT32, &value, 1, true, file);
}

void write_uint64_array_attribute(hid_t obj, const std::string& name, const std::vector<std::uint64_t>& values,
                                  const fs::path& file) {
    write_numbers(obj, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, values.data(), values.size(), false, file);
}

namespace {
herr_t collect_any_child(hid_t group, const char* name, const H5L_info_t*, void* data) noexcept {
    H5O_info_t info{};
    if (H5Oget_info_by_name2(group, name, &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return 0;
    try {
        static_cast<std::vector<Child>*>(data)->push_back(Child{name, info.type == H5O_TYPE_GROUP});
    } catch (...) {
        return -1;
    }
    return 0;
}
}  // namespace

std::vector<Child> children(hid_t group) {
    std::vector<Child> out;
    hsize_t idx = 0;
    H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_any_child, &out);
    return out;
}

std::string base_name(const std::string& path) {
    std::string p = path;
    while (p.size() > 1 && p.back() == '/') p.pop_back();
    const auto slash = p.find_last_of('/');
    return slash == std::string::npos ? p : p.substr(slash + 1);
}

}  // namespace pf::h5
