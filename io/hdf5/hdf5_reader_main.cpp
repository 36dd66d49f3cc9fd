// plasmaflow-hdf5-reader: does the HDF5 library calls that a damaged file can crash, in a process
// of its own, so that a segfault inside libhdf5 costs this process and not the program that asked
// (hdf5_isolated.cpp spawns it; docs/safety.md "Bad files").
//
//   plasmaflow-hdf5-reader check FILE
//       opens FILE read-only and walks every piece of metadata the readers touch later in the
//       parent: every object, every attribute (type, dataspace and value), every dataset's
//       dataspace, datatype, creation properties, filters and chunk index; and for a chunked
//       dataset of numbers, a trial read of its first and last chunk (what a damaged layout
//       message or chunk index crashes in H5Dread).
//   plasmaflow-hdf5-reader read FILE DATASET f32|f64 RANK start... stride... count... FD OFFSET
//       reads the strided box of DATASET into the shared memory FD at byte OFFSET (C order),
//       slab by slab, storing the elements done in the header at the start of FD; OFFSET 0 reads
//       into the helper's own memory for the parent to copy out (hdf5_reader_protocol.hpp).
//
// Exit 0 when all went well; 3 with one line on stderr (the innermost HDF5 message) when HDF5
// reports an error; 2 for bad arguments. A crash shows as the signal that killed it.
// Links HDF5 alone (no project library) so it starts fast and its crash can touch nothing else.
#include <hdf5.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "io/hdf5/hdf5_error_text.hpp"
#include "io/hdf5/hdf5_reader_protocol.hpp"

namespace {

namespace rd = pf::h5::reader;

// Chunk records are looked up one index walk each (H5Dget_chunk_info is linear in 1.10), so a
// dataset's first this many are walked one by one and the rest through its storage size, which
// walks the whole index once: the walk stays linear in the number of chunks.
constexpr hsize_t kChunksWalkedOneByOne = 256;
// Attribute values larger than this are not read (their type and dataspace still are): a damaged
// dataspace can claim any size, and the readers never read such an attribute whole.
constexpr std::size_t kLargestAttributeRead = std::size_t{64} << 20;

// "<what>: <innermost HDF5 message>" in one line; called right after the failing call, before
// another API call clears the error stack.
std::string failure(const std::string& what) {
    const std::string msg = pf::h5::innermost_message();
    return msg.empty() ? what : what + ": " + msg;
}

[[noreturn]] void fail(const std::string& line, int code = rd::kExitHdf5Error) {
    std::fprintf(stderr, "%s\n", line.c_str());
    std::fflush(stderr);
    std::_Exit(code);
}

// Closes an identifier at scope exit (the helper exits right after, but a walk over thousands of
// objects must not keep them all open).
struct Id {
    hid_t id;
    herr_t (*close)(hid_t);
    ~Id() {
        if (id >= 0) close(id);
    }
};

std::string shown(const char* name) { return std::strcmp(name, ".") == 0 ? std::string("/") : "/" + std::string(name); }

// Reads one attribute whole: its type, dataspace and value (variable-length parts included,
// then given back to HDF5). Returns false with `error` set when HDF5 fails.
bool check_attribute(hid_t obj, const char* name, const std::string& where, std::string& error) {
    const std::string what = "attribute '" + std::string(name) + "' of " + where;
    Id a{H5Aopen(obj, name, H5P_DEFAULT), H5Aclose};
    if (a.id < 0) return error = failure("cannot open " + what), false;
    Id type{H5Aget_type(a.id), H5Tclose};
    if (type.id < 0) return error = failure("cannot read the type of " + what), false;
    Id space{H5Aget_space(a.id), H5Sclose};
    if (space.id < 0) return error = failure("cannot read the dataspace of " + what), false;
    const hssize_t points = H5Sget_simple_extent_npoints(space.id);
    if (points < 0) return error = failure("cannot read the dataspace of " + what), false;
    const bool vlen_string = H5Tis_variable_str(type.id) > 0;
    Id mem{vlen_string ? H5Tcopy(H5T_C_S1) : H5Tcopy(type.id), H5Tclose};
    if (mem.id < 0) return error = failure("cannot copy the type of " + what), false;
    if (vlen_string) {  // as the readers read them: char* in the file's character set
        H5Tset_size(mem.id, H5T_VARIABLE);
        H5Tset_cset(mem.id, H5Tget_cset(type.id));
    }
    const std::size_t size = H5Tget_size(mem.id);
    if (size == 0) return error = failure("the type of " + what + " has no size"), false;
    const auto n = static_cast<std::size_t>(points);
    if (n == 0 || n > kLargestAttributeRead / size) return true;
    std::vector<unsigned char> scratch(n * size + 16, 0);
    if (H5Aread(a.id, mem.id, scratch.data()) < 0) return error = failure("cannot read " + what), false;
    // Gives back what a variable-length value allocated (a no-op for fixed-size types).
    if (H5Dvlen_reclaim(mem.id, space.id, H5P_DEFAULT, scratch.data()) < 0)
        return error = failure("cannot release the value of " + what), false;
    return true;
}

struct WalkState {
    hid_t file;
    std::string error;
};

herr_t each_attribute(hid_t obj, const char* name, const H5A_info_t*, void* data) {
    auto* state = static_cast<std::pair<WalkState*, const std::string*>*>(data);
    return check_attribute(obj, name, *state->second, state->first->error) ? 0 : -1;
}

// Reads the first and the last chunk's box of a chunked dataset of numbers as doubles: the read
// path (chunk lookup, filters, copy) that the layout message and the chunk index steer, so that a
// damaged one crashes here and not in the parent's read. Boxes over 64 MiB are not read.
bool trial_read(hid_t d, hid_t space, hid_t type, hid_t dcpl, const std::vector<hsize_t>& dims, int rank,
                const std::string& where, std::string& error) {
    const H5T_class_t cls = H5Tget_class(type);
    if ((cls != H5T_INTEGER && cls != H5T_FLOAT) || rank <= 0) return true;
    const auto r = static_cast<std::size_t>(rank);
    std::vector<hsize_t> chunk(r + 1);
    if (H5Pget_chunk(dcpl, rank, chunk.data()) != rank) return error = failure("cannot read the chunk shape of " + where), false;
    for (int last = 0; last < 2; ++last) {
        std::vector<hsize_t> start(r), count(r);
        hsize_t n = 1;
        for (std::size_t a = 0; a < r; ++a) {
            if (dims[a] == 0) return true;  // nothing stored
            const hsize_t c = std::max<hsize_t>(1, std::min(chunk[a], dims[a]));
            start[a] = last ? (dims[a] - 1) / c * c : 0;
            count[a] = std::min(c, dims[a] - start[a]);
            n *= count[a];
        }
        if (n > kLargestAttributeRead / sizeof(double)) return true;
        std::vector<double> buf(n);
        Id fspace{H5Scopy(space), H5Sclose};
        Id mspace{H5Screate_simple(rank, count.data(), nullptr), H5Sclose};
        if (fspace.id < 0 || mspace.id < 0 ||
            H5Sselect_hyperslab(fspace.id, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0 ||
            H5Dread(d, H5T_NATIVE_DOUBLE, mspace.id, fspace.id, H5P_DEFAULT, buf.data()) < 0)
            return error = failure(std::string("cannot read the ") + (last ? "last" : "first") + " chunk of " + where), false;
    }
    return true;
}

bool check_dataset(hid_t d, const std::string& where, std::string& error) {
    Id space{H5Dget_space(d), H5Sclose};
    if (space.id < 0) return error = failure("cannot read the dataspace of " + where), false;
    const int rank = H5Sget_simple_extent_ndims(space.id);
    if (rank < 0) return error = failure("cannot read the shape of " + where), false;
    std::vector<hsize_t> dims(static_cast<std::size_t>(rank) + 1), maxdims(dims.size());
    if (H5Sget_simple_extent_dims(space.id, dims.data(), maxdims.data()) < 0)
        return error = failure("cannot read the shape of " + where), false;
    Id type{H5Dget_type(d), H5Tclose};
    if (type.id < 0) return error = failure("cannot read the datatype of " + where), false;
    if (H5Tget_class(type.id) == H5T_NO_CLASS || H5Tget_size(type.id) == 0)
        return error = failure("cannot read the datatype of " + where), false;
    Id dcpl{H5Dget_create_plist(d), H5Pclose};
    if (dcpl.id < 0) return error = failure("cannot read the creation properties of " + where), false;
    const H5D_layout_t layout = H5Pget_layout(dcpl.id);
    if (layout < 0) return error = failure("cannot read the layout of " + where), false;
    const int filters = H5Pget_nfilters(dcpl.id);
    if (filters < 0) return error = failure("cannot read the filters of " + where), false;
    for (int i = 0; i < filters; ++i) {
        unsigned flags = 0, config = 0;
        std::size_t nvalues = 16;
        unsigned values[16] = {};
        char fname[64] = {};
        if (H5Pget_filter2(dcpl.id, static_cast<unsigned>(i), &flags, &nvalues, values, sizeof fname, fname, &config) < 0)
            return error = failure("cannot read filter " + std::to_string(i) + " of " + where), false;
    }
    if (layout == H5D_CHUNKED) {
        std::vector<hsize_t> chunk(static_cast<std::size_t>(rank) + 1);
        if (H5Pget_chunk(dcpl.id, rank + 1, chunk.data()) < 0)
            return error = failure("cannot read the chunk shape of " + where), false;
        hsize_t chunks = 0;
        if (H5Dget_num_chunks(d, space.id, &chunks) < 0)
            return error = failure("cannot read the chunk index of " + where), false;
        for (hsize_t i = 0; i < std::min(chunks, kChunksWalkedOneByOne); ++i) {
            std::vector<hsize_t> offset(static_cast<std::size_t>(rank) + 1);
            unsigned mask = 0;
            haddr_t addr = 0;
            hsize_t size = 0;
            if (H5Dget_chunk_info(d, space.id, i, offset.data(), &mask, &addr, &size) < 0)
                return error = failure("cannot read chunk " + std::to_string(i) + " of " + where), false;
        }
    }
    (void)H5Dget_storage_size(d);  // walks a chunk index whole; 0 is a valid answer
    if (layout == H5D_CHUNKED && !trial_read(d, space.id, type.id, dcpl.id, dims, rank, where, error)) return false;
    return true;
}

herr_t each_object(hid_t, const char* name, const H5O_info_t* info, void* data) {
    auto* state = static_cast<WalkState*>(data);
    const std::string where = shown(name);
    Id obj{H5Oopen(state->file, name, H5P_DEFAULT), H5Oclose};
    if (obj.id < 0) return state->error = failure("cannot open " + where), -1;
    std::pair<WalkState*, const std::string*> attr_state{state, &where};
    hsize_t idx = 0;
    if (H5Aiterate2(obj.id, H5_INDEX_NAME, H5_ITER_INC, &idx, each_attribute, &attr_state) < 0) {
        if (state->error.empty()) state->error = failure("cannot list the attributes of " + where);
        return -1;
    }
    if (info->type == H5O_TYPE_DATASET && !check_dataset(obj.id, where, state->error)) return -1;
    return 0;
}

hid_t open_read_only(const char* path) {
    Id fapl{H5Pcreate(H5P_FILE_ACCESS), H5Pclose};
    H5Pset_file_locking(fapl.id, 1, 1);  // as the parent opens it: lock where the file system can
    const hid_t f = H5Fopen(path, H5F_ACC_RDONLY, fapl.id);
    if (f < 0) fail(failure("HDF5 cannot open the file"));
    return f;
}

int check(const char* path) {
    Id f{open_read_only(path), H5Fclose};
    WalkState state{f.id, {}};
    if (H5Ovisit2(f.id, H5_INDEX_NAME, H5_ITER_INC, each_object, &state, H5O_INFO_BASIC) < 0)
        fail(state.error.empty() ? failure("cannot walk the file's objects") : state.error);
    return rd::kExitOk;
}

bool parse(const char* text, unsigned long long& out) {
    if (!text || !*text) return false;
    errno = 0;
    char* end = nullptr;
    out = std::strtoull(text, &end, 10);
    return errno == 0 && *end == '\0' && text[0] != '-';
}

[[noreturn]] void usage(const std::string& why) { fail("plasmaflow-hdf5-reader: " + why, rd::kExitUsage); }

int read(int argc, char** argv) {
    // read FILE DATASET MEMTYPE RANK start... stride... count... FD OFFSET
    if (argc < 6) usage("read needs FILE DATASET f32|f64 RANK start... stride... count... FD OFFSET");
    const char* path = argv[2];
    const char* dataset = argv[3];
    const std::string memtype = argv[4];
    unsigned long long rank = 0;
    if (!parse(argv[5], rank) || rank == 0 || rank > 32) usage("bad rank");
    if (static_cast<unsigned long long>(argc) != 6 + 3 * rank + 2) usage("wrong number of arguments for rank");
    if (memtype != "f32" && memtype != "f64") usage("memory type must be f32 or f64");
    std::vector<hsize_t> start(rank), stride(rank), count(rank);
    for (std::size_t i = 0; i < rank; ++i) {
        unsigned long long s = 0, st = 0, c = 0;
        if (!parse(argv[6 + i], s) || !parse(argv[6 + rank + i], st) || !parse(argv[6 + 2 * rank + i], c) || st == 0)
            usage("bad start, stride or count");
        start[i] = s, stride[i] = st, count[i] = c;
    }
    unsigned long long fd = 0, offset = 0;
    if (!parse(argv[6 + 3 * rank], fd) || !parse(argv[7 + 3 * rank], offset) || fd > 1u << 20) usage("bad FD or OFFSET");
    const std::size_t elem = memtype == "f32" ? 4 : 8;
    std::size_t points = 1;
    for (hsize_t c : count) points *= c;
    struct stat st {};
    if (fstat(static_cast<int>(fd), &st) != 0) usage(std::string("cannot stat the shared memory: ") + std::strerror(errno));
    const auto mapped = static_cast<std::size_t>(st.st_size);
    const bool copy_mode = offset == 0;
    if (mapped < rd::kDataOffset ||
        (!copy_mode && (offset < rd::kDataOffset || offset > mapped || (mapped - offset) / elem < points)))
        usage("the shared memory is too small for the selection");
    const std::size_t map_bytes = copy_mode ? rd::kDataOffset : mapped;
    void* base = mmap(nullptr, map_bytes, PROT_READ | PROT_WRITE, MAP_SHARED, static_cast<int>(fd), 0);
    if (base == MAP_FAILED) usage(std::string("cannot map the shared memory: ") + std::strerror(errno));
    auto* header = static_cast<rd::SharedHeader*>(base);
    header->total.store(points, std::memory_order_relaxed);
    unsigned char* out = static_cast<unsigned char*>(base) + offset;
    std::unique_ptr<unsigned char, void (*)(void*)> own(nullptr, std::free);  // copy mode's memory
    if (copy_mode) {
        // Own memory in 2 MiB pages (the parent copies out of it); 2 MiB aligned so they can be.
        constexpr std::size_t huge = std::size_t{2} << 20;
        const std::size_t bytes = (std::max<std::size_t>(points * elem, 1) + huge - 1) / huge * huge;
        own.reset(static_cast<unsigned char*>(std::aligned_alloc(huge, bytes)));
        out = own.get();
        if (!out) fail("not enough memory to read " + std::string(dataset), rd::kExitUsage);
#ifdef MADV_HUGEPAGE
        madvise(out, bytes, MADV_HUGEPAGE);
#endif
        header->address.store(reinterpret_cast<std::uintptr_t>(out), std::memory_order_release);
    }

    Id f{open_read_only(path), H5Fclose};
    Id d{H5Dopen2(f.id, dataset, H5P_DEFAULT), H5Dclose};
    if (d.id < 0) fail(failure("cannot open dataset " + std::string(dataset)));
    Id fspace{H5Dget_space(d.id), H5Sclose};
    if (fspace.id < 0) fail(failure("cannot read the dataspace of " + std::string(dataset)));
    const hid_t mem = elem == 4 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
    if (points == 0) return rd::kExitOk;  // (copy mode: the parent expects nothing either)
    // Slabs of whole planes of the first axis, as the in-process readers go, for progress.
    const std::size_t plane = points / count[0];
    const std::size_t per = std::max<std::size_t>(1, rd::kSlabBytes / (plane * elem));
    for (std::size_t i = 0; i < count[0]; i += per) {
        const std::size_t n = std::min<std::size_t>(per, count[0] - i);
        std::vector<hsize_t> s = start, c = count;
        s[0] = start[0] + i * stride[0];
        c[0] = n;
        if (H5Sselect_hyperslab(fspace.id, H5S_SELECT_SET, s.data(), stride.data(), c.data(), nullptr) < 0)
            fail(failure("reading the dataset failed"));
        Id mspace{H5Screate_simple(static_cast<int>(rank), c.data(), nullptr), H5Sclose};
        if (mspace.id < 0 || H5Dread(d.id, mem, mspace.id, fspace.id, H5P_DEFAULT, out + i * plane * elem) < 0)
            fail(failure("reading the dataset failed"));
        header->done.store((i + n) * plane, std::memory_order_release);
    }
    if (copy_mode) {
        // Tell the parent all is read, then keep the memory until it has copied it (stdin closes).
        const char ready = '\n';
        while (write(1, &ready, 1) < 0 && errno == EINTR) {
        }
        char sink[64];
        while (true) {
            const ssize_t got = ::read(0, sink, sizeof sink);
            if (got == 0 || (got < 0 && errno != EINTR)) break;
        }
    }
    return rd::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors come back as one line, not HDF5's dump
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "check" && argc == 3) return check(argv[2]);
    if (mode == "read") return read(argc, argv);
    usage("usage: plasmaflow-hdf5-reader check FILE | read FILE DATASET f32|f64 RANK start... stride... count... FD OFFSET");
}
