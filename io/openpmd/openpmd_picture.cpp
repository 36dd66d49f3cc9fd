// The record a first picture shows (see openpmd_picture.hpp).
#include "io/openpmd/openpmd_picture.hpp"

#include <algorithm>
#include <functional>
#include <tuple>

#include "core/errors.hpp"

namespace pf::opmd {
namespace {

bool all_constant(const MeshInfo& m) {
    return !m.components.empty() &&
           std::all_of(m.components.begin(), m.components.end(), [](const ComponentInfo& c) { return c.constant; });
}

std::string names_of(const std::vector<MeshInfo>& meshes) {
    std::string s;
    for (const auto& m : meshes) s += (s.empty() ? "" : ", ") + m.name;
    return s;
}

std::string components_of(const MeshInfo& m) {
    std::string s;
    for (const auto& c : m.components) s += (s.empty() ? "" : ", ") + c.name;
    return s;
}

}  // namespace

PictureChoice choose_picture_record(const std::vector<MeshInfo>& meshes, const std::string& requested,
                                    const std::string& source) {
    const ErrorContext where{{}, {}, "record", source, {}};
    const std::string listed = std::to_string(meshes.size()) + (meshes.size() == 1 ? " record: " : " records: ") +
                               names_of(meshes);
    if (meshes.empty()) throw UserError(ErrorCode::BadParameter, "the iteration has no mesh records", where);
    if (!requested.empty()) {
        const auto slash = requested.find('/');
        const std::string name = requested.substr(0, slash);
        const std::string component = slash == std::string::npos ? "" : requested.substr(slash + 1);
        const auto it = std::find_if(meshes.begin(), meshes.end(), [&](const MeshInfo& m) { return m.name == name; });
        if (it == meshes.end())
            throw UserError(ErrorCode::BadParameter, "no mesh record '" + name + "' (" + listed + ")", where);
        PictureChoice c{it->name, component, false, ""};
        if (!component.empty()) {
            if (it->scalar)
                throw UserError(ErrorCode::BadParameter, "'" + name + "' is a scalar record; it has no component '" +
                                                             component + "'", where);
            if (!it->find(component))
                throw UserError(ErrorCode::BadParameter, "record '" + name + "' has no component '" + component +
                                                             "' (components: " + components_of(*it) + ")", where);
            c.reason = name + "/" + component + ", as asked";
        } else {
            c.magnitude = !it->scalar;
            c.reason = (c.magnitude ? "|" + name + "|, the magnitude of the vector record asked for" : name + ", as asked");
        }
        return c;
    }

    std::vector<std::string> skipped;
    std::vector<const MeshInfo*> candidates;
    for (const auto& m : meshes) {
        if (all_constant(m)) skipped.push_back(m.name);
        else candidates.push_back(&m);
    }
    if (candidates.empty())
        throw UserError(ErrorCode::BadParameter, "every mesh record is constant, nothing to draw (" + listed + ")",
                        ErrorContext{{}, {}, "record", source, "name one to draw it anyway"});
    const std::string tail = " (" + listed + (skipped.empty() ? "" : "; constant, passed over: ") +
                             [&] {
                                 std::string s;
                                 for (const auto& n : skipped) s += (s.empty() ? "" : ", ") + n;
                                 return s;
                             }() +
                             ")";
    auto pick = [&](const std::function<bool(const MeshInfo&)>& ok) -> const MeshInfo* {
        for (const MeshInfo* m : candidates)
            if (ok(*m)) return m;
        return nullptr;
    };
    auto has_dimension = [](const MeshInfo& m, const UnitDimension& d) { return m.dimension && *m.dimension == d; };
    auto choice = [&](const MeshInfo& m, const std::string& why) {
        PictureChoice c{m.name, "", !m.scalar, ""};
        c.reason = (c.magnitude ? "|" + m.name + "|" : m.name) + ": " + why + tail;
        return c;
    };
    if (const MeshInfo* m = pick([](const MeshInfo& r) { return r.name == "rho" || r.name == "Rho"; }))
        return choice(*m, "the charge density");
    if (const MeshInfo* m = pick([&](const MeshInfo& r) { return has_dimension(r, dimension::charge_density()); }))
        return choice(*m, "a charge density (C/m^3)");
    const std::tuple<std::string, UnitDimension, std::string> vectors[] = {
        {"E", dimension::electric_field(), "the electric field's magnitude"},
        {"B", dimension::magnetic_field(), "the magnetic field's magnitude"}};
    for (const auto& v : vectors) {
        const std::string& name = std::get<0>(v);
        const UnitDimension& dim = std::get<1>(v);
        if (const MeshInfo* m = pick([&](const MeshInfo& r) { return !r.scalar && (r.name == name || has_dimension(r, dim)); }))
            return choice(*m, std::get<2>(v));
    }
    return choice(*candidates.front(), "the first record that is not constant, no charge density, E or B vector");
}

}  // namespace pf::opmd
