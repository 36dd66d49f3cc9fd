#include "core/atomic_file.hpp"

#include <signal.h>
#include <sys/types.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <string>
#include <system_error>

#include "core/errors.hpp"

namespace pf {

void write_file_atomically(const std::filesystem::path& destination,
                           const std::function<void(const std::filesystem::path&)>& write) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::path folder = destination.parent_path();
    if (!folder.empty()) {
        fs::create_directories(folder, ec);
        if (ec)
            throw UserError(ErrorCode::WriteFailed, "cannot create folder: " + ec.message(),
                            ErrorContext{{}, {}, {}, folder.string(), {}});
    }
    // Unique per process and call, so concurrent writers never share a temporary file.
    static std::atomic<unsigned> counter{0};
    const fs::path tmp = destination.string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                         std::to_string(counter.fetch_add(1));
    try {
        write(tmp);
    } catch (...) {
        fs::remove(tmp, ec);
        throw;
    }
    fs::rename(tmp, destination, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw UserError(ErrorCode::WriteFailed, "cannot rename the temporary file into place",
                        ErrorContext{{}, {}, {}, destination.string(), {}});
    }
}

std::vector<std::filesystem::path> remove_stale_temporaries(const std::filesystem::path& folder) {
    namespace fs = std::filesystem;
    std::vector<fs::path> removed;
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) return removed;
    for (fs::recursive_directory_iterator it(folder, fs::directory_options::skip_permission_denied, ec), end;
         !ec && it != end; it.increment(ec)) {
        if (!it->is_regular_file(ec)) continue;
        // NAME.tmp-PID-N, as write_file_atomically names them.
        const std::string name = it->path().filename().string();
        const auto tmp = name.rfind(".tmp-");
        if (tmp == std::string::npos) continue;
        const std::string rest = name.substr(tmp + 5);
        const auto dash = rest.find('-');
        if (dash == std::string::npos || dash == 0 || dash + 1 == rest.size() ||
            rest.find_first_not_of("0123456789-") != std::string::npos || rest.find('-', dash + 1) != std::string::npos)
            continue;
        const long pid = std::strtol(rest.substr(0, dash).c_str(), nullptr, 10);
        if (pid <= 0 || pid == ::getpid()) continue;
        if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
        if (fs::remove(it->path(), ec)) removed.push_back(it->path());
        ec.clear();
    }
    return removed;
}

}  // namespace pf
