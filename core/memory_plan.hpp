// The memory plan: before any node computes, what each node will allocate (its outputs, from the
// information and request passes, and its working memory, from its declaration's memory hook),
// the run's planned peak, and the budget it must fit. The executor refuses a run whose plan
// exceeds the budget before anything runs, so a grid too large for the machine is one line and
// exit 2 instead of swapping for minutes and being killed.
//
// The model is coarse and errs high: every output stays alive until the run ends (the run's
// records hold them), and the largest working needs of as many nodes as there are worker
// threads may coincide. Inputs are counted once, as their producer's outputs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/data_request.hpp"

namespace pf {

struct NodeMemory {
    std::string id;
    std::string type;
    bool known = false;         // false: its sizes cannot be known before it runs (not counted)
    std::uint64_t outputs = 0;  // bytes
    std::uint64_t working = 0;  // bytes
    std::string what;           // from the node's hook, or why it is unknown
};

struct MemoryPlan {
    std::vector<NodeMemory> nodes;  // in the run's order
    std::uint64_t outputs = 0;      // all outputs
    std::uint64_t working = 0;      // the largest working needs that may coincide
    std::size_t largest = 0;        // index in nodes of the largest need (outputs + working)
    std::uint64_t limit = 0;        // the budget; 0 = none
    std::string limit_source;       // "80% of 23.4 GiB of physical memory", "--memory-limit 8G"

    std::uint64_t peak() const { return outputs + working; }
    bool over() const { return limit > 0 && peak() > limit; }
    // The refusal's text: the numbers, the node that needs most, and how to change the budget.
    std::string refusal() const;
};

// Bytes of the samples a request selects of a field (the whole field for a full request).
std::uint64_t field_bytes(const FieldInfo& info, const FieldRequest& request = FieldRequest::full());
// Bytes of a particle set of `count` particles: positions and the four conventional attributes.
std::uint64_t particle_bytes(std::uint64_t count);

// Physical memory, or the cgroup's limit when it is lower (a container, a batch job's slot).
std::uint64_t physical_memory_bytes();
// The default budget: this fraction of physical_memory_bytes().
inline constexpr double kDefaultMemoryFraction = 0.8;

// A memory budget as the user writes it: "16G", "512M", "1.5T", "2048K", "1000000" (bytes),
// "50%" (of physical memory), or "none" (no check). Units are binary (G = 2^30).
struct MemoryLimit {
    std::uint64_t bytes = 0;  // 0 = none
    std::string source;       // for messages
};
std::optional<MemoryLimit> parse_memory_limit(std::string_view text);
MemoryLimit default_memory_limit();

// "1.50 GiB", "312 MiB", "4.0 KiB", "12 B".
std::string bytes_text(std::uint64_t bytes);

}  // namespace pf
