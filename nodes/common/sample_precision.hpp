// The `precision` parameters of the nodes that make or read fields: the sample type, spelt
// float32 | float64 (with auto where the file decides). One table, so every node spells and reads
// them alike (docs/glossary.md).
#pragma once

#include <optional>

#include "core/data_types.hpp"
#include "core/node_decl.hpp"

namespace pf::node {

inline const Choices<Precision> kSamplePrecisions{{"float32", Precision::Float32}, {"float64", Precision::Float64}};
// auto: the file's own type (nullopt).
inline const Choices<std::optional<Precision>> kSamplePrecisionsOrAuto{
    {"auto", std::nullopt}, {"float32", Precision::Float32}, {"float64", Precision::Float64}};

}  // namespace pf::node
