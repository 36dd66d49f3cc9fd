// What a port or a parameter holds: a plain value or a shared, immutable data object.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "core/data_types.hpp"

namespace pf {

// The type tag of a port or parameter. Enum and FilePath hold strings but are distinct types
// so that validation and the editor know what the string means.
enum class ValueType {
    Number,
    Integer,
    Bool,
    String,
    Enum,
    Vec3,
    Int3,
    FilePath,
    ScalarField3D,
    VectorField3D,
    Particles,
    TriangleMesh,
    Polylines,
    Image,
    Histogram,
};

// Stable key used in JSON, docs and messages ("number", "ScalarField3D", ...).
std::string_view value_type_name(ValueType t);
std::optional<ValueType> value_type_from_name(std::string_view name);
bool is_plain_type(ValueType t);  // a type a parameter can have

using Value = std::variant<std::monostate, double, std::int64_t, bool, std::string, Vec3, Int3,
                           std::shared_ptr<const ScalarField3D>, std::shared_ptr<const VectorField3D>,
                           std::shared_ptr<const Particles>, std::shared_ptr<const TriangleMesh>,
                           std::shared_ptr<const Polylines>, std::shared_ptr<const Image>,
                           std::shared_ptr<const Histogram>>;

bool is_empty(const Value& v);
std::size_t byte_size(const Value& v);

// Can a value produced on a port of type `from` feed a port or parameter of type `to`?
// Same type, integer <-> number (integral values only, checked at run time), int3 -> vec3,
// or a string into an enum/path.
bool link_compatible(ValueType from, ValueType to);

// Converts a plain value to the representation of `target` (integer -> number, int3 -> vec3,
// an integral number -> integer). Returns nullopt when it cannot.
std::optional<Value> coerce_plain(const Value& v, ValueType target);

// Short human text of a plain value, for messages and the CLI ("1.5e-07", "[1, 2, 3]", "true").
std::string plain_to_string(const Value& v);

// The natural type of a plain value as loaded from JSON (number, integer, bool, string, vec3, int3).
std::optional<ValueType> natural_type(const Value& v);

template <class T>
std::shared_ptr<const T> value_as(const Value& v) {
    if (auto p = std::get_if<std::shared_ptr<const T>>(&v)) return *p;
    return nullptr;
}

}  // namespace pf
