// plasmaflow's version (CMake's project version) and the git commit it was built from
// ("<12 hex digits>", "-dirty" when tracked files had changes, "unknown" outside a checkout).
// The definitions are generated at every build (cmake/version_info.cmake).
#pragma once

namespace pf {

const char* plasmaflow_version();
const char* plasmaflow_commit();

}  // namespace pf
