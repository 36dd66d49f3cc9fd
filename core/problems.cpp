#include "core/problems.hpp"

namespace pf {

std::string Problem::format() const {
    std::string out;
    if (!node_id.empty()) out += "node '" + node_id + "'";
    if (!key.empty()) out += std::string(out.empty() ? "" : ", ") + "'" + key + "'";
    if (!json_pointer.empty()) out += std::string(out.empty() ? "" : " ") + "(" + json_pointer + ")";
    if (!out.empty()) out += ": ";
    return out + message;
}

}  // namespace pf
