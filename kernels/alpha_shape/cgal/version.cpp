// CGAL's version, compiled here because only this library sees CGAL's headers.
#include <CGAL/version.h>

#include <string>

namespace pf::kernels {

std::string cgal_version() { return CGAL_VERSION_STR; }

}  // namespace pf::kernels
