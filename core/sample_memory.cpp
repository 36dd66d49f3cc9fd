// The pool of released large buffers (see sample_memory.hpp for its rules).
#include "core/sample_memory.hpp"
#include "core/settings.hpp"

#include <unistd.h>

#include <list>
#include <mutex>
#include <string>

namespace pf {

namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

std::size_t rounded(std::size_t bytes) { return (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes; }

std::size_t default_capacity() {
    if (kSanitized) return 0;
    if (const char* env = env_setting("PLASMAFLOW_BUFFER_POOL"); env && *env) {
        try {
            return static_cast<std::size_t>(std::stoull(env));
        } catch (const std::exception&) {
            return 0;  // unreadable: keep nothing rather than guess
        }
    }
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    const std::size_t physical = pages > 0 && page > 0 ? static_cast<std::size_t>(pages) * static_cast<std::size_t>(page) : 0;
    return std::min<std::size_t>(physical / 8, std::size_t{4} << 30);
}

struct Block {
    void* p;
    std::size_t bytes;  // rounded to huge pages: what was allocated
};

// Process-wide on purpose, like the allocator it sits on: buffers move between nodes and runs.
struct Pool {
    std::mutex mutex;
    std::list<Block> kept;  // front = most recently released
    std::size_t kept_bytes = 0, reused = 0;
    const std::size_t capacity = default_capacity();

    // Frees kept blocks, oldest first, until `bytes` are gone or nothing is kept. Under the lock.
    void drop_oldest(std::size_t bytes) {
        std::size_t dropped = 0;
        while (!kept.empty() && dropped < bytes) {
            dropped += kept.back().bytes;
            kept_bytes -= kept.back().bytes;
            std::free(kept.back().p);
            kept.pop_back();
        }
    }
};

Pool& pool() {
    static Pool* p = new Pool;  // never destroyed: buffers may be released by static destructors
    return *p;
}

}  // namespace

std::size_t large_pool_capacity() { return pool().capacity; }

LargePoolStats large_pool_stats() {
    Pool& pl = pool();
    std::lock_guard lock(pl.mutex);
    return {pl.kept_bytes, pl.reused};
}

void large_pool_release_all() {
    Pool& pl = pool();
    std::lock_guard lock(pl.mutex);
    pl.drop_oldest(SIZE_MAX);
}

void* large_acquire(std::size_t bytes, bool prefault, bool* reused) {
    if (reused) *reused = false;
    bytes = std::max<std::size_t>(bytes, 1);
    if (bytes < kLargeBytes) {
        void* p = std::malloc(bytes);
        if (!p) throw std::bad_alloc();
        return p;
    }
    const std::size_t want = rounded(bytes);
    Pool& pl = pool();
    {
        std::lock_guard lock(pl.mutex);
        auto best = pl.kept.end();
        for (auto it = pl.kept.begin(); it != pl.kept.end(); ++it)
            if (it->bytes >= want && it->bytes <= want + want / 4 && (best == pl.kept.end() || it->bytes < best->bytes))
                best = it;
        if (best != pl.kept.end()) {
            void* p = best->p;
            pl.kept_bytes -= best->bytes;
            pl.kept.erase(best);
            ++pl.reused;
            if (reused) *reused = true;
            return p;
        }
        pl.drop_oldest(want);  // so that kept + live never passes the peak without the pool
    }
    void* p = std::aligned_alloc(kHugePageBytes, want);
    if (!p) throw std::bad_alloc();
    advise_large(p, want, prefault);
    return p;
}

void large_release(void* p, std::size_t bytes) noexcept {
    if (!p) return;
    bytes = std::max<std::size_t>(bytes, 1);
    if (bytes < kLargeBytes) {
        std::free(p);
        return;
    }
    const std::size_t size = rounded(bytes);
    Pool& pl = pool();
    if (size > pl.capacity) {
        std::free(p);
        return;
    }
    std::lock_guard lock(pl.mutex);
    if (pl.kept_bytes + size > pl.capacity) pl.drop_oldest(pl.kept_bytes + size - pl.capacity);
    try {
        pl.kept.push_front({p, size});
        pl.kept_bytes += size;
    } catch (...) {  // no memory for the list node: just free the buffer
        std::free(p);
    }
}

}  // namespace pf
