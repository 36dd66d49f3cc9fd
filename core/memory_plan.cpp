#include "core/memory_plan.hpp"

#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

namespace pf {

std::uint64_t field_bytes(const FieldInfo& info, const FieldRequest& request) {
    const std::uint64_t samples =
        request.is_full() ? info.grid.size() : select_samples(info.grid, request).size();
    // Unknown precision: float32, the engine's default for fields.
    const std::uint64_t each = info.precision == Precision::Float64 ? 8 : 4;
    return samples * each * (info.vector ? 3 : 1);
}

std::uint64_t particle_bytes(std::uint64_t count) { return count * 7 * sizeof(double); }

namespace {

// A cgroup limit file's value ("max" or a number of bytes); nullopt when absent or unlimited.
std::optional<std::uint64_t> cgroup_limit(const char* path) {
    std::ifstream f(path);
    std::string text;
    if (!(f >> text) || text == "max") return std::nullopt;
    try {
        const unsigned long long v = std::stoull(text);
        // cgroup v1 writes a huge page-aligned number for "no limit".
        if (v == 0 || v >= (1ull << 62)) return std::nullopt;
        return v;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

std::string percent_text(double fraction) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g%%", fraction * 100.0);
    return buf;
}

}  // namespace

std::uint64_t physical_memory_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    std::uint64_t bytes = pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page)
                                                : std::uint64_t{0};
    for (const char* p : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"})
        if (auto c = cgroup_limit(p); c && (bytes == 0 || *c < bytes)) bytes = *c;
    return bytes;
}

MemoryLimit default_memory_limit() {
    const std::uint64_t phys = physical_memory_bytes();
    if (phys == 0) return {};  // unknown machine: no check rather than a wrong one
    return {static_cast<std::uint64_t>(static_cast<double>(phys) * kDefaultMemoryFraction),
            percent_text(kDefaultMemoryFraction) + " of " + bytes_text(phys) + " of physical memory"};
}

std::optional<MemoryLimit> parse_memory_limit(std::string_view text) {
    const std::string source = "--memory-limit " + std::string(text);
    if (text == "none") return MemoryLimit{0, source};
    if (text.empty()) return std::nullopt;
    std::size_t used = 0;
    double v = 0;
    try {
        v = std::stod(std::string(text), &used);
    } catch (const std::exception&) {
        return std::nullopt;
    }
    if (!std::isfinite(v) || v <= 0) return std::nullopt;
    std::string_view unit = text.substr(used);
    if (unit == "%") {
        if (v > 100) return std::nullopt;
        const std::uint64_t phys = physical_memory_bytes();
        if (phys == 0) return std::nullopt;
        return MemoryLimit{static_cast<std::uint64_t>(static_cast<double>(phys) * v / 100.0),
                           source + " (of " + bytes_text(phys) + " of physical memory)"};
    }
    if (unit.size() == 3 && unit.substr(1) == "iB") unit = unit.substr(0, 1);  // "GiB" as "G"
    double scale = 1;
    if (unit.empty() || unit == "B") scale = 1;
    else if (unit.size() == 1) {
        switch (std::toupper(static_cast<unsigned char>(unit[0]))) {
            case 'K': scale = 0x1p10; break;
            case 'M': scale = 0x1p20; break;
            case 'G': scale = 0x1p30; break;
            case 'T': scale = 0x1p40; break;
            default: return std::nullopt;
        }
    } else {
        return std::nullopt;
    }
    const double bytes = v * scale;
    if (bytes < 1 || bytes > 0x1p62) return std::nullopt;
    return MemoryLimit{static_cast<std::uint64_t>(bytes), source};
}

std::string bytes_text(std::uint64_t bytes) {
    char buf[48];
    const double b = static_cast<double>(bytes);
    if (bytes >= (1ull << 30)) std::snprintf(buf, sizeof buf, "%.2f GiB", b / 0x1p30);
    else if (bytes >= (1ull << 20)) std::snprintf(buf, sizeof buf, "%.0f MiB", b / 0x1p20);
    else if (bytes >= (1ull << 10)) std::snprintf(buf, sizeof buf, "%.1f KiB", b / 0x1p10);
    else std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(bytes));
    return buf;
}

std::string MemoryPlan::refusal() const {
    std::string text = "the run needs about " + bytes_text(peak()) + " of memory at its peak (" +
                       bytes_text(outputs) + " of outputs, " + bytes_text(working) +
                       " of working memory), over the limit of " + bytes_text(limit) + " (" + limit_source + ")";
    if (largest < nodes.size()) {
        const NodeMemory& n = nodes[largest];
        text += "; the largest part is node '" + n.id + "' (" + n.type + "): " + bytes_text(n.outputs + n.working);
        if (!n.what.empty()) text += ", " + n.what;
    }
    return text + ". Use smaller grids (a Crop, a stride, a coarser preview) or --memory-limit to change "
                  "the budget";
}

}  // namespace pf
