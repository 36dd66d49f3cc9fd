// Run progress for the terminal: on a TTY one live line per running node, redrawn in place;
// otherwise plain log lines (started, finished, warnings), safe for CI logs and pipes.
#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <ostream>
#include <string>

#include "core/executor.hpp"

namespace pf {

class TerminalProgress : public RunObserver {
public:
    TerminalProgress(std::ostream& err, bool live);
    ~TerminalProgress() override;

    void node_started(const std::string& id) override;
    void node_progress(const std::string& id, double fraction) override;
    void node_warning(const std::string& id, const std::string& message) override;
    void node_finished(const NodeRecord& record) override;

private:
    double now() const;
    void redraw_locked(bool force);
    void clear_live_locked();

    std::ostream& err_;
    bool live_;
    std::mutex mutex_;
    std::map<std::string, double> running_;  // node id -> fraction
    std::size_t drawn_lines_ = 0;
    double last_draw_ = -1.0;
    std::chrono::steady_clock::time_point t0_;
};

std::string human_bytes(std::size_t bytes);

}  // namespace pf
