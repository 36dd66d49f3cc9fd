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
    if (it == index_.end()) return std::nullopt;
    lru_.splice(lru_.begin(), lru_, it->second);
    return Hit{it->second->outputs, it->second->files};
}

std::optional<OutputCache::CoveringHit> OutputCache::find_covering(const std::string& base, const FieldRequest& r) {
    if (base.empty()) return std::nullopt;
    std::lock_guard lock(mutex_);
    // A linear scan: a cache holds tens of entries, and a base has few requests.
    for (auto it = lru_.begin(); it != lru_.end(); ++it) {
        if (it->base != base || !it->request.covers(r)) continue;
        lru_.splice(lru_.begin(), lru_, it);
        return CoveringHit{Hit{it->outputs, it->files}, it->request};
    }
    return std::nullopt;
}

void OutputCache::insert(const std::string& key, ValueMap outputs, std::size_t bytes,
                         std::vector<InputFileRecord> files, std::string base, FieldRequest request) {
    std::lock_guard lock(mutex_);
    if (auto it = index_.find(key); it != index_.end()) {
        used_ -= it->second->bytes;
        lru_.erase(it->second);
        index_.erase(it);
    }
    if (bytes > budget_) return;  // would evict everything and still not fit
    while (used_ + bytes > budget_ && !lru_.empty()) {
        const Entry& victim = lru_.back();
        used_ -= victim.bytes;
        index_.erase(victim.key);
        lru_.pop_back();
        ++evictions_;
    }
    lru_.push_front(Entry{key, std::move(outputs), bytes, std::move(files), std::move(base), request});
    index_[key] = lru_.begin();
    used_ += bytes;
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
