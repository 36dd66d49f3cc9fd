// Large sample arrays, allocated fast. A fresh 155 MB std::vector costs more to fault in, 4 KiB
// page by page, than most passes over it (measured on the 2-core VM: 3 x 155 MB took 1.3-2.5 s
// in 4 KiB pages, 0.06 s in transparent huge pages faulted in from all threads). So: reserve,
// advise huge pages, pre-fault in parallel, then let the vector zero-fill memory already mapped.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <oneapi/tbb/parallel_for.h>

namespace pf {

// n value-initialised (zero) samples; the madvise calls are hints, their failure is harmless.
template <class T>
std::vector<T> large_sample_vector(std::size_t n) {
    std::vector<T> v;
    v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
    const auto base = reinterpret_cast<std::uintptr_t>(v.data());
    const std::uintptr_t lo = (base + kHuge - 1) & ~(kHuge - 1), hi = (base + n * sizeof(T)) & ~(kHuge - 1);
    if (hi >= lo + 4 * kHuge) {
        madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#if defined(MADV_POPULATE_WRITE)
        tbb::parallel_for(lo, hi, 4 * kHuge, [hi](std::uintptr_t b) {
            madvise(reinterpret_cast<void*>(b), std::min<std::uintptr_t>(4 * kHuge, hi - b), MADV_POPULATE_WRITE);
        });
#endif
    }
#endif
    v.resize(n);
    return v;
}

}  // namespace pf
