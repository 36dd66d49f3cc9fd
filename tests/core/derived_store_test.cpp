// Derived values in the run's cache (core/derived_store.hpp): kept beside node outputs in one LRU
// under one budget, found only as derived values (never as outputs, whatever the key), replaced
// under the same key, and evicted with the outputs least recently used first.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "core/cache.hpp"

namespace pf::test {
namespace {
namespace derived_store_test {

std::shared_ptr<const void> blob(std::size_t n) { return std::make_shared<const std::vector<char>>(n, 'x'); }

TEST(DerivedStore, KeptBesideOutputsUnderOneBudgetAndNeverServedAsOutputs) {
    OutputCache cache(1000);
    DerivedStore& store = cache;
    store.keep_derived("spectrum", blob(400), 400);
    cache.insert("spectrum", ValueMap{{"x", 1.0}}, 300);  // an output under the same text: another entry
    EXPECT_EQ(cache.used_bytes(), 700u);
    EXPECT_EQ(cache.derived_bytes(), 400u);
    ASSERT_TRUE(store.find<std::vector<char>>("spectrum"));
    EXPECT_EQ(store.find<std::vector<char>>("spectrum")->size(), 400u);
    ASSERT_TRUE(cache.find("spectrum"));
    EXPECT_EQ(std::get<double>(cache.find("spectrum")->at("x")), 1.0);
    EXPECT_FALSE(store.find_derived("other"));
    // Replacing keeps one entry; a value over the whole budget is not kept.
    store.keep_derived("spectrum", blob(200), 200);
    EXPECT_EQ(cache.derived_bytes(), 200u);
    store.keep_derived("huge", blob(2000), 2000);
    EXPECT_FALSE(store.find_derived("huge"));
    EXPECT_EQ(cache.used_bytes(), 500u);
}

TEST(DerivedStore, EvictedWithTheOutputsLeastRecentlyUsedFirst) {
    OutputCache cache(1000);
    cache.keep_derived("old", blob(400), 400);
    cache.insert("a", ValueMap{{"x", 1.0}}, 400);
    ASSERT_TRUE(cache.find_derived("old"));  // now the most recent
    cache.insert("b", ValueMap{{"x", 2.0}}, 400);  // evicts "a", the least recent
    EXPECT_TRUE(cache.find_derived("old"));
    EXPECT_FALSE(cache.find("a"));
    cache.insert("c", ValueMap{{"x", 3.0}}, 700);  // needs both others out
    EXPECT_FALSE(cache.find_derived("old"));
    EXPECT_EQ(cache.derived_bytes(), 0u);
    EXPECT_EQ(cache.used_bytes(), 700u);
    cache.keep_derived("zero budget", blob(1), 1);
    OutputCache none(0);
    none.keep_derived("x", blob(1), 1);
    EXPECT_FALSE(none.find_derived("x"));
}

}  // namespace derived_store_test
}  // namespace
}  // namespace pf::test
