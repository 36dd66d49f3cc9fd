#include "core/unit_dimension.hpp"

#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

namespace pf {

bool UnitDimension::dimensionless() const {
    for (double e : exponents)
        if (e != 0.0) return false;
    return true;
}

UnitDimension UnitDimension::times(const UnitDimension& o) const {
    UnitDimension r;
    for (std::size_t i = 0; i < 7; ++i) r.exponents[i] = exponents[i] + o.exponents[i];
    return r;
}

UnitDimension UnitDimension::over(const UnitDimension& o) const {
    UnitDimension r;
    for (std::size_t i = 0; i < 7; ++i) r.exponents[i] = exponents[i] - o.exponents[i];
    return r;
}

namespace dimension {
UnitDimension make(double L, double M, double T, double I, double theta, double N, double J) {
    return UnitDimension{{L, M, T, I, theta, N, J}};
}
UnitDimension none() { return {}; }
UnitDimension length() { return make(1, 0, 0, 0); }
UnitDimension charge() { return make(0, 0, 1, 1); }
UnitDimension mass() { return make(0, 1, 0, 0); }
UnitDimension charge_density() { return make(-3, 0, 1, 1); }
UnitDimension current_density() { return make(-2, 0, 0, 1); }
UnitDimension electric_field() { return make(1, 1, -3, -1); }
UnitDimension magnetic_field() { return make(0, 1, -2, -1); }
UnitDimension potential() { return make(2, 1, -3, -1); }
UnitDimension momentum() { return make(1, 1, -1, 0); }
}  // namespace dimension

namespace {

std::string power_text(const char* symbol, double e) {
    if (e == 1.0) return symbol;
    char buf[48];
    std::snprintf(buf, sizeof buf, "%s^%g", symbol, e);
    return buf;
}

std::string join_powers(const UnitDimension& d, const char* const symbols[7]) {
    std::string out;
    for (std::size_t i = 0; i < 7; ++i) {
        if (d.exponents[i] == 0.0) continue;
        out += (out.empty() ? "" : " ") + power_text(symbols[i], d.exponents[i]);
    }
    return out.empty() ? "1" : out;
}

}  // namespace

std::string dimension_exponents_text(const UnitDimension& d) {
    static const char* const symbols[7] = {"L", "M", "T", "I", "theta", "N", "J"};
    return join_powers(d, symbols);
}

namespace {
const std::vector<std::pair<UnitDimension, const char*>>& named_units() {
    static const std::vector<std::pair<UnitDimension, const char*>> named{
        {dimension::none(), "1"},
        {dimension::length(), "m"},
        {dimension::charge(), "C"},
        {dimension::mass(), "kg"},
        {dimension::make(0, 0, 1, 0), "s"},
        {dimension::charge_density(), "C/m^3"},
        {dimension::current_density(), "A/m^2"},
        {dimension::electric_field(), "V/m"},
        {dimension::magnetic_field(), "T"},
        {dimension::potential(), "V"},
        {dimension::momentum(), "kg m/s"},
        {dimension::make(-3, 0, 0, 0), "m^-3"},
        {dimension::make(2, 1, -2, 0), "J"},
        {dimension::make(-1, 1, -2, 0), "J/m^3"},
        {dimension::make(0, 0, 0, 1), "A"},
    };
    return named;
}
}  // namespace

std::optional<UnitDimension> dimension_from_unit(const std::string& unit) {
    if (unit.empty() || unit == "1") return std::nullopt;  // "" means "not stated", not dimensionless
    for (const auto& [dim, text] : named_units())
        if (unit == text) return dim;
    return std::nullopt;
}

std::string dimension_unit_text(const UnitDimension& d) {
    for (const auto& [dim, text] : named_units())
        if (dim == d) return text;
    static const char* const units[7] = {"m", "kg", "s", "A", "K", "mol", "cd"};
    return join_powers(d, units);
}

std::string dimension_text(const UnitDimension& d) {
    return dimension_unit_text(d) + " (" + dimension_exponents_text(d) + ")";
}

}  // namespace pf
