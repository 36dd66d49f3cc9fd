// Node types that exist only in tests, to observe the engine: how often each node ran, how many
// ran at once, failures and cancellation. Their state lives in a Probe the test owns.
#pragma once

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <string>

#include "core/node_type.hpp"

namespace pf::test {

struct Probe {
    std::mutex mutex;
    std::map<std::string, int> runs;  // node id -> compute calls
    std::atomic<int> active{0};
    std::atomic<int> max_active{0};
    std::atomic<int> rendezvous{0};

    int runs_of(const std::string& id) {
        std::lock_guard lock(mutex);
        return runs[id];
    }
    int total_runs() {
        std::lock_guard lock(mutex);
        int n = 0;
        for (auto& [id, c] : runs) n += c;
        return n;
    }
};

// Registers:
//   Number   (param value) -> out
//   Add      (a, b)        -> out = a + b (+ param offset)
//   Meet     (in)          -> out = in; waits up to 5 s for a second Meet to be running at once
//   Fail     (in optional) -> throws a UserError
//   Spin     (in optional) -> loops calling progress() until cancelled (10 s safety limit)
//   Cancel   (in optional) -> sets the run's cancel flag from inside a node (simulates Ctrl-C)
//   Field    (param n)     -> out ScalarField3D n x n x n of value
//   FieldSum (field)       -> out = sum of samples
//   ReadText (param file: input path) -> out = file size in bytes
//   Stamp    (in optional; param file: output path) -> record = ctx.provenance(file), as a writer embeds
void register_test_nodes(NodeRegistry& registry, Probe& probe, std::atomic<bool>* cancel_flag = nullptr);

}  // namespace pf::test
