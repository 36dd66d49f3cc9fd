// Helpers shared by the openPMD source files (not for nodes).
#pragma once

#include <hdf5.h>

#include <optional>
#include <set>
#include <string>
#include <vector>

#include "io/openpmd/openpmd.hpp"

namespace pf::opmd::detail {

// Collects format deviations seen while reading one object, reported once as a warning.
struct Notes {
    std::set<std::string> unterminated;  // string attributes without their NUL terminator
};

std::optional<std::string> text(hid_t obj, const std::string& name, const fs::path& file, Notes& notes);
std::optional<std::vector<std::string>> texts(hid_t obj, const std::string& name, const fs::path& file, Notes& notes);
void flush_notes(const Notes& notes, const fs::path& file, std::vector<std::string>& warnings);

// group + "/" + a relative openPMD path ("meshes/", "." and "./" = the group itself).
std::string join_path(const std::string& group, const std::string& relative);
bool is_group(hid_t file, const std::string& path);
bool path_exists(hid_t file, const std::string& path);

}  // namespace pf::opmd::detail
