// The one progress-and-cancel type every kernel takes: a kernel reports how far it is and polls
// whether to stop, through two plain callbacks, and never sees the node that runs it (a node
// passes ctx.progress and ctx.cancelled; a test or a benchmark passes its own, or nothing).
#pragma once

#include <functional>

namespace pf::kernels {

struct Progress {
    // The fraction done, in [0, 1]; called from the calling thread only, between phases or
    // batches. May throw (a node's ctx.progress throws Cancelled) to stop the kernel there.
    std::function<void(double)> progress;
    // Whether to stop; may be polled from worker threads. A kernel that sees true returns early
    // (what it returns then is discarded by its caller).
    std::function<bool()> cancelled;

    void report(double fraction) const {
        if (progress) progress(fraction);
    }
    bool stop_requested() const { return cancelled && cancelled(); }
};

}  // namespace pf::kernels
