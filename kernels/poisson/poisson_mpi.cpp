// Distributed Poisson solves (see poisson_mpi.hpp).
//
// Free space, per rank r of P (rows I_r = slab_rows(N0, r, P), M = free_padded_dims(N)):
//  0. The kernel spectrum is the DCT-I of the (M0/2+1) x (M1/2+1) x (M2/2+1) octant (as in
//     poisson.cpp), computed by FFTW-MPI with the octant's y-axis first, so that FFTW's block
//     distribution hands rank r the octant rows q in [q0, q0 + nq). Rank r's y-columns are then
//     J_r = {q, M1 - q : q in its block}: the kernel rows it needs are exactly the ones it has.
//  A. Per own row i (parallel): load rho (scaled), r2c along z, zero the padded y rows, c2c along
//     y: a plane of M1 x (M2/2+1) complexes, scattered into bands of z-frequencies. A band's
//     storage is the send buffer of the exchange below (ordered by destination rank).
//  B. Per band: all-to-all into the receiving layout [i][column][s] (the ranks' rows arrive in
//     rank order, so the rows of every column are in x order), then per own column (parallel):
//     zero-extend to M0, c2c along x, multiply by the kernel, inverse, and all-to-all back into
//     the band's own storage (already sent). Only one band of columns exists besides the rows.
//  C. Per own row: gather the bands, inverse c2c along y, c2r along z, store scaled.
// Periodic and Dirichlet: FFTW-MPI in-place transforms on FFTW's x-blocks, the spectrum in the
// transposed layout [y][x][z] (TRANSPOSED_OUT forward, TRANSPOSED_IN inverse: two global
// transposes fewer), rows moved between the balanced slabs and FFTW's blocks by all-to-all.
//
// Collective discipline: every MPI call and every decision that leads to one (cancellation,
// overflow, cache hits, bad input) is taken from values all ranks agree on, via allreduce.
// FFTW's threads run the local transforms only; MPI is called from the calling thread.
#include "kernels/poisson/poisson_mpi.hpp"

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <complex>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <fftw3-mpi.h>
#include <mpi.h>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/info.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

#include "core/errors.hpp"
#include "core/sample_memory.hpp"
#include "core/slabs.hpp"
#include "kernels/fft/fft.hpp"

namespace pf::poisson {

namespace {

using std::size_t;
using fft::Kind;

constexpr size_t kMaxBands = 16;        // z-frequency bands of the free solve's exchanges: 1/16 held twice
constexpr size_t kLoadRounds = 8;       // rounds of the periodic/Dirichlet load: 1/8 of the rows converted at once

// ---- FFTW-MPI of one precision ---------------------------------------------------------

template <class T>
struct Mpi;

template <>
struct Mpi<double> {
    using plan_t = fftw_plan;
    using complex_t = fftw_complex;
    static MPI_Datatype real() { return MPI_DOUBLE; }
    static void init() { fftw_mpi_init(); }
    static void nthreads(int n) { fftw_plan_with_nthreads(n); }
    static ptrdiff_t local_size(const ptrdiff_t* n, MPI_Comm c, ptrdiff_t* ln0, ptrdiff_t* s0) {
        return fftw_mpi_local_size_many(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, c, ln0, s0);
    }
    static ptrdiff_t local_size_transposed(const ptrdiff_t* n, MPI_Comm c, ptrdiff_t* ln0, ptrdiff_t* s0,
                                           ptrdiff_t* ln1, ptrdiff_t* s1) {
        return fftw_mpi_local_size_many_transposed(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, c, ln0, s0,
                                                   ln1, s1);
    }
    static plan_t r2r(const ptrdiff_t* n, double* io, MPI_Comm c, const fftw_r2r_kind* k, unsigned f) {
        return fftw_mpi_plan_many_r2r(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, io, io, c, k, f);
    }
    static plan_t r2c(const ptrdiff_t* n, double* in, std::complex<double>* out, MPI_Comm c, unsigned f) {
        return fftw_mpi_plan_many_dft_r2c(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, in,
                                          reinterpret_cast<complex_t*>(out), c, f);
    }
    static plan_t c2r(const ptrdiff_t* n, std::complex<double>* in, double* out, MPI_Comm c, unsigned f) {
        return fftw_mpi_plan_many_dft_c2r(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK,
                                          reinterpret_cast<complex_t*>(in), out, c, f);
    }
    static void execute(plan_t p) { fftw_execute(p); }
    static void destroy(plan_t p) { fftw_destroy_plan(p); }
};

template <>
struct Mpi<float> {
    using plan_t = fftwf_plan;
    using complex_t = fftwf_complex;
    static MPI_Datatype real() { return MPI_FLOAT; }
    static void init() { fftwf_mpi_init(); }
    static void nthreads(int n) { fftwf_plan_with_nthreads(n); }
    static ptrdiff_t local_size(const ptrdiff_t* n, MPI_Comm c, ptrdiff_t* ln0, ptrdiff_t* s0) {
        return fftwf_mpi_local_size_many(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, c, ln0, s0);
    }
    static ptrdiff_t local_size_transposed(const ptrdiff_t* n, MPI_Comm c, ptrdiff_t* ln0, ptrdiff_t* s0,
                                           ptrdiff_t* ln1, ptrdiff_t* s1) {
        return fftwf_mpi_local_size_many_transposed(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, c, ln0,
                                                    s0, ln1, s1);
    }
    static plan_t r2r(const ptrdiff_t* n, float* io, MPI_Comm c, const fftwf_r2r_kind* k, unsigned f) {
        return fftwf_mpi_plan_many_r2r(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, io, io, c, k, f);
    }
    static plan_t r2c(const ptrdiff_t* n, float* in, std::complex<float>* out, MPI_Comm c, unsigned f) {
        return fftwf_mpi_plan_many_dft_r2c(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK, in,
                                           reinterpret_cast<complex_t*>(out), c, f);
    }
    static plan_t c2r(const ptrdiff_t* n, std::complex<float>* in, float* out, MPI_Comm c, unsigned f) {
        return fftwf_mpi_plan_many_dft_c2r(3, n, 1, FFTW_MPI_DEFAULT_BLOCK, FFTW_MPI_DEFAULT_BLOCK,
                                           reinterpret_cast<complex_t*>(in), out, c, f);
    }
    static void execute(plan_t p) { fftwf_execute(p); }
    static void destroy(plan_t p) { fftwf_destroy_plan(p); }
};

// FFTW-MPI needs FFTW's threads set up first (fftw_init_threads, then fftw_mpi_init). fft::plan
// does the serial part once per process (thread-safe planner, threads on TBB, wisdom), so a
// trivial plan through it comes first: both flavours then share one FFTW setup.
template <class T>
void setup_fftw_mpi() {
    static std::once_flag once;
    std::call_once(once, [] {
        fft::Buffer<T> scratch(4);
        fft::plan<T>({Kind::R2C, {{2, 1, 1}}, {}, fft::Effort::Estimate, 1}, scratch.data(), scratch.data());
        Mpi<T>::init();
    });
}

// MEASURE is safe across ranks: FFTW-MPI reduces the measured costs over the communicator and
// rejects wisdom that differs between ranks, so every rank chooses the same plan.
unsigned plan_flags(fft::Effort e) { return e == fft::Effort::Measure ? FFTW_MEASURE : FFTW_ESTIMATE; }

template <class T>
class MpiPlan {
public:
    MpiPlan() = default;
    explicit MpiPlan(typename Mpi<T>::plan_t p) : p_(p) {
        if (!p_) throw std::runtime_error("FFTW-MPI could not make a plan for this transform");
    }
    ~MpiPlan() {
        if (p_) Mpi<T>::destroy(p_);
    }
    MpiPlan(const MpiPlan&) = delete;
    MpiPlan& operator=(const MpiPlan&) = delete;
    void execute() const { Mpi<T>::execute(p_); }

private:
    typename Mpi<T>::plan_t p_ = nullptr;
};

// The threads fft::plan gives a whole-arena transform. fftw_plan_with_nthreads is global: fft.cpp
// sets it under a lock of its own, not exposed, so a serial plan made at the same moment on
// another thread may take this count (or this plan its count); either way only speed changes.
template <class T>
void set_plan_threads() {
    Mpi<T>::nthreads(std::max(1, tbb::this_task_arena::max_concurrency()));
}

// ---- MPI helpers -----------------------------------------------------------------------

MPI_Comm mpi_comm(const Communicator& comm) { return *static_cast<const MPI_Comm*>(comm.native()); }

class Datatype {
public:
    explicit Datatype(MPI_Datatype t) : t_(t) { MPI_Type_commit(&t_); }
    ~Datatype() { MPI_Type_free(&t_); }
    Datatype(const Datatype&) = delete;
    Datatype& operator=(const Datatype&) = delete;
    MPI_Datatype get() const { return t_; }

private:
    MPI_Datatype t_;
};

int as_int(size_t v) {
    if (v > static_cast<size_t>(INT_MAX)) throw std::length_error("grid too large for one MPI exchange");
    return static_cast<int>(v);
}

// `count` consecutive reals, spaced `pitch` reals apart when repeated.
template <class T>
Datatype line_type(size_t count, size_t pitch) {
    MPI_Datatype c, r;
    MPI_Type_contiguous(as_int(count), Mpi<T>::real(), &c);
    MPI_Type_create_resized(c, 0, static_cast<MPI_Aint>(pitch * sizeof(T)), &r);
    MPI_Type_free(&c);
    return Datatype(r);
}

struct Exchange {
    std::vector<int> send_count, send_at, recv_count, recv_at;
    explicit Exchange(int ranks) : send_count(ranks), send_at(ranks), recv_count(ranks), recv_at(ranks) {}
};

void alltoallv(const void* out, MPI_Datatype out_type, void* in, MPI_Datatype in_type, const Exchange& x, MPI_Comm c) {
    MPI_Alltoallv(out, x.send_count.data(), x.send_at.data(), out_type, in, x.recv_count.data(), x.recv_at.data(),
                  in_type, c);
}

// ---- shared pieces ---------------------------------------------------------------------

// Cancellation decided together: a rank that saw the flag (or skipped work because of it) makes
// every rank throw at the same point.
void agree_on_cancel(const kernels::Progress& h, const Communicator& comm, bool skipped) {
    const double mine = skipped || (h.cancelled && h.cancelled()) ? 1.0 : 0.0;
    if (comm.allreduce(mine, ReduceOp::Max) > 0) throw Cancelled();
}
void report(const kernels::Progress& h, double f) {
    if (h.progress) h.progress(f);
}
bool stop(const kernels::Progress& h) { return h.cancelled && h.cancelled(); }

template <class T, class S>
inline T load(S v, double s) {
    return std::isfinite(v) ? static_cast<T>(static_cast<double>(v) * s) : T(0);
}

// The serial solver's kernel value L <1/r> at displacement (a, b, c) cells (poisson.cpp, Green):
// the same arithmetic, so that both solvers transform the same samples.
struct GreenValue {
    Vec3 h;
    Kernel kernel;
    double L, self;
    GreenValue(const Vec3& spacing, Kernel k)
        : h(spacing), kernel(k), L(std::max({spacing[0], spacing[1], spacing[2]})), self(self_average_inv_r(spacing)) {}
    double operator()(size_t a, size_t b, size_t c) const {
        if (a == 0 && b == 0 && c == 0) return L * self;
        const Vec3 d{static_cast<double>(a) * h[0], static_cast<double>(b) * h[1], static_cast<double>(c) * h[2]};
        if (kernel == Kernel::Point) return L / std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        return L * cell_average_inv_r(d, h);
    }
};

// FFTW's default block distribution of n rows over `size` ranks (what FFTW_MPI_DEFAULT_BLOCK gives).
RowRange fftw_block(size_t n, int rank, int size) {
    const size_t p = static_cast<size_t>(std::max(size, 1)), b = (n + p - 1) / p;
    const size_t begin = std::min(n, static_cast<size_t>(rank) * b);
    return {begin, std::min(b, n - begin)};
}

// What fftw_mpi_local_size_many(_transposed) answers for a 3D a x b x rest array with default
// blocks (FFTW 3.3's mpi/api.c): room for the x-blocks, the y-blocks, and the intermediate
// distributions its rank-geq2 solvers may use when an axis is split.
std::uint64_t fftw_local_alloc(size_t a, size_t b, size_t rest, bool transposed, int rank, int size) {
    const size_t p = static_cast<size_t>(std::max(size, 1)), ba = (a + p - 1) / p, bb = (b + p - 1) / p;
    const auto blk = [&](size_t v) { return fftw_block(v, rank, size).count; };
    const bool split_in = ba < a, split_out = transposed ? bb < b : split_in;
    size_t N = 1;
    if (split_in && split_out) {
        if (!transposed) N = std::max(N, blk(b) * a * rest);
        N = std::max({N, a * blk(b * rest), b * blk(a * rest)});
    }
    N = std::max({N, blk(a) * b * rest, (transposed ? blk(b) * a : blk(a) * b) * rest});
    return N;
}

// The y-columns of the free solve that go with the kernel's octant rows `q`: q and M1 - q.
std::vector<size_t> columns_of(RowRange q, size_t m1) {
    std::vector<size_t> cols;
    for (size_t v = q.begin; v < q.end(); ++v) {
        cols.push_back(v);
        if (v > 0 && 2 * v < m1) cols.push_back(m1 - v);
    }
    return cols;
}

template <class T>
bool all_finite(const SampleArray<T>& v) {
    std::atomic<bool> ok{true};
    tbb::parallel_for(tbb::blocked_range<size_t>(0, v.size(), 1 << 16), [&](const auto& r) {
        for (size_t i = r.begin(); i != r.end(); ++i)
            if (!std::isfinite(v[i])) {
                ok = false;
                return;
            }
    });
    return ok;
}

template <class T>
void agree_on_finite(const SampleArray<T>& v, const Communicator& comm) {
    const double bad = all_finite(v) ? 0.0 : 1.0;
    if (comm.allreduce(bad, ReduceOp::Max) > 0)
        throw NotRepresentable(std::is_same_v<T, float>
                                   ? "the potential exceeds the float32 range; use precision float64"
                                   : "the potential exceeds the float64 range (about 1.8e308): the density "
                                     "is too large for any floating-point result");
}

// ---- kernel spectrum blocks ------------------------------------------------------------

// Rows [q0, q0 + nq) of the octant spectrum (poisson.cpp), laid out [q][p][s], p < M0/2+1,
// s < M2/2+1. `data` has FFTW's allocation size (it may exceed the rows: FFTW's transposes).
template <class T>
struct KernelBlock {
    RowRange q;
    fft::Buffer<T> data;
};

// Kept in the caller's store (the run's cache, as the serial spectrum: Options::store), so a
// repeated solve (timesteps) skips the DCT. The block depends on (M, spacing, kernel, P, rank)
// only. A hit must happen on every rank or on none (the miss path is collective), so hits are
// agreed by allreduce: one rank whose cache evicted its block makes every rank compute.
template <class T>
std::string block_key(const Dims3& m, const Vec3& h, Kernel kernel, const Communicator& comm) {
    std::string k = "poisson-mpi-block:" + std::to_string(sizeof(T)) + ":" + std::to_string(static_cast<int>(kernel)) +
                    ":" + std::to_string(comm.rank()) + "/" + std::to_string(comm.size());
    for (std::size_t a = 0; a < 3; ++a) {
        std::uint64_t bits = 0;
        std::memcpy(&bits, &h[a], sizeof bits);
        k += ":" + std::to_string(m[a]) + "/" + std::to_string(bits);
    }
    return k;
}

template <class T>
std::shared_ptr<const KernelBlock<T>> kernel_block(const Dims3& m, const Vec3& h, Kernel kernel,
                                                   const Communicator& comm, DerivedStore* store) {
    const std::string key = block_key<T>(m, h, kernel, comm);
    std::shared_ptr<const KernelBlock<T>> hit = store ? store->find<KernelBlock<T>>(key) : nullptr;
    if (comm.allreduce(hit ? 1.0 : 0.0, ReduceOp::Min) > 0) return hit;

    const size_t H0 = m[0] / 2 + 1, H1 = m[1] / 2 + 1, H2 = m[2] / 2 + 1;
    const ptrdiff_t N[3] = {static_cast<ptrdiff_t>(H1), static_cast<ptrdiff_t>(H0), static_cast<ptrdiff_t>(H2)};
    ptrdiff_t nq = 0, q0 = 0;
    const MPI_Comm mc = mpi_comm(comm);
    const ptrdiff_t alloc = Mpi<T>::local_size(N, mc, &nq, &q0);
    auto block = std::make_shared<KernelBlock<T>>();
    block->q = {static_cast<size_t>(q0), static_cast<size_t>(nq)};
    block->data = fft::Buffer<T>(static_cast<size_t>(std::max<ptrdiff_t>(alloc, 1)));
    // DCT-I on the octant's axes of more than one sample; R2HC of one sample is the identity, the
    // same as the serial code leaving such axes out. Always FFTW_ESTIMATE, as the serial kernel.
    fftw_r2r_kind kinds[3];
    for (int a = 0; a < 3; ++a) kinds[a] = N[a] > 1 ? FFTW_REDFT00 : FFTW_R2HC;
    T* out = block->data.data();
    set_plan_threads<T>();
    const MpiPlan<T> plan(Mpi<T>::r2r(N, out, mc, kinds, FFTW_ESTIMATE));  // before filling
    const GreenValue g(h, kernel);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, block->q.count), [&](const auto& r) {
        for (size_t ql = r.begin(); ql != r.end(); ++ql)
            for (size_t p = 0; p < H0; ++p)
                for (size_t s = 0; s < H2; ++s)
                    out[(ql * H0 + p) * H2 + s] = static_cast<T>(g(p, block->q.begin + ql, s));
    });
    plan.execute();
    std::shared_ptr<const KernelBlock<T>> result = std::move(block);
    if (store) store->keep_derived(key, result, result->data.size() * sizeof(T));
    return result;
}

// ---- free space ------------------------------------------------------------------------

// The layout shared by the free solve's band exchanges.
struct FreeLayout {
    Dims3 n, m;
    size_t h2 = 0;
    int ranks = 1, me = 0;
    std::vector<RowRange> rows;                 // each rank's x-rows
    std::vector<std::vector<size_t>> columns;   // each rank's y-columns
    std::vector<size_t> column_start;           // prefix sums of the column counts
    std::vector<size_t> owner, position;        // per column j: its rank and index there
    std::vector<RowRange> bands;                // z-frequency bands [s0, s0 + w)

    // Offset (in band segments of w complexes) of own row il, column j in a band's send layout:
    // by destination rank, then row, then the destination's column order.
    size_t send_segment(size_t il, size_t j) const {
        const size_t k = owner[j];
        return rows[static_cast<size_t>(me)].count * column_start[k] + il * columns[k].size() + position[j];
    }
    size_t own_rows() const { return rows[static_cast<size_t>(me)].count; }
    size_t own_columns() const { return columns[static_cast<size_t>(me)].size(); }

    // The forward exchange of one band (rows to columns) in segments; the way back swaps the sides.
    Exchange forward() const {
        Exchange x(ranks);
        const size_t ni = own_rows(), nc = own_columns();
        for (int k = 0; k < ranks; ++k) {
            const auto ku = static_cast<size_t>(k);
            x.send_count[ku] = as_int(ni * columns[ku].size());
            x.send_at[ku] = as_int(ni * column_start[ku]);
            x.recv_count[ku] = as_int(rows[ku].count * nc);
            x.recv_at[ku] = as_int(rows[ku].begin * nc);
        }
        return x;
    }
    Exchange backward() const {
        const Exchange f = forward();
        Exchange x(ranks);
        x.send_count = f.recv_count, x.send_at = f.recv_at, x.recv_count = f.send_count, x.recv_at = f.send_at;
        return x;
    }
};

FreeLayout free_layout(const Dims3& n, const std::vector<RowRange>& q_blocks, int rank) {
    FreeLayout L;
    L.n = n;
    L.m = free_padded_dims(n);
    L.h2 = L.m[2] / 2 + 1;
    L.ranks = static_cast<int>(q_blocks.size());
    L.me = rank;
    L.owner.assign(L.m[1], 0);
    L.position.assign(L.m[1], 0);
    L.column_start.assign(q_blocks.size() + 1, 0);
    for (int k = 0; k < L.ranks; ++k) {
        const auto ku = static_cast<size_t>(k);
        L.rows.push_back(slab_rows(n[0], k, L.ranks));
        L.columns.push_back(columns_of(q_blocks[ku], L.m[1]));
        for (size_t p = 0; p < L.columns[ku].size(); ++p) {
            L.owner[L.columns[ku][p]] = ku;
            L.position[L.columns[ku][p]] = p;
        }
        L.column_start[ku + 1] = L.column_start[ku] + L.columns[ku].size();
    }
    const size_t bands = std::min(L.h2, kMaxBands);
    for (size_t b = 0; b < bands; ++b) L.bands.push_back(slab_rows(L.h2, static_cast<int>(b), static_cast<int>(bands)));
    return L;
}

template <class T>
SampleArray<T> free_distributed(const ScalarField3D& rho, const Grid3& global, double s, const Options& opt,
                                const kernels::Progress& hooks, const Communicator& comm, double factor) {
    using C = std::complex<T>;
    const MPI_Comm mc = mpi_comm(comm);
    const Dims3 n = global.dims;
    const Dims3 m = free_padded_dims(n);
    const size_t h2 = m[2] / 2 + 1, H0 = m[0] / 2 + 1;
    const auto P = [](size_t v) { return static_cast<std::ptrdiff_t>(v); };
    if (n[0] * m[1] > static_cast<size_t>(INT_MAX)) throw std::length_error("grid too large for one MPI exchange");

    auto K = kernel_block<T>(m, global.spacing, opt.kernel, comm, opt.store);
    // Every rank's kernel rows decide every rank's columns: ask FFTW's answer rather than assume it.
    std::vector<long long> qs(2 * static_cast<size_t>(comm.size()));
    const long long mine[2] = {static_cast<long long>(K->q.begin), static_cast<long long>(K->q.count)};
    MPI_Allgather(mine, 2, MPI_LONG_LONG, qs.data(), 2, MPI_LONG_LONG, mc);
    std::vector<RowRange> q_blocks;
    for (int k = 0; k < comm.size(); ++k)
        q_blocks.push_back({static_cast<size_t>(qs[2 * static_cast<size_t>(k)]),
                            static_cast<size_t>(qs[2 * static_cast<size_t>(k) + 1])});
    const FreeLayout L = free_layout(n, q_blocks, comm.rank());
    const size_t ni = L.own_rows(), nc = L.own_columns();
    const std::vector<size_t>& cols = L.columns[static_cast<size_t>(comm.rank())];
    report(hooks, 0.1);
    agree_on_cancel(hooks, comm, false);

    // Plans first (a new MEASURE plan overwrites its arrays), single-threaded: TBB runs rows/columns.
    size_t wmax = 0;
    for (const auto& b : L.bands) wmax = std::max(wmax, b.count);
    tbb::enumerable_thread_specific<fft::Buffer<C>> plane([&] { return fft::Buffer<C>(m[1] * h2); });
    tbb::enumerable_thread_specific<fft::Buffer<C>> column([&] { return fft::Buffer<C>(m[0] * wmax); });
    const bool do2 = m[2] > 1, do1 = m[1] > 1, do0 = m[0] > 1;
    fft::Plan<T> r2c, c2r, fwd1, bwd1;
    {
        C* W = plane.local().data();
        T* Wr = reinterpret_cast<T*>(W);
        if (do2) {
            r2c = fft::plan<T>({Kind::R2C, {{P(m[2]), 1, 1}}, {{P(n[1]), P(2 * h2), P(h2)}}, opt.effort, 1}, Wr, W);
            c2r = fft::plan<T>({Kind::C2R, {{P(m[2]), 1, 1}}, {{P(n[1]), P(h2), P(2 * h2)}}, opt.effort, 1}, W, Wr);
        }
        if (do1) {
            fwd1 = fft::plan<T>({Kind::Forward, {{P(m[1]), P(h2), P(h2)}}, {{P(h2), 1, 1}}, opt.effort, 1}, W, W);
            bwd1 = fft::plan<T>({Kind::Backward, {{P(m[1]), P(h2), P(h2)}}, {{P(h2), 1, 1}}, opt.effort, 1}, W, W);
        }
    }
    // The x transforms of a band of width w (at most two widths).
    struct XPlans {
        size_t w;
        fft::Plan<T> fwd, bwd;
    };
    std::vector<XPlans> xplans;
    if (do0) {
        C* b = column.local().data();
        for (const auto& band : L.bands) {
            const size_t w = band.count;
            if (std::any_of(xplans.begin(), xplans.end(), [&](const XPlans& x) { return x.w == w; })) continue;
            xplans.push_back({w, fft::plan<T>({Kind::Forward, {{P(m[0]), P(w), P(w)}}, {{P(w), 1, 1}}, opt.effort, 1}, b, b),
                              fft::plan<T>({Kind::Backward, {{P(m[0]), P(w), P(w)}}, {{P(w), 1, 1}}, opt.effort, 1}, b, b)});
        }
    }
    report(hooks, 0.15);

    // A: load, r2c along z, c2c along y, scatter into the bands' send layout. The bands lie one
    // after the other in one array: band b's rows come back from the columns into its own place.
    fft::Buffer<C> slabs(ni * m[1] * h2);
    const auto band = [&](size_t b) { return slabs.data() + ni * m[1] * L.bands[b].begin; };
    std::atomic<bool> skipped{false};
    rho.visit([&](const auto& src) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, ni), [&](const auto& r) {
            C* pl = plane.local().data();
            for (size_t il = r.begin(); il != r.end(); ++il) {
                if (stop(hooks)) {
                    skipped = true;
                    return;
                }
                for (size_t j = 0; j < n[1]; ++j) {
                    T* row = reinterpret_cast<T*>(pl + j * h2);
                    const auto* in = &src[(il * n[1] + j) * n[2]];
                    for (size_t k = 0; k < n[2]; ++k) row[k] = load<T>(in[k], s);
                    std::fill(row + n[2], row + 2 * h2, T(0));
                }
                std::fill(pl + n[1] * h2, pl + m[1] * h2, C(0));
                if (do2) r2c.r2c(reinterpret_cast<T*>(pl), pl);
                if (do1) fwd1.c2c(pl, pl);
                for (size_t b = 0; b < L.bands.size(); ++b) {
                    const size_t s0 = L.bands[b].begin, w = L.bands[b].count;
                    C* dst = band(b);
                    for (size_t j = 0; j < m[1]; ++j)
                        std::copy(pl + j * h2 + s0, pl + j * h2 + s0 + w, dst + L.send_segment(il, j) * w);
                }
            }
        });
    });
    agree_on_cancel(hooks, comm, skipped);
    report(hooks, 0.3);

    // B: per band, rows to columns, along x, multiply, back along x, columns to rows.
    const Exchange fwd_x = L.forward(), bwd_x = L.backward();
    const T* Kd = K->data.data();
    fft::Buffer<C> cb(n[0] * nc * wmax);  // one band of the own columns, [i][column][s]
    for (size_t b = 0; b < L.bands.size(); ++b) {
        const size_t s0 = L.bands[b].begin, w = L.bands[b].count;
        const Datatype seg = line_type<T>(2 * w, 2 * w);
        alltoallv(band(b), seg.get(), cb.data(), seg.get(), fwd_x, mc);
        const XPlans* xp = nullptr;
        for (const auto& x : xplans)
            if (x.w == w) xp = &x;
        tbb::parallel_for(tbb::blocked_range<size_t>(0, nc), [&](const auto& r) {
            C* col = column.local().data();
            for (size_t l = r.begin(); l != r.end(); ++l) {
                if (stop(hooks)) {
                    skipped = true;
                    return;
                }
                for (size_t i = 0; i < n[0]; ++i)
                    std::copy(cb.data() + (i * nc + l) * w, cb.data() + (i * nc + l + 1) * w, col + i * w);
                std::fill(col + n[0] * w, col + m[0] * w, C(0));
                if (xp) xp->fwd.c2c(col, col);
                const size_t j = cols[l], ql = std::min(j, m[1] - j) - K->q.begin;
                for (size_t i = 0; i < m[0]; ++i) {
                    const T* kr = Kd + (ql * H0 + std::min(i, m[0] - i)) * h2 + s0;
                    C* cr = col + i * w;
                    for (size_t k = 0; k < w; ++k) cr[k] *= kr[k];
                }
                if (xp) xp->bwd.c2c(col, col);
                for (size_t i = 0; i < n[0]; ++i)
                    std::copy(col + i * w, col + (i + 1) * w, cb.data() + (i * nc + l) * w);
            }
        });
        alltoallv(cb.data(), seg.get(), band(b), seg.get(), bwd_x, mc);
        agree_on_cancel(hooks, comm, skipped);
        report(hooks, 0.3 + 0.5 * static_cast<double>(b + 1) / static_cast<double>(L.bands.size()));
    }
    K.reset();
    cb = fft::Buffer<C>();

    // C: gather the bands, back along y, c2r along z, store (every sample written).
    SampleArray<T> out = uninitialised_samples<T>(ni * n[1] * n[2]);
    factor /= static_cast<double>(m[0]) * static_cast<double>(m[1]) * static_cast<double>(m[2]);
    const T f = static_cast<T>(factor);  // as the serial solver: in T when T holds it normally
    const bool direct_scale = std::isnormal(f);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, ni), [&](const auto& r) {
        C* pl = plane.local().data();
        for (size_t il = r.begin(); il != r.end(); ++il) {
            if (stop(hooks)) {
                skipped = true;
                return;
            }
            for (size_t b = 0; b < L.bands.size(); ++b) {
                const size_t s0 = L.bands[b].begin, w = L.bands[b].count;
                const C* src = band(b);
                for (size_t j = 0; j < m[1]; ++j) {
                    const C* seg = src + L.send_segment(il, j) * w;
                    std::copy(seg, seg + w, pl + j * h2 + s0);
                }
            }
            if (do1) bwd1.c2c(pl, pl);
            if (do2) c2r.c2r(pl, reinterpret_cast<T*>(pl));
            for (size_t j = 0; j < n[1]; ++j) {
                const T* row = reinterpret_cast<const T*>(pl + j * h2);
                T* o = &out[(il * n[1] + j) * n[2]];
                if (direct_scale)
                    for (size_t k = 0; k < n[2]; ++k) o[k] = row[k] * f;
                else
                    for (size_t k = 0; k < n[2]; ++k) o[k] = static_cast<T>(static_cast<double>(row[k]) * factor);
            }
        }
    });
    slabs = fft::Buffer<C>();
    agree_on_cancel(hooks, comm, skipped);
    return out;
}

// ---- rows between the balanced slabs and FFTW's blocks -----------------------------------

std::vector<RowRange> all_blocks(ptrdiff_t begin, ptrdiff_t count, MPI_Comm mc, int ranks) {
    std::vector<long long> v(2 * static_cast<size_t>(ranks));
    const long long mine[2] = {static_cast<long long>(begin), static_cast<long long>(count)};
    MPI_Allgather(mine, 2, MPI_LONG_LONG, v.data(), 2, MPI_LONG_LONG, mc);
    std::vector<RowRange> out;
    for (size_t k = 0; k < static_cast<size_t>(ranks); ++k)
        out.push_back({static_cast<size_t>(v[2 * k]), static_cast<size_t>(v[2 * k + 1])});
    return out;
}

RowRange intersect(RowRange a, RowRange b) {
    const size_t lo = std::max(a.begin, b.begin), hi = std::min(a.end(), b.end());
    return hi > lo ? RowRange{lo, hi - lo} : RowRange{lo, 0};
}

// rho's own rows, scaled by s and non-finite as zero, into FFTW's x-block rows of `dst` (z-lines
// `pitch` reals apart). The conversion needs a copy; in kLoadRounds rounds it is a fraction of
// the rows (every rank makes the same number of rounds).
template <class T>
void rows_to_blocks(const ScalarField3D& rho, const std::vector<RowRange>& rows, const std::vector<RowRange>& blocks,
                    int me, T* dst, size_t pitch, const Dims3& n, double s, MPI_Comm mc) {
    const auto P = static_cast<int>(rows.size());
    const RowRange own = rows[static_cast<size_t>(me)], block = blocks[static_cast<size_t>(me)];
    size_t most = 0;
    for (const auto& r : rows) most = std::max(most, r.count);
    const size_t per = std::max<size_t>(1, (most + kLoadRounds - 1) / kLoadRounds);
    const size_t rounds = (most + per - 1) / per;
    const size_t line = n[2], plane = n[1] * n[2];
    const Datatype send_line = line_type<T>(line, line), recv_line = line_type<T>(line, pitch);
    std::vector<T> send(per * plane);
    // Source rank k's rows in round t.
    auto round_rows = [&](size_t k, size_t t) {
        const RowRange r = rows[k];
        const size_t b = std::min(r.count, t * per), e = std::min(r.count, (t + 1) * per);
        return RowRange{r.begin + b, e - b};
    };
    for (size_t t = 0; t < rounds; ++t) {
        const RowRange mine = round_rows(static_cast<size_t>(me), t);
        rho.visit([&](const auto& src) {
            tbb::parallel_for(tbb::blocked_range<size_t>(0, mine.count * n[1]), [&](const auto& r) {
                for (size_t q = r.begin(); q != r.end(); ++q) {
                    const auto* in = &src[(mine.begin - own.begin) * plane + q * line];
                    T* o = send.data() + q * line;
                    for (size_t k = 0; k < line; ++k) o[k] = load<T>(in[k], s);
                }
            });
        });
        Exchange x(P);
        for (size_t k = 0; k < static_cast<size_t>(P); ++k) {
            const RowRange to = intersect(mine, blocks[k]);
            x.send_count[k] = as_int(to.count * n[1]);
            x.send_at[k] = as_int((to.begin - mine.begin) * n[1]);
            const RowRange from = intersect(round_rows(k, t), block);
            x.recv_count[k] = as_int(from.count * n[1]);
            x.recv_at[k] = as_int((from.begin - block.begin) * n[1]);
        }
        alltoallv(send.data(), send_line.get(), dst, recv_line.get(), x, mc);
    }
}

// FFTW's x-block rows of `src` (z-lines `pitch` reals apart, already scaled) to the own rows.
template <class T>
SampleArray<T> blocks_to_rows(const T* src, size_t pitch, const std::vector<RowRange>& rows,
                              const std::vector<RowRange>& blocks, int me, const Dims3& n, MPI_Comm mc) {
    const auto P = static_cast<int>(rows.size());
    const RowRange own = rows[static_cast<size_t>(me)], block = blocks[static_cast<size_t>(me)];
    SampleArray<T> out = uninitialised_samples<T>(own.count * n[1] * n[2]);
    const Datatype send_line = line_type<T>(n[2], pitch), recv_line = line_type<T>(n[2], n[2]);
    Exchange x(P);
    for (size_t k = 0; k < static_cast<size_t>(P); ++k) {
        const RowRange to = intersect(block, rows[k]);
        x.send_count[k] = as_int(to.count * n[1]);
        x.send_at[k] = as_int((to.begin - block.begin) * n[1]);
        const RowRange from = intersect(blocks[k], own);
        x.recv_count[k] = as_int(from.count * n[1]);
        x.recv_at[k] = as_int((from.begin - own.begin) * n[1]);
    }
    alltoallv(src, send_line.get(), out.data(), recv_line.get(), x, mc);
    return out;
}

// z-lines of FFTW's block rows times factor, in place, as the serial solvers store them.
template <class T>
void scale_lines(T* R, size_t lines, size_t pitch, size_t count, double factor) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, lines), [&](const auto& r) {
        for (size_t q = r.begin(); q != r.end(); ++q)
            for (size_t k = 0; k < count; ++k) R[q * pitch + k] = static_cast<T>(static_cast<double>(R[q * pitch + k]) * factor);
    });
}

// ---- periodic and Dirichlet --------------------------------------------------------------

template <class T>
SampleArray<T> periodic_distributed(const ScalarField3D& rho, const Grid3& global, double s, const Options& opt,
                                    const kernels::Progress& hooks, const Communicator& comm, double factor) {
    using C = std::complex<T>;
    const MPI_Comm mc = mpi_comm(comm);
    const Dims3 n = global.dims;
    const size_t hh = n[2] / 2 + 1;
    const ptrdiff_t N[3] = {static_cast<ptrdiff_t>(n[0]), static_cast<ptrdiff_t>(n[1]), static_cast<ptrdiff_t>(n[2])};
    const ptrdiff_t Nc[3] = {N[0], N[1], static_cast<ptrdiff_t>(hh)};
    ptrdiff_t ln0 = 0, s0 = 0, ln1 = 0, s1 = 0;
    const ptrdiff_t alloc = Mpi<T>::local_size_transposed(Nc, mc, &ln0, &s0, &ln1, &s1);
    fft::Buffer<C> buf(static_cast<size_t>(std::max<ptrdiff_t>(alloc, 1)));
    C* B = buf.data();
    T* R = reinterpret_cast<T*>(B);
    set_plan_threads<T>();
    const unsigned flags = plan_flags(opt.effort);
    const MpiPlan<T> fwd(Mpi<T>::r2c(N, R, B, mc, flags | FFTW_MPI_TRANSPOSED_OUT));
    const MpiPlan<T> bwd(Mpi<T>::c2r(N, B, R, mc, flags | FFTW_MPI_TRANSPOSED_IN));
    std::vector<RowRange> rows;
    for (int k = 0; k < comm.size(); ++k) rows.push_back(slab_rows(n[0], k, comm.size()));
    const auto blocks = all_blocks(s0, ln0, mc, comm.size());
    rows_to_blocks<T>(rho, rows, blocks, comm.rank(), R, 2 * hh, n, s, mc);
    fwd.execute();
    agree_on_cancel(hooks, comm, false);
    report(hooks, 0.5);
    // The serial multipliers 1 / (eps0 |k|^2 N) times c, on the local y-frequencies [s1, s1 + ln1).
    const double Ntot = static_cast<double>(global.size());
    auto kk = [&](size_t a, size_t p) {
        const double fr = p <= n[a] / 2 ? static_cast<double>(p) : static_cast<double>(p) - static_cast<double>(n[a]);
        const double k = 2 * kPi * fr / (static_cast<double>(n[a]) * global.spacing[a]);
        return k * k;
    };
    double kmin2 = std::numeric_limits<double>::infinity();
    for (size_t a = 0; a < 3; ++a)
        if (n[a] > 1) kmin2 = std::min(kmin2, kk(a, 1));
    const double c = std::isfinite(kmin2) ? std::ldexp(1.0, -std::ilogb(1.0 / (kEps0 * kmin2 * Ntot))) : 1.0;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, static_cast<size_t>(ln1)), [&](const auto& r) {
        for (size_t jl = r.begin(); jl != r.end(); ++jl) {
            const size_t j = static_cast<size_t>(s1) + jl;
            for (size_t i = 0; i < n[0]; ++i)
                for (size_t k = 0; k < hh; ++k) {
                    const double k2 = kk(0, i) + kk(1, j) + kk(2, k);
                    B[(jl * n[0] + i) * hh + k] *= k2 == 0 ? T(0) : static_cast<T>(c / (kEps0 * k2 * Ntot));
                }
        }
    });
    bwd.execute();
    agree_on_cancel(hooks, comm, false);
    scale_lines(R, static_cast<size_t>(ln0) * n[1], 2 * hh, n[2], factor / c);
    return blocks_to_rows<T>(R, 2 * hh, rows, blocks, comm.rank(), n, mc);
}

template <class T>
SampleArray<T> dirichlet_distributed(const ScalarField3D& rho, const Grid3& global, double s, const Options& opt,
                                     const kernels::Progress& hooks, const Communicator& comm, double factor) {
    const MPI_Comm mc = mpi_comm(comm);
    const Dims3 n = global.dims;
    const ptrdiff_t N[3] = {static_cast<ptrdiff_t>(n[0]), static_cast<ptrdiff_t>(n[1]), static_cast<ptrdiff_t>(n[2])};
    ptrdiff_t ln0 = 0, s0 = 0, ln1 = 0, s1 = 0;
    const ptrdiff_t alloc = Mpi<T>::local_size_transposed(N, mc, &ln0, &s0, &ln1, &s1);
    fft::Buffer<T> buf(static_cast<size_t>(std::max<ptrdiff_t>(alloc, 1)));
    T* R = buf.data();
    const fftw_r2r_kind kinds[3] = {FFTW_RODFT00, FFTW_RODFT00, FFTW_RODFT00};
    set_plan_threads<T>();
    const unsigned flags = plan_flags(opt.effort);
    const MpiPlan<T> fwd(Mpi<T>::r2r(N, R, mc, kinds, flags | FFTW_MPI_TRANSPOSED_OUT));
    const MpiPlan<T> bwd(Mpi<T>::r2r(N, R, mc, kinds, flags | FFTW_MPI_TRANSPOSED_IN));
    std::vector<RowRange> rows;
    for (int k = 0; k < comm.size(); ++k) rows.push_back(slab_rows(n[0], k, comm.size()));
    const auto blocks = all_blocks(s0, ln0, mc, comm.size());
    rows_to_blocks<T>(rho, rows, blocks, comm.rank(), R, n[2], n, s, mc);
    fwd.execute();
    agree_on_cancel(hooks, comm, false);
    report(hooks, 0.5);
    // RODFT00 twice multiplies by prod 2 (N_a + 1): the serial normalisation.
    double norm = 1;
    for (size_t a = 0; a < 3; ++a) norm *= 2.0 * static_cast<double>(n[a] + 1);
    auto kk = [&](size_t a, size_t p) {
        const double k = kPi * static_cast<double>(p + 1) / (static_cast<double>(n[a] + 1) * global.spacing[a]);
        return k * k;
    };
    const double c = std::ldexp(1.0, -std::ilogb(1.0 / (kEps0 * (kk(0, 0) + kk(1, 0) + kk(2, 0)) * norm)));
    tbb::parallel_for(tbb::blocked_range<size_t>(0, static_cast<size_t>(ln1)), [&](const auto& r) {
        for (size_t jl = r.begin(); jl != r.end(); ++jl) {
            const size_t j = static_cast<size_t>(s1) + jl;
            for (size_t i = 0; i < n[0]; ++i)
                for (size_t k = 0; k < n[2]; ++k)
                    R[(jl * n[0] + i) * n[2] + k] *= static_cast<T>(c / (kEps0 * (kk(0, i) + kk(1, j) + kk(2, k)) * norm));
        }
    });
    bwd.execute();
    agree_on_cancel(hooks, comm, false);
    scale_lines(R, static_cast<size_t>(ln0) * n[1], n[2], n[2], factor / c);
    return blocks_to_rows<T>(R, n[2], rows, blocks, comm.rank(), n, mc);
}

template <class T>
SampleArray<T> solve(const ScalarField3D& rho, const Grid3& global, const Options& opt, const kernels::Progress& hooks,
                     const Communicator& comm) {
    const double max_abs = comm.allreduce(scan_samples(rho).max_abs, ReduceOp::Max);
    if (max_abs == 0) return SampleArray<T>(rho.size(), T(0));  // exactly zero on every rank, no transforms
    setup_fftw_mpi<T>();
    const int e = max_abs > 0 ? std::ilogb(max_abs) : 0;
    const double s = std::ldexp(1.0, -e);
    const Vec3& h = global.spacing;
    const double L = std::max({h[0], h[1], h[2]});
    SampleArray<T> out;
    if (opt.boundary == Boundary::Free)
        out = free_distributed<T>(rho, global, s, opt, hooks, comm, std::ldexp(kCoulomb * (h[0] * h[1] * h[2]) / L, e));
    else if (opt.boundary == Boundary::Periodic)
        out = periodic_distributed<T>(rho, global, s, opt, hooks, comm, std::ldexp(1.0, e));
    else
        out = dirichlet_distributed<T>(rho, global, s, opt, hooks, comm, std::ldexp(1.0, e));
    agree_on_finite(out, comm);
    return out;
}

std::string dims_text(const Dims3& d) {
    return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

}  // namespace

ScalarField3D potential_distributed(const ScalarField3D& rho_rows, const Grid3& global, const Options& opt,
                                    const Communicator& comm, const kernels::Progress& hooks) {
    if (opt.method == Method::Direct)
        throw std::invalid_argument("the distributed potential supports method 'fft' only");
    if (!comm.native()) return potential(rho_rows, opt, hooks);  // one process without MPI: the whole field
    const RowRange own = slab_rows(global.dims[0], comm.rank(), comm.size());
    const Dims3& d = rho_rows.grid().dims;
    const bool ok = global.dims[0] >= 1 && global.dims[1] >= 1 && global.dims[2] >= 1 && d[0] == own.count &&
                    d[1] == global.dims[1] && d[2] == global.dims[2];
    if (comm.allreduce(ok ? 0.0 : 1.0, ReduceOp::Max) > 0)
        throw std::invalid_argument("potential_distributed: some rank's rows are not its slab of " +
                                    dims_text(global.dims));
    SampleBuffer out;
    if (opt.precision == Precision::Float32)
        out = solve<float>(rho_rows, global, opt, hooks, comm);
    else
        out = solve<double>(rho_rows, global, opt, hooks, comm);
    report(hooks, 1.0);
    return ScalarField3D(rho_rows.grid(), std::move(out), "V", "V");
}

std::uint64_t distributed_working_bytes(const Dims3& n, const Options& opt, int rank, int size, std::string* what) {
    // The sizes the solvers above allocate; FFTW's allocation sizes from its default blocks: the
    // larger of the x-block and the transposed y-block (its intermediate layout).
    using U = std::uint64_t;
    const U t = opt.precision == Precision::Float32 ? 4 : 8, c = 2 * t;
    const std::string prec = opt.precision == Precision::Float32 ? "float32" : "float64";
    const U threads = static_cast<U>(std::max(1, tbb::info::default_concurrency()));
    auto fftw_alloc = [&](size_t a, size_t b, size_t rest, bool transposed) {
        return fftw_local_alloc(a, b, rest, transposed, rank, size);
    };
    U bytes = 0;
    std::string text;
    if (opt.method == Method::Direct) {
        text = "nothing (method 'direct' is not distributed)";
    } else if (opt.boundary == Boundary::Free) {
        const Dims3 m = free_padded_dims(n);
        const size_t h2 = m[2] / 2 + 1, H0 = m[0] / 2 + 1, H1 = m[1] / 2 + 1;
        const U ni = slab_rows(n[0], rank, size).count;
        const U nc = columns_of(fftw_block(H1, rank, size), m[1]).size();
        const U wmax = (h2 + std::min(h2, kMaxBands) - 1) / std::min(h2, kMaxBands);
        const U kernel = fftw_alloc(H1, H0, h2, false) * t;
        bytes = ni * m[1] * h2 * c + n[0] * nc * wmax * c + kernel + threads * (m[1] * h2 + m[0] * wmax) * c;
        text = "this rank's " + std::to_string(ni) + " rows of the padded grid " + dims_text(m) + " (complex " + prec +
               ", pruned to " + std::to_string(n[0]) + " rows), one band of its columns and its block of the kernel's "
               "octant spectrum";
    } else {
        const bool periodic = opt.boundary == Boundary::Periodic;
        const size_t last = periodic ? n[2] / 2 + 1 : n[2];
        const U array = fftw_alloc(n[0], n[1], last, true) * (periodic ? c : t);
        U most = 0;
        for (int k = 0; k < size; ++k) most = std::max<U>(most, slab_rows(n[0], k, size).count);
        const U per = std::max<U>(1, (most + kLoadRounds - 1) / kLoadRounds);
        bytes = array + per * n[1] * n[2] * t;
        text = periodic ? "this rank's block of the half spectrum " + dims_text({n[0], n[1], last}) + " (complex " +
                              prec + ")"
                        : "this rank's block of the sine transform's array " + dims_text(n) + " (" + prec + ")";
    }
    if (what) *what = text;
    return bytes;
}

}  // namespace pf::poisson
