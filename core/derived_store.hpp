// Values a kernel derives from its inputs and may reuse in a later call, such as the potential's
// kernel spectrum (a pure function of the grid, 0.5 s and 160 MB at the main job's size). They
// belong to the run's cache, not to the process: the executor's OutputCache keeps them beside the
// node outputs, under the same budget (--cache-mb), least recently used first out, and the run
// report counts them. A kernel receives a DerivedStore* (nullptr: keep nothing; every call
// computes) and never sees more of the run. Thread-safe.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace pf {

class DerivedStore {
public:
    virtual ~DerivedStore() = default;
    // The value kept under `key`, or nullptr. Keys name what the value is and everything it
    // depends on ("poisson-spectrum:f32:..."), so a key found is the value wanted.
    virtual std::shared_ptr<const void> find_derived(const std::string& key) = 0;
    // Keeps `value` (of `bytes`) under `key` unless it alone exceeds the budget.
    virtual void keep_derived(const std::string& key, std::shared_ptr<const void> value, std::size_t bytes) = 0;

    template <class T>
    std::shared_ptr<const T> find(const std::string& key) {
        return std::static_pointer_cast<const T>(find_derived(key));
    }
};

}  // namespace pf
