#include "core/value.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

namespace pf {

namespace {
constexpr std::array<std::pair<ValueType, std::string_view>, 15> kTypeNames{{
    {ValueType::Number, "number"},
    {ValueType::Integer, "integer"},
    {ValueType::Bool, "bool"},
    {ValueType::String, "string"},
    {ValueType::Enum, "enum"},
    {ValueType::Vec3, "vec3"},
    {ValueType::Int3, "int3"},
    {ValueType::FilePath, "path"},
    {ValueType::ScalarField3D, "ScalarField3D"},
    {ValueType::VectorField3D, "VectorField3D"},
    {ValueType::Particles, "Particles"},
    {ValueType::TriangleMesh, "TriangleMesh"},
    {ValueType::Polylines, "Polylines"},
    {ValueType::Image, "Image"},
    {ValueType::Histogram, "Histogram"},
}};

std::string number_text(double d) {
    if (std::isfinite(d) && std::floor(d) == d && std::fabs(d) < 1e15) {
        char i[40];
        std::snprintf(i, sizeof i, "%.0f", d);
        return i;
    }
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", d);
    // Prefer the shortest text that reads back to the same double.
    for (int prec = 1; prec <= 17; ++prec) {
        char s[40];
        std::snprintf(s, sizeof s, "%.*g", prec, d);
        if (std::strtod(s, nullptr) == d) return s;
    }
    return buf;
}
}  // namespace

std::string_view value_type_name(ValueType t) {
    for (const auto& [type, name] : kTypeNames)
        if (type == t) return name;
    return "?";
}

std::optional<ValueType> value_type_from_name(std::string_view name) {
    for (const auto& [type, n] : kTypeNames)
        if (n == name) return type;
    return std::nullopt;
}

bool is_plain_type(ValueType t) {
    switch (t) {
        case ValueType::Number:
        case ValueType::Integer:
        case ValueType::Bool:
        case ValueType::String:
        case ValueType::Enum:
        case ValueType::Vec3:
        case ValueType::Int3:
        case ValueType::FilePath:
            return true;
        default:
            return false;
    }
}

bool is_empty(const Value& v) { return std::holds_alternative<std::monostate>(v); }

std::size_t byte_size(const Value& v) {
    return std::visit(
        [](const auto& x) -> std::size_t {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, std::monostate>) {
                return 0;
            } else if constexpr (std::is_same_v<T, std::string>) {
                return x.size();
            } else if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, Vec3> ||
                                 std::is_same_v<T, Int3>) {
                return sizeof(T);
            } else {
                return x ? x->byte_size() : 0;
            }
        },
        v);
}

bool link_compatible(ValueType from, ValueType to) {
    if (from == to) return true;
    if (from == ValueType::Integer && to == ValueType::Number) return true;
    // A number into an integer is checked when the value arrives (it must be integral).
    if (from == ValueType::Number && to == ValueType::Integer) return true;
    if (from == ValueType::Int3 && to == ValueType::Vec3) return true;
    if (from == ValueType::String && (to == ValueType::Enum || to == ValueType::FilePath)) return true;
    return false;
}

std::optional<Value> coerce_plain(const Value& v, ValueType target) {
    switch (target) {
        case ValueType::Number:
            if (auto d = std::get_if<double>(&v)) return Value{*d};
            if (auto i = std::get_if<std::int64_t>(&v)) return Value{static_cast<double>(*i)};
            return std::nullopt;
        case ValueType::Integer:
            if (auto i = std::get_if<std::int64_t>(&v)) return Value{*i};
            if (auto d = std::get_if<double>(&v)) {
                if (std::isfinite(*d) && std::floor(*d) == *d && std::fabs(*d) < 9.0e15)
                    return Value{static_cast<std::int64_t>(*d)};
            }
            return std::nullopt;
        case ValueType::Bool:
            if (auto b = std::get_if<bool>(&v)) return Value{*b};
            return std::nullopt;
        case ValueType::String:
        case ValueType::Enum:
        case ValueType::FilePath:
            if (auto s = std::get_if<std::string>(&v)) return Value{*s};
            return std::nullopt;
        case ValueType::Vec3:
            if (auto a = std::get_if<Vec3>(&v)) return Value{*a};
            if (auto a = std::get_if<Int3>(&v))
                return Value{Vec3{static_cast<double>((*a)[0]), static_cast<double>((*a)[1]),
                                  static_cast<double>((*a)[2])}};
            return std::nullopt;
        case ValueType::Int3:
            if (auto a = std::get_if<Int3>(&v)) return Value{*a};
            if (auto a = std::get_if<Vec3>(&v)) {
                Int3 out{};
                for (std::size_t c = 0; c < 3; ++c) {
                    double d = (*a)[c];
                    if (!std::isfinite(d) || std::floor(d) != d || std::fabs(d) >= 9.0e15)
                        return std::nullopt;
                    out[c] = static_cast<std::int64_t>(d);
                }
                return Value{out};
            }
            return std::nullopt;
        default:
            return std::nullopt;
    }
}

std::string plain_to_string(const Value& v) {
    return std::visit(
        [](const auto& x) -> std::string {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, std::monostate>) {
                return "(unset)";
            } else if constexpr (std::is_same_v<T, double>) {
                return number_text(x);
            } else if constexpr (std::is_same_v<T, std::int64_t>) {
                return std::to_string(x);
            } else if constexpr (std::is_same_v<T, bool>) {
                return x ? "true" : "false";
            } else if constexpr (std::is_same_v<T, std::string>) {
                return x;
            } else if constexpr (std::is_same_v<T, Vec3>) {
                return "[" + number_text(x[0]) + ", " + number_text(x[1]) + ", " + number_text(x[2]) + "]";
            } else if constexpr (std::is_same_v<T, Int3>) {
                return "[" + std::to_string(x[0]) + ", " + std::to_string(x[1]) + ", " +
                       std::to_string(x[2]) + "]";
            } else {
                return "(data)";
            }
        },
        v);
}

std::optional<ValueType> natural_type(const Value& v) {
    switch (v.index()) {
        case 1: return ValueType::Number;
        case 2: return ValueType::Integer;
        case 3: return ValueType::Bool;
        case 4: return ValueType::String;
        case 5: return ValueType::Vec3;
        case 6: return ValueType::Int3;
        default: return std::nullopt;
    }
}

}  // namespace pf
