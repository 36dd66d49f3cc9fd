// Checks on user errors shared by node tests: the error is a UserError of the expected code,
// one line, and nothing (HDF5's error stack included) was printed to stderr.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

#include "core/errors.hpp"

namespace pf::test {

// Runs f, expecting a UserError with `code` and nothing on stderr; returns the one-line text.
inline std::string error_of(const std::function<void()>& f, ErrorCode code) {
    testing::internal::CaptureStderr();
    std::string text;
    try {
        f();
        ADD_FAILURE() << "no UserError";
    } catch (const UserError& e) {
        text = e.format();
        EXPECT_EQ(e.code(), code) << text;
    }
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "") << "something was printed to stderr";
    EXPECT_EQ(text.find('\n'), std::string::npos) << text;
    return text;
}

// The error text names the parameter and the file.
inline void expect_names(const std::string& text, const std::string& param, const std::filesystem::path& file) {
    EXPECT_NE(text.find("parameter '" + param + "'"), std::string::npos) << text;
    EXPECT_NE(text.find(file.string()), std::string::npos) << text;
}

}  // namespace pf::test
