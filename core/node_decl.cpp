#include "core/node_decl.hpp"

#include <cctype>

namespace pf {

namespace {
template <class Decl>
const Decl* find_by_key(const std::vector<Decl>& v, std::string_view key) {
    for (const auto& d : v)
        if (d.key == key) return &d;
    return nullptr;
}

ParamDecl make_param(std::string key, ValueType type, Value def, std::string unit, std::string doc) {
    ParamDecl p;
    p.label = label_from_key(key);
    p.key = std::move(key);
    p.type = type;
    p.default_value = std::move(def);
    p.unit = std::move(unit);
    p.doc = std::move(doc);
    return p;
}
}  // namespace

const PortDecl* NodeDecl::find_input(std::string_view key) const { return find_by_key(inputs, key); }
const PortDecl* NodeDecl::find_output(std::string_view key) const { return find_by_key(outputs, key); }
const ParamDecl* NodeDecl::find_param(std::string_view key) const { return find_by_key(params, key); }

namespace {
template <class D>
const D* find_by_any_key(const std::vector<D>& decls, std::string_view key) {
    if (const D* d = find_by_key(decls, key)) return d;
    for (const D& d : decls)
        for (const std::string& f : d.former_keys)
            if (f == key) return &d;
    return nullptr;
}
}  // namespace

const PortDecl* NodeDecl::find_input_by_any_key(std::string_view key) const { return find_by_any_key(inputs, key); }
const PortDecl* NodeDecl::find_output_by_any_key(std::string_view key) const { return find_by_any_key(outputs, key); }
const ParamDecl* NodeDecl::find_param_by_any_key(std::string_view key) const { return find_by_any_key(params, key); }

PortDecl formerly(PortDecl p, std::string former) {
    p.former_keys.push_back(std::move(former));
    return p;
}

ParamDecl formerly(ParamDecl p, std::string former) {
    p.former_keys.push_back(std::move(former));
    return p;
}

PortDecl with_dimension(PortDecl p, UnitDimension d) {
    p.dimension = d;
    return p;
}

std::string label_from_key(const std::string& key) {
    std::string out = key;
    for (char& c : out)
        if (c == '_') c = ' ';
    if (!out.empty()) out[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(out[0])));
    return out;
}

PortDecl port(std::string key, ValueType type, std::string doc, std::string unit) {
    PortDecl p;
    p.label = label_from_key(key);
    p.key = std::move(key);
    p.type = type;
    p.doc = std::move(doc);
    p.unit = std::move(unit);
    return p;
}

PortDecl optional_port(std::string key, ValueType type, std::string doc, std::string unit) {
    PortDecl p = port(std::move(key), type, std::move(doc), std::move(unit));
    p.optional = true;
    return p;
}

ParamDecl number_param(std::string key, double def, std::optional<double> min, std::optional<double> max,
                       std::string unit, std::string doc) {
    ParamDecl p = make_param(std::move(key), ValueType::Number, def, std::move(unit), std::move(doc));
    p.min = min;
    p.max = max;
    return p;
}

ParamDecl integer_param(std::string key, std::int64_t def, std::optional<double> min,
                        std::optional<double> max, std::string doc) {
    ParamDecl p = make_param(std::move(key), ValueType::Integer, def, {}, std::move(doc));
    p.min = min;
    p.max = max;
    return p;
}

ParamDecl bool_param(std::string key, bool def, std::string doc) {
    return make_param(std::move(key), ValueType::Bool, def, {}, std::move(doc));
}

ParamDecl string_param(std::string key, std::string def, std::string doc) {
    return make_param(std::move(key), ValueType::String, std::move(def), {}, std::move(doc));
}

ParamDecl enum_param(std::string key, std::string def, std::vector<std::string> options, std::string doc) {
    ParamDecl p = make_param(std::move(key), ValueType::Enum, std::move(def), {}, std::move(doc));
    p.options = std::move(options);
    return p;
}

ParamDecl vec3_param(std::string key, Vec3 def, std::optional<double> min, std::optional<double> max,
                     std::string unit, std::string doc) {
    ParamDecl p = make_param(std::move(key), ValueType::Vec3, def, std::move(unit), std::move(doc));
    p.min = min;
    p.max = max;
    return p;
}

ParamDecl int3_param(std::string key, Int3 def, std::optional<double> min, std::optional<double> max,
                     std::string doc) {
    ParamDecl p = make_param(std::move(key), ValueType::Int3, def, {}, std::move(doc));
    p.min = min;
    p.max = max;
    return p;
}

ParamDecl path_param(std::string key, std::string def, FileRole role, std::string doc) {
    ParamDecl p = make_param(std::move(key), ValueType::FilePath, std::move(def), {}, std::move(doc));
    p.file_role = role;
    return p;
}

const char* distribution_name(Distribution d) {
    switch (d) {
        case Distribution::RankZero: return "rank 0";
        case Distribution::Slabs: return "slabs";
        case Distribution::Collective: return "collective";
    }
    return "?";
}

}  // namespace pf
