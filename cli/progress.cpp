#include "cli/progress.hpp"

#include <cstdio>

namespace pf {

std::string human_bytes(std::size_t bytes) {
    const char* units[] = {"B", "KB", "MB", "GB", "TB"};
    double v = static_cast<double>(bytes);
    int u = 0;
    while (v >= 1000.0 && u < 4) {
        v /= 1000.0;
        ++u;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", v, units[u]);
    return buf;
}

TerminalProgress::TerminalProgress(std::ostream& err, bool live)
    : err_(err), live_(live), t0_(std::chrono::steady_clock::now()) {}

TerminalProgress::~TerminalProgress() {
    std::lock_guard lock(mutex_);
    clear_live_locked();
}

double TerminalProgress::now() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void TerminalProgress::clear_live_locked() {
    if (!live_) return;
    for (std::size_t i = 0; i < drawn_lines_; ++i) err_ << "\x1b[1A\x1b[2K";
    drawn_lines_ = 0;
}

void TerminalProgress::redraw_locked(bool force) {
    if (!live_) return;
    double t = now();
    if (!force && t - last_draw_ < 0.1) return;
    last_draw_ = t;
    clear_live_locked();
    for (const auto& [id, f] : running_) {
        const int width = 30;
        const int filled = static_cast<int>(f * width);
        char line[160];
        std::snprintf(line, sizeof line, "  %-20.20s [%-*.*s] %5.1f%%", id.c_str(), width, filled,
                      "##############################", 100.0 * f);
        err_ << line << "\n";
        ++drawn_lines_;
    }
    err_.flush();
}

void TerminalProgress::node_started(const std::string& id) {
    std::lock_guard lock(mutex_);
    running_[id] = 0.0;
    if (!live_) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "[%7.2f s] ", now());
        err_ << buf << id << ": started\n";
    }
    redraw_locked(true);
}

void TerminalProgress::node_progress(const std::string& id, double fraction) {
    std::lock_guard lock(mutex_);
    running_[id] = fraction;
    redraw_locked(false);
}

void TerminalProgress::node_warning(const std::string& id, const std::string& message) {
    std::lock_guard lock(mutex_);
    clear_live_locked();
    err_ << "warning: node '" << id << "': " << message << "\n";
    redraw_locked(true);
}

void TerminalProgress::node_finished(const NodeRecord& r) {
    std::lock_guard lock(mutex_);
    running_.erase(r.id);
    clear_live_locked();
    std::size_t bytes = 0;
    for (const auto& [port, b] : r.output_bytes) bytes += b;
    char buf[64];
    std::snprintf(buf, sizeof buf, "[%7.2f s] ", now());
    err_ << buf << r.id << ": " << node_status_name(r.status);
    if (r.status == NodeStatus::Computed || r.status == NodeStatus::Cached) {
        char t[64];
        std::snprintf(t, sizeof t, " in %.3f s", r.wall_seconds);
        err_ << t << " (" << human_bytes(bytes) << ")";
    }
    err_ << "\n";
    if (!r.error.empty() && r.status == NodeStatus::Failed) err_ << "error: " << r.error << "\n";
    redraw_locked(true);
}

}  // namespace pf
