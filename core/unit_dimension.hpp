// The physical dimension of a quantity as powers of the seven SI base quantities, in openPMD's
// `unitDimension` order: length L (m), mass M (kg), time T (s), current I (A), temperature theta
// (K), amount N (mol), luminous intensity J (cd). Fields may carry one; ports may expect one, and
// validation refuses links whose dimensions differ (naming both in readable form).
#pragma once

#include <array>
#include <optional>
#include <string>

namespace pf {

struct UnitDimension {
    std::array<double, 7> exponents{};  // L M T I theta N J

    bool operator==(const UnitDimension&) const = default;
    bool dimensionless() const;
    // Product and quotient of quantities: exponents add / subtract.
    UnitDimension times(const UnitDimension& o) const;
    UnitDimension over(const UnitDimension& o) const;
};

namespace dimension {
UnitDimension make(double L, double M, double T, double I, double theta = 0, double N = 0, double J = 0);
UnitDimension none();            // dimensionless
UnitDimension length();          // m
UnitDimension charge();          // C = A s
UnitDimension mass();            // kg
UnitDimension charge_density();  // C/m^3
UnitDimension current_density(); // A/m^2
UnitDimension electric_field();  // V/m
UnitDimension magnetic_field();  // T
UnitDimension potential();       // V
UnitDimension momentum();        // kg m/s
}  // namespace dimension

// "L^-3 T I" (exponents in L M T I theta N J order, 1 omitted; "1" when dimensionless).
std::string dimension_exponents_text(const UnitDimension& d);
// The SI unit: a named one where known ("C/m^3", "V/m", "T", "V"), else products of base units
// ("m^-3 s A").
std::string dimension_unit_text(const UnitDimension& d);
// The dimension of a named SI unit as dimension_unit_text writes it ("C/m^3", "V/m", "V", "T",
// "m", ...); nullopt for anything else (units are informative text elsewhere in the engine).
std::optional<UnitDimension> dimension_from_unit(const std::string& unit);
// Both, for messages: "C/m^3 (L^-3 T I)".
std::string dimension_text(const UnitDimension& d);

}  // namespace pf
