// Which mesh record of an openPMD iteration a first picture shows, chosen by physics: the charge
// density (a record named rho or Rho, then any record whose unitDimension is C/m^3), then |E|,
// then |B| (a vector record with the electric or magnetic field's dimension, or named E / B),
// then the first record that is not constant. Constant records are passed over: a volume of one
// value shows nothing. Used by `plasmaflow volume` (and meant for the editor's `view`).
#pragma once

#include <string>
#include <vector>

#include "io/openpmd/openpmd.hpp"

namespace pf::opmd {

struct PictureChoice {
    std::string record;
    std::string component;   // "" = the scalar record, or the magnitude of the vector record
    bool magnitude = false;  // a vector record drawn as |v|
    std::string reason;      // for the "chose" line: "Rho: the charge density (11 records: ...)"
};

// `requested` is "" (choose), "NAME" or "NAME/COMPONENT". Throws UserError(BadParameter) naming
// what exists when the record or component is not there, or when every record is constant.
// `source` (the series as given) goes into the error.
PictureChoice choose_picture_record(const std::vector<MeshInfo>& meshes, const std::string& requested,
                                    const std::string& source);

}  // namespace pf::opmd
