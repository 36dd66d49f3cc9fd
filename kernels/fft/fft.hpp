// FFTW support shared by the FFT nodes: one-time process setup (thread-safe planner, FFTW's
// threads run on TBB so transforms share the executor's task arena), a plan cache keyed by
// (precision, kind, sizes/strides, alignment, effort, threads), wisdom kept in a cache file, and
// FFT-friendly sizes. Plans come from the guru64 interface: `dims` are the transform axes and
// `howmany` the loops of independent transforms, both as {n, input stride, output stride} in
// elements (reals or complexes as the kind says), exactly as fftw_iodim64.
#pragma once

#include <complex>
#include <cstddef>
#include <filesystem>
#include <string_view>
#include <vector>

#include "core/data_types.hpp"

namespace pf::fft {

// FFTW_ESTIMATE (instant, heuristic plans) or FFTW_MEASURE (times candidates; minutes for
// large sizes the first time, then instant from wisdom).
enum class Effort { Estimate, Measure };

// The smallest 2^a 3^b 5^c 7^d >= n (n >= 1). FFTW's codelets make these sizes fast.
std::size_t good_size(std::size_t n);
// The smallest even such size >= n (n >= 2); 1 for n <= 1.
std::size_t good_even_size(std::size_t n);

enum class Kind { R2C, C2R, Forward, Backward, Redft00, Rodft00 };

struct Dim {
    std::ptrdiff_t n, is, os;
    bool operator==(const Dim&) const = default;
    auto operator<=>(const Dim&) const = default;
};

struct PlanSpec {
    Kind kind = Kind::R2C;
    std::vector<Dim> dims;
    std::vector<Dim> howmany;
    Effort effort = Effort::Estimate;
    int threads = 1;  // FFTW threads (run as TBB tasks); 0 = the arena's max concurrency
};

// A cached plan; cheap to copy; never destroyed (plans live for the process).
template <class T>
class Plan {
public:
    Plan() = default;
    explicit Plan(void* p) : p_(p) {}
    // New-array execution: arrays must have the alignment and in-place-ness planned for.
    void r2c(T* in, std::complex<T>* out) const;
    void c2r(std::complex<T>* in, T* out) const;
    void c2c(std::complex<T>* in, std::complex<T>* out) const;
    void r2r(T* in, T* out) const;

private:
    void* p_ = nullptr;
};

// The plan for spec on arrays like in/out (same alignment, in == out for in-place). Made once
// per key; with Effort::Measure a new plan overwrites in/out, so plan before filling them.
template <class T>
Plan<T> plan(const PlanSpec& spec, void* in, void* out);

// FFTW's SIMD alignment class of a pointer (fftw_alignment_of).
int alignment_of(const void* p);

// Aligned, uninitialised storage for FFTW arrays (fftw_malloc; buffers of 16 MiB and more are
// 2 MiB aligned with madvise(MADV_HUGEPAGE): first-touch page faults cost ~0.2 s per GB otherwise).
template <class T>
class Buffer {
public:
    Buffer() = default;
    explicit Buffer(std::size_t n);
    ~Buffer();
    Buffer(Buffer&& o) noexcept : p_(o.p_), n_(o.n_) { o.p_ = nullptr, o.n_ = 0; }
    Buffer& operator=(Buffer&& o) noexcept;
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    T* data() const { return p_; }
    std::size_t size() const { return n_; }
    T& operator[](std::size_t i) const { return p_[i]; }

private:
    T* p_ = nullptr;
    std::size_t n_ = 0;
};

// The wisdom file of a precision: $PLASMAFLOW_FFTW_WISDOM/fftw-wisdom-{f,d} when that variable
// is set, else $XDG_CACHE_HOME or ~/.cache, /plasmaflow/fftw-wisdom-{f,d}.
std::filesystem::path wisdom_path(Precision p);

Effort effort_from_name(std::string_view name);  // "estimate" | "measure"

}  // namespace pf::fft
