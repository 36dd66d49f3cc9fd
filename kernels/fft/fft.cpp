// FFTW setup, plan cache and wisdom (see fft.hpp).
//
// Process-wide FFTW state and why it is guarded:
//  - fftw_init_threads / fftw_make_planner_thread_safe / fftw_threads_set_callback change global
//    planner state and must run once, before any plan, so they sit in a std::call_once per
//    precision (nodes may run concurrently on executor threads).
//  - fftw_plan_with_nthreads is a global setting read by the next planner call, and the plan
//    cache and wisdom import/export are shared maps/files: one mutex per precision covers them,
//    so "set nthreads, plan, insert, export wisdom" is atomic with respect to other nodes.
//  - fftw_execute_* on an existing plan is thread-safe in FFTW and needs no lock.
#include "kernels/fft/fft.hpp"

#include <unistd.h>

#include <string>

#include "core/sample_memory.hpp"
#include "core/settings.hpp"

#include <fftw3.h>

#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <tuple>

#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>

namespace pf::fft {

std::size_t good_size(std::size_t n) {
    if (n <= 1) return 1;
    std::size_t best = SIZE_MAX;
    for (std::size_t a = 1; a < 2 * n; a *= 2)
        for (std::size_t b = a; b < 2 * n; b *= 3)
            for (std::size_t c = b; c < 2 * n; c *= 5)
                for (std::size_t d = c; d < 2 * n; d *= 7)
                    if (d >= n && d < best) best = d;
    return best;
}

std::size_t good_even_size(std::size_t n) { return n <= 1 ? 1 : 2 * good_size((n + 1) / 2); }

Effort effort_from_name(std::string_view name) { return name == "measure" ? Effort::Measure : Effort::Estimate; }

int alignment_of(const void* p) { return fftw_alignment_of(static_cast<double*>(const_cast<void*>(p))); }

std::filesystem::path wisdom_path(Precision p) {
    const char* file = p == Precision::Float32 ? "fftw-wisdom-f" : "fftw-wisdom-d";
    if (const char* dir = env_setting("PLASMAFLOW_FFTW_WISDOM"); dir && *dir) return std::filesystem::path(dir) / file;
    std::filesystem::path base;
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
        base = x;
    else if (const char* h = std::getenv("HOME"); h && *h)
        base = std::filesystem::path(h) / ".cache";
    else
        return {};
    return base / "plasmaflow" / file;
}

namespace {

// FFTW's threads as TBB tasks: FFTW splits a transform into njobs pieces and asks us to run
// work(jobdata + i * elsize) for each; tbb::parallel_for runs them in the caller's arena.
void tbb_parallel_loop(void* (*work)(char*), char* jobdata, std::size_t elsize, int njobs, void*) {
    tbb::parallel_for(0, njobs, [&](int i) { work(jobdata + elsize * static_cast<std::size_t>(i)); });
}

// The FFTW API of one precision, so the cache below is written once.
template <class T>
struct Api;

template <>
struct Api<double> {
    using plan_t = fftw_plan;
    static constexpr Precision precision = Precision::Float64;
    static void init() {
        fftw_init_threads();
        fftw_make_planner_thread_safe();
        fftw_threads_set_callback(tbb_parallel_loop, nullptr);
    }
    static void nthreads(int n) { fftw_plan_with_nthreads(n); }
    static int import_wisdom(const char* f) { return fftw_import_wisdom_from_filename(f); }
    static int export_wisdom(const char* f) { return fftw_export_wisdom_to_filename(f); }
    static plan_t r2c(int r, const fftw_iodim64* d, int h, const fftw_iodim64* hd, void* in, void* out, unsigned f) {
        return fftw_plan_guru64_dft_r2c(r, d, h, hd, static_cast<double*>(in), static_cast<fftw_complex*>(out), f);
    }
    static plan_t c2r(int r, const fftw_iodim64* d, int h, const fftw_iodim64* hd, void* in, void* out, unsigned f) {
        return fftw_plan_guru64_dft_c2r(r, d, h, hd, static_cast<fftw_complex*>(in), static_cast<double*>(out), f);
    }
    static plan_t c2c(int r, const fftw_iodim64* d, int h, const fftw_iodim64* hd, void* in, void* out, int sign,
                      unsigned f) {
        return fftw_plan_guru64_dft(r, d, h, hd, static_cast<fftw_complex*>(in), static_cast<fftw_complex*>(out), sign,
                                    f);
    }
    static plan_t r2r(int r, const fftw_iodim64* d, int h, const fftw_iodim64* hd, void* in, void* out,
                      const fftw_r2r_kind* k, unsigned f) {
        return fftw_plan_guru64_r2r(r, d, h, hd, static_cast<double*>(in), static_cast<double*>(out), k, f);
    }
    static void* malloc(std::size_t n) { return fftw_malloc(n * sizeof(double)); }
    static void free(void* p) { fftw_free(p); }
};

template <>
struct Api<float> {
    using plan_t = fftwf_plan;
    static constexpr Precision precision = Precision::Float32;
    static void init() {
        fftwf_init_threads();
        fftwf_make_planner_thread_safe();
        fftwf_threads_set_callback(tbb_parallel_loop, nullptr);
    }
    static void nthreads(int n) { fftwf_plan_with_nthreads(n); }
    static int import_wisdom(const char* f) { return fftwf_import_wisdom_from_filename(f); }
    static int export_wisdom(const char* f) { return fftwf_export_wisdom_to_filename(f); }
    static plan_t r2c(int r, const fftw_iodim64* d, int h, const fftw_iodim64* hd, void* in, void* out, unsigned f) {
        return fftwf_plan_guru64_dft_r2c(r, d, h, hd, static_cast<float*>(in), static_cast<fftwf_complex*>(out), f);
    }
    static plan_t c2r(int r, const fftw_iodim64* d, int h, const fftw_iodim64* hd, void* in, void* out, unsigned f) {
        return fftwf_plan_guru64_dft_c2r(r, d, h, hd, static_cast<fftwf_complex*>(in), static_cast<float*>(out), f);
    }
    static plan_t c2c(int r, const fftw_iodim64* d, int h, const fftw_iodim64* hd, void* in, void* out, int sign,
                      unsigned f) {
        return fftwf_plan_guru64_dft(r, d, h, hd, static_cast<fftwf_complex*>(in), static_cast<fftwf_complex*>(out),
                                     sign, f);
    }
    static plan_t r2r(int r, const fftw_iodim64* d, int h, const fftw_iodim64* hd, void* in, void* out,
                      const fftwf_r2r_kind* k, unsigned f) {
        return fftwf_plan_guru64_r2r(r, d, h, hd, static_cast<float*>(in), static_cast<float*>(out), k, f);
    }
    static void* malloc(std::size_t n) { return fftwf_malloc(n * sizeof(float)); }
    static void free(void* p) { fftwf_free(p); }
};

using Key = std::tuple<Kind, std::vector<Dim>, std::vector<Dim>, Effort, int, int, int, bool>;

template <class T>
struct Cache {
    std::once_flag once;
    std::mutex mutex;  // guards plans, fftw_plan_with_nthreads and the wisdom file
    std::map<Key, typename Api<T>::plan_t> plans;
};

template <class T>
Cache<T>& cache() {
    // Heap-allocated and never destroyed: plans may be executed by static destructors' callers
    // until exit, and FFTW's own cleanup is not needed at process end.
    static Cache<T>* c = new Cache<T>;
    return *c;
}

template <class T>
void setup_once(Cache<T>& c) {
    std::call_once(c.once, [] {
        Api<T>::init();
        const auto path = wisdom_path(Api<T>::precision);
        std::error_code ec;
        if (!path.empty() && std::filesystem::exists(path, ec)) Api<T>::import_wisdom(path.c_str());  // bad file: ignored
    });
}

// Best effort: a folder that cannot be created or written leaves the wisdom in memory only.
template <class T>
void export_wisdom() {
    const auto path = wisdom_path(Api<T>::precision);
    if (path.empty()) return;
    std::error_code ec;
    std::filesystem::create_directories(path.parent_path(), ec);
    if (ec) return;
    // One temporary per process: MPI ranks (or two runs) exporting at once each rename a whole
    // file into place, and the last one wins.
    auto tmp = path;
    tmp += ".tmp-" + std::to_string(::getpid());
    if (Api<T>::export_wisdom(tmp.c_str()) == 0) {
        std::filesystem::remove(tmp, ec);
        return;
    }
    std::filesystem::rename(tmp, path, ec);
    if (ec) std::filesystem::remove(tmp, ec);
}

std::vector<fftw_iodim64> iodims(const std::vector<Dim>& v) {
    std::vector<fftw_iodim64> out;
    for (const auto& d : v) out.push_back({d.n, d.is, d.os});
    return out;
}

}  // namespace

template <class T>
Plan<T> plan(const PlanSpec& spec, void* in, void* out) {
    Cache<T>& c = cache<T>();
    setup_once(c);
    const int threads = spec.threads > 0 ? spec.threads : std::max(1, tbb::this_task_arena::max_concurrency());
    Key key{spec.kind, spec.dims, spec.howmany, spec.effort, threads, alignment_of(in), alignment_of(out), in == out};
    std::lock_guard lock(c.mutex);
    if (auto it = c.plans.find(key); it != c.plans.end()) return Plan<T>(it->second);
    Api<T>::nthreads(threads);
    const unsigned flags = spec.effort == Effort::Measure ? FFTW_MEASURE : FFTW_ESTIMATE;
    const auto d = iodims(spec.dims);
    const auto h = iodims(spec.howmany);
    const int r = static_cast<int>(d.size()), hr = static_cast<int>(h.size());
    typename Api<T>::plan_t p = nullptr;
    switch (spec.kind) {
        case Kind::R2C: p = Api<T>::r2c(r, d.data(), hr, h.data(), in, out, flags); break;
        case Kind::C2R: p = Api<T>::c2r(r, d.data(), hr, h.data(), in, out, flags); break;
        case Kind::Forward: p = Api<T>::c2c(r, d.data(), hr, h.data(), in, out, FFTW_FORWARD, flags); break;
        case Kind::Backward: p = Api<T>::c2c(r, d.data(), hr, h.data(), in, out, FFTW_BACKWARD, flags); break;
        case Kind::Redft00:
        case Kind::Rodft00: {
            std::vector<fftw_r2r_kind> kinds(d.size(), spec.kind == Kind::Redft00 ? FFTW_REDFT00 : FFTW_RODFT00);
            p = Api<T>::r2r(r, d.data(), hr, h.data(), in, out, kinds.data(), flags);
            break;
        }
    }
    if (!p) throw std::runtime_error("FFTW could not make a plan for this transform");
    c.plans.emplace(key, p);
    if (spec.effort == Effort::Measure) export_wisdom<T>();
    return Plan<T>(p);
}

template <>
void Plan<double>::r2c(double* in, std::complex<double>* out) const {
    fftw_execute_dft_r2c(static_cast<fftw_plan>(p_), in, reinterpret_cast<fftw_complex*>(out));
}
template <>
void Plan<double>::c2r(std::complex<double>* in, double* out) const {
    fftw_execute_dft_c2r(static_cast<fftw_plan>(p_), reinterpret_cast<fftw_complex*>(in), out);
}
template <>
void Plan<double>::c2c(std::complex<double>* in, std::complex<double>* out) const {
    fftw_execute_dft(static_cast<fftw_plan>(p_), reinterpret_cast<fftw_complex*>(in),
                     reinterpret_cast<fftw_complex*>(out));
}
template <>
void Plan<double>::r2r(double* in, double* out) const {
    fftw_execute_r2r(static_cast<fftw_plan>(p_), in, out);
}
template <>
void Plan<float>::r2c(float* in, std::complex<float>* out) const {
    fftwf_execute_dft_r2c(static_cast<fftwf_plan>(p_), in, reinterpret_cast<fftwf_complex*>(out));
}
template <>
void Plan<float>::c2r(std::complex<float>* in, float* out) const {
    fftwf_execute_dft_c2r(static_cast<fftwf_plan>(p_), reinterpret_cast<fftwf_complex*>(in), out);
}
template <>
void Plan<float>::c2c(std::complex<float>* in, std::complex<float>* out) const {
    fftwf_execute_dft(static_cast<fftwf_plan>(p_), reinterpret_cast<fftwf_complex*>(in),
                      reinterpret_cast<fftwf_complex*>(out));
}
template <>
void Plan<float>::r2r(float* in, float* out) const {
    fftwf_execute_r2r(static_cast<fftwf_plan>(p_), in, out);
}

namespace {

// Large buffers (kLargeBytes and more) come from the pool of sample_memory.hpp, others from FFTW.
void release(void* p, std::size_t bytes) {
    if (!p) return;
    if (bytes >= kLargeBytes)
        large_release(p, bytes);
    else
        Api<double>::free(p);
}
}  // namespace

template <class T>
Buffer<T>::Buffer(std::size_t n) : n_(n) {
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= kLargeBytes) {
        // The pool's buffers (sample_memory.hpp): a kept one is already faulted in; a fresh one is
        // faulted in by the transform's own (parallel) writes.
        p_ = static_cast<T*>(large_acquire(bytes, false));
    } else {
        p_ = static_cast<T*>(Api<double>::malloc((bytes + 7) / 8));
    }
    if (n && !p_) throw std::bad_alloc();
}
template <class T>
Buffer<T>::~Buffer() {
    release(p_, n_ * sizeof(T));
}
template <class T>
Buffer<T>& Buffer<T>::operator=(Buffer&& o) noexcept {
    if (this != &o) {
        release(p_, n_ * sizeof(T));
        p_ = o.p_, n_ = o.n_;
        o.p_ = nullptr, o.n_ = 0;
    }
    return *this;
}

template Plan<float> plan<float>(const PlanSpec&, void*, void*);
template Plan<double> plan<double>(const PlanSpec&, void*, void*);
template class Buffer<float>;
template class Buffer<double>;
template class Buffer<std::complex<float>>;
template class Buffer<std::complex<double>>;

}  // namespace pf::fft
