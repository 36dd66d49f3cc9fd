#include "io/hdf5/hdf5_parallel.hpp"

#include <mpi.h>

#include <algorithm>
#include <numeric>

namespace pf::h5 {

namespace fs = std::filesystem;

namespace {
UserError write_error(const std::string& what, const fs::path& shown) {
    return file_error(ErrorCode::WriteFailed, failure(what), shown);
}
}  // namespace

File create_file_on_ranks(const fs::path& path, const Communicator& comm, const fs::path& shown) {
    if (!comm.native()) throw file_error(ErrorCode::Internal, "a parallel HDF5 file needs an MPI communicator", shown);
    const MPI_Comm mpi = *static_cast<const MPI_Comm*>(comm.native());
    PropList fapl(H5Pcreate(H5P_FILE_ACCESS));
    // No file locking here (the serial create_file locks): every rank opens the file at once,
    // and the MPI-IO driver has no lock to take.
    if (!fapl.valid() || H5Pset_fapl_mpio(fapl, mpi, MPI_INFO_NULL) < 0 ||
        H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0)
        throw write_error("cannot set up parallel HDF5 access", shown);
    File f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl));
    if (!f.valid()) throw write_error("HDF5 cannot create the file", shown);
    return f;
}

Dataset create_dataset_on_ranks(hid_t loc, const std::string& path, hid_t file_type, const std::vector<hsize_t>& shape,
                                const std::vector<hsize_t>& chunk, int compression, const fs::path& shown) {
    PropList lcpl(H5Pcreate(H5P_LINK_CREATE));
    H5Pset_create_intermediate_group(lcpl, 1);
    PropList dcpl(H5Pcreate(H5P_DATASET_CREATE));
    if (!chunk.empty()) {
        if (compression > 0 && H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0)
            throw file_error(ErrorCode::WriteFailed, "this HDF5 library has no gzip filter; set compression to 0",
                             shown);
        if (H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()) < 0 ||
            (compression > 0 && (H5Pset_shuffle(dcpl) < 0 || H5Pset_deflate(dcpl, static_cast<unsigned>(compression)) < 0)))
            throw write_error("cannot set up compression for '" + path + "'", shown);
    }
    Dataspace space(H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr));
    Dataset d(H5Dcreate2(loc, path.c_str(), file_type, space, lcpl, dcpl, H5P_DEFAULT));
    if (!d.valid()) throw write_error("cannot create dataset '" + path + "'", shown);
    return d;
}

std::vector<hsize_t> rank_aligned_chunk(const std::vector<hsize_t>& shape, std::size_t element_bytes,
                                        std::size_t row_axis, const std::vector<hsize_t>& rank_starts,
                                        hsize_t chunk_axis0) {
    std::vector<hsize_t> c = chunk_shape(shape, element_bytes);
    if (chunk_axis0 > 0) c[0] = std::min(c[0], chunk_axis0);
    hsize_t common = 0;  // gcd(0, s) = s, so the first rank's start (0) changes nothing
    for (hsize_t s : rank_starts) common = std::gcd(common, s);
    if (common == 0) return c;
    const hsize_t serial = c[row_axis];
    hsize_t d = std::min(serial, common);
    while (common % d != 0) --d;
    // Half the rows per chunk still compresses about as well; far fewer makes chunks too small
    // to compress and to index cheaply, worse than sending a shared chunk's rows once.
    if (2 * d >= serial) c[row_axis] = d;
    return c;
}

void write_rows(hid_t dataset, hid_t mem_type, const std::vector<hsize_t>& start, const std::vector<hsize_t>& count,
                std::size_t row_axis, hsize_t most_rows, const void* buf, Transfer transfer, const std::string& what,
                const fs::path& shown, std::size_t max_bytes) {
    hsize_t row_bytes = H5Tget_size(mem_type);
    for (std::size_t a = row_axis + 1; a < count.size(); ++a) row_bytes *= count[a];
    const hsize_t rows_per_call = std::max<hsize_t>(1, max_bytes / std::max<hsize_t>(row_bytes, 1));
    const hsize_t calls = (most_rows + rows_per_call - 1) / rows_per_call;

    PropList dcpl(H5Dget_create_plist(dataset));
    const bool filtered = dcpl.valid() && H5Pget_nfilters(dcpl) > 0;
    const bool collective = filtered || transfer == Transfer::Collective;
    std::string error;
    PropList dxpl(H5Pcreate(H5P_DATASET_XFER));
    if (!dxpl.valid() || H5Pset_dxpl_mpio(dxpl, collective ? H5FD_MPIO_COLLECTIVE : H5FD_MPIO_INDEPENDENT) < 0)
        error = failure("cannot set up the parallel write of " + what);
    const hsize_t mine = count[row_axis];
    for (hsize_t k = 0; k < calls; ++k) {
        const hsize_t first = k * rows_per_call;
        const hsize_t n = first < mine ? std::min(rows_per_call, mine - first) : 0;
        if (n == 0 && !collective) continue;
        std::vector<hsize_t> at = start, box = count;
        at[row_axis] += first;
        box[row_axis] = n;
        // Made even after a failure on this rank: in a collective call the other ranks wait for it.
        Dataspace fspace(H5Dget_space(dataset));
        Dataspace mspace(H5Screate_simple(static_cast<int>(box.size()), box.data(), nullptr));
        if (n > 0) H5Sselect_hyperslab(fspace, H5S_SELECT_SET, at.data(), nullptr, box.data(), nullptr);
        else {
            H5Sselect_none(fspace);
            H5Sselect_none(mspace);
        }
        const void* from = n > 0 ? static_cast<const char*>(buf) + first * row_bytes : buf;
        if (H5Dwrite(dataset, mem_type, mspace, fspace, dxpl.valid() ? dxpl.id() : H5P_DEFAULT, from) < 0 &&
            error.empty())
            error = failure("cannot write " + what);
    }
    if (!error.empty()) throw file_error(ErrorCode::WriteFailed, error, shown);
}

}  // namespace pf::h5
