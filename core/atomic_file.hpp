// Writing files so that a failure never leaves a half-written file or destroys the old one:
// the writer fills a temporary file in the destination's folder, which is then renamed over it.
#pragma once

#include <filesystem>
#include <functional>
#include <vector>

namespace pf {

// Calls write(temporary_path); on success renames it to `destination` (creating the folder),
// on any exception removes the temporary file and rethrows. Throws UserError(WriteFailed) when
// the folder cannot be made or the rename fails.
void write_file_atomically(const std::filesystem::path& destination,
                           const std::function<void(const std::filesystem::path&)>& write);

// Removes the temporary files ("NAME.tmp-PID-N") that processes no longer running left in
// `folder` and below (a writer killed mid-write, SIGKILL, cannot clean up). Temporaries of live
// processes stay. Returns the files removed; symlinks are not followed; errors are ignored.
std::vector<std::filesystem::path> remove_stale_temporaries(const std::filesystem::path& folder);

}  // namespace pf
