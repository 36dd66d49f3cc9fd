// Small HDF5 helpers shared by the HDF5 nodes: RAII handles for hid_t, open/create helpers that
// throw pf::UserError naming the file, attribute read/write (double, double[3], strings), dtype
// inspection, and Silence, which turns off HDF5's automatic error printing for one scope.
// In the thread-safe HDF5 build the error-stack settings are per thread, so every entry point
// (each node's compute) starts with an h5::Silence guard. Errors raised here carry the file but
// no node or parameter; nodes add those with node::for_key() (nodes/common/node_errors.hpp).
#pragma once

#include <hdf5.h>

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/data_types.hpp"
#include "core/errors.hpp"

namespace pf::h5 {

// Turns off automatic error printing on this thread; restores the previous handler at exit.
class Silence {
public:
    Silence();
    ~Silence();
    Silence(const Silence&) = delete;
    Silence& operator=(const Silence&) = delete;

private:
    H5E_auto2_t func_ = nullptr;
    void* data_ = nullptr;
    bool saved_ = false;
};

// Owns one HDF5 identifier and closes it with Close.
template <herr_t (*Close)(hid_t)>
class Handle {
public:
    Handle() = default;
    explicit Handle(hid_t id) : id_(id) {}
    ~Handle() { reset(); }
    Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)) {}
    Handle& operator=(Handle&& o) noexcept {
        if (this != &o) {
            reset();
            id_ = std::exchange(o.id_, H5I_INVALID_HID);
        }
        return *this;
    }
    Handle(const Handle&) = delete;
    Handle& operator=(const Handle&) = delete;

    hid_t id() const { return id_; }
    operator hid_t() const { return id_; }  // NOLINT: pass straight to the C API
    bool valid() const { return id_ >= 0; }
    // Closes now and reports whether HDF5 succeeded (for files: whether everything was flushed).
    bool close() {
        if (id_ < 0) return true;
        return Close(std::exchange(id_, H5I_INVALID_HID)) >= 0;
    }
    void reset() { (void)close(); }

private:
    hid_t id_ = H5I_INVALID_HID;
};

using File = Handle<H5Fclose>;
using Dataset = Handle<H5Dclose>;
using Dataspace = Handle<H5Sclose>;
using Datatype = Handle<H5Tclose>;
using Attribute = Handle<H5Aclose>;
using Group = Handle<H5Gclose>;
using PropList = Handle<H5Pclose>;

// The innermost message on this thread's HDF5 error stack ("" when empty); call it right after
// the failing call. Also returns the text for a failed call in one line: "<what>: <innermost>".
std::string innermost_error();
std::string failure(const std::string& what);

// A UserError with only the file set (the node adds itself and the parameter with node::for_key()).
UserError file_error(ErrorCode code, std::string message, const std::filesystem::path& file);

// Opens an existing HDF5 file read-only. Throws FileNotFound (no such file) or BadFile (not an
// HDF5 file, or HDF5 cannot open it) with the innermost HDF5 message.
File open_file(const std::filesystem::path& path);
// Creates (truncates) a file for writing; every object is closed when the file is. Errors name
// `shown` (the destination of an atomic write), or path when shown is empty.
File create_file(const std::filesystem::path& path, const std::filesystem::path& shown = {});
// Opens a file this process just wrote, to add to it (every object closed with the file). Errors
// name `shown`, or path when empty.
File open_to_append(const std::filesystem::path& path, const std::filesystem::path& shown = {});
// Closes a written file, throwing WriteFailed when HDF5 cannot flush it.
void close_written(File& file, const std::filesystem::path& path);

// Opens a dataset by path relative to loc. Throws BadFile when there is none or it is not a dataset.
Dataset open_dataset(hid_t loc, const std::string& path, const std::filesystem::path& file);
// Every dataset in the file whose rank is `rank` (or any rank when rank < 0), as absolute paths.
std::vector<std::string> list_datasets(hid_t file, int rank);
// The shape of a dataset's simple dataspace (empty for scalar or null dataspaces).
std::vector<hsize_t> shape_of(hid_t dataset);
std::string shape_text(const std::vector<hsize_t>& shape);  // "4 x 5 x 6"

// Numeric storage of a dataset: its class and a name like "float32", "int16", "uint8".
struct NumericType {
    bool is_float = false;
    std::size_t bytes = 0;
    std::string name;
};
// nullopt when the type is not an integer or floating-point number (strings, compounds, ...);
// `description` then receives a short name of the type ("string", "compound", ...).
std::optional<NumericType> numeric_type(hid_t dataset, std::string* description = nullptr);

// Attributes on an object; read functions return nullopt when the attribute is absent and throw
// BadFile when it exists with the wrong type or size.
bool has_attribute(hid_t obj, const std::string& name);
std::optional<std::string> read_string_attribute(hid_t obj, const std::string& name,
                                                 const std::filesystem::path& file);
std::optional<double> read_double_attribute(hid_t obj, const std::string& name,
                                            const std::filesystem::path& file);
std::optional<Vec3> read_vec3_attribute(hid_t obj, const std::string& name, const std::filesystem::path& file);
// Writes (variable-length UTF-8 strings, float64 scalars and double[3]); throw WriteFailed.
void write_string_attribute(hid_t obj, const std::string& name, const std::string& value,
                            const std::filesystem::path& file);
void write_double_attribute(hid_t obj, const std::string& name, double value, const std::filesystem::path& file);
void write_vec3_attribute(hid_t obj, const std::string& name, const Vec3& value, const std::filesystem::path& file);
void write_uint64_attribute(hid_t obj, const std::string& name, std::uint64_t value,
                            const std::filesystem::path& file);

// For openPMD and other attribute-heavy formats: any-length numeric arrays (read as double with
// HDF5's conversion, so 80-bit long doubles work too), string arrays, and the fixed-length string
// forms the openPMD HDF5 convention asks for. `unterminated` (when given) is set when a
// fixed-length NUL-terminated string fills its whole size without a NUL (Smilei writes these);
// the full size is then taken as the text.
std::optional<std::vector<double>> read_number_array_attribute(hid_t obj, const std::string& name,
                                                               const std::filesystem::path& file);
std::optional<std::vector<std::string>> read_string_array_attribute(hid_t obj, const std::string& name,
                                                                    const std::filesystem::path& file,
                                                                    bool* unterminated = nullptr);
std::optional<std::string> read_text_attribute(hid_t obj, const std::string& name, const std::filesystem::path& file,
                                               bool* unterminated = nullptr);
void write_fixed_string_attribute(hid_t obj, const std::string& name, const std::string& value,
                                  const std::filesystem::path& file);
void write_string_array_attribute(hid_t obj, const std::string& name, const std::vector<std::string>& values,
                                  const std::filesystem::path& file);
void write_double_array_attribute(hid_t obj, const std::string& name, const std::vector<double>& values,
                                  const std::filesystem::path& file);
void write_uint32_attribute(hid_t obj, const std::string& name, std::uint32_t value, const std::filesystem::path& file);
void write_uint64_array_attribute(hid_t obj, const std::string& name, const std::vector<std::uint64_t>& values,
                                  const std::filesystem::path& file);

// The names of the links directly inside a group, in name order, with whether each is a group.
struct Child {
    std::string name;
    bool is_group = false;
};
std::vector<Child> children(hid_t group);

// The datasets directly inside a group, by link name in name order.
std::vector<std::string> child_datasets(hid_t group);

// Reads the strided box start + i * stride (i < count, per axis) of a dataset into buf (C order,
// prod(count) elements of mem_type). Throws BadFile with the innermost HDF5 message.
void read_hyperslab(hid_t dataset, hid_t mem_type, const std::vector<hsize_t>& start,
                    const std::vector<hsize_t>& stride, const std::vector<hsize_t>& count, void* buf,
                    const std::filesystem::path& file);

// Creates a dataset (making intermediate groups). compression > 0 turns on shuffle + gzip at that
// level with chunks of about 1 MiB; chunk_axis0 (when nonzero) caps the chunk's first axis.
Dataset create_dataset(hid_t loc, const std::string& path, hid_t file_type, const std::vector<hsize_t>& shape,
                       int compression, const std::filesystem::path& file, hsize_t chunk_axis0 = 0);
// Chunk shape of about `target_bytes` for a dataset of `shape` (every axis >= 1).
std::vector<hsize_t> chunk_shape(const std::vector<hsize_t>& shape, std::size_t element_bytes,
                                 std::size_t target_bytes = std::size_t{1} << 20);
// Writes a whole dataset from buf; throws WriteFailed.
void write_all(hid_t dataset, hid_t mem_type, const void* buf, const std::string& what,
               const std::filesystem::path& file);
// Writes buf into the box [start, start + count) of a dataset; throws WriteFailed.
void write_hyperslab(hid_t dataset, hid_t mem_type, const std::vector<hsize_t>& start,
                     const std::vector<hsize_t>& count, const void* buf, const std::string& what,
                     const std::filesystem::path& file);

// The last component of an HDF5 path: "/a/b/rho" -> "rho".
std::string base_name(const std::string& path);

}  // namespace pf::h5
