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

// ---- reuse of released large buffers ------------------------------------------------------
// Faulting fresh memory in costs more than a cheap node's own work (Gradient: ~0.05 s to fault its
// three 155 MB outputs in, ~0.015 s of stencil), so large buffers released by one compute are kept,
// already faulted, for the next allocation of about the same size (a re-run after a parameter
// change, the next frame's texture, the next timestep of a batch). Rules that keep it bounded:
//  - only buffers of kLargeBytes or more are kept, at most large_pool_capacity() bytes in all;
//  - a request takes the smallest kept buffer of its size up to 5/4 of it, else it is allocated
//    fresh, and before that kept buffers are released (oldest first) until as many bytes as it
//    asks for are gone: the process's memory never exceeds what it would be without the pool by
//    more than one request, so the memory plan's peak stays true;
//  - sanitizer builds keep nothing (the address sanitizer must see every free).
// Reused memory holds stale samples: callers of these functions write every element anyway.

// Bytes the pool may keep: $PLASMAFLOW_BUFFER_POOL (bytes, 0 = keep nothing) when set, else 1/8
// of physical memory, at most 4 GiB.
std::size_t large_pool_capacity();

struct LargePoolStats {
    std::size_t kept_bytes = 0;  // released buffers held now
    std::size_t reused = 0;      // requests served from kept buffers (since the start)
};
LargePoolStats large_pool_stats();
void large_pool_release_all();  // frees what is kept (tests; a caller about to need much memory)

// bytes (any size) of uninitialised memory, 2 MiB aligned, advised and (with `prefault`) faulted
// in when large; *reused tells whether it came from the pool. Throws std::bad_alloc.
void* large_acquire(std::size_t bytes, bool prefault, bool* reused = nullptr);
void large_release(void* p, std::size_t bytes) noexcept;  // the same bytes as asked for

struct LargeDeleter {
    std::size_t bytes = 0;
    void operator()(void* p) const noexcept { large_release(p, bytes); }
};

template <class T>
using LargeArray = std::unique_ptr<T[], LargeDeleter>;

// n uninitialised T (trivially copyable), from the pool or fresh (then faulted in from all threads
// when `prefault`). Throws std::bad_alloc.
template <class T>
LargeArray<T> allocate_large(std::size_t n, bool prefault = true) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t bytes = std::max<std::size_t>(n, 1) * sizeof(T);
    return LargeArray<T>(static_cast<T*>(large_acquire(bytes, prefault)), LargeDeleter{bytes});
}

// n uninitialised samples for a node that writes every one of them (no zero-fill pass). Not
// pre-faulted: the node's own parallel writes fault fresh huge pages in, each thread its part.
template <class T>
SampleArray<T> uninitialised_samples(std::size_t n) {
    LargeArray<T> a = allocate_large<T>(n, false);
    T* data = a.get();
    std::shared_ptr<T> owner(a.release(), a.get_deleter());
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
