#include "core/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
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

}  // namespace pf
