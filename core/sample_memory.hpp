// Large sample arrays, allocated fast. A fresh 155 MB std::vector costs more to fault in, 4 KiB
// page by page, than most passes over it (measured on the 2-core VM: 3 x 155 MB took 1.3-2.5 s
// in 4 KiB pages, 0.06 s in transparent huge pages faulted in from all threads), and its zero
// fill is a pass of its own. So large buffers are 2 MiB aligned, advised to huge pages and
// pre-faulted in parallel, and a node that writes every sample takes them uninitialised.
// advise_large() is the one place that gives that advice (vectors, fft::Buffer, scratch copies,
// field outputs); the madvise calls are hints, their failure is harmless.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <type_traits>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <oneapi/tbb/parallel_for.h>

#include "core/sample_array.hpp"

namespace pf {

inline constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;
inline constexpr std::size_t kLargeBytes = 16 * kHugePageBytes;  // from here on: huge pages

// Asks for transparent huge pages over the 2 MiB-aligned part of [p, p + bytes) when it spans at
// least 4 of them, and with `prefault` faults it in from all threads (MADV_POPULATE_WRITE).
inline void advise_large(void* p, std::size_t bytes, bool prefault) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    const auto base = reinterpret_cast<std::uintptr_t>(p);
    const std::uintptr_t lo = (base + kHugePageBytes - 1) & ~(kHugePageBytes - 1),
                         hi = (base + bytes) & ~(kHugePageBytes - 1);
    if (!p || hi < lo + 4 * kHugePageBytes) return;
    madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#if defined(MADV_POPULATE_WRITE)
    if (prefault)
        tbb::parallel_for(lo, hi, 4 * kHugePageBytes, [hi](std::uintptr_t b) {
            madvise(reinterpret_cast<void*>(b), std::min<std::uintptr_t>(4 * kHugePageBytes, hi - b), MADV_POPULATE_WRITE);
        });
#else
    (void)prefault;
#endif
#else
    (void)p, (void)bytes, (void)prefault;
#endif
}

struct FreeDeleter {
    void operator()(void* p) const { std::free(p); }
};

// n uninitialised T (trivially copyable), released with std::free: 2 MiB aligned and advised
// when large. Throws std::bad_alloc.
template <class T>
std::unique_ptr<T[], FreeDeleter> allocate_large(std::size_t n, bool prefault = true) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t bytes = std::max<std::size_t>(n, 1) * sizeof(T);
    const bool large = bytes >= kLargeBytes;
    void* p = large ? std::aligned_alloc(kHugePageBytes, (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes)
                    : std::malloc(bytes);
    if (!p) throw std::bad_alloc();
    if (large) advise_large(p, bytes, prefault);
    return std::unique_ptr<T[], FreeDeleter>(static_cast<T*>(p));
}

// n uninitialised samples for a node that writes every one of them (no zero-fill pass). Not
// pre-faulted: the node's own parallel writes fault the huge pages in, each thread its part.
template <class T>
SampleArray<T> uninitialised_samples(std::size_t n) {
    std::shared_ptr<T> owner(allocate_large<T>(n, false).release(), FreeDeleter{});
    T* data = owner.get();
    return SampleArray<T>::external(data, n, std::move(owner));
}

// n value-initialised (zero) samples in a std::vector, with the same advice.
template <class T>
std::vector<T> large_sample_vector(std::size_t n) {
    std::vector<T> v;
    v.reserve(n);
    advise_large(v.data(), n * sizeof(T), true);
    v.resize(n);
    return v;
}

}  // namespace pf
