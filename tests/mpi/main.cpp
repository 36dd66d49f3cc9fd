// The MPI tests' main: starts MPI, runs every test on every rank (a test's collective calls meet
// on all ranks because all run the same tests in the same order), and fails when any rank failed.
// Only rank 0 prints gtest's progress; the others print their failures.
#include <gtest/gtest.h>

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/mpi_communicator.hpp"
#include "tests/mpi/mpi_test_support.hpp"

namespace {
const pf::Communicator* g_world = nullptr;  // set once in main, before any test runs

// The other ranks' failures, one line each (their full printer would repeat rank 0's output).
class FailurePrinter : public ::testing::EmptyTestEventListener {
public:
    explicit FailurePrinter(int rank) : rank_(rank) {}
    void OnTestPartResult(const ::testing::TestPartResult& r) override {
        if (r.failed())
            std::fprintf(stderr, "rank %d: %s:%d: %s\n", rank_, r.file_name() ? r.file_name() : "?", r.line_number(),
                         r.summary());
    }

private:
    int rank_;
};
}  // namespace

namespace pf::test {
const Communicator& world() { return *g_world; }
}  // namespace pf::test

// --compare-h5 A B TOLERANCE DATASET...: exit 0 when every dataset of B equals A's within
// max |a - b| <= TOLERANCE * max |a| (0: bit-identical values): tests/mpi/run_graphs.sh compares
// the CLI's files this way.
std::vector<double> read_all(const char* file, const char* name) {
    std::vector<double> v;
    hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return v;
    if (hid_t d = H5Dopen2(f, name, H5P_DEFAULT); d >= 0) {
        hid_t s = H5Dget_space(d);
        v.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)));
        if (H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) v.clear();
        H5Sclose(s);
        H5Dclose(d);
    }
    H5Fclose(f);
    return v;
}

int compare_h5(int argc, char** argv) {
    int rc = 0;
    const double tolerance = std::atof(argv[4]);
    for (int k = 5; k < argc; ++k) {
        const auto a = read_all(argv[2], argv[k]), b = read_all(argv[3], argv[k]);
        double peak = 0, worst = 0;
        for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
            peak = std::max(peak, std::abs(a[i]));
            worst = std::max(worst, std::abs(a[i] - b[i]));
        }
        const bool ok = !a.empty() && a.size() == b.size() && worst <= tolerance * peak;
        std::printf("%s: %zu vs %zu samples, max |difference| %.3g of max |value| %.3g: %s\n", argv[k], a.size(),
                    b.size(), worst, peak, ok ? "equal" : "DIFFERENT");
        if (!ok) rc = 1;
    }
    return rc;
}

// --empty-h5 FILE NX NY NZ: a float32 dataset /rho of that shape (spacing attribute 1e-7 m), chunked
// and never written, so that a file of any size costs nothing: bench/bench_mpi.sh asks the memory
// plan (plasmaflow validate) which grids fit, which reads the metadata only.
int empty_h5(char** argv) {
    const hsize_t dims[3] = {std::stoull(argv[3]), std::stoull(argv[4]), std::stoull(argv[5])};
    const hsize_t chunk[3] = {std::min<hsize_t>(dims[0], 64), std::min<hsize_t>(dims[1], 64), std::min<hsize_t>(dims[2], 64)};
    hid_t f = H5Fcreate(argv[2], H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f < 0) return 1;
    hid_t space = H5Screate_simple(3, dims, nullptr), dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 3, chunk);
    H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER);
    hid_t d = H5Dcreate2(f, "/rho", H5T_NATIVE_FLOAT, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    const hsize_t three = 3;
    const double spacing[3] = {1e-7, 1e-7, 1e-7};
    hid_t aspace = H5Screate_simple(1, &three, nullptr);
    hid_t a = H5Acreate2(d, "spacing", H5T_NATIVE_DOUBLE, aspace, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t rc = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_DOUBLE, spacing);
    H5Aclose(a);
    H5Sclose(aspace);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(space);
    return H5Fclose(f) < 0 || d < 0 || rc < 0 ? 1 : 0;
}

int main(int argc, char** argv) {
    if (argc == 6 && std::strcmp(argv[1], "--empty-h5") == 0) return empty_h5(argv);
    if (argc >= 6 && std::strcmp(argv[1], "--compare-h5") == 0) return compare_h5(argc, argv);
    pf::MpiSession mpi(&argc, &argv);
    g_world = &mpi.world();
    ::testing::InitGoogleTest(&argc, argv);
    if (mpi.world().rank() != 0) {
        auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
        delete listeners.Release(listeners.default_result_printer());
        listeners.Append(new FailurePrinter(mpi.world().rank()));
    }
    const std::int64_t failed = RUN_ALL_TESTS() != 0 ? 1 : 0;
    const std::int64_t any = mpi.world().allreduce(failed, pf::ReduceOp::Max);
    if (failed) std::fprintf(stderr, "rank %d of %d: some tests failed\n", mpi.world().rank(), mpi.world().size());
    return any ? 1 : 0;
}
