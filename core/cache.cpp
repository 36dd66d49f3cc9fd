#include "core/cache.hpp"

namespace pf {

OutputCache::OutputCache(std::size_t budget_bytes) : budget_(budget_bytes) {}

std::optional<ValueMap> OutputCache::find(const std::string& key) {
    auto hit = find_with_files(key);
    if (!hit) return std::nullopt;
    return std::move(hit->outputs);
}

std::optional<OutputCache::Hit> OutputCache::find_with_files(const std::string& key) {
    std::lock_guard lock(mutex_);
    auto it = index_.find(key);
    if (it == index_.end() || it->second->derived) return std::nullopt;
    lru_.splice(lru_.begin(), lru_, it->second);
    return Hit{it->second->outputs, it->second->files};
}

std::optional<OutputCache::CoveringHit> OutputCache::find_covering(const std::string& base, const FieldRequest& r) {
    if (base.empty()) return std::nullopt;
    std::lock_guard lock(mutex_);
    // A linear scan: a cache holds tens of entries, and a base has few requests.
    for (auto it = lru_.begin(); it != lru_.end(); ++it) {
        if (it->derived || it->base != base || !it->request.covers(r)) continue;
        lru_.splice(lru_.begin(), lru_, it);
        return CoveringHit{Hit{it->outputs, it->files}, it->request};
    }
    return std::nullopt;
}

void OutputCache::insert(const std::string& key, ValueMap outputs, std::size_t bytes,
                         std::vector<InputFileRecord> files, std::string base, FieldRequest request) {
    std::lock_guard lock(mutex_);
    put(Entry{key, std::move(outputs), bytes, std::move(files), std::move(base), request, nullptr});
}

bool OutputCache::put(Entry e) {
    if (auto it = index_.find(e.key); it != index_.end()) {
        used_ -= it->second->bytes;
        lru_.erase(it->second);
        index_.erase(it);
    }
    if (e.bytes > budget_) return false;  // would evict everything and still not fit
    while (used_ + e.bytes > budget_ && !lru_.empty()) {
        const Entry& victim = lru_.back();
        used_ -= victim.bytes;
        index_.erase(victim.key);
        lru_.pop_back();
        ++evictions_;
    }
    used_ += e.bytes;
    lru_.push_front(std::move(e));
    index_[lru_.front().key] = lru_.begin();
    return true;
}

namespace {
// Derived values live under keys no node output can have (those are hex digests).
std::string derived_key(const std::string& key) { return "derived:" + key; }
}  // namespace

std::shared_ptr<const void> OutputCache::find_derived(const std::string& key) {
    std::lock_guard lock(mutex_);
    auto it = index_.find(derived_key(key));
    if (it == index_.end()) return nullptr;
    lru_.splice(lru_.begin(), lru_, it->second);
    return it->second->derived;
}

void OutputCache::keep_derived(const std::string& key, std::shared_ptr<const void> value, std::size_t bytes) {
    if (!value) return;
    std::lock_guard lock(mutex_);
    put(Entry{derived_key(key), {}, bytes, {}, {}, {}, std::move(value)});
}

std::size_t OutputCache::derived_bytes() const {
    std::lock_guard lock(mutex_);
    std::size_t n = 0;
    for (const Entry& e : lru_)
        if (e.derived) n += e.bytes;
    return n;
}

void OutputCache::clear() {
    std::lock_guard lock(mutex_);
    lru_.clear();
    index_.clear();
    used_ = 0;
}

std::size_t OutputCache::used_bytes() const {
    std::lock_guard lock(mutex_);
    return used_;
}

std::size_t OutputCache::entries() const {
    std::lock_guard lock(mutex_);
    return lru_.size();
}

std::size_t OutputCache::evictions() const {
    std::lock_guard lock(mutex_);
    return evictions_;
}

}  // namespace pf
