// Every environment variable plasmaflow reads, in one table: its name, what the program does when
// it is unset, what it changes, and the file that reads it. Library code reads one only through
// env_setting(), which refuses a name that is not in the table, so the table cannot miss one;
// `plasmaflow settings` prints it with the values set now, and docs/settings.md lists it
// (tests/architecture/check_layers.sh checks that no code reads PLASMAFLOW_* otherwise, and that
// the docs name every entry).
#pragma once

#include <string_view>
#include <vector>

namespace pf {

struct EnvSetting {
    const char* name;
    const char* when_unset;  // what the program does without it
    const char* meaning;     // the values it takes and what they change
    const char* read_by;     // the source file that reads it
    bool for_tests;          // meant for tests and diagnosis rather than for users
};

// The table, in the order `plasmaflow settings` prints it.
const std::vector<EnvSetting>& env_settings();

// std::getenv(name) for a name in the table (nullptr when unset); std::logic_error for a name that
// is not in it (a programming error, caught by any test that reaches the call).
const char* env_setting(std::string_view name);

}  // namespace pf
