// Node output cache: outputs kept under a key made of the node type, its parameter values, the
// keys of its inputs, (for file readers) the file's identity and the request the outputs were
// computed for (core/data_request.hpp). The key without the request is the entry's base: an
// entry computed for a request that covers another one (a bigger box, finer samples) can serve
// it (find_covering). Least-recently-used eviction
// under a byte budget. Thread-safe. It also keeps the values kernels derive from their inputs
// (core/derived_store.hpp: kernel spectra) in the same LRU and budget, so --cache-mb bounds both.
#pragma once

#include <cstddef>
#include <list>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "core/derived_store.hpp"
#include "core/node_type.hpp"

namespace pf {

class OutputCache final : public DerivedStore {
public:
    explicit OutputCache(std::size_t budget_bytes = std::size_t{4} << 30);

    // A cached result: the outputs and the input files they were read from (for provenance:
    // an output served from the cache still names the files behind it).
    struct Hit {
        ValueMap outputs;
        std::vector<InputFileRecord> files;
    };

    std::optional<ValueMap> find(const std::string& key);
    std::optional<Hit> find_with_files(const std::string& key);
    // Keeps `outputs` unless they alone exceed the budget; evicts least recently used entries.
    void insert(const std::string& key, ValueMap outputs, std::size_t bytes,
                std::vector<InputFileRecord> files = {}, std::string base = {}, FieldRequest request = {});
    // The most recently used entry of the same base whose request covers `r`, with that request.
    struct CoveringHit {
        Hit hit;
        FieldRequest request;
    };
    std::optional<CoveringHit> find_covering(const std::string& base, const FieldRequest& r);
    void clear();

    // DerivedStore: kept and evicted with the outputs, never served as outputs.
    std::shared_ptr<const void> find_derived(const std::string& key) override;
    void keep_derived(const std::string& key, std::shared_ptr<const void> value, std::size_t bytes) override;

    std::size_t budget() const { return budget_; }
    std::size_t used_bytes() const;
    std::size_t entries() const;
    std::size_t evictions() const;
    std::size_t derived_bytes() const;  // of used_bytes(), what the kept derived values hold

private:
    struct Entry {
        std::string key;
        ValueMap outputs;
        std::size_t bytes;
        std::vector<InputFileRecord> files;
        std::string base;  // empty: serves only its exact key
        FieldRequest request;
        std::shared_ptr<const void> derived;  // set: a derived value, not outputs
    };
    // Under mutex_: makes room for `bytes` and puts the entry first (false: it alone is too big).
    bool put(Entry e);
    mutable std::mutex mutex_;
    std::size_t budget_;
    std::size_t used_ = 0;
    std::size_t evictions_ = 0;
    std::list<Entry> lru_;  // front = most recent
    std::unordered_map<std::string, std::list<Entry>::iterator> index_;
};

}  // namespace pf
