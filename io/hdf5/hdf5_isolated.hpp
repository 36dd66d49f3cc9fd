// HDF5 reads in a helper process (plasmaflow-hdf5-reader, hdf5_reader_main.cpp), so that a damaged
// file that crashes libhdf5 (a mutated chunk index or layout message can make 1.10.8 segfault in
// H5Dread) fails one node with a BadFile error instead of killing the program.
//
// - check_file(): h5::open_file() has the helper walk the file's metadata (objects, attributes,
//   dataset layouts, chunk indexes) before HDF5 opens it in this process; once per file version
//   per process.
// - read_shared(): the helper reads a strided box into shared memory (memfd) that becomes the
//   field's samples without a copy (SharedSamples, SampleArray::external).
// - h5::read_hyperslab() reads through the helper too, copying into the caller's buffer.
//
// PLASMAFLOW_HDF5_ISOLATION=process (default) or off (everything in-process, as before).
// PLASMAFLOW_HDF5_READER=PATH names the helper; else it is looked for beside the executable, in
// ../io/ of it (the build tree), beside the library holding this code, and at the path it was
// built at. Isolation on and no helper found is an error (no silent in-process fallback).
#pragma once

#include <hdf5.h>

#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "core/sample_array.hpp"
#include "core/sample_memory.hpp"
#include "io/hdf5/hdf5_reader_protocol.hpp"

namespace pf::h5 {

// PLASMAFLOW_HDF5_ISOLATION, read at each call so a test or a caller may switch it:
// - check (the default): the helper checks each file once per version per process (metadata walk
//   and a trial read of each chunked dataset's first and last chunk); the samples are read here,
//   at in-process speed. A damaged layout or chunk index crashes the check, not this process.
// - process: the check, and every read in the helper too (a damaged chunk deep in an index that
//   the trial read does not reach is caught as well), one copy more per read.
// - off: everything in-process, as before. An unknown value is refused.
enum class Isolation { Off, Check, Process };
Isolation isolation_mode();
// Whether reads go through the helper (mode process).
bool isolation_on();

// The helper's path; throws UserError (Internal, naming `file`) saying where it looked.
std::filesystem::path reader_executable(const std::filesystem::path& file);

// Samples in shared memory: a memfd mapped MAP_SHARED, the header first (reader::SharedHeader),
// the samples from reader::kDataOffset. The mapping is released when the last owner goes.
class SharedSamples {
public:
    explicit SharedSamples(std::size_t data_bytes);  // throws std::bad_alloc
    ~SharedSamples();
    SharedSamples(const SharedSamples&) = delete;
    SharedSamples& operator=(const SharedSamples&) = delete;

    void* data() const { return static_cast<char*>(base_) + reader::kDataOffset; }
    std::size_t bytes() const { return bytes_; }
    int fd() const { return fd_; }
    reader::SharedHeader& header() const { return *static_cast<reader::SharedHeader*>(base_); }
    // Reserves the memory now (fallocate) so a shortage is an error here and not a SIGBUS in the
    // helper; false when there is not enough.
    bool reserve();
    // Maps the helper's pages into this process now (no fault per page on the first pass).
    void populate() const;
    // The fd is only needed while the helper runs; a field keeps just the mapping.
    void close_fd();

private:
    int fd_ = -1;
    void* base_ = nullptr;
    std::size_t mapped_ = 0, bytes_ = 0;
};

// What a wait for the helper does between polls (every ~20 ms): report the fraction done and
// throw pf::Cancelled when the caller was cancelled (the helper is then killed and reaped).
struct Watch {
    std::function<void(double)> progress;
    std::function<void()> check_cancelled;
};

// Has the helper walk the file's metadata; throws BadFile when HDF5 reports an error or crashes
// in it. A file that passed is remembered (by path, size, mtime, inode) for the process.
void check_file(const std::filesystem::path& file);

// Reads the box start + i * stride (i < count) of `dataset` in `file` as float32 (f64 false) or
// float64, C order, through the helper. Throws BadFile (HDF5 error or crash), Cancelled, or
// Internal (no helper, spawn failure).
std::shared_ptr<SharedSamples> read_shared(const std::filesystem::path& file, const std::string& dataset, bool f64,
                                           const std::vector<hsize_t>& start, const std::vector<hsize_t>& stride,
                                           const std::vector<hsize_t>& count, const Watch& watch = {});

// Whether read_into copies from the helper's memory (false once that was refused).
bool copy_mode_allowed();

// The same read into dest (prod(count) elements). The helper reads into its own memory in 2 MiB
// pages and this process copies each slab out (process_vm_readv) while it reads the next: on the
// VM measured that costs far less than a 4 KiB-page shared mapping touched by both processes
// (bench/README.md "HDF5 crash guard"). Where this process may not read the helper's memory, it
// goes through read_shared and one copy.
void read_into(const std::filesystem::path& file, const std::string& dataset, bool f64,
               const std::vector<hsize_t>& start, const std::vector<hsize_t>& stride,
               const std::vector<hsize_t>& count, void* dest, const Watch& watch = {});

// The same as samples: in 2 MiB pages copied from the helper (read_into), or where that is not
// allowed the shared memory itself, kept by the samples (no copy).
template <class T>
SampleArray<T> read_samples_shared(const std::filesystem::path& file, const std::string& dataset,
                                   const std::vector<hsize_t>& start, const std::vector<hsize_t>& stride,
                                   const std::vector<hsize_t>& count, const Watch& watch = {}) {
    static_assert(std::is_same_v<T, float> || std::is_same_v<T, double>);
    if (copy_mode_allowed()) {
        std::size_t n = 1;
        for (hsize_t c : count) n *= c;
        SampleArray<T> out = uninitialised_samples<T>(n);
        read_into(file, dataset, std::is_same_v<T, double>, start, stride, count, out.data(), watch);
        return out;
    }
    auto shared = read_shared(file, dataset, std::is_same_v<T, double>, start, stride, count, watch);
    T* data = static_cast<T*>(shared->data());
    const std::size_t n = shared->bytes() / sizeof(T);
    return SampleArray<T>::external(data, n, std::move(shared));
}

// For h5::read_hyperslab: whether this dataset's read can go through the helper (isolation on, a
// float32/float64 memory type, a file opened read-only with the default driver, rank >= 1), and
// then the file and dataset path to give it.
bool isolatable(hid_t dataset, hid_t mem_type, std::size_t rank, std::filesystem::path& file, std::string& path);

// Forgets the vetted files (tests).
void forget_checked_files();

}  // namespace pf::h5
