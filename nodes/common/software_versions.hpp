// The versions of plasmaflow and of the libraries its nodes use, as a JSON object's text, for
// provenance records: {"plasmaflow": {"version", "commit"}, "libraries": {...}, "compiler"}.
// The GL renderer is listed once the render thread runs (something rendered), else omitted.
#pragma once

#include <string>

namespace pf {

std::string software_versions_json();

namespace kernels {
std::string cgal_version();  // kernels/alpha_shape/cgal/version.cpp (compiled with CGAL's flags)
}

}  // namespace pf
