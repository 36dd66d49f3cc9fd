// The real PIC output in ../shared/data/real (see each folder's README). Tests that use it skip,
// saying why, where ../shared is absent; the files are never copied into the repository.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace pf::test {

inline std::filesystem::path real(const std::string& relative) {
    return std::filesystem::path(PLASMAFLOW_SHARED_DIR) / "data/real" / relative;
}

}  // namespace pf::test

#define REQUIRE_FILE(p)                                                                                               \
    if (!std::filesystem::exists(p)) GTEST_SKIP() << "real data file " << (p) << " is absent (PLASMAFLOW_SHARED_DIR=" \
                                                  << PLASMAFLOW_SHARED_DIR << "); skipped"
