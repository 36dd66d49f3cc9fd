// How the ranks read their rows of a field: the measurement behind the readers' independent reads
// (docs/mpi.md). Run it with
//   mpirun ... -np 2 plasmaflow_mpi_tests --gtest_also_run_disabled_tests
//       --gtest_filter='ReadHDF5Mpi.DISABLED_CollectiveAgainstIndependentReads'
// (PLASMAFLOW_TIMING_DIR: the folder of the file; default the system's temporary folder). The
// reads are of the same file each time, so they come from the page cache: what differs between
// the ways is the library's and MPI-IO's own work, not the disk's.
#include <gtest/gtest.h>

#include <hdf5.h>
#include <mpi.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/slabs.hpp"
#include "tests/mpi/mpi_test_support.hpp"

namespace pf {
namespace {

namespace fs = std::filesystem;
using test::world;

enum class Way { Serial, MpiIoCollective, MpiIoIndependent };

// This rank's rows of /rho, read one way; returns the sum of the samples (so nothing is skipped).
double read_rows(const fs::path& file, const Dims3& n, RowRange rows, Way way) {
    const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS), dxpl = H5Pcreate(H5P_DATASET_XFER);
    if (way != Way::Serial) {
        H5Pset_fapl_mpio(fapl, *static_cast<const MPI_Comm*>(world().native()), MPI_INFO_NULL);
        H5Pset_dxpl_mpio(dxpl, way == Way::MpiIoCollective ? H5FD_MPIO_COLLECTIVE : H5FD_MPIO_INDEPENDENT);
    }
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, fapl), d = H5Dopen2(f, "/rho", H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    const hsize_t start[3] = {rows.begin, 0, 0}, count[3] = {rows.count, n[1], n[2]};
    H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t mem = H5Screate_simple(3, count, nullptr);
    std::vector<float> v(rows.count * n[1] * n[2]);
    const herr_t ok = H5Dread(d, H5T_NATIVE_FLOAT, mem, space, dxpl, v.data());
    for (hid_t s : {mem, space}) H5Sclose(s);
    H5Dclose(d);
    H5Fclose(f);
    for (hid_t p : {fapl, dxpl}) H5Pclose(p);
    EXPECT_GE(ok, 0);
    double sum = 0;
    for (float x : v) sum += x;
    return sum;
}

TEST(ReadHDF5Mpi, DISABLED_CollectiveAgainstIndependentReads) {
    const Dims3 n{241, 401, 401};
    const char* env = std::getenv("PLASMAFLOW_TIMING_DIR");
    const fs::path folder = env ? fs::path(env) : fs::temp_directory_path();
    const fs::path file = folder / ("read-timing-" + world().broadcast(std::to_string(::getpid()), 0) + ".h5");
    if (world().rank() == 0) {  // contiguous, as WriteHDF5 stores an uncompressed field
        std::vector<float> all(n[0] * n[1] * n[2]);
        for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<float>(std::sin(0.001 * static_cast<double>(i)));
        const hsize_t dims[3] = {n[0], n[1], n[2]};
        const hid_t f = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
        const hid_t space = H5Screate_simple(3, dims, nullptr);
        const hid_t d = H5Dcreate2(f, "/rho", H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, all.data());
        H5Dclose(d);
        H5Sclose(space);
        H5Fclose(f);
    }
    world().barrier();
    const RowRange rows = slab_rows(n[0], world().rank(), world().size());
    constexpr int kRuns = 10;
    const std::pair<const char*, Way> ways[] = {{"independent, each rank its own file handle (the readers')", Way::Serial},
                                                {"MPI-IO, collective", Way::MpiIoCollective},
                                                {"MPI-IO, independent", Way::MpiIoIndependent}};
    double reference = 0;
    for (int round = 0; round < 2; ++round)
        for (const auto& [label, way] : ways) {
            std::vector<double> seconds;
            for (int run = 0; run < kRuns; ++run) {
                world().barrier();
                const auto t0 = std::chrono::steady_clock::now();
                const double sum = world().allreduce(read_rows(file, n, rows, way), ReduceOp::Sum);
                seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
                if (reference == 0) reference = sum;
                EXPECT_EQ(sum, reference) << label;
            }
            std::sort(seconds.begin(), seconds.end());
            if (world().rank() == 0)
                std::printf("%-58s best %.3f s, median %.3f s of %d (%d ranks, %.0f MB)\n", label, seconds.front(),
                            seconds[kRuns / 2], kRuns, world().size(), static_cast<double>(n[0] * n[1] * n[2] * 4) / 1e6);
        }
    world().barrier();
    if (world().rank() == 0) fs::remove(file);
}

}  // namespace
}  // namespace pf
